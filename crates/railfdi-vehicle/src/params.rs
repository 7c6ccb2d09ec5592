//! Vehicle parameters (thesis Table 2.1) and their validation.

use crate::error::{non_negative, positive, VehicleError};
use crate::geometry::{BogieGeometry, N_DAMPER};

/// Physical parameters of the 13-DoF vertical vehicle.
///
/// [`Default`] gives thesis Table 2.1. Symbols in brackets are the thesis's.
/// Every field is checked by [`VehicleParams::validate`] (called by
/// [`crate::VehicleModel::new`]): masses, inertias, lengths and the primary,
/// reservoir and air-spring stiffnesses must be finite and `> 0`; damping
/// coefficients and the change-of-area stiffness `K_a` may be zero.
///
/// With the `serde` feature it reads and writes itself under its field
/// names (units in the names, as Table 2.1's); every key is optional and
/// defaults to the thesis vehicle, an unknown key is an error, and the
/// values are checked by [`VehicleParams::check`] afterwards:
///
/// ```
/// # #[cfg(feature = "serde")] {
/// use railfdi_vehicle::VehicleParams;
/// let p: VehicleParams = toml::from_str("primary_damping_ns_per_m = 21480.0").unwrap();
/// assert_eq!(p.primary_damping_ns_per_m, 21_480.0);
/// assert_eq!(p.bogie_mass_kg, VehicleParams::default().bogie_mass_kg);
/// assert!(toml::from_str::<VehicleParams>("bogie_mass = 1.0").is_err());
/// assert!(p.check().is_ok());
/// # }
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct VehicleParams {
    /// Carbody mass (`m_bd`), kg.
    pub carbody_mass_kg: f64,
    /// Carbody pitch inertia (`I_bdx`), kg·m².
    pub carbody_pitch_inertia_kgm2: f64,
    /// Carbody roll inertia (`I_bdy`), kg·m².
    pub carbody_roll_inertia_kgm2: f64,
    /// Bogie frame mass (`m_b`), kg (each bogie).
    pub bogie_mass_kg: f64,
    /// Bogie pitch inertia (`I_bx`), kg·m².
    pub bogie_pitch_inertia_kgm2: f64,
    /// Bogie roll inertia (`I_by`), kg·m².
    pub bogie_roll_inertia_kgm2: f64,
    /// Air-spring mid-point mass (`m_m`), kg (each of the four air springs).
    pub air_spring_mass_kg: f64,
    /// Bogie semi-spacing (`L_bdx`), m: bogie centres at `x = ±L_bdx`.
    pub bogie_semi_spacing_m: f64,
    /// Lateral semi-span of the air springs on the carbody (`L_bdy`), m.
    pub air_spring_semi_span_m: f64,
    /// Bogie semi-wheelbase (`L_bx`), m: wheelsets at `x = ±L_bx` from the bogie centre.
    pub semi_wheelbase_m: f64,
    /// Lateral semi-span of the primary suspensions and of the air springs on
    /// the bogie (`L_by`), m.
    pub semi_gauge_m: f64,
    /// Primary spring stiffness per corner (`K_p`), N/m.
    pub primary_stiffness_n_per_m: f64,
    /// Nominal primary damping per corner (`C`), N·s/m.
    pub primary_damping_ns_per_m: f64,
    /// Air-spring change-of-area stiffness (`K_a`), N/m (bogie to carbody).
    pub air_spring_area_stiffness_n_per_m: f64,
    /// Air-spring reservoir stiffness (`K_r`), N/m (bogie to mid-point mass).
    pub air_spring_reservoir_stiffness_n_per_m: f64,
    /// Air-spring main-volume stiffness (`K_s`), N/m (mid-point mass to carbody).
    pub air_spring_stiffness_n_per_m: f64,
    /// Surge-pipe damping (`C_r`), N·s/m (parallel with `K_r`).
    pub air_spring_damping_ns_per_m: f64,
    /// Per-corner multipliers of `K_p` (manufacturing spread), indexed like
    /// [`crate::DamperId::index`]. All 1 by default.
    pub primary_stiffness_factors: [f64; N_DAMPER],
    /// Per-damper multipliers of `C` for the healthy vehicle (manufacturing
    /// spread), indexed like [`crate::DamperId::index`]. All 1 by default.
    pub primary_damping_factors: [f64; N_DAMPER],
}

