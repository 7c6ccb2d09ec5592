//! Exact discretisation of a linear model under a first-order hold.
//!
//! For `ẋ = A x + B w` with `w` varying linearly over a step of length `h`,
//! `x(h) = Φ x(0) + Γ₀ w(0) + Γ₁ w(h)` exactly. The three matrices are read
//! off the exponential of the augmented matrix
//!
//! ```text
//!     ⎡ A h  B h  0 ⎤
//! exp ⎢  0    0   I ⎥ = ⎡ Φ  Γa  Γb ⎤      Γ₀ = Γa − Γb,  Γ₁ = Γb
//!     ⎣  0    0   0 ⎦   ⎣ …         ⎦
//! ```
//!
//! which is stable however stiff `A` is (the air-spring mid-point masses put
//! a pole near −6000 1/s, which explicit RK4 at 1 ms cannot take).

use nalgebra::DMatrix;

/// `x(h) = phi x(0) + gamma0 w(0) + gamma1 w(h)` for linearly varying `w`.
#[derive(Debug, Clone)]
pub struct FirstOrderHold {
    /// State transition `Φ = exp(A h)`.
    pub phi: DMatrix<f64>,
    /// Weight of the input at the start of the step.
    pub gamma0: DMatrix<f64>,
    /// Weight of the input at the end of the step.
    pub gamma1: DMatrix<f64>,
}

/// The hold of the selection of an input matrix's nonzero rows, which
/// [`FirstOrderHold::through_rows`] forms a hold from.
#[derive(Debug, Clone)]
pub struct RowHold {
    /// The nonzero rows, ascending.
    pub rows: Vec<usize>,
    /// The hold of their selection `P` (`n × k`).
    pub hold: FirstOrderHold,
}

impl FirstOrderHold {
    /// Discretises `(a, b)` over a step of `h_s` seconds.
    ///
    /// Where `b` has fewer nonzero rows than columns (the vehicle's track
    /// inputs and damper forces push on six of its 26 states), `b = P M`
    /// with `P` the selection of those rows, and the hold is that of `(a,
    /// P)` times `M` ([`FirstOrderHold::through_rows`]): the integrals are
    /// linear in the input matrix, so this is exact, and the exponential
    /// is of `n + 2 k` rows instead of `n + 2 m`. Otherwise it is
    /// [`FirstOrderHold::dense`].
    ///
    /// ```
    /// use nalgebra::DMatrix;
    /// use railfdi_vehicle::discretise::FirstOrderHold;
    /// // two states, three inputs that all push on the second
    /// let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -400.0, -8.0]);
    /// let b = DMatrix::from_row_slice(2, 3, &[0.0, 0.0, 0.0, 1.0, -2.0, 0.5]);
    /// let (through, dense) = (FirstOrderHold::new(&a, &b, 1e-3), FirstOrderHold::dense(&a, &b, 1e-3));
    /// assert!((&through.gamma1 - &dense.gamma1).amax() < 1e-15 * dense.gamma1.amax());
    /// ```
    ///
    /// # Panics
    /// If `a` is not square or `b` has a different number of rows; both are
    /// internal invariants, never user data.
    pub fn new(a: &DMatrix<f64>, b: &DMatrix<f64>, h_s: f64) -> Self {
        Self::through_rows(a, b, h_s).0
    }

    /// [`FirstOrderHold::new`], and where it went through `b`'s nonzero
    /// rows, those rows (ascending) with the hold of their selection
    /// `P` (`n × k`, ones at `(rows[i], i)`): `b`'s weights are that
    /// hold's times `M`, the rows of `b`, and a caller that reads the
    /// input through those `k` rows can take the hold as it is.
    ///
    /// # Panics
    /// As [`FirstOrderHold::new`].
    pub fn through_rows(a: &DMatrix<f64>, b: &DMatrix<f64>, h_s: f64) -> (Self, Option<RowHold>) {
        let n = a.nrows();
        assert_eq!(b.nrows(), n, "B must have as many rows as A");
        let rows = nonzero_rows(b);
        if rows.is_empty() || rows.len() >= b.ncols() {
            return (Self::dense(a, b, h_s), None);
        }
        let pick = DMatrix::from_fn(n, rows.len(), |i, k| if rows[k] == i { 1.0 } else { 0.0 });
        let held = Self::dense(a, &pick, h_s);
        let m = b.select_rows(&rows);
        let hold = Self {
            phi: held.phi.clone(),
            gamma0: &held.gamma0 * &m,
            gamma1: &held.gamma1 * &m,
        };
        (hold, Some(RowHold { rows, hold: held }))
    }

