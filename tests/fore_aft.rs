//! Travel direction breaks the fore-aft symmetry of a healthy bogie's
//! statistics (SPEC §2): the rear wheelset sees the front one's input
//! 2 L_bx / V later, so the bogie's bounce and pitch responses are
//! correlated and the front and rear corner variances differ, though the
//! vehicle itself is symmetric. Reversing the direction of travel swaps
//! them. This is physics, and the detectors' healthy baseline must carry it.
//!
//! Measured here (leading bogie, 50 m/s, identical rails, 118 s of data;
//! `cargo test --release --test fore_aft -- --nocapture` prints them):
//! relative variances FL/FR/RL/RR of 1.125/1.125/0.875/0.875 with the
//! consistent 80 Hz input and 1.043/1.043/0.957/0.957 with the `thesis`
//! input variant (linear dampers; bilinear within 0.003). The CompRail 2008
//! paper reports 1.06/1.06/0.94/0.94 for its input.

use railfdi::vehicle::excitation::{InputVariant, WhiteVelocityTrack};
use railfdi::vehicle::{
    Bogie, Corner, DamperLaw, SimConfig, Simulator, VehicleModel, VehicleParams, WheelInput,
};

const SECONDS: usize = 120;

/// Relative variances of the leading bogie's corners, FL, FR, RL, RR
/// (4 V_c / Σ V; sums to 4).
fn relative_variances(model: &VehicleModel, law: DamperLaw, inputs: &[WheelInput]) -> [f64; 4] {
    let mut sim = Simulator::new(
        model,
        SimConfig {
            damper_law: law,
            ..SimConfig::default()
        },
    )
    .expect("valid");
    let r = sim.run(inputs).expect("finite");
    let p = model.params();
    let skip = 2000; // let the start-up transient die out
    let var = Corner::ALL.map(|c| {
        let a = r.bogie(Bogie::Leading).corner(c, &p.bogie_geometry());
        let a = &a[skip..];
        let mean = a.iter().sum::<f64>() / a.len() as f64;
        a.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / a.len() as f64
    });
    let total: f64 = var.iter().sum();
    var.map(|v| 4.0 * v / total)
}

/// The same track driven the other way: each bogie's rear wheelset now
/// leads, and the trailing bogie is in front.
fn reversed(inputs: &[WheelInput]) -> Vec<WheelInput> {
    // Mirror in x: contact order lead FL FR RL RR, trail FL FR RL RR; the
    // leading bogie's front wheels now see what the trailing bogie's rear
    // wheels saw, and so on, so each bogie's rear wheelset leads.
    const MAP: [usize; 8] = [6, 7, 4, 5, 2, 3, 0, 1];
    inputs
        .iter()
        .map(|w| {
            let mut r = WheelInput::default();
            for (to, &from) in MAP.iter().enumerate() {
                r.displacement_m[to] = w.displacement_m[from];
                r.velocity_mps[to] = w.velocity_mps[from];
            }
            r
        })
        .collect()
}

#[test]
fn healthy_front_and_rear_corners_differ_and_swap_with_direction() {
    let model = VehicleModel::new(VehicleParams::default()).expect("valid");
    for variant in [InputVariant::Consistent, InputVariant::Thesis] {
        for law in [DamperLaw::Linear, DamperLaw::bilinear_thesis()] {
            let track = WhiteVelocityTrack {
                variant,
                right_rail_fraction: 0.0,
                seed: 5,
                ..WhiteVelocityTrack::default()
            };
            let inputs = track
                .generate(model.params(), SECONDS * 1000)
                .expect("valid");
            let forward = relative_variances(&model, law, &inputs);
            let back = relative_variances(&model, law, &reversed(&inputs));
            println!("{variant:?} {law:?}: forward {forward:.3?} reversed {back:.3?}");
            let sum: f64 = forward.iter().sum();
            assert!((sum - 4.0).abs() < 1e-12);
            // left and right alike (identical rails)
            assert!((forward[0] - forward[1]).abs() < 1e-6);
            assert!((forward[2] - forward[3]).abs() < 1e-6);
            // front and rear differ by more than sampling noise
            let gap = forward[0] - forward[2];
            assert!(gap.abs() > 0.03, "front-rear gap {gap}");
            // reversing travel swaps front and rear
            assert!((back[0] - forward[2]).abs() < 0.25 * gap.abs());
            assert!((back[2] - forward[0]).abs() < 0.25 * gap.abs());
        }
    }
}