impl Default for VehicleParams {
    /// Thesis Table 2.1.
    fn default() -> Self {
        Self {
            carbody_mass_kg: 38_000.0,
            carbody_pitch_inertia_kgm2: 2.31e6,
            carbody_roll_inertia_kgm2: 1.44e4,
            bogie_mass_kg: 2_500.0,
            bogie_pitch_inertia_kgm2: 2_000.0,
            bogie_roll_inertia_kgm2: 720.0,
            air_spring_mass_kg: 5.0,
            bogie_semi_spacing_m: 9.5,
            air_spring_semi_span_m: 0.75,
            semi_wheelbase_m: 1.25,
            semi_gauge_m: 0.75,
            primary_stiffness_n_per_m: 2.5e6,
            primary_damping_ns_per_m: 17_900.0,
            air_spring_area_stiffness_n_per_m: 1.0,
            air_spring_reservoir_stiffness_n_per_m: 254e3,
            air_spring_stiffness_n_per_m: 508e3,
            air_spring_damping_ns_per_m: 30e3,
            primary_stiffness_factors: [1.0; N_DAMPER],
            primary_damping_factors: [1.0; N_DAMPER],
        }
    }
}

const STIFFNESS_FACTOR_FIELDS: [&str; N_DAMPER] = [
    "primary_stiffness_factors[0]",
    "primary_stiffness_factors[1]",
    "primary_stiffness_factors[2]",
    "primary_stiffness_factors[3]",
    "primary_stiffness_factors[4]",
    "primary_stiffness_factors[5]",
    "primary_stiffness_factors[6]",
    "primary_stiffness_factors[7]",
];

const DAMPING_FACTOR_FIELDS: [&str; N_DAMPER] = [
    "primary_damping_factors[0]",
    "primary_damping_factors[1]",
    "primary_damping_factors[2]",
    "primary_damping_factors[3]",
    "primary_damping_factors[4]",
    "primary_damping_factors[5]",
    "primary_damping_factors[6]",
    "primary_damping_factors[7]",
];

/// Vehicle parameters that passed [`VehicleParams::check`]; read-only (they
/// deref to [`VehicleParams`]), so code that takes them checks nothing
/// again.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedParams(VehicleParams);

impl std::ops::Deref for CheckedParams {
    type Target = VehicleParams;

    fn deref(&self) -> &VehicleParams {
        &self.0
    }
}

/// Thesis Table 2.1, which passes the checks (a unit test says so).
impl Default for CheckedParams {
    fn default() -> Self {
        Self(VehicleParams::default())
    }
}

impl CheckedParams {
    /// The plain parameters, e.g. to change one and check again.
    pub fn into_inner(self) -> VehicleParams {
        self.0
    }

    /// The bogie's corners, `L_bx` and `L_by` (both checked positive).
    ///
    /// ```
    /// use railfdi_vehicle::CheckedParams;
    /// assert_eq!(CheckedParams::default().bogie_geometry(), railfdi_vehicle::BogieGeometry::THESIS);
    /// ```
    pub fn bogie_geometry(&self) -> BogieGeometry {
        BogieGeometry::new(self.semi_wheelbase_m, self.semi_gauge_m)
            .unwrap_or_else(|_| unreachable!("checked positive by VehicleParams::check"))
    }
}

impl TryFrom<VehicleParams> for CheckedParams {
    type Error = VehicleError;

    fn try_from(p: VehicleParams) -> Result<Self, VehicleError> {
        p.check()
    }
}

impl VehicleParams {
    /// Checks every field ([`VehicleParams::validate`]) once, giving the
    /// checked parameters the model, the track inputs and the detectors
    /// take.
    ///
    /// ```
    /// use railfdi_vehicle::{VehicleError, VehicleParams};
    /// let checked = VehicleParams::default().check()?;
    /// assert_eq!(checked.semi_wheelbase_m, 1.25);
    /// let bad = VehicleParams { semi_gauge_m: -0.75, ..VehicleParams::default() };
    /// assert!(matches!(bad.check(), Err(VehicleError::NotPositive { field: "semi_gauge_m", .. })));
    /// # Ok::<(), VehicleError>(())
    /// ```
    pub fn check(self) -> Result<CheckedParams, VehicleError> {
        self.validate()?;
        Ok(CheckedParams(self))
    }

