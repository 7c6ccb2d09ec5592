//! Modal analysis: eigenvalues of the state matrix, natural frequencies,
//! damping ratios and a label for each oscillatory mode.
//!
//! Frequency is the undamped natural frequency `|λ|/2π` and the damping
//! ratio `-Re λ / |λ|`, as in thesis Table 2.2.
//!
//! Labels come from the eigenvector: each oscillatory mode's kinetic-energy
//! share `m_i |v_i|²` is taken per body (carbody, leading bogie, trailing
//! bogie) and motion (bounce, pitch, roll), and the nine labels are handed
//! out greedily, largest share first, one label per mode. The two bogies of
//! a symmetric vehicle are coupled through the carbody, so their modes of
//! the same motion are in-phase and anti-phase combinations (about 50 % in
//! each bogie) with frequencies a few parts in 10⁴ apart; "leading" then
//! goes to whichever has the larger leading share, which is arbitrary but
//! harmless since the two frequencies and damping ratios agree to 10⁻³. A
//! faulty bogie breaks the tie, and a strong fault can also mix its pitch
//! and roll, in which case the labels say which motion dominates.

use std::fmt;

use faer::Mat;
use num_complex::Complex64;

use crate::error::VehicleError;
use crate::geometry::{Bogie, Dof, N_DOF, N_STATE};
use crate::model::{StateSpace, VehicleModel};

/// The body a mode mainly moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Body {
    /// The carbody.
    Carbody,
    /// One of the bogie frames.
    Bogie(Bogie),
}

/// The motion of a mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Motion {
    /// Vertical translation.
    Bounce,
    /// Rotation about the lateral axis.
    Pitch,
    /// Rotation about the longitudinal axis.
    Roll,
}

/// Which body moves and how: `carbody_bounce`, ..., `trailing_bogie_roll`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ModeLabel {
    /// The dominant body.
    pub body: Body,
    /// The dominant motion.
    pub motion: Motion,
}

impl ModeLabel {
    /// The nine labels in Table 2.2 order.
    pub const ALL: [ModeLabel; 9] = {
        const B: [Body; 3] = [
            Body::Carbody,
            Body::Bogie(Bogie::Leading),
            Body::Bogie(Bogie::Trailing),
        ];
        const M: [Motion; 3] = [Motion::Bounce, Motion::Pitch, Motion::Roll];
        let mut all = [ModeLabel {
            body: Body::Carbody,
            motion: Motion::Bounce,
        }; 9];
        let mut i = 0;
        while i < 9 {
            all[i] = ModeLabel {
                body: B[i / 3],
                motion: M[i % 3],
            };
            i += 1;
        }
        all
    };

    /// Snake-case name, e.g. `leading_bogie_pitch`.
    pub fn name(&self) -> &'static str {
        const NAMES: [&str; 9] = [
            "carbody_bounce",
            "carbody_pitch",
            "carbody_roll",
            "leading_bogie_bounce",
            "leading_bogie_pitch",
            "leading_bogie_roll",
            "trailing_bogie_bounce",
            "trailing_bogie_pitch",
            "trailing_bogie_roll",
        ];
        let b = match self.body {
            Body::Carbody => 0,
            Body::Bogie(Bogie::Leading) => 1,
            Body::Bogie(Bogie::Trailing) => 2,
        };
        let m = match self.motion {
            Motion::Bounce => 0,
            Motion::Pitch => 1,
            Motion::Roll => 2,
        };
        NAMES[3 * b + m]
    }
}

impl fmt::Display for ModeLabel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One oscillatory mode (a complex-conjugate eigenvalue pair).
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// What moves, or `None` when the eigenvector does not fit the pattern.
    pub label: Option<ModeLabel>,
    /// The eigenvalue with positive imaginary part, 1/s.
    pub eigenvalue: Complex64,
    /// Undamped natural frequency `|λ|/2π`, Hz.
    pub frequency_hz: f64,
    /// Damping ratio `-Re λ/|λ|`.
    pub damping_ratio: f64,
    /// Kinetic-energy share of each body and motion, `[body][motion]` with
    /// bodies carbody, leading, trailing and motions bounce, pitch, roll.
    /// Sums to at most 1 (the rest is in the air-spring masses).
    pub participation: [[f64; 3]; 3],
}

