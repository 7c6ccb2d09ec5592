//! The simulator: exact discretisation of the linear part, an exponential
//! integrator for the nonlinear damper forces, and exact handling of fault
//! onsets between samples.
//!
//! # Scheme
//!
//! Between fault onsets the damper coefficients are constant. For each such
//! segment the model is split into a linear part, with every damper at the
//! mean of its extension and compression coefficients, and a deviation
//! force on each bogie corner, `f = −½(c_ext − c_comp)·|v|` for extension
//! velocity `v` (zero for linear dampers). The linear part with the track
//! input and the deviation force held first-order over the step is
//! integrated exactly (matrix exponential, [`crate::discretise`]), so the
//! stiff air-spring pole costs nothing. The deviation force at the end of
//! the step is found by predictor-corrector iteration: predict with the
//! force held constant, re-evaluate the force from the predicted velocity,
//! correct (each correction is a 26 × 8 update). A fault onset between two
//! samples splits that step at the onset; each part uses its own exact
//! discretisation, computed once at construction.
//!
//! The track input between samples is taken as linear (first-order hold),
//! the same convention as `scipy.signal.lsim`.
//!
//! Ordinary steps run in the real modal coordinates of the segment's linear
//! part: the state is carried as `x = T z + G₁ u` (`T` the eigenvector
//! basis, `G₁` the end-of-step input weight), so the transition is a 2 × 2
//! block per mode and the end-of-step input drops out of the update; the
//! corrector of nonlinear dampers iterates on the eight damper velocities
//! and updates the state once. A step with a fault onset inside it,
//! `substeps > 1`, and a segment whose eigenvectors are ill-conditioned
//! (condition number above 10⁶) or do not block-diagonalise the step to
//! 1e-10 run in physical coordinates; the state changes coordinates where
//! the form changes.
//!
//! The per-step path allocates nothing and uses small fixed-size kernels
//! over column-major arrays, not a matrix library. The kernels are
//! compiled for the portable target and, on x86-64, for AVX2 and
//! AVX-512F, chosen at run time ([`crate::Kernel`]).

use std::fmt;

use nalgebra::DMatrix;

use crate::damper::{DamperLaw, FaultSchedule};
use crate::discretise::{FirstOrderHold, RowHold};
use crate::error::VehicleError;
use crate::geometry::{Bogie, BogieGeometry, Corner, Dof, N_DAMPER, N_DOF, N_INPUT, N_STATE};
use crate::kernel::Kernel;
use crate::model::{Output, VehicleModel};
use crate::noise::SensorNoise;
use crate::step::{
    all_finite, columns, deviation, mul_acc, Generalised, ModalStep, PhysicalStep, N_OUT, P, PB,
    PG, PO,
};

/// Inputs to the discretised model: 16 track inputs then 8 corner forces.
const N_W: usize = N_INPUT + N_DAMPER;

/// Inputs checked at a time before a whole-run loop steps over them
/// (32 KiB of them).
const CHECKED_BLOCK: usize = 256;

/// Ordinary modal steps taken as one block in a whole run
/// ([`Simulator::modal_block`]).
const MODAL_BLOCK: usize = 32;

/// Track input at one instant: vertical displacement and velocity at the
/// eight wheel-rail contacts, in [`crate::DamperId::ALL`] order.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WheelInput {
    /// Track displacement under each wheel, m (up positive).
    pub displacement_m: [f64; N_DAMPER],
    /// Track vertical velocity under each wheel, m/s.
    pub velocity_mps: [f64; N_DAMPER],
}

impl WheelInput {
    /// `[displacement; velocity]`, the model's input vector `u`.
    pub(crate) fn to_array(self) -> [f64; N_INPUT] {
        let mut u = [0.0; N_INPUT];
        u[..N_DAMPER].copy_from_slice(&self.displacement_m);
        u[N_DAMPER..].copy_from_slice(&self.velocity_mps);
        u
    }

    /// True when every displacement and velocity of every input is finite:
    /// `0 · v` is zero for a finite value and NaN for an infinite or NaN
    /// one, summed in one running sum per quantity (vector lanes, no
    /// branch per value).
    #[inline(always)]
    fn all_finite(inputs: &[WheelInput]) -> bool {
        let mut zeros = [[0.0; N_DAMPER]; 2];
        for w in inputs {
            for (z, values) in zeros.iter_mut().zip([&w.displacement_m, &w.velocity_mps]) {
                for i in 0..N_DAMPER {
                    z[i] += 0.0 * values[i];
                }
            }
        }
        zeros.iter().flatten().all(|z| *z == 0.0)
    }

    /// True when every displacement and velocity is finite.
    #[inline(always)]
    fn is_finite(&self) -> bool {
        let mut finite = true;
        for v in self.displacement_m.iter().chain(&self.velocity_mps) {
            finite &= v.is_finite();
        }
        finite
    }

    fn check(&self, sample: u64) -> Result<(), VehicleError> {
        for (quantity, values) in [
            ("displacement", &self.displacement_m),
            ("velocity", &self.velocity_mps),
        ] {
            if let Some((contact, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite())
            {
                return Err(VehicleError::NonFiniteInput {
                    sample,
                    quantity,
                    contact,
                    value,
                });
            }
        }
        Ok(())
    }
}

/// Bounce (m/s²), pitch and roll (rad/s²) accelerations of one body.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BodyAcceleration {
    /// Vertical acceleration, m/s².
    pub bounce_mps2: f64,
    /// Pitch angular acceleration, rad/s².
    pub pitch_radps2: f64,
    /// Roll angular acceleration, rad/s².
    pub roll_radps2: f64,
}

impl BodyAcceleration {
    /// Vertical acceleration of a bogie corner (thesis eq 5.1-5.4), m/s².
    pub fn corner(&self, corner: Corner, geometry: &BogieGeometry) -> f64 {
        geometry.corner(
            corner,
            [self.bounce_mps2, self.pitch_radps2, self.roll_radps2],
        )
    }
}

/// All accelerations at one sample.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Accelerations {
    /// Carbody bounce, pitch and roll.
    pub carbody: BodyAcceleration,
    /// Sensor-box accelerations of the leading (`[0]`) and trailing (`[1]`) bogie.
    pub bogies: [BodyAcceleration; 2],
}

impl Accelerations {
    /// The sensor box of one bogie.
    pub fn bogie(&self, bogie: Bogie) -> &BodyAcceleration {
        &self.bogies[bogie.index()]
    }
}

/// Simulator options.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Sample rate of inputs and outputs, Hz (default 1000).
    pub sample_rate_hz: f64,
    /// Damper law of all eight primary dampers (default linear).
    pub damper_law: DamperLaw,
    /// Faults to apply (default none).
    pub faults: FaultSchedule,
    /// Corrector iterations for nonlinear damper forces (default 2; unused
    /// for linear dampers).
    pub corrector_iterations: usize,
    /// Integration steps per sample (default 1). More substeps only help
    /// nonlinear dampers; the linear part is exact at any step.
    pub substeps: usize,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            sample_rate_hz: 1000.0,
            damper_law: DamperLaw::Linear,
            faults: FaultSchedule::healthy(),
            corrector_iterations: 2,
            substeps: 1,
        }
    }
}

/// Grid of kink positions per step for the crossing correction.
const KINK_GRID: usize = 16;

/// Discretised step: `x1 = X x0 + W0 w0 + U1 u1 + F1 f1`, column-major,
/// plus the kink table for nonlinear dampers.
#[derive(Debug, Clone)]
struct StepMatrices {
    x: Vec<[f64; P]>,
    w0: Vec<[f64; P]>,
    u1: Vec<[f64; P]>,
    f1: Vec<[f64; P]>,
    /// `kink[i][j]`: end-of-step state response to a unit triangular force
    /// pulse on corner `j` that rises from 0 at the step start to 1 at
    /// `i / KINK_GRID` of the step and falls back to 0 at its end. Empty for
    /// linear dampers.
    kink: Vec<[[f64; P]; N_DAMPER]>,
}

impl StepMatrices {
    /// Discretises `ẋ = A x + [B E] w` over `h_s`; with `kinks`, also
    /// tabulates the triangular-pulse responses.
    /// The hold of `[B E]`'s nonzero rows comes back too, for the modal
    /// form's generalised forces.
    fn new(
        a: &DMatrix<f64>,
        bw: &DMatrix<f64>,
        h_s: f64,
        kinks: bool,
    ) -> (Self, FirstOrderHold, Option<RowHold>) {
        let (d, rows) = FirstOrderHold::through_rows(a, bw, h_s);
        let mut kink = Vec::new();
        if kinks {
            kink = kink_tables(a, &bw.columns(N_INPUT, N_DAMPER).into_owned(), h_s);
        }
        let m = Self {
            x: columns::<P>(&d.phi, 0..N_STATE),
            w0: columns(&d.gamma0, 0..N_W),
            u1: columns(&d.gamma1, 0..N_INPUT),
            f1: columns(&d.gamma1, N_INPUT..N_W),
            kink,
        };
        (m, d, rows)
    }
}

