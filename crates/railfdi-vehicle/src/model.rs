//! Assembly of the 13-DoF vertical vehicle from its elements (SPEC §2).
//!
//! Every spring and damper joins two points; a point's vertical
//! displacement is a linear form `l·q` in the 13 coordinates (see
//! [`crate::geometry`] for the conventions). An element of rate `k` between
//! points `p` and `r` adds `k (l_p - l_r)(l_p - l_r)ᵀ` to the stiffness (or
//! damping) matrix; a primary element between a bogie corner `l` and a track
//! input adds `k l lᵀ` and feeds the input through `k l`. Appendix A of the
//! thesis is not used: it has typos.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use crate::error::VehicleError;
use crate::geometry::{Bogie, DamperId, Dof, N_DAMPER, N_DOF, N_INPUT, N_STATE};
use crate::params::{CheckedParams, VehicleParams};

type Form = [f64; N_DOF];

/// A validated vehicle: its parameters and the structural matrices that do
/// not depend on the primary damping.
#[derive(Debug, Clone)]
pub struct VehicleModel {
    params: CheckedParams,
    mass: [f64; N_DOF],
    stiffness: DMatrix<f64>,
    secondary_damping: DMatrix<f64>,
    /// Displacement form of each primary corner, indexed by `DamperId::index`.
    corners: [Form; N_DAMPER],
    /// Primary spring rate of each corner, N/m.
    primary_stiffness: [f64; N_DAMPER],
}

/// Continuous-time state-space model `ẋ = A x + B u + E f`.
///
/// * `x` (26): `[q; q̇]`, `q` in [`Dof`] order.
/// * `u` (16): track displacement at the 8 contacts (m), then track velocity
///   at the 8 contacts (m/s), contacts in [`DamperId::ALL`] order.
/// * `f` (8): extra upward force on each bogie corner (N), used for the
///   part of a nonlinear damper force that the linear damping does not carry.
#[derive(Debug, Clone)]
pub struct StateSpace {
    /// State matrix, 26 × 26.
    pub a: DMatrix<f64>,
    /// Track input matrix, 26 × 16.
    pub b: DMatrix<f64>,
    /// Corner force input matrix, 26 × 8.
    pub e: DMatrix<f64>,
}

impl StateSpace {
    /// `[B E]`: the track inputs' then the corner forces' columns (26 × 24).
    pub(crate) fn input_matrix(&self) -> DMatrix<f64> {
        let mut bw = DMatrix::zeros(N_STATE, N_INPUT + N_DAMPER);
        bw.columns_mut(0, N_INPUT).copy_from(&self.b);
        bw.columns_mut(N_INPUT, N_DAMPER).copy_from(&self.e);
        bw
    }
}

/// How the two rails move under a unit profile, for a frequency response
/// ([`VehicleModel::track_response`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RailPattern {
    /// Both rails alike: the mean vertical profile `(z_l + z_r) / 2`.
    Mean,
    /// The cross-level `z_l − z_r`: the left rail up by half, the right
    /// down by half.
    CrossLevel,
}

/// The track-to-output transfer matrix of a model at one frequency
/// ([`VehicleModel::track_transfer`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackTransfer {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Wheelset offsets behind the leading one, m.
    offsets_m: [f64; 4],
    /// Outputs × 16 wheel inputs.
    gain: DMatrix<Complex64>,
}

impl TrackTransfer {
    /// Response of the outputs to a unit sinusoidal profile of `pattern`
    /// passing at `speed_mps` (> 0; wheelset `k` sees it `offset_k / V`
    /// later).
    pub fn response(&self, pattern: RailPattern, speed_mps: f64) -> Vec<Complex64> {
        self.response_under(pattern, speed_mps, |_| true)
    }

