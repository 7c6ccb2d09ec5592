//! Primary damper laws and fault schedules.

use std::fmt;
use std::str::FromStr;

use crate::error::VehicleError;
use crate::geometry::{DamperId, N_DAMPER};

/// Force-velocity law of the primary dampers, relative to the nominal
/// coefficient `C`.
///
/// The force resists the extension velocity `v` (see
/// [`crate::geometry`] for the sign): `F = c(v)·v` acts to pull the bogie
/// corner back toward the wheel.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum DamperLaw {
    /// `F = C·v`.
    #[default]
    Linear,
    /// `F = extension·C·v` for `v > 0`, `compression·C·v` otherwise
    /// (thesis eq 4.1).
    Bilinear {
        /// Multiplier of `C` in extension (thesis 1.52).
        extension: f64,
        /// Multiplier of `C` in compression (thesis 0.48).
        compression: f64,
    },
}

impl DamperLaw {
    /// The thesis's bilinear damper: 1.52·C in extension, 0.48·C in compression.
    pub const fn bilinear_thesis() -> Self {
        Self::Bilinear {
            extension: 1.52,
            compression: 0.48,
        }
    }

    /// Checks the ratios of a bilinear law.
    pub fn validate(&self) -> Result<(), VehicleError> {
        if let DamperLaw::Bilinear {
            extension,
            compression,
        } = *self
        {
            for (which, value) in [("extension", extension), ("compression", compression)] {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(VehicleError::DamperRatio { which, value });
                }
            }
        }
        Ok(())
    }

    /// Short name as [`Display`](fmt::Display) prints it and
    /// [`FromStr`] reads it: `linear`, `bilinear` (the thesis's ratios) or
    /// `bilinear:E:C` (extension and compression multipliers).
    pub fn name(&self) -> String {
        self.to_string()
    }

    /// The mean of the extension and compression multipliers: the linear
    /// part the simulator discretises exactly.
    pub(crate) fn mean_ratio(&self) -> f64 {
        match *self {
            DamperLaw::Linear => 1.0,
            DamperLaw::Bilinear {
                extension,
                compression,
            } => 0.5 * (extension + compression),
        }
    }

    /// Half the difference of the multipliers: the force beyond the mean
    /// linear part is `half_asymmetry·C·|v|`.
    pub(crate) fn half_asymmetry(&self) -> f64 {
        match *self {
            DamperLaw::Linear => 0.0,
            DamperLaw::Bilinear {
                extension,
                compression,
            } => 0.5 * (extension - compression),
        }
    }

    /// Damper force in newtons for coefficient `c_ns_per_m` and extension
    /// velocity `v_mps`.
    pub fn force(&self, c_ns_per_m: f64, v_mps: f64) -> f64 {
        match *self {
            DamperLaw::Linear => c_ns_per_m * v_mps,
            DamperLaw::Bilinear {
                extension,
                compression,
            } => {
                let r = if v_mps > 0.0 { extension } else { compression };
                r * c_ns_per_m * v_mps
            }
        }
    }
}

/// A damper fault: from `onset_s` on, damper `damper` keeps the fraction
/// `remaining` of its healthy coefficient (1 = healthy, 0 = no damping).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// The faulty damper.
    pub damper: DamperId,
    /// Remaining fraction of damping, in `[0, 1]`.
    pub remaining: f64,
    /// Time from the start of the run at which the fault appears, s.
    pub onset_s: f64,
}

impl Fault {
    /// A fault on `damper` leaving `remaining` of its damping from `onset_s` on.
    pub const fn new(damper: DamperId, remaining: f64, onset_s: f64) -> Self {
        Self {
            damper,
            remaining,
            onset_s,
        }
    }

    /// Checks the level and onset.
    pub fn validate(&self) -> Result<(), VehicleError> {
        if !(self.remaining.is_finite() && (0.0..=1.0).contains(&self.remaining)) {
            return Err(VehicleError::FaultLevel {
                damper: self.damper,
                value: self.remaining,
            });
        }
        if !(self.onset_s.is_finite() && self.onset_s >= 0.0) {
            return Err(VehicleError::FaultOnset {
                damper: self.damper,
                value: self.onset_s,
            });
        }
        Ok(())
    }
}

/// A validated, time-ordered list of faults.
///
/// Several faults may be scheduled, on the same or different dampers; a
/// later fault on a damper replaces the earlier level (levels are fractions
/// of the healthy coefficient, not of the previous level).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FaultSchedule {
    faults: Vec<Fault>,
}

impl FaultSchedule {
    /// No faults: a healthy vehicle.
    pub fn healthy() -> Self {
        Self::default()
    }

    /// Validates each fault and sorts by onset (stable for equal onsets).
    ///
    /// ```
    /// use railfdi_vehicle::{Bogie, Corner, DamperId, Fault, FaultSchedule};
    /// // Thesis case 4.12: FL at 5 s, FR at 10 s, RL at 15 s, each to 50 %.
    /// let lead = |c| DamperId::new(Bogie::Leading, c);
    /// let s = FaultSchedule::new(vec![
    ///     Fault::new(lead(Corner::FrontLeft), 0.5, 5.0),
    ///     Fault::new(lead(Corner::FrontRight), 0.5, 10.0),
    ///     Fault::new(lead(Corner::RearLeft), 0.5, 15.0),
    /// ])?;
    /// assert_eq!(s.remaining_at(12.0)[lead(Corner::FrontRight).index()], 0.5);
    /// assert_eq!(s.remaining_at(12.0)[lead(Corner::RearLeft).index()], 1.0);
    /// # Ok::<(), railfdi_vehicle::VehicleError>(())
    /// ```
    pub fn new(mut faults: Vec<Fault>) -> Result<Self, VehicleError> {
        for f in &faults {
            f.validate()?;
        }
        faults.sort_by(|a, b| a.onset_s.total_cmp(&b.onset_s));
        Ok(Self { faults })
    }