/// `kink[i][j]` of [`StepMatrices`] over a step of `h_s`: the pulse is
/// linear between the grid points `k h / KINK_GRID`, so its response is
/// exactly that of the first-order hold stepped over the grid, `x_G =
/// Σ_k M_k w_k` with `M_k = Φ_δ^{G−1−k} Γ₀ + Φ_δ^{G−k} Γ₁` (one matrix
/// exponential for the grid step δ, instead of one per peak position).
fn kink_tables(a: &DMatrix<f64>, e: &DMatrix<f64>, h_s: f64) -> Vec<[[f64; P]; N_DAMPER]> {
    let g = KINK_GRID;
    let d = FirstOrderHold::new(a, e, h_s / g as f64);
    // Φ^m Γ₀ and Φ^m Γ₁ for m = 0 ..= G
    let mut a_pow = vec![d.gamma0.clone()];
    let mut b_pow = vec![d.gamma1.clone()];
    for m in 1..=g {
        a_pow.push(&d.phi * &a_pow[m - 1]);
        b_pow.push(&d.phi * &b_pow[m - 1]);
    }
    let weights: Vec<DMatrix<f64>> = (0..=g)
        .map(|k| {
            let mut m = DMatrix::zeros(N_STATE, N_DAMPER);
            if k < g {
                m += &a_pow[g - 1 - k];
            }
            if k > 0 {
                m += &b_pow[g - k];
            }
            m
        })
        .collect();
    (0..=g)
        .map(|i| {
            // the pulse at the grid points: 0 → 1 at i, back to 0 at G (a
            // pulse peaking at the start begins at 1)
            let value = |k: usize| -> f64 {
                if k <= i && i > 0 {
                    k as f64 / i as f64
                } else {
                    (g - k) as f64 / (g - i) as f64
                }
            };
            let mut r = DMatrix::zeros(N_STATE, N_DAMPER);
            for (k, m) in weights.iter().enumerate() {
                r += m * value(k);
            }
            let mut table = [[0.0; P]; N_DAMPER];
            table.copy_from_slice(&columns(&r, 0..N_DAMPER));
            table
        })
        .collect()
}

/// One stretch of time with constant damper coefficients.
#[derive(Debug, Clone)]
struct Segment {
    /// First sample index at which the segment is in force.
    first_sample: u64,
    /// `f_j = -asym_j |v_j|`, N·s/m.
    asym: [f64; N_DAMPER],
    /// Output map: columns for x (26), u (16), f (8).
    out: Vec<[f64; PO]>,
    /// The ordinary step in modal coordinates, when the segment has one.
    fast: Option<ModalStep>,
}

/// Part of a step: integrate with `mats` (of `segment`) up to `end_frac` of the step.
#[derive(Debug, Clone, Copy)]
struct Part {
    segment: usize,
    mats: usize,
    end_frac: f64,
}

/// The streaming simulator.
///
/// Feed one [`WheelInput`] per sample with [`Simulator::push`]; each call
/// writes the accelerations at that sample. The first push is the sample at
/// `t = 0` with the vehicle at rest (zero state).
///
/// ```
/// use railfdi_vehicle::{simulate::{Accelerations, SimConfig, Simulator, WheelInput}, VehicleModel, VehicleParams};
/// let model = VehicleModel::new(VehicleParams::default())?;
/// let mut sim = Simulator::new(&model, SimConfig::default())?;
/// let mut out = Accelerations::default();
/// let mut input = WheelInput::default();
/// let w = 2.0 * std::f64::consts::PI * 3.0; // a 3 Hz, 1 mm track wave
/// for k in 0..1000 {
///     let t = k as f64 / 1000.0;
///     input.displacement_m = [1e-3 * (w * t).sin(); 8];
///     input.velocity_mps = [1e-3 * w * (w * t).cos(); 8];
///     sim.push(&input, &mut out)?;
/// }
/// assert_eq!(sim.samples(), 1000);
/// # Ok::<(), railfdi_vehicle::VehicleError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Simulator {
    dt_s: f64,
    iterations: usize,
    nonlinear: bool,
    /// Per damper: index of its bogie's bounce velocity in x, pitch lever, roll lever.
    levers: [(usize, f64, f64); N_DAMPER],
    segments: Vec<Segment>,
    mats: Vec<StepMatrices>,
    /// Parts of an ordinary step, per segment.
    normal_parts: Vec<Vec<Part>>,
    /// Steps that contain an onset strictly inside them, ascending.
    event_steps: Vec<(u64, Vec<Part>)>,
    /// Whether ordinary steps run in modal form where a segment has one.
    modal_form: bool,
    // --- state ---
    /// The state: physical `[q; q̇]`, or in the modal coordinates of
    /// segment `coords` when that is `Some`.
    x: [f64; P],
    coords: Option<usize>,
    /// Damper extension velocities at the state (kept in modal form with
    /// nonlinear dampers).
    v: [f64; N_DAMPER],
    u: [f64; N_INPUT],
    samples: u64,
    segment: usize,
    next_event: usize,
    kernel: Kernel,
    /// Room for a block of ordinary steps ([`Simulator::modal_block`]).
    scratch: Box<BlockScratch>,
}

/// A block's inputs, states, deviation forces and accelerations
/// ([`Simulator::modal_block`]), kept with the simulator so a block
/// does not clear them.
#[derive(Clone)]
struct BlockScratch {
    u: [[f64; N_INPUT]; MODAL_BLOCK],
    g: [Generalised; MODAL_BLOCK],
    z: [[f64; P]; MODAL_BLOCK],
    f: [[f64; N_DAMPER]; MODAL_BLOCK],
    out: [Accelerations; MODAL_BLOCK],
}

impl Default for BlockScratch {
    fn default() -> Self {
        Self {
            u: [[0.0; N_INPUT]; MODAL_BLOCK],
            g: [[0.0; PG]; MODAL_BLOCK],
            z: [[0.0; P]; MODAL_BLOCK],
            f: [[0.0; N_DAMPER]; MODAL_BLOCK],
            out: [Accelerations::default(); MODAL_BLOCK],
        }
    }
}

impl fmt::Debug for BlockScratch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("BlockScratch")
    }
}

impl Simulator {
    /// Builds the simulator: validates the options and precomputes every
    /// discretisation the run will need. Its kernel is
    /// [`Kernel::fastest`].
    pub fn new(model: &VehicleModel, config: SimConfig) -> Result<Self, VehicleError> {
        let mut sim = Self::with_portable_kernel(model, config)?;
        sim.kernel = Kernel::fastest();
        Ok(sim)
    }

