//! The simulator's fast step: the exact discretisation rewritten in the
//! real modal coordinates of the segment's linear part.
//!
//! With `Φ = exp(A h)` and the first-order hold `x₁ = Φ x₀ + G₀ u₀ + G₁ u₁`
//! (track inputs `u`; the damper deviation forces `f` enter the same way
//! through `F₀`, `F₁`), the state is carried as
//!
//! ```text
//! x = T z + G₁ u        (z: real modal coordinates, T: eigenvector basis)
//! ```
//!
//! so that the end-of-step input drops out of the update,
//! `z₁ = Λ z₀ + T⁻¹(Φ G₁ + G₀) u₀ + T⁻¹F₀ f₀ + T⁻¹F₁ f₁`, and `Λ = T⁻¹ Φ T`
//! is block diagonal: a 2 × 2 block per oscillatory mode, a 1 × 1 per real
//! pole. A step is then three multiply-adds per state for the transition
//! (instead of 26), the input columns once (instead of twice), and the
//! outputs from `z` and the input. For nonlinear dampers the
//! predictor-corrector iterates on the eight damper velocities only
//! (`v = L x − u̇`, an 8 × 8 map per correction) and updates the state
//! once at the end.
//!
//! The track pushes on the vehicle through the primary suspensions alone,
//! that is on the bogies' bounce, pitch and roll: of the continuous input
//! matrix `B` only those six velocity rows are not zero, so `B = S R` with
//! `S` picking the rows and `R` (6 × 16) the forces per unit input, and
//! each bogie's three rows read only its own four contacts. The holds are
//! then `G₀ = Γ₀ R`, `G₁ = Γ₁ R` with `Γ₀`, `Γ₁` the hold of `(A, S)`, and
//! the outputs' feedthrough is `D = W S R` (`W` the outputs' weights on
//! the accelerations). A step forms the six generalised forces `g = R u`
//! (8 multiply-adds per row) and carries `T⁻¹(Φ Γ₁ + Γ₀)` over their 6
//! columns instead of 16, and the outputs read `C Γ₁ + W S` over the same 6
//! instead of `C G₁ + D` over 16: about a third fewer multiply-adds in a
//! linear step. The damper velocities and the physical form keep the 16
//! inputs.
//!
//! The basis is built from the eigenvectors of `A` (columns scaled to unit
//! length). When they are not well conditioned (condition number above
//! [`MAX_CONDITION`], near a defective eigenvalue) or `Λ` is not block
//! diagonal to [`MAX_OFF_BLOCK`], the segment keeps the physical form.

use faer::Mat;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use crate::discretise::{nonzero_rows, FirstOrderHold, RowHold};
use crate::geometry::{N_DAMPER, N_DOF, N_INPUT, N_STATE};

/// Padded state length: a multiple of four so the kernels vectorise.
pub(crate) const P: usize = 28;
/// Padded output length (two 512-bit vectors: a length of 12 made the
/// compiler shuffle halves of vectors on every column).
pub(crate) const PO: usize = 16;
/// Outputs computed each step (carbody, leading and trailing bogie bounce,
/// pitch, roll).
pub(crate) const N_OUT: usize = 9;
/// Padded length of the two sensor boxes' outputs alone (rows
/// [`BOGIE_ROW`].. of the outputs, then two zeros): one 512-bit or two
/// 256-bit vectors, half the work of all nine.
pub(crate) const PB: usize = 8;
/// The leading bogie's first row in the outputs (the carbody's three come
/// first).
pub(crate) const BOGIE_ROW: usize = 3;

/// How many rows of the continuous input matrix `[B E]` may be nonzero:
/// the track and the primary dampers push on the bogies' bounce, pitch
/// and roll alone, so they enter through these six generalised forces.
pub(crate) const NG: usize = 6;
/// [`NG`] padded to two 256-bit vectors.
pub(crate) const PG: usize = 8;
/// The generalised forces in two halves of [`HALF`] (the leading bogie's
/// three, then the trailing one's), each formed from the inputs that
/// reach it alone.
const HALF: usize = NG / 2;
/// The track inputs that reach each half of the generalised forces: the
/// displacements and velocities at the leading bogie's four contacts,
/// then at the trailing one's (see `Contact`).
const HALF_INPUTS: [[usize; N_INPUT / 2]; 2] =
    [[0, 1, 2, 3, 8, 9, 10, 11], [4, 5, 6, 7, 12, 13, 14, 15]];
/// The generalised forces of one sample's track input (see [`NG`]).
pub(crate) type Generalised = [f64; PG];

/// Largest 1-norm condition number of the modal basis that is used.
pub(crate) const MAX_CONDITION: f64 = 1e6;
/// Largest off-block entry of `T⁻¹ Φ T`, relative to its largest entry,
/// that is dropped.
pub(crate) const MAX_OFF_BLOCK: f64 = 1e-10;

/// `y += Σ_j cols[j] · x[j]` over fixed-length columns.
#[inline(always)]
pub(crate) fn mul_acc<const R: usize>(cols: &[[f64; R]], x: &[f64], y: &mut [f64; R]) {
    for (c, &xj) in cols.iter().zip(x) {
        for r in 0..R {
            y[r] += c[r] * xj;
        }
    }
}

