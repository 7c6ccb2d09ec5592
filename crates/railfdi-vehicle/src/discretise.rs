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

impl FirstOrderHold {
    /// Discretises `(a, b)` over a step of `h_s` seconds.
    ///
    /// # Panics
    /// If `a` is not square or `b` has a different number of rows; both are
    /// internal invariants, never user data.
    pub fn new(a: &DMatrix<f64>, b: &DMatrix<f64>, h_s: f64) -> Self {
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