    /// [`Simulator::new`] on the portable kernel (what
    /// [`Kernel::fastest`] builds its timing runs with).
    fn with_portable_kernel(model: &VehicleModel, config: SimConfig) -> Result<Self, VehicleError> {
        let fs = config.sample_rate_hz;
        if !(fs.is_finite() && fs > 0.0) {
            return Err(VehicleError::SampleRate(fs));
        }
        config.damper_law.validate()?;
        if config.corrector_iterations == 0 {
            return Err(VehicleError::ZeroCount {
                field: "corrector_iterations",
                value: 0,
            });
        }
        if config.substeps == 0 {
            return Err(VehicleError::ZeroCount {
                field: "substeps",
                value: 0,
            });
        }
        let dt = 1.0 / fs;
        let law = config.damper_law;
        let healthy = model.healthy_damping();
        let p = model.params();
        let mut levers = [(0, 0.0, 0.0); N_DAMPER];
        for id in crate::geometry::DamperId::ALL {
            levers[id.index()] = (
                N_DOF + Dof::BogieBounce(id.bogie).index(),
                id.corner.x_sign() * p.semi_wheelbase_m,
                id.corner.y_sign() * p.semi_gauge_m,
            );
        }

        // Segment start times: 0 and every distinct onset.
        let mut starts = vec![0.0];
        for t in config.faults.onsets() {
            if t > 0.0 {
                starts.push(t);
            }
        }
        let tol = 1e-9;
        let mut segments = Vec::with_capacity(starts.len());
        let mut output_maps = Vec::with_capacity(starts.len());
        let mut linear = Vec::with_capacity(starts.len());
        for &t0 in &starts {
            let remaining = config.faults.remaining_at(t0);
            let mut base = [0.0; N_DAMPER];
            let mut asym = [0.0; N_DAMPER];
            for j in 0..N_DAMPER {
                base[j] = healthy[j] * remaining[j] * law.mean_ratio();
                asym[j] = healthy[j] * remaining[j] * law.half_asymmetry();
            }
            let ss = model.state_space(&base);
            let (c, d, f) = model.output_matrices(&ss, &Output::BODIES);
            let mut out = Vec::with_capacity(N_STATE + N_W);
            for (m, ncols) in [(&c, N_STATE), (&d, N_INPUT), (&f, N_DAMPER)] {
                for j in 0..ncols {
                    let mut col = [0.0; PO];
                    for (i, ci) in col.iter_mut().enumerate().take(N_OUT) {
                        *ci = m[(i, j)];
                    }
                    out.push(col);
                }
            }
            let first_sample = (t0 * fs - tol).ceil().max(0.0) as u64;
            segments.push(Segment {
                first_sample,
                asym,
                out,
                fast: None,
            });
            output_maps.push((c, d, f));
            let bw = ss.input_matrix();
            linear.push((ss.a, bw));
        }

        let sub = config.substeps;
        let nonlinear = law.half_asymmetry() != 0.0;
        let mut mats = Vec::new();
        let mut normal_parts = Vec::with_capacity(segments.len());
        // damper extension velocities: v = lx x + lu u
        let mut lx = DMatrix::zeros(N_DAMPER, N_STATE);
        let mut lu = DMatrix::zeros(N_DAMPER, N_INPUT);
        for (j, &(iz, x_lever, y_lever)) in levers.iter().enumerate() {
            lx[(j, iz)] = 1.0;
            lx[(j, iz + 1)] = x_lever;
            lx[(j, iz + 2)] = y_lever;
            lu[(j, N_DAMPER + j)] = -1.0;
        }
        let weights = model.output_weight_rows(&Output::BODIES);
        for (g, (a, bw)) in linear.iter().enumerate() {
            let (step, hold, row_hold) = StepMatrices::new(a, bw, dt / sub as f64, nonlinear);
            if sub == 1 {
                let (c, d, f) = &output_maps[g];
                segments[g].fast = ModalStep::new(&PhysicalStep {
                    a,
                    bw,
                    h_s: dt,
                    weights: &weights,
                    phi: &hold.phi,
                    gamma0: &hold.gamma0,
                    gamma1: &hold.gamma1,
                    row_hold: row_hold.as_ref(),
                    c,
                    d,
                    f,
                    lx: &lx,
                    lu: &lu,
                    kink: &step.kink,
                });
            }
            mats.push(step);
            let idx = mats.len() - 1;
            normal_parts.push(
                (1..=sub)
                    .map(|i| Part {
                        segment: g,
                        mats: idx,
                        end_frac: i as f64 / sub as f64,
                    })
                    .collect(),
            );
        }

        // Steps with an onset strictly inside.
        let mut event_steps: Vec<(u64, Vec<Part>)> = Vec::new();
        for &t0 in starts.iter().skip(1) {
            let pos = t0 * fs;
            if (pos - pos.round()).abs() <= tol {
                continue;
            }
            let step = pos.floor() as u64;
            if event_steps.last().is_some_and(|(s, _)| *s == step) {
                continue;
            }
            let mut bounds: Vec<f64> = (1..=sub).map(|i| i as f64 / sub as f64).collect();
            for &t in &starts {
                let frac = t * fs - step as f64;
                if frac > tol && frac < 1.0 - tol {
                    bounds.push(frac);
                }
            }
            bounds.sort_by(f64::total_cmp);
            bounds.dedup_by(|a, b| (*a - *b).abs() <= tol);
            let mut parts = Vec::with_capacity(bounds.len());
            let mut from = 0.0;
            for &to in &bounds {
                let t_from = (step as f64 + from) / fs;
                let g = starts
                    .iter()
                    .rposition(|&s| s <= t_from + tol * dt)
                    .unwrap_or(0);
                let (a, bw) = &linear[g];
                mats.push(StepMatrices::new(a, bw, (to - from) * dt, nonlinear).0);
                parts.push(Part {
                    segment: g,
                    mats: mats.len() - 1,
                    end_frac: to,
                });
                from = to;
            }
            event_steps.push((step, parts));
        }

        // a vehicle whose modes lie far beyond the step (a stiffness or
        // damping of 1e300, a mass of 1e-300) has a discretisation that
        // overflows; refuse it here rather than write NaN accelerations
        let matrices_finite = mats.iter().all(|m| {
            [&m.x, &m.w0, &m.u1, &m.f1]
                .into_iter()
                .all(|cols| all_finite(cols))
                && m.kink.iter().all(|t| all_finite(t))
        });
        let outputs_finite = segments.iter().all(|s| all_finite(&s.out));
        if !(matrices_finite && outputs_finite) {
            return Err(VehicleError::NotDiscretisable {
                sample_rate_hz: fs,
                what: if matrices_finite {
                    "its output map"
                } else {
                    "its step matrices"
                },
            });
        }
        Ok(Self {
            dt_s: dt,
            iterations: config.corrector_iterations,
            nonlinear,
            levers,
            segments,
            mats,
            normal_parts,
            event_steps,
            modal_form: true,
            x: [0.0; P],
            coords: None,
            v: [0.0; N_DAMPER],
            u: [0.0; N_INPUT],
            samples: 0,
            segment: 0,
            next_event: 0,
            scratch: Box::default(),
            kernel: Kernel::Portable,
        })
    }

    /// The instruction set the per-step kernels use: the fastest on this
    /// processor ([`Kernel::fastest`]) unless set otherwise.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// Chooses the per-step kernel (every kernel gives the same
    /// accelerations to the last bit; a narrower one is only slower). A
    /// kernel this processor does not run is refused.
    pub fn set_kernel(&mut self, kernel: Kernel) -> Result<(), VehicleError> {
        if !kernel.is_available() {
            return Err(VehicleError::KernelUnavailable(kernel));
        }
        self.kernel = kernel;
        Ok(())
    }

    /// Back to rest at `t = 0`, keeping the configuration.
    pub fn reset(&mut self) {
        self.x = [0.0; P];
        self.coords = None;
        self.v = [0.0; N_DAMPER];
        self.u = [0.0; N_INPUT];
        self.samples = 0;
        self.segment = 0;
        self.next_event = 0;
    }

    /// Number of samples pushed since construction or [`Simulator::reset`].
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Sample period, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The current state `[q; q̇]` (26 values, [`Dof`] order).
    pub fn state(&self) -> [f64; N_STATE] {
        let x = self.physical_state();
        let mut q = [0.0; N_STATE];
        q.copy_from_slice(&x[..N_STATE]);
        q
    }

    /// Whether ordinary steps run in the modal coordinates of each
    /// segment's linear part (the default; see the module docs for when a
    /// segment keeps the physical form), or all in physical coordinates.
    /// Both are the same exact discretisation; they agree to rounding
    /// (2.4e-12 of the sensor-box peak, tested).
    pub fn set_modal_form(&mut self, on: bool) {
        self.modal_form = on;
    }

    /// How many of the run's constant-coefficient segments (one, plus one
    /// per distinct fault onset) step in modal form.
    pub fn modal_segments(&self) -> usize {
        if self.modal_form {
            self.segments.iter().filter(|s| s.fast.is_some()).count()
        } else {
            0
        }
    }

    /// The state in physical coordinates.
    #[inline(always)]
    fn physical_state(&self) -> [f64; P] {
        match self.coords.and_then(|g| self.segments[g].fast.as_ref()) {
            Some(fast) => fast.to_physical(&self.x, &self.u),
            None => self.x,
        }
    }

    /// Puts the state in the coordinates the current segment steps in.
    #[inline(always)]
    fn settle_coords(&mut self) {
        let wanted =
            (self.modal_form && self.segments[self.segment].fast.is_some()).then_some(self.segment);
        if self.coords == wanted {
            return;
        }
        let x = self.physical_state();
        self.x = x;
        self.coords = None;
        if let Some(g) = wanted {
            if let Some(fast) = &self.segments[g].fast {
                self.x = fast.to_modal(&x, &self.u);
                self.v = fast.velocities(&self.x, &self.u);
                self.coords = Some(g);
            }
        }
    }

    /// Takes the track input at the next sample and writes the
    /// accelerations there. The first call is the sample at `t = 0`.
    ///
    /// A non-finite input is rejected with its sample index and contact,
    /// and leaves the simulator unchanged.
    pub fn push(
        &mut self,
        input: &WheelInput,
        out: &mut Accelerations,
    ) -> Result<(), VehicleError> {
        input.check(self.samples)?;
        self.dispatch::<true>(&input.to_array(), out);
        Ok(())
    }

    /// [`Simulator::step`] on the chosen kernel; with `CARBODY` false
    /// only the sensor boxes' accelerations are written. Whole runs go
    /// through [`Simulator::run_dispatch`] instead, whose kernel copies
    /// hold the loop over the samples.
    #[inline(always)]
    fn dispatch<const CARBODY: bool>(&mut self, u1: &[f64; N_INPUT], out: &mut Accelerations) {
        match self.kernel {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `set_kernel` and `new` only choose a kernel the
            // processor runs (`Kernel::is_available`).
            Kernel::Avx512 => unsafe { self.step_avx512::<CARBODY>(u1, out) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above.
            Kernel::Avx2 => unsafe { self.step_avx2::<CARBODY>(u1, out) },
            _ => self.step::<CARBODY>(u1, out),
        }
    }

    /// [`Simulator::step`] compiled for AVX-512F.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn step_avx512<const CARBODY: bool>(&mut self, u1: &[f64; N_INPUT], out: &mut Accelerations) {
        self.step::<CARBODY>(u1, out)
    }

