//! Side-view bogie model (thesis eq 2.3-2.4, 3.1-3.12): a bogie frame with
//! bounce and pitch on a front and a rear primary suspension, and the
//! transfer functions from the wheelset track accelerations to the bogie
//! accelerations.
//!
//! With `P_i(s) = C_pi s + K_pi`, `B_s = C_ps s + K_ps`, `B_d = C_pd s + K_pd`
//! (sum and difference of front and rear), `A_z = m s² + B_s` and
//! `A_φ = I s² + L² B_s`:
//!
//! ```text
//! z̈_b = ½ G_0 [G_11 z̈_t1 + G_12 z̈_t2]           (eq 3.9)
//! φ̈_b = (L/2) G_0 [G_21 z̈_t1 − G_22 z̈_t2]        (eq 3.10)
//! G_0  = A_z A_φ / (A_z A_φ − L² B_d²)
//! G_11 = 2 P_1 / A_z · (1 − L² B_d / A_φ)    G_12 = 2 P_2 / A_z · (1 + L² B_d / A_φ)
//! G_21 = 2 P_1 / A_φ · (1 − B_d / A_z)       G_22 = 2 P_2 / A_φ · (1 + B_d / A_z)
//! ```
//!
//! The secondary-suspension force is neglected, as in eq 3.9-3.10. These
//! forms were re-derived from eq 2.3-2.4 by solving the 2 × 2 system; the
//! printed eq 3.6 has stray factors of 2 in some denominators.

use num_complex::Complex64;

use crate::error::VehicleError;
use crate::params::VehicleParams;

/// One primary suspension of the side-view model (both sides of a wheelset
/// lumped together).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Suspension {
    /// Spring rate, N/m.
    pub stiffness_n_per_m: f64,
    /// Damping coefficient, N·s/m.
    pub damping_ns_per_m: f64,
}

/// The side-view bogie of thesis Fig 2.5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SideViewBogie {
    /// Bogie mass `m_b`, kg.
    pub mass_kg: f64,
    /// Bogie pitch inertia `I_b`, kg·m².
    pub pitch_inertia_kgm2: f64,
    /// Semi-wheelbase `L_bx`, m.
    pub semi_wheelbase_m: f64,
    /// Front suspension (`C_p1`, `K_p1`).
    pub front: Suspension,
    /// Rear suspension (`C_p2`, `K_p2`).
    pub rear: Suspension,
}

impl Default for SideViewBogie {
    /// The Table 2.1 bogie seen from the side: each suspension is the left
    /// and right corner of one wheelset together (`2 K_p`, `2 C`).
    fn default() -> Self {
        Self::from_vehicle(&VehicleParams::default())
    }
}

/// Frequency responses of the side-view bogie at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SideViewResponse {
    /// Common factor `G_0`: exactly 1 when front and rear are equal.
    pub g0: Complex64,
    /// Bounce response to the front wheelset input.
    pub g11: Complex64,
    /// Bounce response to the rear wheelset input.
    pub g12: Complex64,
    /// Pitch response to the front wheelset input.
    pub g21: Complex64,
    /// Pitch response to the rear wheelset input.
    pub g22: Complex64,
}

impl SideViewResponse {
    /// `z̈_b / z̈_t1` and `z̈_b / z̈_t2` (eq 3.9).
    pub fn bounce(&self) -> (Complex64, Complex64) {
        (0.5 * self.g0 * self.g11, 0.5 * self.g0 * self.g12)
    }
}

impl SideViewBogie {
    /// The side view of a vehicle's bogie with healthy suspensions.
    pub fn from_vehicle(p: &VehicleParams) -> Self {
        let s = Suspension {
            stiffness_n_per_m: 2.0 * p.primary_stiffness_n_per_m,
            damping_ns_per_m: 2.0 * p.primary_damping_ns_per_m,
        };
        Self {
            mass_kg: p.bogie_mass_kg,
            pitch_inertia_kgm2: p.bogie_pitch_inertia_kgm2,
            semi_wheelbase_m: p.semi_wheelbase_m,
            front: s,
            rear: s,
        }
    }