    /// Checks every field; the error names the first bad one.
    ///
    /// ```
    /// use railfdi_vehicle::{VehicleError, VehicleParams};
    /// let mut p = VehicleParams::default();
    /// assert!(p.validate().is_ok());
    /// p.bogie_mass_kg = -1.0;
    /// assert!(matches!(
    ///     p.validate(),
    ///     Err(VehicleError::NotPositive { field: "bogie_mass_kg", .. })
    /// ));
    /// ```
    pub fn validate(&self) -> Result<(), VehicleError> {
        positive("carbody_mass_kg", self.carbody_mass_kg)?;
        positive(
            "carbody_pitch_inertia_kgm2",
            self.carbody_pitch_inertia_kgm2,
        )?;
        positive("carbody_roll_inertia_kgm2", self.carbody_roll_inertia_kgm2)?;
        positive("bogie_mass_kg", self.bogie_mass_kg)?;
        positive("bogie_pitch_inertia_kgm2", self.bogie_pitch_inertia_kgm2)?;
        positive("bogie_roll_inertia_kgm2", self.bogie_roll_inertia_kgm2)?;
        positive("air_spring_mass_kg", self.air_spring_mass_kg)?;
        positive("bogie_semi_spacing_m", self.bogie_semi_spacing_m)?;
        positive("air_spring_semi_span_m", self.air_spring_semi_span_m)?;
        positive("semi_wheelbase_m", self.semi_wheelbase_m)?;
        positive("semi_gauge_m", self.semi_gauge_m)?;
        positive("primary_stiffness_n_per_m", self.primary_stiffness_n_per_m)?;
        non_negative("primary_damping_ns_per_m", self.primary_damping_ns_per_m)?;
        non_negative(
            "air_spring_area_stiffness_n_per_m",
            self.air_spring_area_stiffness_n_per_m,
        )?;
        positive(
            "air_spring_reservoir_stiffness_n_per_m",
            self.air_spring_reservoir_stiffness_n_per_m,
        )?;
        positive(
            "air_spring_stiffness_n_per_m",
            self.air_spring_stiffness_n_per_m,
        )?;
        non_negative(
            "air_spring_damping_ns_per_m",
            self.air_spring_damping_ns_per_m,
        )?;
        for (i, &f) in self.primary_stiffness_factors.iter().enumerate() {
            positive(STIFFNESS_FACTOR_FIELDS[i], f)?;
        }
        for (i, &f) in self.primary_damping_factors.iter().enumerate() {
            non_negative(DAMPING_FACTOR_FIELDS[i], f)?;
        }
        Ok(())
    }

    /// Distance of each wheelset behind the leading one, m: leading bogie
    /// front and rear, trailing bogie front and rear, `[0, 2 L_bx, 2 L_bdx,
    /// 2 (L_bdx + L_bx)]`.
    pub fn wheelset_offsets_m(&self) -> [f64; 4] {
        let (a, b) = (self.semi_wheelbase_m, self.bogie_semi_spacing_m);
        [0.0, 2.0 * a, 2.0 * b, 2.0 * (a + b)]
    }

    /// Time for a point of track to travel from a bogie's front wheelset to
    /// its rear one, `2 L_bx / V` in seconds (thesis `T_shift`).
    pub fn wheelset_delay_s(&self, speed_mps: f64) -> f64 {
        2.0 * self.semi_wheelbase_m / speed_mps
    }

    /// Time from the leading bogie's rear wheelset to the trailing bogie's
    /// front wheelset, `2 (L_bdx - L_bx) / V` in seconds.
    pub fn bogie_gap_delay_s(&self, speed_mps: f64) -> f64 {
        2.0 * (self.bogie_semi_spacing_m - self.semi_wheelbase_m) / speed_mps
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid() {
        assert_eq!(VehicleParams::default().validate(), Ok(()));
        // so the checked default is honest
        assert_eq!(
            VehicleParams::default().check(),
            Ok(CheckedParams::default())
        );
    }

    #[test]
    fn each_bad_field_is_named() {
        let p = VehicleParams {
            air_spring_damping_ns_per_m: f64::NAN,
            ..VehicleParams::default()
        };
        match p.validate() {
            Err(VehicleError::Negative { field, value }) => {
                assert_eq!(field, "air_spring_damping_ns_per_m");
                assert!(value.is_nan());
            }
            other => panic!("unexpected {other:?}"),
        }
        let mut p = VehicleParams::default();
        p.primary_stiffness_factors[5] = 0.0;
        assert_eq!(
            p.validate(),
            Err(VehicleError::NotPositive {
                field: "primary_stiffness_factors[5]",
                value: 0.0
            })
        );
        let p = VehicleParams {
            carbody_mass_kg: f64::INFINITY,
            ..VehicleParams::default()
        };
        assert!(matches!(
            p.validate(),
            Err(VehicleError::NotPositive {
                field: "carbody_mass_kg",
                ..
            })
        ));
    }

    #[test]
    fn zero_damping_and_area_stiffness_are_allowed() {
        let p = VehicleParams {
            primary_damping_ns_per_m: 0.0,
            air_spring_area_stiffness_n_per_m: 0.0,
            ..VehicleParams::default()
        };
        assert_eq!(p.validate(), Ok(()));
    }

    #[test]
    fn delays_follow_geometry() {
        let p = VehicleParams::default();
        assert!((p.wheelset_delay_s(50.0) - 0.05).abs() < 1e-15);
        assert!((p.bogie_gap_delay_s(50.0) - 0.33).abs() < 1e-15);
    }
}