    /// [`Simulator::step`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn step_avx2<const CARBODY: bool>(&mut self, u1: &[f64; N_INPUT], out: &mut Accelerations) {
        self.step::<CARBODY>(u1, out)
    }

    /// The step to the next sample (input `u1`, already checked) and the
    /// accelerations there (the sensor boxes' alone unless `CARBODY`);
    /// inlined into each kernel's copy.
    #[inline(always)]
    fn step<const CARBODY: bool>(&mut self, u1: &[f64; N_INPUT], out: &mut Accelerations) {
        let u1 = *u1;
        if self.samples > 0 {
            let step = self.samples - 1;
            let event = self
                .event_steps
                .get(self.next_event)
                .filter(|(s, _)| *s == step)
                .map(|(_, parts)| parts.as_slice());
            let fast = match (event, self.coords) {
                (None, Some(g)) => self.segments[g].fast.as_ref(),
                _ => None,
            };
            if let Some(fast) = fast {
                let g0 = fast.generalised(&self.u);
                if self.nonlinear {
                    let asym = &self.segments[self.segment].asym;
                    let (z, v) = fast.nonlinear(&self.x, &self.v, &g0, &u1, asym, self.iterations);
                    self.x = z;
                    self.v = v;
                } else {
                    self.x = fast.linear(&self.x, &g0);
                }
            } else {
                let parts = match event {
                    Some(parts) => {
                        self.next_event += 1;
                        parts
                    }
                    None => self.normal_parts[self.segment].as_slice(),
                };
                let u0 = self.u;
                let mut x = self.physical_state();
                self.coords = None;
                let mut ua = u0;
                for part in parts {
                    // Input at the end of this part, on the line from u0 to u1.
                    let mut ub = u1;
                    if part.end_frac < 1.0 {
                        for i in 0..N_INPUT {
                            ub[i] = u0[i] + part.end_frac * (u1[i] - u0[i]);
                        }
                    }
                    x = self.advance(part, &x, &ua, &ub);
                    ua = ub;
                }
                self.x = x;
            }
        }
        self.u = u1;
        while self
            .segments
            .get(self.segment + 1)
            .is_some_and(|s| s.first_sample <= self.samples)
        {
            self.segment += 1;
        }
        self.samples += 1;
        self.settle_coords();
        self.write_outputs::<CARBODY>(out);
    }

    /// Simulates from rest over `inputs` (sample 0 at `t = 0`) and returns
    /// every acceleration channel; the simulator is reset first.
    pub fn run(&mut self, inputs: &[WheelInput]) -> Result<Response, VehicleError> {
        self.reset();
        let mut r = Response::with_capacity(1.0 / self.dt_s, inputs.len());
        self.run_checked::<true>(inputs, &mut |a| r.extend(a))?;
        Ok(r)
    }

    /// [`Simulator::run`] for the two sensor boxes alone: their
    /// accelerations are the same, bit for bit, as `run`'s bogies, and the
    /// carbody's outputs are not formed: 1.3-1.5x linear and 1.1x
    /// bilinear on a Zen 4 (`cargo bench --bench vehicle -- sensor_boxes`).
    ///
    /// ```
    /// use railfdi_vehicle::{excitation::WhiteVelocityTrack, SimConfig, Simulator, VehicleModel, VehicleParams};
    /// let model = VehicleModel::new(VehicleParams::default())?;
    /// let inputs = WhiteVelocityTrack::default().generate(model.params(), 2000)?;
    /// let mut sim = Simulator::new(&model, SimConfig::default())?;
    /// let boxes = sim.run_bogies(&inputs)?;
    /// assert_eq!(boxes.bogies, sim.run(&inputs)?.bogies);
    /// # Ok::<(), railfdi_vehicle::VehicleError>(())
    /// ```
    pub fn run_bogies(&mut self, inputs: &[WheelInput]) -> Result<BogieResponse, VehicleError> {
        let mut r = BogieResponse::with_capacity(1.0 / self.dt_s, inputs.len());
        self.run_bogies_into(inputs, &mut r)?;
        Ok(r)
    }

    /// [`Simulator::run_bogies`] into a response that is kept from run
    /// to run, as a batch of runs does: its channels are cleared and
    /// refilled, so their memory is reused and a run allocates nothing
    /// once they are long enough. The same bits as `run_bogies`. At a
    /// non-finite input the error is returned and `out` holds the samples
    /// before it.
    ///
    /// ```
    /// use railfdi_vehicle::{excitation::WhiteVelocityTrack, BogieResponse, SimConfig, Simulator, VehicleModel, VehicleParams};
    /// let model = VehicleModel::new(VehicleParams::default())?;
    /// let mut sim = Simulator::new(&model, SimConfig::default())?;
    /// let mut boxes = BogieResponse::default();
    /// for seed in 0..3 {
    ///     let track = WhiteVelocityTrack { seed, ..WhiteVelocityTrack::default() };
    ///     let inputs = track.generate(model.params(), 2000)?;
    ///     sim.run_bogies_into(&inputs, &mut boxes)?;
    ///     assert_eq!(boxes, sim.run_bogies(&inputs)?);
    /// }
    /// # Ok::<(), railfdi_vehicle::VehicleError>(())
    /// ```
    pub fn run_bogies_into(
        &mut self,
        inputs: &[WheelInput],
        out: &mut BogieResponse,
    ) -> Result<(), VehicleError> {
        self.reset();
        out.sample_rate_hz = 1.0 / self.dt_s;
        for series in &mut out.bogies {
            series.clear_and_reserve(inputs.len());
        }
        self.run_checked::<false>(inputs, &mut |a| out.extend(a))
    }

    /// Steps over `inputs` from the current state, handing the samples'
    /// accelerations to `sink` (a block of them at a time), as
    /// [`Simulator::push`] would one by one: the same bits, and at the
    /// first non-finite input the same error, with the samples before it
    /// stepped. The inputs are checked a block at a time (while the block
    /// is in cache), so the loop over a block runs inside the kernel's
    /// copy with nothing but the steps and the sink in it.
    fn run_checked<const CARBODY: bool>(
        &mut self,
        inputs: &[WheelInput],
        sink: &mut impl FnMut(&[Accelerations]),
    ) -> Result<(), VehicleError> {
        for block in inputs.chunks(CHECKED_BLOCK) {
            let good = self.run_dispatch::<CARBODY>(block, sink);
            if let Some(bad) = block.get(good) {
                return bad.check(self.samples);
            }
        }
        Ok(())
    }

    /// The loop of [`Simulator::run_checked`] on the chosen kernel: how
    /// many of `inputs` it stepped, all of them up to the first that is
    /// not finite.
    #[inline(always)]
    fn run_dispatch<const CARBODY: bool>(
        &mut self,
        inputs: &[WheelInput],
        sink: &mut impl FnMut(&[Accelerations]),
    ) -> usize {
        match self.kernel {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `set_kernel` and `new` only choose a kernel the
            // processor runs (`Kernel::is_available`).
            Kernel::Avx512 => unsafe { self.run_avx512::<CARBODY>(inputs, sink) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above.
            Kernel::Avx2 => unsafe { self.run_avx2::<CARBODY>(inputs, sink) },
            _ => self.run_steps::<CARBODY, false>(inputs, sink),
        }
    }

    /// [`Simulator::run_steps`] compiled for AVX-512F.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn run_avx512<const CARBODY: bool>(
        &mut self,
        inputs: &[WheelInput],
        sink: &mut impl FnMut(&[Accelerations]),
    ) -> usize {
        self.run_steps::<CARBODY, true>(inputs, sink)
    }

    /// [`Simulator::run_steps`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn run_avx2<const CARBODY: bool>(
        &mut self,
        inputs: &[WheelInput],
        sink: &mut impl FnMut(&[Accelerations]),
    ) -> usize {
        self.run_steps::<CARBODY, true>(inputs, sink)
    }

    /// A step per input up to the first that is not finite (the inputs
    /// checked first, in the kernel's vector lanes), inlined into each
    /// kernel's copy: runs of ordinary steps in a segment's modal form a
    /// block at a time ([`Simulator::modal_block`]), every other step (the
    /// first sample, fault onsets, changes of segment, the physical form)
    /// one by one. `WIDE`: the kernel has 256-bit vectors or wider, so
    /// the outputs of several steps fit its registers at once. Returns
    /// how many inputs it stepped.
    #[inline(always)]
    fn run_steps<const CARBODY: bool, const WIDE: bool>(
        &mut self,
        inputs: &[WheelInput],
        sink: &mut impl FnMut(&[Accelerations]),
    ) -> usize {
        let good = if WheelInput::all_finite(inputs) {
            inputs.len()
        } else {
            inputs
                .iter()
                .position(|w| !w.is_finite())
                .unwrap_or(inputs.len())
        };
        let inputs = &inputs[..good];
        let mut a = Accelerations::default();
        let mut i = 0;
        while i < inputs.len() {
            let n = self.ordinary_modal_steps(inputs.len() - i);
            let taken = if n > 1 {
                self.modal_block::<CARBODY, WIDE>(&inputs[i..i + n], sink)
            } else {
                0
            };
            if taken > 0 {
                i += taken;
            } else {
                self.step::<CARBODY>(&inputs[i].to_array(), &mut a);
                sink(std::slice::from_ref(&a));
                i += 1;
            }
        }
        good
    }

    /// How many of the next `wanted` steps (at most [`MODAL_BLOCK`]) are
    /// ordinary steps in the current segment's modal form, each
    /// [`ModalStep::linear`] or [`ModalStep::nonlinear`] and its outputs:
    /// no change of segment after any of them but the last, and so no
    /// fault onset inside one (an onset's step is the one before its
    /// segment starts; the events are checked as well). Zero when the
    /// next step is not one.
    #[inline(always)]
    fn ordinary_modal_steps(&self, wanted: usize) -> usize {
        if self.samples == 0 || self.coords != Some(self.segment) {
            return 0;
        }
        // the next step's index is `samples - 1`; the step at index `s`
        // ends at sample `s + 1`, after which the segment may change
        let first = self.samples - 1;
        let mut n = wanted.min(MODAL_BLOCK) as u64;
        if let Some((event, _)) = self.event_steps.get(self.next_event) {
            n = n.min(event.saturating_sub(first));
        }
        if let Some(next) = self.segments.get(self.segment + 1) {
            n = n.min(next.first_sample.saturating_sub(self.samples));
        }
        n as usize
    }

    /// The first `inputs.len()` (at most [`MODAL_BLOCK`]) ordinary modal
    /// steps, counted by [`Simulator::ordinary_modal_steps`], and their
    /// accelerations to `sink` at once; returns how many it took (none
    /// without a modal form). The same bits as [`Simulator::step`] one by
    /// one. The states come first (with linear dampers the input parts of
    /// the whole block before the chain of transitions,
    /// [`ModalStep::linear_many`]), then the outputs of several steps at a
    /// time ([`block_outputs`]): their sums are chains of dependent
    /// additions that one step alone leaves waiting.
    #[inline(always)]
    fn modal_block<const CARBODY: bool, const WIDE: bool>(
        &mut self,
        inputs: &[WheelInput],
        sink: &mut impl FnMut(&[Accelerations]),
    ) -> usize {
        let n = inputs.len().min(MODAL_BLOCK);
        let Some(fast) = self.segments[self.segment].fast.as_ref() else {
            return 0;
        };
        let asym = &self.segments[self.segment].asym;
        let BlockScratch { u, g, z, f, out } = &mut *self.scratch;
        for ((uk, gk), input) in u.iter_mut().zip(g.iter_mut()).zip(inputs) {
            *uk = input.to_array();
            *gk = fast.generalised(uk);
        }
        let g_start = fast.generalised(&self.u);
        if self.nonlinear {
            for k in 0..n {
                let g0 = if k == 0 { &g_start } else { &g[k - 1] };
                let (z1, v1) = fast.nonlinear(&self.x, &self.v, g0, &u[k], asym, self.iterations);
                self.x = z1;
                self.v = v1;
                self.u = u[k];
                z[k] = z1;
                f[k] = deviation(asym, &v1);
            }
        } else {
            fast.linear_many(&self.x, &g_start, &g[..n], &mut z[..n]);
            self.x = z[n - 1];
            self.u = u[n - 1];
        }
        self.samples += n as u64;
        let forces = self.nonlinear.then_some(&f[..n]);
        // with 256-bit vectors, all nine outputs of two steps or the
        // sensor boxes' six of four fill eight accumulators; 128-bit ones
        // have room for one step's
        let (z, g, out) = (&z[..n], &g[..n], &mut out[..n]);
        match (WIDE, CARBODY) {
            (true, true) => block_outputs::<true, 2>(fast, z, g, forces, out),
            (true, false) => block_outputs::<false, 4>(fast, z, g, forces, out),
            (false, _) => block_outputs::<CARBODY, 1>(fast, z, g, forces, out),
        }
        sink(out);
        n
    }

    /// Extension velocity of each damper (corner minus track velocity).
    #[inline(always)]
    fn velocities(&self, x: &[f64; P], u: &[f64; N_INPUT]) -> [f64; N_DAMPER] {
        let mut v = [0.0; N_DAMPER];
        for (j, vj) in v.iter_mut().enumerate() {
            let (iz, lx, ly) = self.levers[j];
            *vj = x[iz] + lx * x[iz + 1] + ly * x[iz + 2] - u[N_DAMPER + j];
        }
        v
    }

    #[inline(always)]
    fn advance(
        &self,
        part: &Part,
        x0: &[f64; P],
        u0: &[f64; N_INPUT],
        u1: &[f64; N_INPUT],
    ) -> [f64; P] {
        let m = &self.mats[part.mats];
        let mut base = [0.0; P];
        mul_acc(&m.x, &x0[..N_STATE], &mut base);
        mul_acc(&m.w0[..N_INPUT], u0, &mut base);
        mul_acc(&m.u1, u1, &mut base);
        if !self.nonlinear {
            return base;
        }
        let asym = &self.segments[part.segment].asym;
        let v0 = self.velocities(x0, u0);
        let f0 = deviation(asym, &v0);
        mul_acc(&m.w0[N_INPUT..], &f0, &mut base);
        // Predictor: force held at its start value.
        let mut x1 = base;
        mul_acc(&m.f1, &f0, &mut x1);
        for _ in 0..self.iterations {
            let v1 = self.velocities(&x1, u1);
            let f1 = deviation(asym, &v1);
            x1 = base;
            mul_acc(&m.f1, &f1, &mut x1);
            // Where a damper's velocity changes sign within the step, |v| is
            // V-shaped, not the straight line the hold assumes: add the
            // response to the difference, a triangular pulse with its peak
            // at the zero crossing τ (velocity taken linear over the step).
            for j in 0..N_DAMPER {
                if v0[j] * v1[j] < 0.0 {
                    let tau = v0[j] / (v0[j] - v1[j]);
                    let chord = v0[j].abs() + (v1[j].abs() - v0[j].abs()) * tau;
                    let amp = asym[j] * chord;
                    let pos = tau * KINK_GRID as f64;
                    let i = (pos as usize).min(KINK_GRID - 1);
                    let w = pos - i as f64;
                    let (lo, hi) = (&m.kink[i][j], &m.kink[i + 1][j]);
                    for r in 0..P {
                        x1[r] += amp * (lo[r] + w * (hi[r] - lo[r]));
                    }
                }
            }
        }
        x1
    }

    #[inline(always)]
    fn write_outputs<const CARBODY: bool>(&self, out: &mut Accelerations) {
        let seg = &self.segments[self.segment];
        let fast = self.coords.and_then(|g| self.segments[g].fast.as_ref());
        if !CARBODY {
            if let Some(fast) = fast {
                let f = self.nonlinear.then(|| deviation(&seg.asym, &self.v));
                let y = fast.bogie_outputs(&self.x, &fast.generalised(&self.u), f.as_ref());
                out.bogies = [body_at(&y, 0), body_at(&y, 3)];
                return;
            }
        }
        let y = match fast {
            Some(fast) => {
                let f = self.nonlinear.then(|| deviation(&seg.asym, &self.v));
                fast.outputs(&self.x, &fast.generalised(&self.u), f.as_ref())
            }
            None => {
                let mut y = [0.0; PO];
                mul_acc(&seg.out[..N_STATE], &self.x[..N_STATE], &mut y);
                mul_acc(&seg.out[N_STATE..N_STATE + N_INPUT], &self.u, &mut y);
                if self.nonlinear {
                    let f = deviation(&seg.asym, &self.velocities(&self.x, &self.u));
                    mul_acc(&seg.out[N_STATE + N_INPUT..], &f, &mut y);
                }
                y
            }
        };
        if CARBODY {
            out.carbody = body_at(&y, 0);
        }
        out.bogies = [body_at(&y, 3), body_at(&y, 6)];
    }
}