/// `y += Σ_j cols[j] · x[j]` as two independent running sums over the
/// halves of the columns, added at the end: half the chain of dependent
/// additions, for products on the step's critical path.
#[inline(always)]
pub(crate) fn mul_acc_split<const R: usize>(cols: &[[f64; R]], x: &[f64], y: &mut [f64; R]) {
    let mut ys = [*y];
    mul_acc_split_steps(cols, [x], &mut ys);
    *y = ys[0];
}

/// [`mul_acc_split`] for each of `S` steps `k` (`x[k]`, `y[k]`), their
/// sums formed side by side.
#[inline(always)]
fn mul_acc_split_steps<const R: usize, const S: usize>(
    cols: &[[f64; R]],
    x: [&[f64]; S],
    y: &mut [[f64; R]; S],
) {
    let half = cols.len() / 2;
    let mut second = [[0.0; R]; S];
    mul_acc_steps(&cols[..half], x, y);
    mul_acc_steps(&cols[half..], x.map(|x| &x[half..]), &mut second);
    for (y, second) in y.iter_mut().zip(&second) {
        for r in 0..R {
            y[r] += second[r];
        }
    }
}

/// Whether every entry of fixed-length columns is finite.
pub(crate) fn all_finite<const R: usize>(cols: &[[f64; R]]) -> bool {
    cols.iter().flatten().all(|v| v.is_finite())
}

/// The sensor boxes' rows of output columns, padded to [`PB`].
fn bogie_rows(cols: &[[f64; PO]]) -> Vec<[f64; PB]> {
    cols.iter()
        .map(|c| {
            let mut b = [0.0; PB];
            b[..N_OUT - BOGIE_ROW].copy_from_slice(&c[BOGIE_ROW..N_OUT]);
            b
        })
        .collect()
}

/// Column-major copy of `m`'s columns `range`, rows padded to `R`.
pub(crate) fn columns<const R: usize>(
    m: &DMatrix<f64>,
    range: std::ops::Range<usize>,
) -> Vec<[f64; R]> {
    range
        .map(|j| {
            let mut c = [0.0; R];
            for (i, ci) in c.iter_mut().enumerate().take(m.nrows().min(R)) {
                *ci = m[(i, j)];
            }
            c
        })
        .collect()
}

/// What a segment's fast step is built from: its physical one-sample
/// discretisation and output map.
pub(crate) struct PhysicalStep<'a> {
    /// State matrix `A` (for the eigenvectors).
    pub a: &'a DMatrix<f64>,
    /// Input matrix `[B E]` of the 16 track inputs then the 8 forces
    /// (26 × 24), and the step `h` it is held over.
    pub bw: &'a DMatrix<f64>,
    /// See `bw`.
    pub h_s: f64,
    /// Weight of each coordinate's acceleration in each of the 9 outputs
    /// (9 × 13; see `VehicleModel::output_weights`).
    pub weights: &'a DMatrix<f64>,
    /// `Φ`.
    pub phi: &'a DMatrix<f64>,
    /// `G₀` of the 16 track inputs then the 8 forces (26 × 24).
    pub gamma0: &'a DMatrix<f64>,
    /// `G₁`, same columns.
    pub gamma1: &'a DMatrix<f64>,
    /// The hold of `[B E]`'s nonzero rows these came from, if they did
    /// ([`FirstOrderHold::through_rows`]): the generalised forces' own.
    pub row_hold: Option<&'a RowHold>,
    /// Output map of the state (9 × 26), the track inputs (9 × 16) and the
    /// forces (9 × 8).
    pub c: &'a DMatrix<f64>,
    /// See `c`.
    pub d: &'a DMatrix<f64>,
    /// See `c`.
    pub f: &'a DMatrix<f64>,
    /// Velocity map: extension velocity of each damper is `lx x + lu u`
    /// (8 × 26 and 8 × 16).
    pub lx: &'a DMatrix<f64>,
    /// See `lx`.
    pub lu: &'a DMatrix<f64>,
    /// Kink responses in physical coordinates, `[grid][damper]`.
    pub kink: &'a [[[f64; P]; N_DAMPER]],
}