/// Result of a modal analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalAnalysis {
    /// Oscillatory modes, labelled ones in [`ModeLabel::ALL`] order first,
    /// then any unlabelled ones by frequency.
    pub modes: Vec<Mode>,
    /// Real (overdamped) eigenvalues, 1/s, ascending.
    pub real_poles: Vec<f64>,
}

impl ModalAnalysis {
    /// The mode with this label, if found.
    pub fn mode(&self, label: ModeLabel) -> Option<&Mode> {
        self.modes.iter().find(|m| m.label == Some(label))
    }
}

impl VehicleModel {
    /// Modal analysis of the healthy vehicle (linear dampers at their
    /// healthy coefficients).
    ///
    /// ```
    /// use railfdi_vehicle::{VehicleModel, VehicleParams};
    /// let model = VehicleModel::new(VehicleParams::default())?;
    /// let modes = model.modes()?;
    /// let bounce = &modes.modes[3]; // leading bogie bounce
    /// assert_eq!(bounce.label.unwrap().name(), "leading_bogie_bounce");
    /// assert!((bounce.frequency_hz - 10.57).abs() < 0.1);
    /// # Ok::<(), railfdi_vehicle::VehicleError>(())
    /// ```
    pub fn modes(&self) -> Result<ModalAnalysis, VehicleError> {
        self.modes_of(&self.state_space(&self.healthy_damping()))
    }

    /// Modal analysis of a state-space model of this vehicle (for example
    /// with faulty damper coefficients).
    pub fn modes_of(&self, ss: &StateSpace) -> Result<ModalAnalysis, VehicleError> {
        let a = Mat::<f64>::from_fn(N_STATE, N_STATE, |i, j| ss.a[(i, j)]);
        let evd = a.eigen().map_err(|_| VehicleError::Eigen)?;
        let s = evd.S();
        let u = evd.U();
        let mass = self.mass_diagonal();
        let mut modes = Vec::new();
        let mut real_poles = Vec::new();
        for k in 0..N_STATE {
            let lam: Complex64 = s[k];
            let mag = lam.norm();
            if lam.im.abs() <= 1e-9 * mag.max(1.0) {
                real_poles.push(lam.re);
                continue;
            }
            if lam.im < 0.0 {
                continue;
            }
            // Kinetic energy share from the velocity part of the eigenvector.
            let mut energy = [0.0; N_DOF];
            for (i, e) in energy.iter_mut().enumerate() {
                let v: Complex64 = u[(N_DOF + i, k)];
                *e = mass[i] * v.norm_sqr();
            }
            let total: f64 = energy.iter().sum();
            let mut participation = [[0.0; 3]; 3];
            let bodies = [
                [Dof::CarbodyBounce, Dof::CarbodyPitch, Dof::CarbodyRoll],
                [
                    Dof::BogieBounce(Bogie::Leading),
                    Dof::BogiePitch(Bogie::Leading),
                    Dof::BogieRoll(Bogie::Leading),
                ],
                [
                    Dof::BogieBounce(Bogie::Trailing),
                    Dof::BogiePitch(Bogie::Trailing),
                    Dof::BogieRoll(Bogie::Trailing),
                ],
            ];
            for (b, dofs) in bodies.iter().enumerate() {
                for (m, dof) in dofs.iter().enumerate() {
                    participation[b][m] = energy[dof.index()] / total;
                }
            }
            modes.push(Mode {
                label: None,
                eigenvalue: lam,
                frequency_hz: mag / (2.0 * std::f64::consts::PI),
                damping_ratio: -lam.re / mag,
                participation,
            });
        }
        real_poles.sort_by(f64::total_cmp);
        modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        label_modes(&mut modes);
        modes.sort_by_key(|m| {
            m.label
                .and_then(|l| ModeLabel::ALL.iter().position(|x| *x == l))
                .unwrap_or(usize::MAX)
        });
        Ok(ModalAnalysis { modes, real_poles })
    }
}