    /// [`TrackTransfer::response`] to the pattern under the wheelsets
    /// `under` takes (0 the leading wheelset, to 3), the others on level
    /// track: each wheelset's own share, before the wheelsets' delays add
    /// them (a bogie's two wheelsets cancel in its bounce and roll where
    /// they are in antiphase).
    pub fn response_under(
        &self,
        pattern: RailPattern,
        speed_mps: f64,
        under: impl Fn(usize) -> bool,
    ) -> Vec<Complex64> {
        let w = 2.0 * std::f64::consts::PI * self.frequency_hz;
        let mut u = DVector::<Complex64>::zeros(N_INPUT);
        for id in DamperId::ALL {
            let wheelset = match (id.bogie, id.corner.x_sign() > 0.0) {
                (Bogie::Leading, true) => 0,
                (Bogie::Leading, false) => 1,
                (Bogie::Trailing, true) => 2,
                (Bogie::Trailing, false) => 3,
            };
            let rail = match pattern {
                RailPattern::Mean => 1.0,
                RailPattern::CrossLevel => 0.5 * id.corner.y_sign(),
            };
            let rail = if under(wheelset) { rail } else { 0.0 };
            let z = Complex64::from_polar(rail, -w * self.offsets_m[wheelset] / speed_mps);
            u[id.index()] = z;
            u[N_DAMPER + id.index()] = Complex64::new(0.0, w) * z;
        }
        (&self.gain * u).iter().copied().collect()
    }
}

/// An acceleration the model can output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// Second derivative of one coordinate (m/s² or rad/s²).
    Dof(Dof),
    /// Vertical acceleration of a bogie corner, above a primary suspension (m/s²).
    Corner(DamperId),
}

impl Output {
    /// The nine body accelerations the simulator reports: carbody bounce,
    /// pitch, roll, then [`Output::SENSOR_BOXES`].
    pub const BODIES: [Output; 9] = [
        Output::Dof(Dof::CarbodyBounce),
        Output::Dof(Dof::CarbodyPitch),
        Output::Dof(Dof::CarbodyRoll),
        Output::SENSOR_BOXES[0],
        Output::SENSOR_BOXES[1],
        Output::SENSOR_BOXES[2],
        Output::SENSOR_BOXES[3],
        Output::SENSOR_BOXES[4],
        Output::SENSOR_BOXES[5],
    ];

    /// The sensor-box channels of both bogies: leading bounce, pitch, roll,
    /// then trailing bounce, pitch, roll.
    pub const SENSOR_BOXES: [Output; 6] = [
        Output::Dof(Dof::BogieBounce(Bogie::Leading)),
        Output::Dof(Dof::BogiePitch(Bogie::Leading)),
        Output::Dof(Dof::BogieRoll(Bogie::Leading)),
        Output::Dof(Dof::BogieBounce(Bogie::Trailing)),
        Output::Dof(Dof::BogiePitch(Bogie::Trailing)),
        Output::Dof(Dof::BogieRoll(Bogie::Trailing)),
    ];
}

impl VehicleModel {
    /// Validates the parameters and assembles the structural matrices.
    ///
    /// ```
    /// use railfdi_vehicle::{VehicleModel, VehicleParams};
    /// let model = VehicleModel::new(VehicleParams::default())?;
    /// let ss = model.state_space(&model.healthy_damping());
    /// assert_eq!(ss.a.shape(), (26, 26));
    /// # Ok::<(), railfdi_vehicle::VehicleError>(())
    /// ```
    pub fn new(params: VehicleParams) -> Result<Self, VehicleError> {
        Ok(Self::from_checked(params.check()?))
    }