/// The accelerations of a block's steps (states `z`, generalised forces
/// `g` of their inputs, deviation forces `f` with nonlinear dampers) into
/// `out`, `S` steps at a time
/// ([`ModalStep::outputs_of`], or [`ModalStep::bogie_outputs_of`] for the
/// sensor boxes alone); a short last group repeats its last step, whose
/// extra rows are dropped.
#[inline(always)]
fn block_outputs<const CARBODY: bool, const S: usize>(
    fast: &ModalStep,
    z: &[[f64; P]],
    g: &[Generalised],
    f: Option<&[[f64; N_DAMPER]]>,
    out: &mut [Accelerations],
) {
    let n = out.len();
    for (i, group) in out.chunks_mut(S).enumerate() {
        let at = |j: usize| (i * S + j).min(n - 1);
        let zs = std::array::from_fn(|j| &z[at(j)]);
        let gs = std::array::from_fn(|j| &g[at(j)]);
        let fs = f.map(|f| std::array::from_fn(|j| &f[at(j)]));
        if CARBODY {
            let y: [[f64; PO]; S] = fast.outputs_of(zs, gs, fs);
            for (a, y) in group.iter_mut().zip(&y) {
                a.carbody = body_at(y, 0);
                a.bogies = [body_at(y, 3), body_at(y, 6)];
            }
        } else {
            let y: [[f64; PB]; S] = fast.bogie_outputs_of(zs, gs, fs);
            for (a, y) in group.iter_mut().zip(&y) {
                a.bogies = [body_at(y, 0), body_at(y, 3)];
            }
        }
    }
}