    /// Discretises `(a, b)` from the exponential of the whole augmented
    /// matrix (`n + 2 m` rows), whatever `b`'s structure: the reference
    /// [`FirstOrderHold::new`] is checked against.
    ///
    /// # Panics
    /// As [`FirstOrderHold::new`].
    pub fn dense(a: &DMatrix<f64>, b: &DMatrix<f64>, h_s: f64) -> Self {
        let n = a.nrows();
        let m = b.ncols();
        assert_eq!(a.ncols(), n, "A must be square");
        assert_eq!(b.nrows(), n, "B must have as many rows as A");
        let size = n + 2 * m;
        let mut aug = DMatrix::<f64>::zeros(size, size);
        aug.view_mut((0, 0), (n, n)).copy_from(&(a * h_s));
        aug.view_mut((0, n), (n, m)).copy_from(&(b * h_s));
        for i in 0..m {
            aug[(n + i, n + m + i)] = 1.0;
        }
        let e = aug.exp();
        let phi = e.view((0, 0), (n, n)).into_owned();
        let ga = e.view((0, n), (n, m)).into_owned();
        let gb = e.view((0, n + m), (n, m)).into_owned();
        Self {
            phi,
            gamma0: ga - &gb,
            gamma1: gb,
        }
    }
}

/// The rows of `b` with an entry that is not zero, ascending.
pub(crate) fn nonzero_rows(b: &DMatrix<f64>) -> Vec<usize> {
    (0..b.nrows())
        .filter(|&i| b.row(i).iter().any(|v| *v != 0.0))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_ramp_response_is_exact() {
        // ẋ = -a x + w, w ramps from w0 to w1 over h: closed form.
        let (a, h, w0, w1, x0) = (3.0_f64, 0.2_f64, 1.0_f64, 2.0_f64, 0.5_f64);
        let d = FirstOrderHold::new(
            &DMatrix::from_element(1, 1, -a),
            &DMatrix::from_element(1, 1, 1.0),
            h,
        );
        let x = d.phi[(0, 0)] * x0 + d.gamma0[(0, 0)] * w0 + d.gamma1[(0, 0)] * w1;
        // w(t) = w0 + s t, s = (w1 - w0)/h; x(t) = x0 e^{-at} + ∫ e^{-a(t-τ)} w(τ) dτ
        let s = (w1 - w0) / h;
        let e = (-a * h).exp();
        let exact = x0 * e + w0 * (1.0 - e) / a + s * (h / a - (1.0 - e) / (a * a));
        assert!((x - exact).abs() < 1e-14, "{x} vs {exact}");
    }

    /// A state matrix and an input matrix with only `rows` nonzero, their
    /// entries of the scale of a vehicle's (k/m up to 1e5 1/s²).
    fn sparse_rows(n: usize, m: usize, rows: &[usize]) -> (DMatrix<f64>, DMatrix<f64>) {
        let mut seed = 12345u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut a = DMatrix::from_fn(n, n, |_, _| 200.0 * next());
        for i in 0..n {
            a[(i, i)] -= 3000.0 * (1.0 + i as f64);
        }
        let b = DMatrix::from_fn(
            n,
            m,
            |i, _| {
                if rows.contains(&i) {
                    1e5 * next()
                } else {
                    0.0
                }
            },
        );
        (a, b)
    }

    #[test]
    fn a_hold_through_the_nonzero_rows_is_the_dense_one() {
        let (n, m) = (10, 7);
        let rows = [2, 5, 6];
        let (a, b) = sparse_rows(n, m, &rows);
        for h in [1e-3, 2.5e-4, 7e-5] {
            let (through, row_hold) = FirstOrderHold::through_rows(&a, &b, h);
            let dense = FirstOrderHold::dense(&a, &b, h);
            let row_hold = row_hold.expect("three of ten rows");
            assert_eq!(row_hold.rows, rows);
            assert_eq!(row_hold.hold.gamma1.shape(), (n, rows.len()));
            for (got, want) in [
                (&through.phi, &dense.phi),
                (&through.gamma0, &dense.gamma0),
                (&through.gamma1, &dense.gamma1),
            ] {
                let err = (got - want).amax() / want.amax();
                assert!(err < 1e-13, "h {h}: {err:e}");
            }
        }
    }

    #[test]
    fn an_input_matrix_without_fewer_rows_than_columns_is_held_dense() {
        // as many nonzero rows as columns: nothing to gain
        let (a, b) = sparse_rows(6, 3, &[0, 1, 4]);
        let (through, row_hold) = FirstOrderHold::through_rows(&a, &b, 1e-3);
        assert!(row_hold.is_none());
        assert_eq!(through.gamma0, FirstOrderHold::dense(&a, &b, 1e-3).gamma0);
        // no input at all
        let zero = DMatrix::zeros(6, 2);
        let (through, row_hold) = FirstOrderHold::through_rows(&a, &zero, 1e-3);
        assert!(row_hold.is_none());
        assert_eq!(through.gamma1, DMatrix::zeros(6, 2));
    }

    #[test]
    fn stiff_pole_is_stable() {
        let d = FirstOrderHold::new(
            &DMatrix::from_element(1, 1, -6000.0),
            &DMatrix::from_element(1, 1, 6000.0),
            1e-3,
        );
        assert!(d.phi[(0, 0)].abs() < 1e-2);
        // steady state gain is exactly 1 for constant input
        assert!((d.phi[(0, 0)] + d.gamma0[(0, 0)] + d.gamma1[(0, 0)] - 1.0).abs() < 1e-12);
    }
}