/// A segment's step in modal coordinates.
#[derive(Debug, Clone)]
pub(crate) struct ModalStep {
    /// Block-diagonal transition: `z₁[i] = diag[i] z[i] + upper[i] z[i+1] +
    /// lower[i] z[i−1]` (zero outside a block; padded at both ends).
    diag: [f64; P],
    upper: [f64; P],
    lower: [f64; P],
    /// With every 2 × 2 block at an even index: each row's coefficient
    /// of its block partner (`upper` on even rows, `lower` on odd).
    partner: Option<[f64; P]>,
    /// The generalised forces of the track input: `g = R u`, with `R`
    /// the rows of `B` that are not zero, in two halves of [`HALF`] rows
    /// (padded to four), each the columns of its [`HALF_INPUTS`].
    generalised: [[[f64; 4]; N_INPUT / 2]; 2],
    /// Input columns of the generalised forces, `T⁻¹(Φ Γ₁ + Γ₀)` with
    /// `Γ₀`, `Γ₁` the hold of `(A, S)` (`S` picks the rows, `B = S R`).
    input: Vec<[f64; P]>,
    /// Force columns `T⁻¹ F₀`, `T⁻¹ F₁`.
    force0: Vec<[f64; P]>,
    force1: Vec<[f64; P]>,
    /// Outputs: `C T` (26 columns), `C Γ₁ + W S` of the generalised forces
    /// ([`NG`]; `W` the output weights, `D = W S R`), force feedthrough (8).
    out_z: Vec<[f64; PO]>,
    out_g: Vec<[f64; PO]>,
    out_f: Vec<[f64; PO]>,
    /// The same columns' sensor-box rows alone (copies, so finite when
    /// those are).
    bogie_z: Vec<[f64; PB]>,
    bogie_g: Vec<[f64; PB]>,
    bogie_f: Vec<[f64; PB]>,
    /// Damper velocities: `L T` (26 columns of 8) and `L G₁ − S` (16).
    vel_z: Vec<[f64; N_DAMPER]>,
    vel_u: Vec<[f64; N_DAMPER]>,
    /// Velocity response to end-of-step forces, `L F₁` (8 columns of 8).
    vel_f1: Vec<[f64; N_DAMPER]>,
    /// Kink tables: `T⁻¹ kink` and `L kink`, `[grid][damper]`.
    kink_z: Vec<[[f64; P]; N_DAMPER]>,
    kink_v: Vec<[[f64; N_DAMPER]; N_DAMPER]>,
    /// Back to physical coordinates: `x = T z + G₁ u`.
    to_x: Vec<[f64; P]>,
    g1: Vec<[f64; P]>,
    /// From physical coordinates: `z = T⁻¹ (x − G₁ u)`.
    to_z: Vec<[f64; P]>,
}

/// The real modal basis of `a`: columns (unit length) and block sizes, or
/// `None` when `a` has no full set of eigenvectors the solver returns.
fn modal_basis(a: &DMatrix<f64>) -> Option<(DMatrix<f64>, Vec<usize>)> {
    let n = a.nrows();
    let m = Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)]);
    let evd = m.eigen().ok()?;
    let (s, u) = (evd.S(), evd.U());
    let mut cols: Vec<Vec<f64>> = Vec::with_capacity(n);
    let mut blocks = Vec::new();
    let ac = a.map(|v| Complex64::new(v, 0.0));
    for k in 0..n {
        let lam: Complex64 = s[k];
        let scale = lam.norm().max(1.0);
        let real = lam.im.abs() <= 1e-9 * scale;
        if !real && lam.im < 0.0 {
            continue;
        }
        // two steps of inverse iteration at the eigenvalue: nearly equal
        // eigenvalues (the carbody's bounce and roll are 3e-4 1/s apart)
        // leave the solver's vectors mixed at 1e-5, which would couple
        // the blocks; each step divides the mixing by |λ − λ'| / |δλ|
        let mut v = DVector::from_fn(n, |i, _| u[(i, k)]);
        let shifted = &ac - DMatrix::from_diagonal_element(n, n, lam * (1.0 + 1e-12));
        let lu = shifted.lu();
        for _ in 0..2 {
            let Some(w) = lu.solve(&v) else { break };
            let norm = w.norm();
            if !(norm.is_finite() && norm > 0.0) {
                break;
            }
            v = w / Complex64::new(norm, 0.0);
        }
        if real {
            // a real eigenvector up to a complex factor: take the larger part
            let (re, im) = (v.map(|c| c.re), v.map(|c| c.im));
            cols.push(
                if re.norm() >= im.norm() { re } else { im }
                    .iter()
                    .copied()
                    .collect(),
            );
            blocks.push(1);
        } else {
            cols.push(v.iter().map(|c| c.re).collect());
            cols.push(v.iter().map(|c| c.im).collect());
            blocks.push(2);
        }
    }
    if cols.len() != n {
        return None;
    }
    let mut t = DMatrix::zeros(n, n);
    for (j, c) in cols.iter().enumerate() {
        let norm = c.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        for (i, v) in c.iter().enumerate() {
            t[(i, j)] = v / norm;
        }
    }
    Some((t, blocks))
}