/// The body whose bounce, pitch and roll are `y[i..i + 3]`.
#[inline(always)]
fn body_at(y: &[f64], i: usize) -> BodyAcceleration {
    BodyAcceleration {
        bounce_mps2: y[i],
        pitch_radps2: y[i + 1],
        roll_radps2: y[i + 2],
    }
}

/// Sensor noise on the two sensor boxes' six channels, streams 3-8 (0-2
/// are the carbody's in a whole [`Response`]).
fn add_bogie_noise(bogies: &mut [BodySeries; 2], noise: &SensorNoise) -> Result<(), VehicleError> {
    let [lead, trail] = bogies;
    let [d, e, f] = lead.channels_mut();
    let [g, h, i] = trail.channels_mut();
    for (stream, ch) in (3u64..).zip([d, e, f, g, h, i]) {
        noise.apply(ch, stream)?;
    }
    Ok(())
}

/// The two sensor boxes' accelerations of a run, without the carbody's
/// ([`Simulator::run_bogies`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BogieResponse {
    /// Sample rate, Hz; sample `i` is at `t = i / sample_rate_hz`.
    pub sample_rate_hz: f64,
    /// Sensor-box accelerations of the leading (`[0]`) and trailing (`[1]`) bogie.
    pub bogies: [BodySeries; 2],
}

impl BogieResponse {
    fn with_capacity(sample_rate_hz: f64, n: usize) -> Self {
        Self {
            sample_rate_hz,
            bogies: [BodySeries::with_capacity(n), BodySeries::with_capacity(n)],
        }
    }

    fn extend(&mut self, a: &[Accelerations]) {
        for (b, series) in self.bogies.iter_mut().enumerate() {
            series.extend(a.iter().map(|a| &a.bogies[b]));
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.bogies[0].bounce.len()
    }

    /// True when no sample was simulated.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// One bogie's sensor box.
    pub fn bogie(&self, bogie: Bogie) -> &BodySeries {
        &self.bogies[bogie.index()]
    }

    /// Adds sensor noise to the six channels: each channel the same noise
    /// as [`Response::add_noise`] adds to it (the same streams), so a
    /// run's noisy sensor boxes are the same either way.
    pub fn add_noise(&mut self, noise: &SensorNoise) -> Result<(), VehicleError> {
        add_bogie_noise(&mut self.bogies, noise)
    }
}

/// The best of `rounds` times of `steps` steps of the thesis vehicle with
/// bilinear dampers over a white track, for each of `kernels` (each
/// available), the kernels taking turns within a round; `None` if that
/// vehicle cannot be built or simulated. For [`Kernel::fastest`].
pub(crate) fn time_kernels(
    kernels: &[Kernel],
    steps: usize,
    rounds: usize,
) -> Option<Vec<(Kernel, std::time::Duration)>> {
    use crate::excitation::WhiteVelocityTrack;
    let model = VehicleModel::new(crate::VehicleParams::default()).ok()?;
    let config = SimConfig {
        damper_law: crate::DamperLaw::bilinear_thesis(),
        ..SimConfig::default()
    };
    let inputs = WhiteVelocityTrack::default()
        .generate(model.params(), steps)
        .ok()?;
    let mut sim = Simulator::with_portable_kernel(&model, config).ok()?;
    let mut best = vec![std::time::Duration::MAX; kernels.len()];
    for _ in 0..rounds {
        for (k, t) in kernels.iter().zip(best.iter_mut()) {
            sim.set_kernel(*k).ok()?;
            sim.reset();
            let start = std::time::Instant::now();
            std::hint::black_box(sim.run_bogies(&inputs).ok()?);
            *t = (*t).min(start.elapsed());
        }
    }
    Some(kernels.iter().copied().zip(best).collect())
}

/// Bounce, pitch and roll acceleration histories of one body.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BodySeries {
    /// Bounce acceleration, m/s².
    pub bounce: Vec<f64>,
    /// Pitch acceleration, rad/s².
    pub pitch: Vec<f64>,
    /// Roll acceleration, rad/s².
    pub roll: Vec<f64>,
}

impl BodySeries {
    fn with_capacity(n: usize) -> Self {
        Self {
            bounce: Vec::with_capacity(n),
            pitch: Vec::with_capacity(n),
            roll: Vec::with_capacity(n),
        }
    }

    /// Empties the channels and makes room for `n` samples in each,
    /// keeping the memory they hold.
    fn clear_and_reserve(&mut self, n: usize) {
        for channel in [&mut self.bounce, &mut self.pitch, &mut self.roll] {
            channel.clear();
            channel.reserve(n);
        }
    }

    fn push(&mut self, a: &BodyAcceleration) {
        self.bounce.push(a.bounce_mps2);
        self.pitch.push(a.pitch_radps2);
        self.roll.push(a.roll_radps2);
    }

    /// Appends a block of samples, each channel in one pass.
    fn extend<'a>(&mut self, bodies: impl Iterator<Item = &'a BodyAcceleration> + Clone) {
        self.bounce.extend(bodies.clone().map(|b| b.bounce_mps2));
        self.pitch.extend(bodies.clone().map(|b| b.pitch_radps2));
        self.roll.extend(bodies.map(|b| b.roll_radps2));
    }

    /// Corner acceleration history (thesis eq 5.1-5.4), m/s².
    pub fn corner(&self, corner: Corner, geometry: &BogieGeometry) -> Vec<f64> {
        self.bounce
            .iter()
            .zip(&self.pitch)
            .zip(&self.roll)
            .map(|((&b, &p), &r)| geometry.corner(corner, [b, p, r]))
            .collect()
    }

    fn channels_mut(&mut self) -> [&mut Vec<f64>; 3] {
        [&mut self.bounce, &mut self.pitch, &mut self.roll]
    }
}

/// A simulated run: every acceleration channel at every sample.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Response {
    /// Sample rate, Hz; sample `i` is at `t = i / sample_rate_hz`.
    pub sample_rate_hz: f64,
    /// Carbody accelerations.
    pub carbody: BodySeries,
    /// Sensor-box accelerations of the leading (`[0]`) and trailing (`[1]`) bogie.
    pub bogies: [BodySeries; 2],
}

impl Response {
    pub(crate) fn with_capacity(sample_rate_hz: f64, n: usize) -> Self {
        Self {
            sample_rate_hz,
            carbody: BodySeries::with_capacity(n),
            bogies: [BodySeries::with_capacity(n), BodySeries::with_capacity(n)],
        }
    }

    pub(crate) fn push(&mut self, a: &Accelerations) {
        self.carbody.push(&a.carbody);
        self.bogies[0].push(&a.bogies[0]);
        self.bogies[1].push(&a.bogies[1]);
    }