    /// The faults, ordered by onset.
    pub fn faults(&self) -> &[Fault] {
        &self.faults
    }

    /// Remaining damping fraction of each damper at time `t_s` (faults with
    /// `onset_s <= t_s` are in force).
    pub fn remaining_at(&self, t_s: f64) -> [f64; N_DAMPER] {
        let mut r = [1.0; N_DAMPER];
        for f in self.faults.iter().take_while(|f| f.onset_s <= t_s) {
            r[f.damper.index()] = f.remaining;
        }
        r
    }

    /// Distinct onset times, ascending.
    pub(crate) fn onsets(&self) -> Vec<f64> {
        let mut t: Vec<f64> = self.faults.iter().map(|f| f.onset_s).collect();
        t.dedup();
        t
    }
}

impl fmt::Display for DamperLaw {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            DamperLaw::Linear => f.write_str("linear"),
            law if law == DamperLaw::bilinear_thesis() => f.write_str("bilinear"),
            DamperLaw::Bilinear {
                extension,
                compression,
            } => write!(f, "bilinear:{extension}:{compression}"),
        }
    }
}

impl FromStr for DamperLaw {
    type Err = VehicleError;

    /// `linear`, `bilinear` (thesis eq 4.1: 1.52 in extension, 0.48 in
    /// compression) or `bilinear:E:C`; the ratios are checked.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let unknown = || VehicleError::UnknownName {
            what: "damper law",
            value: s.to_string(),
            expected: "linear, bilinear or bilinear:E:C",
        };
        let law = match s.trim() {
            "linear" => DamperLaw::Linear,
            "bilinear" => DamperLaw::bilinear_thesis(),
            other => {
                let rest = other.strip_prefix("bilinear:").ok_or_else(unknown)?;
                let (e, c) = rest.split_once(':').ok_or_else(unknown)?;
                DamperLaw::Bilinear {
                    extension: e.trim().parse().map_err(|_| unknown())?,
                    compression: c.trim().parse().map_err(|_| unknown())?,
                }
            }
        };
        law.validate()?;
        Ok(law)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Bogie, Corner};

    const FL: DamperId = DamperId::new(Bogie::Leading, Corner::FrontLeft);

    #[test]
    fn bilinear_force_switches_at_zero() {
        let law = DamperLaw::bilinear_thesis();
        assert_eq!(law.force(1000.0, 2.0), 1.52 * 2000.0);
        assert_eq!(law.force(1000.0, -2.0), -0.48 * 2000.0);
        // mean part plus asymmetric part reproduces the law
        for v in [-1.3, -0.2, 0.0, 0.4, 2.0] {
            let split = law.mean_ratio() * 1000.0 * v + law.half_asymmetry() * 1000.0 * v.abs();
            assert!((split - law.force(1000.0, v)).abs() < 1e-9);
        }
    }

    #[test]
    fn bad_faults_are_rejected() {
        for bad in [-0.1, 1.5, f64::NAN] {
            assert!(matches!(
                FaultSchedule::new(vec![Fault::new(FL, bad, 1.0)]),
                Err(VehicleError::FaultLevel { .. })
            ));
        }
        assert!(matches!(
            FaultSchedule::new(vec![Fault::new(FL, 0.5, -1.0)]),
            Err(VehicleError::FaultOnset { .. })
        ));
        assert!(matches!(
            DamperLaw::Bilinear {
                extension: f64::NAN,
                compression: 0.5
            }
            .validate(),
            Err(VehicleError::DamperRatio {
                which: "extension",
                ..
            })
        ));
    }

    #[test]
    fn later_fault_replaces_earlier_level() {
        let s = FaultSchedule::new(vec![Fault::new(FL, 0.0, 8.0), Fault::new(FL, 0.5, 2.0)])
            .expect("valid");
        assert_eq!(s.remaining_at(1.0)[0], 1.0);
        assert_eq!(s.remaining_at(2.0)[0], 0.5);
        assert_eq!(s.remaining_at(9.0)[0], 0.0);
        assert_eq!(s.onsets(), vec![2.0, 8.0]);
    }

    #[test]
    fn damper_laws_print_and_parse_themselves() {
        for law in [
            DamperLaw::Linear,
            DamperLaw::bilinear_thesis(),
            DamperLaw::Bilinear {
                extension: 1.3,
                compression: 0.7,
            },
        ] {
            assert_eq!(law.to_string().parse::<DamperLaw>(), Ok(law));
        }
        assert_eq!(DamperLaw::bilinear_thesis().to_string(), "bilinear");
        assert!(matches!(
            "cubic".parse::<DamperLaw>(),
            Err(VehicleError::UnknownName { .. })
        ));
        assert!(matches!(
            "bilinear:-1:0.5".parse::<DamperLaw>(),
            Err(VehicleError::DamperRatio { .. })
        ));
    }
}