    /// Assembles the structural matrices of parameters checked before.
    pub fn from_checked(params: CheckedParams) -> Self {
        let p = &params;
        let mass = {
            let mut m = [0.0; N_DOF];
            m[Dof::CarbodyBounce.index()] = p.carbody_mass_kg;
            m[Dof::CarbodyPitch.index()] = p.carbody_pitch_inertia_kgm2;
            m[Dof::CarbodyRoll.index()] = p.carbody_roll_inertia_kgm2;
            for b in Bogie::ALL {
                m[Dof::BogieBounce(b).index()] = p.bogie_mass_kg;
                m[Dof::BogiePitch(b).index()] = p.bogie_pitch_inertia_kgm2;
                m[Dof::BogieRoll(b).index()] = p.bogie_roll_inertia_kgm2;
                for left in [true, false] {
                    m[Dof::AirSpringMass { bogie: b, left }.index()] = p.air_spring_mass_kg;
                }
            }
            m
        };

        let mut stiffness = DMatrix::zeros(N_DOF, N_DOF);
        let mut secondary_damping = DMatrix::zeros(N_DOF, N_DOF);
        let mut corners = [[0.0; N_DOF]; N_DAMPER];
        let mut primary_stiffness = [0.0; N_DAMPER];

        for id in DamperId::ALL {
            let form = bogie_point(
                id.bogie,
                id.corner.x_sign() * p.semi_wheelbase_m,
                id.corner.y_sign() * p.semi_gauge_m,
            );
            let k = p.primary_stiffness_n_per_m * p.primary_stiffness_factors[id.index()];
            add_element(&mut stiffness, k, &form, None);
            corners[id.index()] = form;
            primary_stiffness[id.index()] = k;
        }

        // Secondary suspension, one air spring per side of each bogie (Fig 2.7):
        // K_a bogie side point to carbody point; K_r ∥ C_r bogie side point to
        // mid-point mass; K_s mid-point mass to carbody point.
        for b in Bogie::ALL {
            for left in [true, false] {
                let side = if left { 1.0 } else { -1.0 };
                let bogie_side = bogie_point(b, 0.0, side * p.semi_gauge_m);
                let carbody = carbody_point(
                    b.x_sign() * p.bogie_semi_spacing_m,
                    side * p.air_spring_semi_span_m,
                );
                let mut midpoint = [0.0; N_DOF];
                midpoint[Dof::AirSpringMass { bogie: b, left }.index()] = 1.0;
                add_element(
                    &mut stiffness,
                    p.air_spring_area_stiffness_n_per_m,
                    &bogie_side,
                    Some(&carbody),
                );
                add_element(
                    &mut stiffness,
                    p.air_spring_reservoir_stiffness_n_per_m,
                    &bogie_side,
                    Some(&midpoint),
                );
                add_element(
                    &mut secondary_damping,
                    p.air_spring_damping_ns_per_m,
                    &bogie_side,
                    Some(&midpoint),
                );
                add_element(
                    &mut stiffness,
                    p.air_spring_stiffness_n_per_m,
                    &midpoint,
                    Some(&carbody),
                );
            }
        }

        Self {
            params,
            mass,
            stiffness,
            secondary_damping,
            corners,
            primary_stiffness,
        }
    }

    /// The parameters this model was built from.
    pub fn params(&self) -> &CheckedParams {
        &self.params
    }

    /// Healthy damping coefficient of each primary damper, N·s/m
    /// (`C` times its manufacturing factor), indexed by [`DamperId::index`].
    pub fn healthy_damping(&self) -> [f64; N_DAMPER] {
        let mut c = [0.0; N_DAMPER];
        for (ci, f) in c.iter_mut().zip(self.params.primary_damping_factors) {
            *ci = self.params.primary_damping_ns_per_m * f;
        }
        c
    }

    /// Diagonal of the mass matrix (kg and kg·m²), in [`Dof`] order.
    pub fn mass_diagonal(&self) -> &[f64; N_DOF] {
        &self.mass
    }

    /// Stiffness matrix `K` (13 × 13), N/m and N·m/rad.
    pub fn stiffness_matrix(&self) -> &DMatrix<f64> {
        &self.stiffness
    }

    /// Damping matrix `C` (13 × 13) with primary damper coefficients
    /// `damping_ns_per_m` (indexed by [`DamperId::index`]).
    pub fn damping_matrix(&self, damping_ns_per_m: &[f64; N_DAMPER]) -> DMatrix<f64> {
        let mut c = self.secondary_damping.clone();
        for (form, &cj) in self.corners.iter().zip(damping_ns_per_m) {
            add_element(&mut c, cj, form, None);
        }
        c
    }

    /// Displacement form `l` of a bogie corner: corner displacement is `l·q`.
    pub fn corner_form(&self, id: DamperId) -> &[f64; N_DOF] {
        &self.corners[id.index()]
    }