    /// Appends a block of samples.
    fn extend(&mut self, a: &[Accelerations]) {
        self.carbody.extend(a.iter().map(|a| &a.carbody));
        for (b, series) in self.bogies.iter_mut().enumerate() {
            series.extend(a.iter().map(|a| &a.bogies[b]));
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.carbody.bounce.len()
    }

    /// True when no sample was simulated.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Time of sample `i`, s.
    pub fn time_s(&self, i: usize) -> f64 {
        i as f64 / self.sample_rate_hz
    }

    /// The sensor box of one bogie.
    pub fn bogie(&self, bogie: Bogie) -> &BodySeries {
        &self.bogies[bogie.index()]
    }

    /// Adds independent Gaussian noise to each of the nine channels
    /// (channel `c` draws from stream `c` of the noise's seed: carbody
    /// bounce, pitch, roll = 0, 1, 2, then leading and trailing bogie).
    pub fn add_noise(&mut self, noise: &SensorNoise) -> Result<(), VehicleError> {
        for (stream, ch) in (0u64..).zip(self.carbody.channels_mut()) {
            noise.apply(ch, stream)?;
        }
        add_bogie_noise(&mut self.bogies, noise)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::damper::Fault;
    use crate::excitation::WhiteVelocityTrack;
    use crate::geometry::DamperId;
    use crate::params::VehicleParams;

    #[test]
    fn a_vehicle_whose_discretisation_overflows_is_refused_not_run_into_nan() {
        for p in [
            VehicleParams {
                primary_stiffness_n_per_m: 1e300,
                ..VehicleParams::default()
            },
            VehicleParams {
                air_spring_mass_kg: 1e-300,
                ..VehicleParams::default()
            },
        ] {
            let m = VehicleModel::new(p).expect("positive parameters");
            assert!(matches!(
                Simulator::new(&m, SimConfig::default()),
                Err(VehicleError::NotDiscretisable {
                    what: "its step matrices",
                    ..
                })
            ));
        }
        // heavy but representable: simulated, and finite
        let m = VehicleModel::new(VehicleParams {
            bogie_mass_kg: 1e300,
            ..VehicleParams::default()
        })
        .expect("positive parameters");
        let inputs = WhiteVelocityTrack::default()
            .generate(m.params(), 200)
            .expect("valid");
        let r = Simulator::new(&m, SimConfig::default())
            .and_then(|mut s| s.run(&inputs))
            .expect("simulates");
        assert!(r.bogies[0].bounce.iter().all(|x| x.is_finite()));
    }

    fn model() -> VehicleModel {
        VehicleModel::new(VehicleParams::default()).expect("valid parameters")
    }

    fn inputs(n: usize) -> Vec<WheelInput> {
        WhiteVelocityTrack::default()
            .generate(&VehicleParams::default(), n)
            .expect("valid track")
    }

    #[test]
    fn streaming_equals_batch_and_reset_repeats() {
        let m = model();
        let config = SimConfig {
            damper_law: DamperLaw::bilinear_thesis(),
            faults: FaultSchedule::new(vec![Fault::new(
                DamperId::new(Bogie::Leading, Corner::RearLeft),
                0.5,
                0.1234,
            )])
            .expect("valid"),
            ..SimConfig::default()
        };
        let mut sim = Simulator::new(&m, config).expect("valid");
        let u = inputs(300);
        let batch = sim.run(&u).expect("finite");
        assert_eq!(batch.len(), 300);
        sim.reset();
        let mut a = Accelerations::default();
        for (i, w) in u.iter().enumerate() {
            sim.push(w, &mut a).expect("finite");
            assert_eq!(a.bogies[0].bounce_mps2, batch.bogies[0].bounce[i]);
            assert_eq!(a.bogies[1].roll_radps2, batch.bogies[1].roll[i]);
            assert_eq!(a.carbody.pitch_radps2, batch.carbody.pitch[i]);
        }
        assert_eq!(sim.run(&u).expect("finite"), batch);
    }

    /// Whole runs take their ordinary steps in blocks: every channel and
    /// the end state equal pushes sample by sample, with either damper
    /// law, fault onsets inside a step (an event), on a sample (a change
    /// of segment), near the end of a block, and in the physical form.
    #[test]
    fn whole_runs_in_blocks_equal_pushes_to_the_last_bit() {
        let m = model();
        let u = inputs(700);
        let lead = |c| DamperId::new(Bogie::Leading, c);
        let trail = |c| DamperId::new(Bogie::Trailing, c);
        let schedules = [
            vec![],
            vec![Fault::new(lead(Corner::RearLeft), 0.5, 0.1234)],
            vec![
                Fault::new(lead(Corner::FrontRight), 0.3, 0.2),
                Fault::new(trail(Corner::RearRight), 0.0, 0.033),
                Fault::new(trail(Corner::FrontLeft), 0.6, 0.0335),
            ],
            vec![Fault::new(trail(Corner::RearLeft), 0.0, 0.001)],
        ];
        let laws = [DamperLaw::Linear, DamperLaw::bilinear_thesis()];
        for (k, (faults, law)) in schedules
            .iter()
            .flat_map(|s| laws.map(|l| (s, l)))
            .enumerate()
        {
            for modal in [true, false] {
                let config = SimConfig {
                    damper_law: law,
                    faults: FaultSchedule::new(faults.clone()).expect("valid"),
                    ..SimConfig::default()
                };
                let mut sim = Simulator::new(&m, config).expect("valid");
                sim.set_modal_form(modal);
                let whole = sim.run(&u).expect("finite");
                let end = sim.state();
                let boxes = sim.run_bogies(&u).expect("finite");
                assert_eq!(boxes.bogies, whole.bogies, "schedule {k}");
                assert_eq!(sim.state(), end, "schedule {k}");
                sim.reset();
                let mut a = Accelerations::default();
                for (i, w) in u.iter().enumerate() {
                    sim.push(w, &mut a).expect("finite");
                    let bodies = [
                        (&a.carbody, &whole.carbody),
                        (&a.bogies[0], &whole.bogies[0]),
                        (&a.bogies[1], &whole.bogies[1]),
                    ];
                    for (one, series) in bodies {
                        let at = [series.bounce[i], series.pitch[i], series.roll[i]];
                        let pushed = [one.bounce_mps2, one.pitch_radps2, one.roll_radps2];
                        assert_eq!(pushed, at, "schedule {k}, modal {modal}, sample {i}");
                    }
                }
                assert_eq!(sim.state(), end, "schedule {k}, modal {modal}");
            }
        }
    }

    /// The thesis vehicle's modes, healthy and with faults, put every
    /// 2 × 2 block at an even index, so the transition takes the paired
    /// form, and it gives the shifted form's bits.
    #[test]
    fn the_paired_transition_equals_the_shifted_one() {
        let m = model();
        let config = SimConfig {
            faults: FaultSchedule::new(vec![
                Fault::new(DamperId::new(Bogie::Leading, Corner::RearLeft), 0.0, 0.1),
                Fault::new(DamperId::new(Bogie::Trailing, Corner::FrontRight), 0.4, 0.2),
            ])
            .expect("valid"),
            ..SimConfig::default()
        };
        let sim = Simulator::new(&m, config).expect("valid");
        assert_eq!(sim.segments.len(), 3);
        let u = inputs(40);
        for seg in &sim.segments {
            let fast = seg.fast.as_ref().expect("modal form");
            for (k, w) in u.iter().enumerate() {
                let mut z0 = [0.0; P];
                for (i, v) in z0.iter_mut().take(N_STATE).enumerate() {
                    let x = w.to_array()[i % N_INPUT];
                    *v = if (i + k) % 3 == 0 { -x } else { x * 1e3 };
                }
                let (paired, shifted) = fast.transitions(&z0).expect("aligned blocks");
                assert_eq!(paired.map(f64::to_bits), shifted.map(f64::to_bits));
            }
        }
    }

    #[test]
    fn every_kernel_gives_the_portable_accelerations_to_the_last_bit() {
        let m = model();
        let u = inputs(3000);
        let lead = |c| DamperId::new(Bogie::Leading, c);
        let configs = [
            SimConfig::default(),
            SimConfig {
                damper_law: DamperLaw::bilinear_thesis(),
                faults: FaultSchedule::new(vec![
                    Fault::new(lead(Corner::RearLeft), 0.5, 0.7004),
                    Fault::new(DamperId::new(Bogie::Trailing, Corner::FrontRight), 0.2, 1.5),
                ])
                .expect("valid"),
                ..SimConfig::default()
            },
        ];
        for config in configs {
            let mut sim = Simulator::new(&m, config).expect("valid");
            sim.set_kernel(Kernel::Portable).expect("always available");
            let reference = sim.run(&u).expect("finite");
            for kernel in Kernel::ALL.into_iter().filter(|k| k.is_available()) {
                sim.set_kernel(kernel).expect("available");
                assert_eq!(sim.kernel(), kernel);
                assert!(sim.run(&u).expect("finite") == reference, "{kernel}");
            }
        }
    }

    /// The sensor boxes alone are `run`'s, bit for bit, on every kernel,
    /// in modal and physical form, linear and bilinear, across fault
    /// onsets (one inside a step); and so is their noise. A bad input is
    /// refused with its sample.
    #[test]
    fn the_sensor_boxes_alone_are_the_whole_runs_to_the_last_bit() {
        let m = model();
        let mut u = inputs(3000);
        let lead = |c| DamperId::new(Bogie::Leading, c);
        let faults = FaultSchedule::new(vec![
            Fault::new(lead(Corner::RearLeft), 0.5, 0.7004),
            Fault::new(DamperId::new(Bogie::Trailing, Corner::FrontRight), 0.2, 1.5),
        ])
        .expect("valid");
        for law in [DamperLaw::Linear, DamperLaw::bilinear_thesis()] {
            let config = SimConfig {
                damper_law: law,
                faults: faults.clone(),
                ..SimConfig::default()
            };
            let mut sim = Simulator::new(&m, config).expect("valid");
            for modal in [true, false] {
                sim.set_modal_form(modal);
                for kernel in Kernel::ALL.into_iter().filter(|k| k.is_available()) {
                    sim.set_kernel(kernel).expect("available");
                    let mut whole = sim.run(&u).expect("finite");
                    let mut boxes = sim.run_bogies(&u).expect("finite");
                    assert_eq!(boxes.len(), u.len());
                    assert_eq!(boxes.sample_rate_hz, whole.sample_rate_hz);
                    assert!(boxes.bogies == whole.bogies, "{kernel}, modal {modal}");
                    let noise = SensorNoise::thesis(11);
                    whole.add_noise(&noise).expect("valid level");
                    boxes.add_noise(&noise).expect("valid level");
                    assert!(
                        boxes.bogies == whole.bogies,
                        "{kernel}, modal {modal}, noisy"
                    );
                    assert!(boxes.bogie(Bogie::Trailing) == whole.bogie(Bogie::Trailing));
                }
            }
        }
        u[1200].velocity_mps[5] = f64::INFINITY;
        let mut sim = Simulator::new(&m, SimConfig::default()).expect("valid");
        assert!(matches!(
            sim.run_bogies(&u),
            Err(VehicleError::NonFiniteInput {
                sample: 1200,
                contact: 5,
                ..
            })
        ));
    }

    #[test]
    fn the_modal_form_agrees_with_the_physical_one_to_rounding() {
        let m = model();
        let u = inputs(20_000);
        let lead = |c| DamperId::new(Bogie::Leading, c);
        let faults = FaultSchedule::new(vec![
            Fault::new(lead(Corner::FrontLeft), 0.0, 5.0),
            Fault::new(lead(Corner::RearRight), 0.5, 9.2345),
            Fault::new(
                DamperId::new(Bogie::Trailing, Corner::FrontRight),
                0.25,
                14.0,
            ),
        ])
        .expect("valid");
        for law in [DamperLaw::Linear, DamperLaw::bilinear_thesis()] {
            for faults in [FaultSchedule::healthy(), faults.clone()] {
                let config = SimConfig {
                    damper_law: law,
                    faults,
                    ..SimConfig::default()
                };
                let mut sim = Simulator::new(&m, config).expect("valid");
                assert_eq!(sim.modal_segments(), sim.segments.len(), "{law:?}");
                let modal = sim.run(&u).expect("finite");
                let end_modal = sim.state();
                sim.set_modal_form(false);
                assert_eq!(sim.modal_segments(), 0);
                let physical = sim.run(&u).expect("finite");
                let end_physical = sim.state();
                // measured: 2.4e-12 of the peak on the sensor boxes, 1.9e-11
                // on the carbody's roll (a small channel of a state whose
                // rounding the basis, condition number 2e3, spreads evenly)
                for (a, b, tol) in [
                    (&modal.bogies[0], &physical.bogies[0], 1e-11),
                    (&modal.bogies[1], &physical.bogies[1], 1e-11),
                    (&modal.carbody, &physical.carbody, 1e-10),
                ] {
                    for (x, y) in [
                        (&a.bounce, &b.bounce),
                        (&a.pitch, &b.pitch),
                        (&a.roll, &b.roll),
                    ] {
                        let peak = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                        let err = x
                            .iter()
                            .zip(y)
                            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
                        assert!(err <= tol * peak, "{law:?}: {err:e} of {peak:e}");
                    }
                }
                let scale = end_physical.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (p, q) in end_modal.iter().zip(&end_physical) {
                    assert!((p - q).abs() <= 1e-11 * scale, "state {p:e} vs {q:e}");
                }
            }
        }
    }

    #[test]
    fn kink_tables_equal_the_direct_pulse_responses() {
        // direct: a ramp 0 → 1 over [0, τ] carried to the end of the step
        // by Φ(h − τ), plus a ramp 1 → 0 over [τ, h], one exponential each
        let m = model();
        let ss = m.state_space(&m.healthy_damping());
        let h = 1e-3;
        let tables = kink_tables(&ss.a, &ss.e, h);
        for (i, table) in tables.iter().enumerate() {
            let tau = h * i as f64 / KINK_GRID as f64;
            let (rise, fall) = (
                FirstOrderHold::new(&ss.a, &ss.e, tau),
                FirstOrderHold::new(&ss.a, &ss.e, h - tau),
            );
            let r = &fall.phi * &rise.gamma1 + &fall.gamma0;
            let scale = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for j in 0..N_DAMPER {
                for k in 0..N_STATE {
                    assert!(
                        (table[j][k] - r[(k, j)]).abs() <= 1e-12 * scale,
                        "{i} {j} {k}"
                    );
                }
            }
        }
    }

    #[test]
    fn non_finite_input_is_rejected_and_not_counted() {
        let m = model();
        let mut sim = Simulator::new(&m, SimConfig::default()).expect("valid");
        let mut a = Accelerations::default();
        let good = WheelInput::default();
        sim.push(&good, &mut a).expect("finite");
        let mut bad = good;
        bad.velocity_mps[5] = f64::NAN;
        match sim.push(&bad, &mut a) {
            Err(VehicleError::NonFiniteInput {
                sample,
                quantity,
                contact,
                ..
            }) => {
                assert_eq!((sample, quantity, contact), (1, "velocity", 5));
            }
            other => panic!("unexpected {other:?}"),
        }
        assert_eq!(sim.samples(), 1);
        assert!(sim.state().iter().all(|x| x.is_finite()));
    }

    #[test]
    fn a_whole_run_stops_at_a_bad_input_where_pushes_would() {
        let m = model();
        // bad inputs in the first and in a later block of the whole-run
        // loop's checks, and at a block's first and last input
        for at in [
            0,
            7,
            CHECKED_BLOCK - 1,
            CHECKED_BLOCK,
            3 * CHECKED_BLOCK + 5,
        ] {
            let mut u = inputs(4 * CHECKED_BLOCK);
            u[at].displacement_m[2] = f64::NEG_INFINITY;
            for law in [DamperLaw::Linear, DamperLaw::bilinear_thesis()] {
                let config = SimConfig {
                    damper_law: law,
                    ..SimConfig::default()
                };
                let mut whole = Simulator::new(&m, config.clone()).expect("valid");
                let mut pushed = Simulator::new(&m, config).expect("valid");
                match whole.run(&u) {
                    Err(VehicleError::NonFiniteInput {
                        sample,
                        quantity,
                        contact,
                        ..
                    }) => assert_eq!((sample, quantity, contact), (at as u64, "displacement", 2)),
                    other => panic!("unexpected {other:?}"),
                }
                let mut a = Accelerations::default();
                for w in &u[..at] {
                    pushed.push(w, &mut a).expect("finite");
                }
                assert!(pushed.push(&u[at], &mut a).is_err());
                assert_eq!(whole.samples(), at as u64);
                assert_eq!(whole.state(), pushed.state());
                // and both go on alike after it
                let (mut b, mut c) = (Accelerations::default(), Accelerations::default());
                whole.push(&u[at + 1], &mut b).expect("finite");
                pushed.push(&u[at + 1], &mut c).expect("finite");
                assert_eq!(b, c);
                assert!(matches!(
                    whole.run_bogies(&u),
                    Err(VehicleError::NonFiniteInput { sample, .. }) if sample == at as u64
                ));
                // into a kept response (longer from a run before): the
                // same error, and the samples before the bad input
                let mut kept = whole
                    .run_bogies(&inputs(5 * CHECKED_BLOCK))
                    .expect("finite");
                assert!(matches!(
                    whole.run_bogies_into(&u, &mut kept),
                    Err(VehicleError::NonFiniteInput { sample, .. }) if sample == at as u64
                ));
                assert_eq!(kept, whole.run_bogies(&u[..at]).expect("finite"));
            }
        }
    }

    #[test]
    fn bad_options_are_rejected() {
        let m = model();
        for fs in [0.0, -1.0, f64::NAN] {
            let r = Simulator::new(
                &m,
                SimConfig {
                    sample_rate_hz: fs,
                    ..SimConfig::default()
                },
            );
            assert!(matches!(r, Err(VehicleError::SampleRate(_))));
        }
        let r = Simulator::new(
            &m,
            SimConfig {
                substeps: 0,
                ..SimConfig::default()
            },
        );
        assert!(matches!(
            r,
            Err(VehicleError::ZeroCount {
                field: "substeps",
                ..
            })
        ));
    }

    #[test]
    fn at_rest_on_flat_track_stays_at_rest() {
        let m = model();
        let mut sim = Simulator::new(
            &m,
            SimConfig {
                damper_law: DamperLaw::bilinear_thesis(),
                ..SimConfig::default()
            },
        )
        .expect("valid");
        let r = sim.run(&vec![WheelInput::default(); 100]).expect("finite");
        assert!(r.bogies[0].bounce.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn complete_damper_loss_reduces_damping_of_its_bogie_only() {
        // Rough check on the end result: with FL gone, leading-bogie
        // acceleration variance grows near the bogie modes; the trailing
        // bogie (not faulty) is unaffected before the fault reaches it.
        let m = model();
        let u = inputs(4000);
        let run = |faults: FaultSchedule| {
            Simulator::new(
                &m,
                SimConfig {
                    faults,
                    ..SimConfig::default()
                },
            )
            .and_then(|mut s| s.run(&u))
            .expect("valid")
        };
        let healthy = run(FaultSchedule::healthy());
        let faulty = run(FaultSchedule::new(vec![Fault::new(
            DamperId::new(Bogie::Leading, Corner::FrontLeft),
            0.0,
            0.0,
        )])
        .expect("valid"));
        assert_ne!(healthy.bogies[0].pitch, faulty.bogies[0].pitch);
        let rel = |a: &[f64], b: &[f64]| {
            let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
            (d / b.iter().map(|y| y * y).sum::<f64>()).sqrt()
        };
        let lead = rel(&faulty.bogies[0].bounce, &healthy.bogies[0].bounce);
        let trail = rel(&faulty.bogies[1].bounce, &healthy.bogies[1].bounce);
        assert!(lead > 0.1, "leading change {lead}");
        assert!(trail < 0.05 * lead, "trailing change {trail} vs {lead}");
    }
}