fn label_modes(modes: &mut [Mode]) {
    // Greedy assignment: repeatedly give the largest remaining share its
    // (mode, label) pair. Modes are in ascending frequency, and a strict `>`
    // keeps the first of equal shares, so exact ties go to the lower
    // frequency and to the leading bogie.
    let mut label_taken = [false; 9];
    let mut mode_taken = vec![false; modes.len()];
    loop {
        let mut best: Option<(usize, usize, f64)> = None;
        for (k, mode) in modes.iter().enumerate() {
            if mode_taken[k] {
                continue;
            }
            for (l, taken) in label_taken.iter().enumerate() {
                let share = mode.participation[l / 3][l % 3];
                if !taken && best.is_none_or(|(_, _, s)| share > s) {
                    best = Some((k, l, share));
                }
            }
        }
        match best {
            Some((k, l, share)) if share > 0.0 => {
                modes[k].label = Some(ModeLabel::ALL[l]);
                mode_taken[k] = true;
                label_taken[l] = true;
            }
            _ => break,
        }
    }
}

/// Thesis Table 2.2: `(label, frequency Hz, damping ratio)`.
pub const THESIS_TABLE_2_2: [(ModeLabel, f64, f64); 9] = {
    const V: [(f64, f64); 9] = [
        (0.68, 0.16),
        (0.84, 0.19),
        (0.84, 0.19),
        (10.57, 0.23),
        (14.07, 0.32),
        (14.79, 0.31),
        (10.57, 0.23),
        (14.07, 0.32),
        (14.79, 0.31),
    ];
    let mut t = [(ModeLabel::ALL[0], 0.0, 0.0); 9];
    let mut i = 0;
    while i < 9 {
        t[i] = (ModeLabel::ALL[i], V[i].0, V[i].1);
        i += 1;
    }
    t
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Corner, DamperId};
    use crate::params::VehicleParams;

    fn analysis() -> ModalAnalysis {
        VehicleModel::new(VehicleParams::default())
            .and_then(|m| m.modes())
            .expect("modal analysis of the default vehicle")
    }

    #[test]
    fn reproduces_table_2_2() {
        let a = analysis();
        assert_eq!(a.modes.len(), 9);
        let (mut worst_f, mut worst_zeta) = (0.0f64, 0.0f64);
        for (label, f, zeta) in THESIS_TABLE_2_2 {
            let m = a.mode(label).unwrap_or_else(|| panic!("{label} missing"));
            let rel = (m.frequency_hz - f).abs() / f;
            // SPEC: within 0.2 % (measured 0.19 %)
            assert!(rel < 0.002, "{label}: {} Hz vs {f} Hz", m.frequency_hz);
            // the table gives ζ to two decimals, so ±0.005 is its own
            // rounding (measured 0.004)
            assert!(
                (m.damping_ratio - zeta).abs() <= 0.005,
                "{label}: ζ {} vs {zeta}",
                m.damping_ratio
            );
            worst_f = worst_f.max(rel);
            worst_zeta = worst_zeta.max((m.damping_ratio - zeta).abs());
        }
        println!(
            "worst frequency {:.3} %, worst ζ {worst_zeta:.4}",
            100.0 * worst_f
        );
    }

    #[test]
    fn stiff_air_spring_pole_is_present() {
        let a = analysis();
        let fastest = a.real_poles[0];
        assert!(
            (-6500.0..-5500.0).contains(&fastest),
            "fastest real pole {fastest}"
        );
        assert_eq!(a.real_poles.len() + 2 * a.modes.len(), N_STATE);
    }

    #[test]
    fn faulty_bogie_modes_are_told_apart() {
        let model = VehicleModel::new(VehicleParams::default()).expect("valid");
        let mut d = model.healthy_damping();
        d[DamperId::new(Bogie::Leading, Corner::FrontLeft).index()] = 0.0;
        let a = model.modes_of(&model.state_space(&d)).expect("converges");
        let lead = a
            .mode(ModeLabel {
                body: Body::Bogie(Bogie::Leading),
                motion: Motion::Bounce,
            })
            .expect("labelled");
        let trail = a
            .mode(ModeLabel {
                body: Body::Bogie(Bogie::Trailing),
                motion: Motion::Bounce,
            })
            .expect("labelled");
        // Losing a damper lowers the leading bogie's damping only.
        assert!(lead.participation[1][0] > 0.9);
        assert!(lead.damping_ratio < trail.damping_ratio - 0.03);
        assert!((trail.damping_ratio - 0.23).abs() <= 0.005);
    }
}
