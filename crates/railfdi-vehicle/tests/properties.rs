//! Properties over randomised parameters and inputs.

use proptest::prelude::*;
use railfdi_vehicle::excitation::WhiteVelocityTrack;
use railfdi_vehicle::{
    Accelerations, DamperLaw, SimConfig, Simulator, VehicleError, VehicleModel, VehicleParams,
    WheelInput,
};

fn scaled(f: [f64; 8], damping: [f64; 8]) -> VehicleParams {
    let d = VehicleParams::default();
    VehicleParams {
        carbody_mass_kg: d.carbody_mass_kg * f[0],
        bogie_mass_kg: d.bogie_mass_kg * f[1],
        bogie_pitch_inertia_kgm2: d.bogie_pitch_inertia_kgm2 * f[2],
        primary_stiffness_n_per_m: d.primary_stiffness_n_per_m * f[3],
        air_spring_stiffness_n_per_m: d.air_spring_stiffness_n_per_m * f[4],
        air_spring_damping_ns_per_m: d.air_spring_damping_ns_per_m * f[5],
        semi_wheelbase_m: d.semi_wheelbase_m * f[6],
        air_spring_mass_kg: d.air_spring_mass_kg * f[7],
        primary_damping_factors: damping,
        ..d
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Any positive masses, stiffnesses and non-negative damping give a
    /// stable vehicle, and the simulator stays finite on it.
    #[test]
    fn perturbed_vehicles_are_stable(
        f in proptest::array::uniform8(0.5f64..2.0),
        damping in proptest::array::uniform8(0.0f64..1.2),
        bilinear in any::<bool>(),
    ) {
        let model = VehicleModel::new(scaled(f, damping)).expect("valid parameters");
        let ss = model.state_space(&model.healthy_damping());
        let modes = model.modes_of(&ss).expect("converges");
        for m in &modes.modes {
            prop_assert!(m.eigenvalue.re < 0.0, "unstable mode {:?}", m);
        }
        for &p in &modes.real_poles {
            prop_assert!(p < 0.0);
        }
        let law = if bilinear { DamperLaw::bilinear_thesis() } else { DamperLaw::Linear };
        let mut sim = Simulator::new(&model, SimConfig { damper_law: law, ..SimConfig::default() })
            .expect("valid config");
        let inputs = WhiteVelocityTrack::default().generate(model.params(), 2000).expect("valid");
        let r = sim.run(&inputs).expect("finite");
        prop_assert!(r.bogies[0].bounce.iter().chain(&r.bogies[1].roll).all(|v| v.is_finite()));
    }

    /// Bad parameter values are errors naming a field, never panics.
    #[test]
    fn bad_parameters_are_errors(
        which in 0usize..6,
        value in prop_oneof![Just(f64::NAN), Just(f64::NEG_INFINITY), -1e9f64..0.0],
    ) {
        let mut p = VehicleParams::default();
        match which {
            0 => p.carbody_mass_kg = value,
            1 => p.bogie_roll_inertia_kgm2 = value,
            2 => p.primary_damping_ns_per_m = value,
            3 => p.air_spring_reservoir_stiffness_n_per_m = value,
            4 => p.semi_gauge_m = value,
            _ => p.primary_damping_factors[3] = value,
        }
        let err = VehicleModel::new(p).expect_err("must be rejected");
        let named = matches!(
            err,
            VehicleError::NotPositive { .. } | VehicleError::Negative { .. }
        );
        prop_assert!(named, "{err}");
    }

    /// The simulator is linear in the input for linear dampers and
    /// positively homogeneous for bilinear ones: scaling the track by k > 0
    /// scales every acceleration by k, to rounding on the scale of the
    /// channel (a sample near a zero crossing has only that: at k = 6.43,
    /// seed 155, one pitch sample of 6e-6 rad/s² is off by 2e-14, 3e-9 of
    /// itself and 3e-15 of the channel's peak).
    #[test]
    fn response_is_homogeneous(k in 0.1f64..10.0, seed in 0u64..1000) {
        let model = VehicleModel::new(VehicleParams::default()).expect("valid");
        let track = WhiteVelocityTrack { seed, ..WhiteVelocityTrack::default() };
        let inputs = track.generate(model.params(), 300).expect("valid");
        let scaled: Vec<WheelInput> = inputs
            .iter()
            .map(|w| WheelInput {
                displacement_m: w.displacement_m.map(|v| k * v),
                velocity_mps: w.velocity_mps.map(|v| k * v),
            })
            .collect();
        let mut sim = Simulator::new(
            &model,
            SimConfig { damper_law: DamperLaw::bilinear_thesis(), ..SimConfig::default() },
        )
        .expect("valid");
        let mut a = Accelerations::default();
        let mut b = Accelerations::default();
        let mut sim2 = sim.clone();
        let (mut peak, mut worst) = (0.0f64, 0.0f64);
        for (w, ws) in inputs.iter().zip(&scaled) {
            sim.push(w, &mut a).expect("finite");
            sim2.push(ws, &mut b).expect("finite");
            let (x, y) = (a.bogies[0].pitch_radps2, b.bogies[0].pitch_radps2);
            peak = peak.max((k * x).abs());
            worst = worst.max((k * x - y).abs());
        }
        prop_assert!(peak > 0.0);
        prop_assert!(worst <= 1e-12 * peak, "{worst:e} of a peak of {peak:e}");
    }
}