    /// Continuous-time state-space model with the given primary damper
    /// coefficients (N·s/m, indexed by [`DamperId::index`]).
    pub fn state_space(&self, damping_ns_per_m: &[f64; N_DAMPER]) -> StateSpace {
        let n = N_DOF;
        let inv_m = DVector::from_iterator(n, self.mass.iter().map(|m| 1.0 / m));
        let c = self.damping_matrix(damping_ns_per_m);
        let mut a = DMatrix::zeros(N_STATE, N_STATE);
        let mut b = DMatrix::zeros(N_STATE, N_INPUT);
        let mut e = DMatrix::zeros(N_STATE, N_DAMPER);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            for j in 0..n {
                a[(n + i, j)] = -inv_m[i] * self.stiffness[(i, j)];
                a[(n + i, n + j)] = -inv_m[i] * c[(i, j)];
            }
        }
        for (j, form) in self.corners.iter().enumerate() {
            for i in 0..n {
                let g = inv_m[i] * form[i];
                b[(n + i, j)] = g * self.primary_stiffness[j];
                b[(n + i, N_DAMPER + j)] = g * damping_ns_per_m[j];
                e[(n + i, j)] = g;
            }
        }
        StateSpace { a, b, e }
    }

    /// Row vectors mapping `[x; u; f]` to each requested acceleration:
    /// returns `(C, D, F)` with `y = C x + D u + F f`.
    ///
    /// Bogie accelerations have a direct feed-through of track velocity
    /// (`D ≠ 0`) because the primary dampers act on velocity.
    pub fn output_matrices(
        &self,
        ss: &StateSpace,
        outputs: &[Output],
    ) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let rows = outputs.len();
        let mut c = DMatrix::zeros(rows, N_STATE);
        let mut d = DMatrix::zeros(rows, N_INPUT);
        let mut f = DMatrix::zeros(rows, N_DAMPER);
        for (r, out) in outputs.iter().enumerate() {
            let weights = self.output_weights(*out);
            for (i, &w) in weights.iter().enumerate() {
                if w == 0.0 {
                    continue;
                }
                let src = N_DOF + i;
                for j in 0..N_STATE {
                    c[(r, j)] += w * ss.a[(src, j)];
                }
                for j in 0..N_INPUT {
                    d[(r, j)] += w * ss.b[(src, j)];
                }
                for j in 0..N_DAMPER {
                    f[(r, j)] += w * ss.e[(src, j)];
                }
            }
        }
        (c, d, f)
    }

    /// [`output_weights`](Self::output_weights) of each of `outputs`, a
    /// row each (`outputs.len()` × 13).
    pub(crate) fn output_weight_rows(&self, outputs: &[Output]) -> DMatrix<f64> {
        let mut w = DMatrix::zeros(outputs.len(), N_DOF);
        for (r, out) in outputs.iter().enumerate() {
            for (i, v) in self.output_weights(*out).into_iter().enumerate() {
                w[(r, i)] = v;
            }
        }
        w
    }

    /// The weight of each coordinate's acceleration in `out`: the output
    /// is `Σ_i w_i q̈_i`.
    pub(crate) fn output_weights(&self, out: Output) -> [f64; N_DOF] {
        match out {
            Output::Dof(dof) => {
                let mut weights = [0.0; N_DOF];
                weights[dof.index()] = 1.0;
                weights
            }
            Output::Corner(id) => self.corners[id.index()],
        }
    }

    /// Frequency response of `outputs` (accelerations) to a unit sinusoidal
    /// track profile of the given `pattern`, passing at `speed_mps`: the
    /// wheelset `k` of [`VehicleParams::wheelset_offsets_m`] sees it delayed
    /// by `offset_k / V`. Linear dampers with the nominal (healthy)
    /// coefficients; for bilinear dampers this is the response of their
    /// mean law. The response to a profile with one-sided density `S(Ω)` in
    /// distance is an acceleration density `|H(f)|² S(2π f / V) 2π / V`.
    pub fn track_response(
        &self,
        ss: &StateSpace,
        outputs: &[Output],
        pattern: RailPattern,
        speed_mps: f64,
        frequency_hz: f64,
    ) -> Result<Vec<Complex64>, VehicleError> {
        crate::error::positive("speed_mps", speed_mps)?;
        Ok(self
            .track_transfer(ss, outputs, frequency_hz)?
            .response(pattern, speed_mps))
    }

    /// The transfer matrix from the 16 wheel inputs (displacements, then
    /// velocities) to `outputs` at one frequency: one factorisation of
    /// `iωI − A`, from which [`TrackTransfer::response`] gives the
    /// response to any rail pattern at any speed (what
    /// [`VehicleModel::track_response`] computes, for many speeds at once).
    pub fn track_transfer(
        &self,
        ss: &StateSpace,
        outputs: &[Output],
        frequency_hz: f64,
    ) -> Result<TrackTransfer, VehicleError> {
        crate::error::positive("frequency_hz", frequency_hz)?;
        let w = 2.0 * std::f64::consts::PI * frequency_hz;
        let a = ss.a.map(|x| Complex64::new(-x, 0.0))
            + DMatrix::from_diagonal_element(N_STATE, N_STATE, Complex64::new(0.0, w));
        let x = a
            .lu()
            .solve(&ss.b.map(|x| Complex64::new(x, 0.0)))
            .ok_or(VehicleError::SingularResponse { frequency_hz })?;
        let (c, d, _) = self.output_matrices(ss, outputs);
        let gain = c.map(|v| Complex64::new(v, 0.0)) * x + d.map(|v| Complex64::new(v, 0.0));
        Ok(TrackTransfer {
            frequency_hz,
            offsets_m: self.params.wheelset_offsets_m(),
            gain,
        })
    }

    /// Extension velocity of each primary damper (bogie corner velocity
    /// minus track velocity), m/s, from state `x` and input `u`.
    pub fn damper_velocities(&self, x: &[f64], u: &[f64]) -> [f64; N_DAMPER] {
        let mut v = [0.0; N_DAMPER];
        for (j, form) in self.corners.iter().enumerate() {
            let mut s = -u[N_DAMPER + j];
            for (l, xv) in form.iter().zip(&x[N_DOF..]) {
                s += l * xv;
            }
            v[j] = s;
        }
        v
    }
}

