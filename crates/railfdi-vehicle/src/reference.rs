//! A slow, independent reference integrator for checking the simulator.
//!
//! Classic fourth-order Runge-Kutta at a fine fixed step on the healthy
//! linear model, with the whole difference between the actual damper force
//! (nonlinear law, faults switched on at their onset times) and the healthy
//! linear force applied as a corner force evaluated at every stage. The
//! track input is interpolated linearly between samples. It shares the
//! assembled matrices with the fast scheme but none of its discretisation,
//! splitting or predictor-corrector logic.
//!
//! RK4 is only stable here with steps well below 1/6000 s (the air-spring
//! pole); 10 µs is a safe choice. It is meant for short horizons in tests.

use crate::damper::{DamperLaw, FaultSchedule};
use crate::error::VehicleError;
use crate::geometry::{N_DAMPER, N_INPUT, N_STATE};
use crate::model::{Output, VehicleModel};
use crate::simulate::{Accelerations, BodyAcceleration, Response, WheelInput};

/// Simulates `inputs` (sample 0 at `t = 0`) with RK4 using
/// `steps_per_sample` steps per sample period, and returns the same
/// channels as [`crate::Simulator::run`].
pub fn simulate_rk4(
    model: &VehicleModel,
    law: DamperLaw,
    faults: &FaultSchedule,
    sample_rate_hz: f64,
    steps_per_sample: usize,
    inputs: &[WheelInput],
) -> Result<Response, VehicleError> {
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(VehicleError::SampleRate(sample_rate_hz));
    }
    if steps_per_sample == 0 {
        return Err(VehicleError::ZeroCount {
            field: "steps_per_sample",
            value: 0,
        });
    }
    law.validate()?;
    let healthy = model.healthy_damping();
    let ss = model.state_space(&healthy);
    let (c, d, fo) = model.output_matrices(&ss, &Output::BODIES);
    let dense = |m: &nalgebra::DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
            .collect()
    };
    let (a, b, e) = (dense(&ss.a), dense(&ss.b), dense(&ss.e));
    let (c, d, fo) = (dense(&c), dense(&d), dense(&fo));

    let us: Vec<[f64; N_INPUT]> = inputs.iter().map(|w| w.to_array()).collect();

    // Corner force beyond the healthy linear damping at time t.
    let force = |x: &[f64], u: &[f64], t: f64| -> [f64; N_DAMPER] {
        let v = model.damper_velocities(x, u);
        let rem = faults.remaining_at(t);
        let mut f = [0.0; N_DAMPER];
        for j in 0..N_DAMPER {
            f[j] = -(law.force(healthy[j] * rem[j], v[j]) - healthy[j] * v[j]);
        }
        f
    };
    let deriv = |x: &[f64], u: &[f64], t: f64, out: &mut [f64]| {
        let f = force(x, u, t);
        for (i, o) in out.iter_mut().enumerate() {
            *o = affine(&a[i], &b[i], &e[i], x, u, &f);
        }
    };
    let dt = 1.0 / sample_rate_hz;
    let h = dt / steps_per_sample as f64;
    let mut x = vec![0.0; N_STATE];
    let mut r = Response {
        sample_rate_hz,
        ..Response::default()
    };
    let emit = |x: &[f64], u: &[f64], t: f64, r: &mut Response| {
        let f = force(x, u, t);
        let mut y = [0.0; 9];
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = affine(&c[i], &d[i], &fo[i], x, u, &f);
        }
        let body = |k: usize| BodyAcceleration {
            bounce_mps2: y[k],
            pitch_radps2: y[k + 1],
            roll_radps2: y[k + 2],
        };
        let acc = Accelerations {
            carbody: body(0),
            bogies: [body(3), body(6)],
        };
        r.push(&acc);
    };
    let Some(first) = us.first() else {
        return Ok(r);
    };
    emit(&x, first, 0.0, &mut r);
    let (mut k1, mut k2, mut k3, mut k4) = (
        vec![0.0; N_STATE],
        vec![0.0; N_STATE],
        vec![0.0; N_STATE],
        vec![0.0; N_STATE],
    );
    let mut tmp = vec![0.0; N_STATE];
    for n in 1..us.len() {
        let (u0, u1) = (&us[n - 1], &us[n]);
        let lerp = |frac: f64| -> [f64; N_INPUT] {
            let mut u = [0.0; N_INPUT];
            for i in 0..N_INPUT {
                u[i] = u0[i] + frac * (u1[i] - u0[i]);
            }
            u
        };
        for s in 0..steps_per_sample {
            let f0 = s as f64 / steps_per_sample as f64;
            // Faults are piecewise constant: take their state at the middle
            // of each RK4 step, so an onset on the fine grid switches exactly
            // between two steps (and any other onset at the nearest one).
            let t_fault = (n - 1) as f64 * dt + (s as f64 + 0.5) * h;
            let fh = (s as f64 + 0.5) / steps_per_sample as f64;
            let f1 = (s as f64 + 1.0) / steps_per_sample as f64;
            let (ua, um, ub) = (lerp(f0), lerp(fh), lerp(f1));
            deriv(&x, &ua, t_fault, &mut k1);
            for i in 0..N_STATE {
                tmp[i] = x[i] + 0.5 * h * k1[i];
            }
            deriv(&tmp, &um, t_fault, &mut k2);
            for i in 0..N_STATE {
                tmp[i] = x[i] + 0.5 * h * k2[i];
            }
            deriv(&tmp, &um, t_fault, &mut k3);
            for i in 0..N_STATE {
                tmp[i] = x[i] + h * k3[i];
            }
            deriv(&tmp, &ub, t_fault, &mut k4);
            for i in 0..N_STATE {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        emit(&x, u1, n as f64 * dt, &mut r);
    }
    Ok(r)
}

/// `a·x + b·u + e·f` for one row of each matrix.
fn affine(a: &[f64], b: &[f64], e: &[f64], x: &[f64], u: &[f64], f: &[f64]) -> f64 {
    let dot = |p: &[f64], q: &[f64]| p.iter().zip(q).map(|(p, q)| p * q).sum::<f64>();
    dot(a, x) + dot(b, u) + dot(e, f)
}