fn norm_1(m: &DMatrix<f64>) -> f64 {
    m.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

impl ModalStep {
    /// The fast form of `s`, or `None` when its modal basis is not fit for
    /// use (see the module docs).
    pub(crate) fn new(s: &PhysicalStep<'_>) -> Option<Self> {
        let (t, blocks) = modal_basis(s.a)?;
        let t_inv = t.clone().try_inverse()?;
        let condition = norm_1(&t) * norm_1(&t_inv);
        if condition.is_nan() || condition > MAX_CONDITION {
            return None;
        }
        let lambda = &t_inv * s.phi * &t;
        let largest = lambda.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut diag = [0.0; P];
        let mut upper = [0.0; P];
        let mut lower = [0.0; P];
        let mut start = 0;
        let mut in_block = vec![usize::MAX; N_STATE];
        for (b, &size) in blocks.iter().enumerate() {
            in_block[start..start + size].fill(b);
            start += size;
        }
        for i in 0..N_STATE {
            for j in 0..N_STATE {
                let v = lambda[(i, j)];
                if in_block[i] != in_block[j] {
                    if v.abs() > MAX_OFF_BLOCK * largest {
                        return None;
                    }
                } else if i == j {
                    diag[i] = v;
                } else if j == i + 1 {
                    upper[i] = v;
                } else {
                    lower[i] = v;
                }
            }
        }
        let aligned =
            (0..P).all(|i| (upper[i] == 0.0 || i % 2 == 0) && (lower[i] == 0.0 || i % 2 == 1));
        let partner =
            aligned.then(|| std::array::from_fn(|i| if i % 2 == 0 { upper[i] } else { lower[i] }));
        let g1u = s.gamma1.columns(0, N_INPUT).into_owned();
        // the rows the track and the dampers push on, `B = S R`
        let rows = nonzero_rows(s.bw);
        if rows.len() > NG || rows.iter().any(|&i| i < N_DOF) {
            return None;
        }
        let mut pick = DMatrix::zeros(N_STATE, NG);
        let mut r = DMatrix::zeros(NG, N_INPUT);
        let mut feed = DMatrix::zeros(s.weights.nrows(), NG);
        for (k, &i) in rows.iter().enumerate() {
            pick[(i, k)] = 1.0;
            for j in 0..N_INPUT {
                r[(k, j)] = s.bw[(i, j)];
            }
            for o in 0..s.weights.nrows() {
                feed[(o, k)] = s.weights[(o, i - N_DOF)];
            }
        }
        // the outputs' feedthrough must be that of the generalised forces
        let d_scale = s.d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if (&feed * &r - s.d).amax() > 1e-12 * d_scale {
            return None;
        }
        // and each half of them is reached by its bogie's inputs alone
        for (h, inputs) in HALF_INPUTS.iter().enumerate() {
            for k in h * HALF..(h + 1) * HALF {
                if (0..N_INPUT).any(|j| !inputs.contains(&j) && r[(k, j)] != 0.0) {
                    return None;
                }
            }
        }
        // the hold of the same selection, if the physical one went through it
        let own;
        let held = match s.row_hold {
            Some(h) if h.rows == rows => &h.hold,
            _ => {
                own = FirstOrderHold::new(s.a, &pick, s.h_s);
                &own
            }
        };
        let input = &t_inv * (s.phi * &held.gamma1 + &held.gamma0);
        let force0 = &t_inv * s.gamma0.columns(N_INPUT, N_DAMPER);
        let g1f = s.gamma1.columns(N_INPUT, N_DAMPER).into_owned();
        let force1 = &t_inv * &g1f;
        let out_z = s.c * &t;
        let out_g = s.c * &held.gamma1 + feed;
        let vel_z = s.lx * &t;
        let vel_u = s.lx * &g1u + s.lu;
        let vel_f1 = s.lx * &g1f;
        let mut kink_z = Vec::with_capacity(s.kink.len());
        let mut kink_v = Vec::with_capacity(s.kink.len());
        for row in s.kink {
            let x = DMatrix::from_fn(N_STATE, N_DAMPER, |i, j| row[j][i]);
            let mut kz = [[0.0; P]; N_DAMPER];
            let mut kv = [[0.0; N_DAMPER]; N_DAMPER];
            kz.copy_from_slice(&columns(&(&t_inv * &x), 0..N_DAMPER));
            kv.copy_from_slice(&columns(&(s.lx * &x), 0..N_DAMPER));
            kink_z.push(kz);
            kink_v.push(kv);
        }
        let (out_z, out_g, out_f) = (
            columns(&out_z, 0..N_STATE),
            columns(&out_g, 0..NG),
            columns(s.f, 0..N_DAMPER),
        );
        let step = Self {
            diag,
            upper,
            lower,
            partner,
            generalised: [0, 1].map(|h| {
                HALF_INPUTS[h].map(|j| {
                    std::array::from_fn(|i| if i < HALF { r[(h * HALF + i, j)] } else { 0.0 })
                })
            }),
            input: columns(&input, 0..NG),
            force0: columns(&force0, 0..N_DAMPER),
            force1: columns(&force1, 0..N_DAMPER),
            bogie_z: bogie_rows(&out_z),
            bogie_g: bogie_rows(&out_g),
            bogie_f: bogie_rows(&out_f),
            out_z,
            out_g,
            out_f,
            vel_z: columns(&vel_z, 0..N_STATE),
            vel_u: columns(&vel_u, 0..N_INPUT),
            vel_f1: columns(&vel_f1, 0..N_DAMPER),
            kink_z,
            kink_v,
            to_x: columns(&t, 0..N_STATE),
            g1: columns(&g1u, 0..N_INPUT),
            to_z: columns(&t_inv, 0..N_STATE),
        };
        step.is_finite().then_some(step)
    }

    fn is_finite(&self) -> bool {
        all_finite(&[self.diag, self.upper, self.lower])
            && self.generalised.iter().all(|half| all_finite(half))
            && [
                &self.input,
                &self.force0,
                &self.force1,
                &self.to_x,
                &self.g1,
                &self.to_z,
            ]
            .into_iter()
            .all(|cols| all_finite(cols))
            && [&self.out_z, &self.out_g, &self.out_f]
                .into_iter()
                .all(|cols| all_finite(cols))
            && [&self.vel_z, &self.vel_u, &self.vel_f1]
                .into_iter()
                .all(|cols| all_finite(cols))
            && self.kink_z.iter().all(|t| all_finite(t))
            && self.kink_v.iter().all(|t| all_finite(t))
    }

    /// Physical state of modal state `z` with input `u`.
    #[inline(always)]
    pub(crate) fn to_physical(&self, z: &[f64; P], u: &[f64; N_INPUT]) -> [f64; P] {
        let mut x = [0.0; P];
        mul_acc(&self.to_x, &z[..N_STATE], &mut x);
        mul_acc(&self.g1, u, &mut x);
        x
    }

    /// Modal state of physical state `x` with input `u`.
    #[inline(always)]
    pub(crate) fn to_modal(&self, x: &[f64; P], u: &[f64; N_INPUT]) -> [f64; P] {
        let mut d = *x;
        let mut g = [0.0; P];
        mul_acc(&self.g1, u, &mut g);
        for r in 0..P {
            d[r] -= g[r];
        }
        let mut z = [0.0; P];
        mul_acc(&self.to_z, &d[..N_STATE], &mut z);
        z
    }

    /// Damper extension velocities at modal state `z` with input `u`.
    #[inline(always)]
    pub(crate) fn velocities(&self, z: &[f64; P], u: &[f64; N_INPUT]) -> [f64; N_DAMPER] {
        let mut v = [0.0; N_DAMPER];
        mul_acc(&self.vel_u, u, &mut v);
        mul_acc_split(&self.vel_z, &z[..N_STATE], &mut v);
        v
    }

    /// The generalised forces `g = R u` of track input `u` (see [`NG`]),
    /// what [`linear`](Self::linear) and the outputs read of it.
    #[inline(always)]
    pub(crate) fn generalised(&self, u: &[f64; N_INPUT]) -> Generalised {
        // (plain loops: an array's `map` here is not inlined into the
        // kernels' copies)
        let mut halves = [[0.0; 4]; 2];
        for (half, (cols, inputs)) in halves
            .iter_mut()
            .zip(self.generalised.iter().zip(&HALF_INPUTS))
        {
            for (c, &j) in cols.iter().zip(inputs) {
                for r in 0..4 {
                    half[r] += c[r] * u[j];
                }
            }
        }
        let [lo, hi] = halves;
        let mut g = [0.0; PG];
        g[..HALF].copy_from_slice(&lo[..HALF]);
        g[HALF..NG].copy_from_slice(&hi[..HALF]);
        g
    }

    /// Outputs at modal state `z`, generalised forces `g` of the input
    /// there, deviation forces `f` (zero for linear dampers).
    #[inline(always)]
    pub(crate) fn outputs(
        &self,
        z: &[f64; P],
        g: &Generalised,
        f: Option<&[f64; N_DAMPER]>,
    ) -> [f64; PO] {
        let [y] = self.outputs_of([z], [g], f.map(|f| [f]));
        y
    }

    /// [`outputs`](Self::outputs) of `S` steps at once (their states,
    /// generalised forces and deviation forces), the same bits as one by
    /// one.
    #[inline(always)]
    pub(crate) fn outputs_of<const S: usize>(
        &self,
        z: [&[f64; P]; S],
        g: [&Generalised; S],
        f: Option<[&[f64; N_DAMPER]; S]>,
    ) -> [[f64; PO]; S] {
        output_rows([&self.out_g, &self.out_f, &self.out_z], z, g, f)
    }

    /// The sensor boxes' outputs alone ([`BOGIE_ROW`].. of
    /// [`outputs`](Self::outputs), then zeros): each row's sums in the
    /// same order as there, so the same bits.
    #[inline(always)]
    pub(crate) fn bogie_outputs(
        &self,
        z: &[f64; P],
        g: &Generalised,
        f: Option<&[f64; N_DAMPER]>,
    ) -> [f64; PB] {
        let [y] = self.bogie_outputs_of([z], [g], f.map(|f| [f]));
        y
    }

    /// [`bogie_outputs`](Self::bogie_outputs) of `S` steps at once, the
    /// same bits as one by one.
    #[inline(always)]
    pub(crate) fn bogie_outputs_of<const S: usize>(
        &self,
        z: [&[f64; P]; S],
        g: [&Generalised; S],
        f: Option<[&[f64; N_DAMPER]; S]>,
    ) -> [[f64; PB]; S] {
        output_rows([&self.bogie_g, &self.bogie_f, &self.bogie_z], z, g, f)
    }

    /// The linear part of a step: `Λ z₀ + T⁻¹(Φ Γ₁ + Γ₀) g₀`, from the
    /// generalised forces `g₀` of the input at its start.
    #[inline(always)]
    pub(crate) fn linear(&self, z0: &[f64; P], g0: &Generalised) -> [f64; P] {
        // the input's part first: it does not wait for the state
        let mut z = self.input_part(g0);
        self.add_transition(z0, &mut z);
        z
    }

    /// [`linear`](Self::linear) over several steps: `z[k]` is the state
    /// after step `k`, from `z0` with generalised forces `g0`, then
    /// `g[0]`, `g[1]`, … at the steps' starts (`z` as long as `g`). The same bits as
    /// `linear` step by step; the input parts of all the steps, which do
    /// not wait for the state, are formed first, so only the
    /// block-diagonal transition is left on the chain from step to step.
    #[inline(always)]
    pub(crate) fn linear_many(
        &self,
        z0: &[f64; P],
        g0: &Generalised,
        g: &[Generalised],
        z: &mut [[f64; P]],
    ) {
        debug_assert_eq!(g.len(), z.len());
        let starts = std::iter::once(g0).chain(g);
        for (zk, gk) in z.iter_mut().zip(starts) {
            *zk = self.input_part(gk);
        }
        let mut state = *z0;
        for zk in z.iter_mut() {
            // (the chain through a local, which stays in registers)
            let mut next = *zk;
            self.add_transition(&state, &mut next);
            *zk = next;
            state = next;
        }
    }

    /// `T⁻¹(Φ Γ₁ + Γ₀) g₀`, the input's part of a step.
    #[inline(always)]
    fn input_part(&self, g0: &Generalised) -> [f64; P] {
        let mut z = [0.0; P];
        mul_acc(&self.input, &g0[..NG], &mut z);
        z
    }

    /// `z += Λ z₀`.
    #[inline(always)]
    fn add_transition(&self, z0: &[f64; P], z: &mut [f64; P]) {
        match &self.partner {
            Some(partner) => self.add_paired(partner, z0, z),
            None => self.add_shifted(z0, z),
        }
    }

    /// `z += Λ z₀` with every block at an even index: each row's partner
    /// is its neighbour within its pair of lanes, a swap in registers.
    /// The same terms as [`add_shifted`](Self::add_shifted) without the
    /// zero one, so the same values.
    #[inline(always)]
    fn add_paired(&self, partner: &[f64; P], z0: &[f64; P], z: &mut [f64; P]) {
        let mut swapped = [0.0; P];
        for r in (0..P).step_by(2) {
            swapped[r] = z0[r + 1];
            swapped[r + 1] = z0[r];
        }
        for r in 0..P {
            z[r] += self.diag[r] * z0[r] + partner[r] * swapped[r];
        }
    }

    /// `z += Λ z₀` with the neighbours above and below each row.
    #[inline(always)]
    fn add_shifted(&self, z0: &[f64; P], z: &mut [f64; P]) {
        // neighbours with zero padding at both ends
        let mut next = [0.0; P];
        let mut prev = [0.0; P];
        next[..P - 1].copy_from_slice(&z0[1..]);
        prev[1..].copy_from_slice(&z0[..P - 1]);
        for r in 0..P {
            z[r] += self.diag[r] * z0[r] + self.upper[r] * next[r] + self.lower[r] * prev[r];
        }
    }

    /// The transition of `z0` both ways (paired, if the blocks allow it,
    /// and shifted), for the tests.
    #[cfg(test)]
    pub(crate) fn transitions(&self, z0: &[f64; P]) -> Option<([f64; P], [f64; P])> {
        let partner = self.partner.as_ref()?;
        let (mut paired, mut shifted) = ([0.0; P], [0.0; P]);
        self.add_paired(partner, z0, &mut paired);
        self.add_shifted(z0, &mut shifted);
        Some((paired, shifted))
    }

    /// A nonlinear step from `z0` (damper velocities `v0` there, forces
    /// `f0 = -asym |v0|`) with inputs `u0 → u1` (`g0` the generalised
    /// forces of `u0`): the end state and the damper velocities there.
    #[inline(always)]
    pub(crate) fn nonlinear(
        &self,
        z0: &[f64; P],
        v0: &[f64; N_DAMPER],
        g0: &Generalised,
        u1: &[f64; N_INPUT],
        asym: &[f64; N_DAMPER],
        iterations: usize,
    ) -> ([f64; P], [f64; N_DAMPER]) {
        let f0 = deviation(asym, v0);
        let mut base = self.linear(z0, g0);
        mul_acc(&self.force0, &f0, &mut base);
        let vb = self.velocities(&base, u1);
        // predictor: the force held at its start value
        let mut f1 = f0;
        let mut v = vb;
        mul_acc(&self.vel_f1, &f1, &mut v);
        // kinks of the current candidate: (damper, amplitude, grid cell, weight)
        let mut kinks = [(0.0f64, 0usize, 0.0f64); N_DAMPER];
        let mut crossing = [false; N_DAMPER];
        for _ in 0..iterations {
            f1 = deviation(asym, &v);
            let mut next = vb;
            mul_acc(&self.vel_f1, &f1, &mut next);
            // where a damper's velocity changes sign within the step, |v| is
            // V-shaped, not the straight line the hold assumes: add the
            // response to the difference, a triangular pulse with its peak
            // at the zero crossing τ (velocity taken linear over the step)
            for j in 0..N_DAMPER {
                crossing[j] = v0[j] * v[j] < 0.0;
                if crossing[j] {
                    let tau = v0[j] / (v0[j] - v[j]);
                    let chord = v0[j].abs() + (v[j].abs() - v0[j].abs()) * tau;
                    let amp = asym[j] * chord;
                    let pos = tau * (self.kink_v.len() - 1) as f64;
                    let i = (pos as usize).min(self.kink_v.len() - 2);
                    let w = pos - i as f64;
                    kinks[j] = (amp, i, w);
                    let (lo, hi) = (&self.kink_v[i][j], &self.kink_v[i + 1][j]);
                    for r in 0..N_DAMPER {
                        next[r] += amp * (lo[r] + w * (hi[r] - lo[r]));
                    }
                }
            }
            v = next;
        }
        let mut z1 = base;
        mul_acc(&self.force1, &f1, &mut z1);
        for j in 0..N_DAMPER {
            if crossing[j] {
                let (amp, i, w) = kinks[j];
                let (lo, hi) = (&self.kink_z[i][j], &self.kink_z[i + 1][j]);
                for r in 0..P {
                    z1[r] += amp * (lo[r] + w * (hi[r] - lo[r]));
                }
            }
        }
        (z1, v)
    }
}

/// Output rows of `S` steps from their generalised-force, force and
/// state columns (`[g, f, z]`): the input's part first, as it does not wait for the
/// state, then the state's in two running sums over the halves of its
/// columns ([`mul_acc_split`]). Each step's row sums are formed in
/// the same order whatever `S`, so the same bits; with several steps their
/// chains of dependent additions are interleaved, one column load for all.
#[inline(always)]
fn output_rows<const R: usize, const S: usize>(
    [cols_g, cols_f, cols_z]: [&[[f64; R]]; 3],
    z: [&[f64; P]; S],
    g: [&Generalised; S],
    f: Option<[&[f64; N_DAMPER]; S]>,
) -> [[f64; R]; S] {
    let mut y = [[0.0; R]; S];
    mul_acc_steps(cols_g, g.map(|g| &g[..NG]), &mut y);
    if let Some(f) = f {
        mul_acc_steps(cols_f, f.map(|f| &f[..]), &mut y);
    }
    mul_acc_split_steps(cols_z, z.map(|z| &z[..N_STATE]), &mut y);
    y
}

/// `y[k] += Σ_j cols[j] · x[k][j]` for each of `S` steps `k`, column by
/// column ([`mul_acc`]'s order for each step).
#[inline(always)]
fn mul_acc_steps<const R: usize, const S: usize>(
    cols: &[[f64; R]],
    x: [&[f64]; S],
    y: &mut [[f64; R]; S],
) {
    // (as long as the columns, so the indexing below needs no checks)
    let x = x.map(|x| &x[..cols.len()]);
    for (j, c) in cols.iter().enumerate() {
        for k in 0..S {
            let xj = x[k][j];
            for r in 0..R {
                y[k][r] += c[r] * xj;
            }
        }
    }
}

/// Corner forces beyond the linear part: `f_j = -asym_j |v_j|`.
#[inline(always)]
pub(crate) fn deviation(asym: &[f64; N_DAMPER], v: &[f64; N_DAMPER]) -> [f64; N_DAMPER] {
    let mut f = [0.0; N_DAMPER];
    for j in 0..N_DAMPER {
        f[j] = -asym[j] * v[j].abs();
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Output, VehicleModel};
    use crate::params::VehicleParams;

    /// What a fast step of the healthy thesis vehicle at 1 kHz is built
    /// from, with its input matrix `[B E]` edited by `edit`; the
    /// dampers' velocity maps and kink tables are left out (a linear
    /// step reads neither).
    struct Physical {
        a: DMatrix<f64>,
        bw: DMatrix<f64>,
        hold: FirstOrderHold,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        f: DMatrix<f64>,
        weights: DMatrix<f64>,
    }

    const H_S: f64 = 1e-3;

    fn physical(edit: impl FnOnce(&mut DMatrix<f64>)) -> Physical {
        let model = VehicleModel::new(VehicleParams::default()).expect("valid");
        let ss = model.state_space(&model.healthy_damping());
        let (c, d, f) = model.output_matrices(&ss, &Output::BODIES);
        let mut bw = ss.input_matrix();
        edit(&mut bw);
        // the reference: the whole augmented exponential
        let hold = FirstOrderHold::dense(&ss.a, &bw, H_S);
        let weights = model.output_weight_rows(&Output::BODIES);
        Physical {
            a: ss.a,
            bw,
            hold,
            c,
            d,
            f,
            weights,
        }
    }

    fn modal(p: &Physical) -> Option<ModalStep> {
        modal_with(p, &p.hold, None)
    }

    /// The modal step of `p` from the physical hold `hold` and, if given,
    /// the hold of `[B E]`'s rows it came from.
    fn modal_with(
        p: &Physical,
        hold: &FirstOrderHold,
        row_hold: Option<&RowHold>,
    ) -> Option<ModalStep> {
        let none = DMatrix::zeros(N_DAMPER, N_STATE);
        let none_u = DMatrix::zeros(N_DAMPER, N_INPUT);
        ModalStep::new(&PhysicalStep {
            a: &p.a,
            bw: &p.bw,
            h_s: H_S,
            weights: &p.weights,
            phi: &hold.phi,
            gamma0: &hold.gamma0,
            gamma1: &hold.gamma1,
            row_hold,
            c: &p.c,
            d: &p.d,
            f: &p.f,
            lx: &none,
            lu: &none_u,
            kink: &[],
        })
    }

    /// Track inputs of the size the tracks give (mm, cm/s), a different
    /// pattern for each `k`.
    fn input(k: usize) -> [f64; N_INPUT] {
        std::array::from_fn(|j| {
            let phase = (k * 17 + j * 5) as f64;
            if j < N_DAMPER {
                2e-3 * phase.sin()
            } else {
                5e-2 * (0.7 * phase).cos()
            }
        })
    }

    /// Every `got[i]` within `tol` of `want`'s largest magnitude of `want[i]`.
    fn assert_close(got: &[f64], want: &[f64], tol: f64, what: &str) {
        assert_eq!(got.len(), want.len());
        let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            assert!(
                (g - w).abs() <= tol * scale,
                "{what} {i}: {g:e} against {w:e}"
            );
        }
    }

    #[test]
    fn a_step_through_the_generalised_forces_is_the_physical_hold() {
        let p = physical(|_| {});
        let step = modal(&p).expect("the thesis vehicle has a modal form");
        let mut x0 = [0.0; P];
        for (i, x) in x0.iter_mut().take(N_STATE).enumerate() {
            *x = 1e-3 * (i as f64 * 0.37).sin();
        }
        for k in 0..20 {
            let (u0, u1) = (input(k), input(k + 1));
            // the physical hold with all 16 inputs at both ends
            let want = &p.hold.phi * DVector::from_row_slice(&x0[..N_STATE])
                + p.hold.gamma0.columns(0, N_INPUT) * DVector::from_row_slice(&u0)
                + p.hold.gamma1.columns(0, N_INPUT) * DVector::from_row_slice(&u1);
            let z0 = step.to_modal(&x0, &u0);
            let z1 = step.linear(&z0, &step.generalised(&u0));
            let got = step.to_physical(&z1, &u1);
            assert_close(
                &got[..N_STATE],
                want.as_slice(),
                1e-12,
                &format!("step {k}, state"),
            );
            // the accelerations there: C x + D u
            let want_y = &p.c * &want + &p.d * DVector::from_row_slice(&u1);
            let g1 = step.generalised(&u1);
            let y = step.outputs(&z1, &g1, None);
            let boxes = step.bogie_outputs(&z1, &g1, None);
            assert_close(
                &y[..N_OUT],
                want_y.as_slice(),
                1e-11,
                &format!("step {k}, output"),
            );
            assert_eq!(boxes[..N_OUT - BOGIE_ROW], y[BOGIE_ROW..N_OUT]);
            x0 = got;
        }
    }

    #[test]
    fn a_step_from_the_hold_of_the_six_rows_is_that_of_the_whole_hold() {
        // as the simulator builds it: the physical hold through `[B E]`'s
        // six rows, whose own hold the modal form takes over
        let p = physical(|_| {});
        let (hold, row_hold) = FirstOrderHold::through_rows(&p.a, &p.bw, H_S);
        let row_hold = row_hold.expect("six rows of 24 columns");
        assert_eq!(row_hold.rows.len(), NG);
        let shared = modal_with(&p, &hold, Some(&row_hold)).expect("modal form");
        let own = modal_with(&p, &hold, None).expect("modal form");
        let dense = modal(&p).expect("modal form");
        let mut z = [0.0; P];
        for (i, x) in z.iter_mut().take(N_STATE).enumerate() {
            *x = 1e-3 * (i as f64 * 0.37).sin();
        }
        for k in 0..20 {
            let g = shared.generalised(&input(k));
            let [a, b, c] = [&shared, &own, &dense].map(|s| s.linear(&z, &g));
            // the shared hold is the one the modal form would make itself
            assert_eq!(a, b, "step {k}");
            assert_close(&a[..N_STATE], &c[..N_STATE], 1e-12, &format!("step {k}"));
            let (ya, yc) = (shared.outputs(&a, &g, None), dense.outputs(&c, &g, None));
            assert_close(
                &ya[..N_OUT],
                &yc[..N_OUT],
                1e-11,
                &format!("step {k}, output"),
            );
            z = a;
        }
    }

    #[test]
    fn an_input_beyond_the_bogies_six_rows_keeps_the_physical_form() {
        // a push on a position state, then on the carbody's velocity
        for row in [0, N_DOF] {
            let p = physical(|bw| bw[(row, 0)] = 1.0);
            assert!(modal(&p).is_none(), "row {row}");
        }
        // the leading bogie's bounce pushed by a trailing bogie's contact
        let row =
            N_DOF + crate::geometry::Dof::BogieBounce(crate::geometry::Bogie::Leading).index();
        let p = physical(|bw| bw[(row, HALF_INPUTS[1][0])] = 1.0);
        assert!(modal(&p).is_none());
        // and unedited it has one
        assert!(modal(&physical(|_| {})).is_some());
    }
}