    /// Checks that masses and lengths are finite and positive and that the
    /// suspension rates are finite and non-negative.
    pub fn validate(&self) -> Result<(), VehicleError> {
        let pos = [
            ("mass_kg", self.mass_kg),
            ("pitch_inertia_kgm2", self.pitch_inertia_kgm2),
            ("semi_wheelbase_m", self.semi_wheelbase_m),
        ];
        for (field, value) in pos {
            if !(value.is_finite() && value > 0.0) {
                return Err(VehicleError::SideView {
                    field,
                    rule: "> 0",
                    value,
                });
            }
        }
        let nonneg = [
            ("front.stiffness_n_per_m", self.front.stiffness_n_per_m),
            ("front.damping_ns_per_m", self.front.damping_ns_per_m),
            ("rear.stiffness_n_per_m", self.rear.stiffness_n_per_m),
            ("rear.damping_ns_per_m", self.rear.damping_ns_per_m),
        ];
        for (field, value) in nonneg {
            if !(value.is_finite() && value >= 0.0) {
                return Err(VehicleError::SideView {
                    field,
                    rule: ">= 0",
                    value,
                });
            }
        }
        Ok(())
    }

    /// The transfer functions at `frequency_hz` (eq 3.7-3.12).
    ///
    /// ```
    /// use railfdi_vehicle::side_view::SideViewBogie;
    /// let bogie = SideViewBogie::default();
    /// let r = bogie.response(10.0)?;
    /// assert_eq!(r.g0.re, 1.0); // balanced suspensions: no coupling
    /// # Ok::<(), railfdi_vehicle::VehicleError>(())
    /// ```
    pub fn response(&self, frequency_hz: f64) -> Result<SideViewResponse, VehicleError> {
        self.validate()?;
        let s = Complex64::new(0.0, 2.0 * std::f64::consts::PI * frequency_hz);
        let l = self.semi_wheelbase_m;
        let (f, r) = (self.front, self.rear);
        let p1 = f.damping_ns_per_m * s + f.stiffness_n_per_m;
        let p2 = r.damping_ns_per_m * s + r.stiffness_n_per_m;
        let bs = (f.damping_ns_per_m + r.damping_ns_per_m) * s
            + (f.stiffness_n_per_m + r.stiffness_n_per_m);
        let bd = (f.damping_ns_per_m - r.damping_ns_per_m) * s
            + (f.stiffness_n_per_m - r.stiffness_n_per_m);
        let az = self.mass_kg * s * s + bs;
        let aphi = self.pitch_inertia_kgm2 * s * s + l * l * bs;
        let g0 = az * aphi / (az * aphi - l * l * bd * bd);
        Ok(SideViewResponse {
            g0,
            g11: 2.0 * p1 / az * (1.0 - l * l * bd / aphi),
            g12: 2.0 * p2 / az * (1.0 + l * l * bd / aphi),
            g21: 2.0 * p1 / aphi * (1.0 - bd / az),
            g22: 2.0 * p2 / aphi * (1.0 + bd / az),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> impl Iterator<Item = f64> {
        (0..2000).map(|i| 0.1 * 10f64.powf(i as f64 * 3.0 / 2000.0)) // 0.1 Hz .. 100 Hz
    }

    /// Solves the 2 × 2 system of eq 2.3-2.4 directly for unit inputs.
    fn direct(b: &SideViewBogie, f_hz: f64) -> [[Complex64; 2]; 2] {
        let s = Complex64::new(0.0, 2.0 * std::f64::consts::PI * f_hz);
        let l = b.semi_wheelbase_m;
        let p1 = b.front.damping_ns_per_m * s + b.front.stiffness_n_per_m;
        let p2 = b.rear.damping_ns_per_m * s + b.rear.stiffness_n_per_m;
        let m11 = b.mass_kg * s * s + p1 + p2;
        let m12 = l * (p1 - p2);
        let m22 = b.pitch_inertia_kgm2 * s * s + l * l * (p1 + p2);
        let det = m11 * m22 - m12 * m12;
        let mut out = [[Complex64::new(0.0, 0.0); 2]; 2];
        // columns: input 1 (front), input 2 (rear); rows: bounce, pitch
        for (col, (f1, f2)) in [(p1, l * p1), (p2, -l * p2)].into_iter().enumerate() {
            out[0][col] = (m22 * f1 - m12 * f2) / det;
            out[1][col] = (m11 * f2 - m12 * f1) / det;
        }
        out
    }

    #[test]
    fn closed_forms_match_direct_solution() {
        let mut b = SideViewBogie::default();
        b.front.damping_ns_per_m *= 0.5;
        b.rear.stiffness_n_per_m *= 0.9;
        for f in grid() {
            let r = b.response(f).expect("valid");
            let d = direct(&b, f);
            let l = b.semi_wheelbase_m;
            let got = [
                [0.5 * r.g0 * r.g11, 0.5 * r.g0 * r.g12],
                [0.5 * l * r.g0 * r.g21, -0.5 * l * r.g0 * r.g22],
            ];
            for i in 0..2 {
                for j in 0..2 {
                    assert!((got[i][j] - d[i][j]).norm() <= 1e-12 * d[i][j].norm().max(1e-9));
                }
            }
        }
    }

    #[test]
    fn g0_is_one_when_balanced() {
        let b = SideViewBogie::default();
        for f in grid() {
            let r = b.response(f).expect("valid");
            assert_eq!(r.g0, Complex64::new(1.0, 0.0));
            assert_eq!(r.g11, r.g12);
            assert_eq!(r.g21, r.g22);
        }
    }

    #[test]
    fn lost_rear_damper_magnifies_g0_near_bogie_modes() {
        let mut b = SideViewBogie::default();
        b.rear.damping_ns_per_m = 0.0;
        let (peak_f, peak) = grid()
            .map(|f| (f, b.response(f).expect("valid").g0.norm()))
            .fold((0.0, 0.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        // Thesis §3.2.2: magnified by up to 66 % around the bogie modes.
        assert!((1.60..1.72).contains(&peak), "peak |G0| = {peak}");
        assert!((8.0..20.0).contains(&peak_f), "peak at {peak_f} Hz");
        // ...and no noticeable change at low or high frequency.
        assert!((b.response(0.5).expect("valid").g0.norm() - 1.0).abs() < 0.01);
        assert!((b.response(100.0).expect("valid").g0.norm() - 1.0).abs() < 0.05);
    }

    #[test]
    fn front_fault_changes_g11_far_more_than_g12() {
        // Thesis Figs 3.2-3.3: above the bogie modes a halved front damper
        // lowers G11 by several dB while G12 hardly moves. Near the modes
        // both change, since the resonance is shared (G12 by up to ~3 dB at
        // 15 Hz), which is why the comparison is made over 30-100 Hz.
        let healthy = SideViewBogie::default();
        let mut faulty = healthy;
        faulty.front.damping_ns_per_m *= 0.5;
        let db = |a: Complex64, b: Complex64| 20.0 * (a.norm() / b.norm()).log10();
        for f in grid().filter(|f| (30.0..=100.0).contains(f)) {
            let h = healthy.response(f).expect("valid");
            let x = faulty.response(f).expect("valid");
            let (d11, d12) = (db(x.g11, h.g11), db(x.g12, h.g12));
            assert!(d11 < -2.5, "{f} Hz: ΔG11 = {d11} dB");
            assert!(d12.abs() < 0.2, "{f} Hz: ΔG12 = {d12} dB");
            assert!(d11.abs() > 10.0 * d12.abs());
        }
    }

    #[test]
    fn bad_parameters_are_named() {
        let mut b = SideViewBogie::default();
        b.rear.damping_ns_per_m = -1.0;
        assert_eq!(
            b.response(1.0),
            Err(VehicleError::SideView {
                field: "rear.damping_ns_per_m",
                rule: ">= 0",
                value: -1.0
            })
        );
    }
}