fn bogie_point(b: Bogie, x_m: f64, y_m: f64) -> Form {
    let mut l = [0.0; N_DOF];
    l[Dof::BogieBounce(b).index()] = 1.0;
    l[Dof::BogiePitch(b).index()] = x_m;
    l[Dof::BogieRoll(b).index()] = y_m;
    l
}

fn carbody_point(x_m: f64, y_m: f64) -> Form {
    let mut l = [0.0; N_DOF];
    l[Dof::CarbodyBounce.index()] = 1.0;
    l[Dof::CarbodyPitch.index()] = x_m;
    l[Dof::CarbodyRoll.index()] = y_m;
    l
}

/// Adds an element of rate `k` between points `p` and `r` (or the ground /
/// track when `r` is `None`) to the symmetric matrix `m`.
fn add_element(m: &mut DMatrix<f64>, k: f64, p: &Form, r: Option<&Form>) {
    let mut d = *p;
    if let Some(r) = r {
        for (di, ri) in d.iter_mut().zip(r) {
            *di -= ri;
        }
    }
    for i in 0..N_DOF {
        if d[i] == 0.0 {
            continue;
        }
        for j in 0..N_DOF {
            m[(i, j)] += k * d[i] * d[j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Corner;

    fn model() -> VehicleModel {
        VehicleModel::new(VehicleParams::default()).expect("default parameters are valid")
    }

    #[test]
    fn one_transfer_matrix_gives_the_direct_response_at_every_speed() {
        // direct: solve (iωI − A) x = B u for the speed's input vector u
        let m = model();
        let ss = m.state_space(&m.healthy_damping());
        let outputs = Output::BODIES;
        let (c, d, _) = m.output_matrices(&ss, &outputs);
        let offsets = m.params().wheelset_offsets_m();
        for f in [0.7, 3.0, 8.5, 14.0] {
            let transfer = m.track_transfer(&ss, &outputs, f).expect("regular");
            let w = 2.0 * std::f64::consts::PI * f;
            for v in [20.0, 47.0, 80.0] {
                for pattern in [RailPattern::Mean, RailPattern::CrossLevel] {
                    let mut u = DVector::<Complex64>::zeros(N_INPUT);
                    for id in DamperId::ALL {
                        let k = usize::from(id.corner.x_sign() < 0.0)
                            + 2 * usize::from(id.bogie == Bogie::Trailing);
                        let rail = match pattern {
                            RailPattern::Mean => 1.0,
                            RailPattern::CrossLevel => 0.5 * id.corner.y_sign(),
                        };
                        let z = Complex64::from_polar(rail, -w * offsets[k] / v);
                        u[id.index()] = z;
                        u[N_DAMPER + id.index()] = Complex64::new(0.0, w) * z;
                    }
                    let a = ss.a.map(|x| Complex64::new(-x, 0.0))
                        + DMatrix::from_diagonal_element(N_STATE, N_STATE, Complex64::new(0.0, w));
                    let x = a
                        .lu()
                        .solve(&(ss.b.map(|x| Complex64::new(x, 0.0)) * &u))
                        .expect("regular");
                    let direct = c.map(|x| Complex64::new(x, 0.0)) * x
                        + d.map(|x| Complex64::new(x, 0.0)) * &u;
                    let got = transfer.response(pattern, v);
                    let scale = direct.iter().fold(0.0f64, |m, e| m.max(e.norm()));
                    for (g, e) in got.iter().zip(direct.iter()) {
                        assert!(
                            (g - e).norm() <= 1e-12 * scale,
                            "{f} Hz {v} m/s {pattern:?}: {g} vs {e}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn matrices_are_symmetric() {
        let m = model();
        let k = m.stiffness_matrix();
        let c = m.damping_matrix(&m.healthy_damping());
        for i in 0..N_DOF {
            for j in 0..N_DOF {
                assert_eq!(k[(i, j)], k[(j, i)]);
                assert_eq!(c[(i, j)], c[(j, i)]);
            }
        }
    }

    #[test]
    fn matches_thesis_bogie_equations() {
        // Thesis eq 2.17-2.21 for the leading bogie, written out by hand.
        let m = model();
        let p = m.params();
        let k = m.stiffness_matrix();
        let c = m.damping_matrix(&m.healthy_damping());
        let z1 = Dof::BogieBounce(Bogie::Leading).index();
        let ph1 = Dof::BogiePitch(Bogie::Leading).index();
        let ps1 = Dof::BogieRoll(Bogie::Leading).index();
        let zc = Dof::CarbodyBounce.index();
        let phc = Dof::CarbodyPitch.index();
        let zdl = Dof::AirSpringMass {
            bogie: Bogie::Leading,
            left: true,
        }
        .index();
        let (kp, ka, kr, ks) = (
            p.primary_stiffness_n_per_m,
            p.air_spring_area_stiffness_n_per_m,
            p.air_spring_reservoir_stiffness_n_per_m,
            p.air_spring_stiffness_n_per_m,
        );
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
        assert!(close(k[(z1, z1)], 4.0 * kp + 2.0 * (ka + kr)));
        assert!(close(k[(z1, zc)], -2.0 * ka));
        assert!(close(k[(z1, phc)], -2.0 * ka * p.bogie_semi_spacing_m));
        assert!(close(k[(z1, zdl)], -kr));
        assert!(close(
            k[(ph1, ph1)],
            4.0 * kp * p.semi_wheelbase_m * p.semi_wheelbase_m
        ));
        let lby2 = p.semi_gauge_m * p.semi_gauge_m;
        assert!(close(
            k[(ps1, ps1)],
            4.0 * kp * lby2 + 2.0 * lby2 * (ka + kr)
        ));
        assert!(close(
            c[(z1, z1)],
            4.0 * p.primary_damping_ns_per_m + 2.0 * p.air_spring_damping_ns_per_m
        ));
        assert_eq!(c[(z1, ph1)], 0.0);
        // Mid-point mass, eq 2.30
        assert!(close(k[(zdl, zdl)], ks + kr));
        assert!(close(c[(zdl, zdl)], p.air_spring_damping_ns_per_m));
        assert!(close(k[(zdl, phc)], -ks * p.bogie_semi_spacing_m));
    }

    #[test]
    fn front_fault_couples_bounce_and_pitch() {
        let m = model();
        let mut d = m.healthy_damping();
        d[DamperId::new(Bogie::Leading, Corner::FrontLeft).index()] *= 0.5;
        let c = m.damping_matrix(&d);
        let z1 = Dof::BogieBounce(Bogie::Leading).index();
        let ph1 = Dof::BogiePitch(Bogie::Leading).index();
        let expect = 0.5 * m.params().primary_damping_ns_per_m * m.params().semi_wheelbase_m;
        // thesis eq 2.17: coupling L_bx (C_FL + C_FR - C_RL - C_RR)
        assert!((c[(z1, ph1)] + expect).abs() < 1e-9);
    }

    #[test]
    fn static_track_lift_moves_everything_up() {
        // Equilibrium under equal track displacement at all wheels: every
        // body rises by the same amount (rigid translation).
        let m = model();
        let ss = m.state_space(&m.healthy_damping());
        let mut u = DVector::zeros(N_INPUT);
        for j in 0..N_DAMPER {
            u[j] = 0.01;
        }
        let kq = -ss.a.view((N_DOF, 0), (N_DOF, N_DOF)).into_owned();
        let rhs = ss.b.view((N_DOF, 0), (N_DOF, N_INPUT)) * &u;
        let q = kq.lu().solve(&rhs).expect("stiffness is nonsingular");
        for dof in [0usize, 3, 6, 9, 10, 11, 12] {
            assert!((q[dof] - 0.01).abs() < 1e-9, "dof {dof}: {}", q[dof]);
        }
        for dof in [1usize, 2, 4, 5, 7, 8] {
            assert!(q[dof].abs() < 1e-9);
        }
    }
}
