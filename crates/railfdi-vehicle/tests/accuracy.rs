//! The fast simulator against an independent fine-step RK4 reference.

use railfdi_vehicle::excitation::{InputVariant, WhiteVelocityTrack};
use railfdi_vehicle::reference::simulate_rk4;
use railfdi_vehicle::{
    Bogie, Corner, DamperId, DamperLaw, Fault, FaultSchedule, Response, SimConfig, Simulator,
    VehicleModel, VehicleParams,
};

/// Largest error on each bogie channel relative to that channel's peak.
fn bogie_errors(fast: &Response, reference: &Response) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for b in Bogie::ALL {
        let (f, r) = (fast.bogie(b), reference.bogie(b));
        for (name, x, y) in [
            ("bounce", &f.bounce, &r.bounce),
            ("pitch", &f.pitch, &r.pitch),
            ("roll", &f.roll, &r.roll),
        ] {
            assert_eq!(x.len(), y.len());
            let peak = y.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            let err = x
                .iter()
                .zip(y)
                .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
            out.push((format!("{b} {name}"), err / peak));
        }
    }
    out
}

fn case(law: DamperLaw, faults: FaultSchedule, variant: InputVariant) -> Vec<(String, f64)> {
    let model = VehicleModel::new(VehicleParams::default()).expect("valid parameters");
    let track = WhiteVelocityTrack {
        variant,
        seed: 11,
        ..WhiteVelocityTrack::default()
    };
    let inputs = track.generate(model.params(), 600).expect("valid track");
    let mut sim = Simulator::new(
        &model,
        SimConfig {
            damper_law: law,
            faults: faults.clone(),
            ..SimConfig::default()
        },
    )
    .expect("valid config");
    let fast = sim.run(&inputs).expect("finite inputs");
    let reference = simulate_rk4(&model, law, &faults, 1000.0, 100, &inputs).expect("valid");
    bogie_errors(&fast, &reference)
}

fn faults() -> FaultSchedule {
    FaultSchedule::new(vec![
        // off the sample grid: the step is split at the onset
        Fault::new(
            DamperId::new(Bogie::Leading, Corner::FrontLeft),
            0.25,
            0.2503,
        ),
        // on the grid
        Fault::new(DamperId::new(Bogie::Trailing, Corner::RearRight), 0.0, 0.4),
    ])
    .expect("valid faults")
}

#[test]
fn linear_healthy_matches_rk4() {
    for (name, e) in case(
        DamperLaw::Linear,
        FaultSchedule::healthy(),
        InputVariant::Consistent,
    ) {
        assert!(e < 1e-6, "{name}: {e:e}");
    }
}

#[test]
fn linear_with_fault_onsets_matches_rk4() {
    for (name, e) in case(DamperLaw::Linear, faults(), InputVariant::Consistent) {
        assert!(e < 1e-6, "{name}: {e:e}");
    }
}

#[test]
fn bilinear_with_fault_onsets_matches_rk4() {
    for variant in [InputVariant::Consistent, InputVariant::Thesis] {
        for (name, e) in case(DamperLaw::bilinear_thesis(), faults(), variant) {
            println!("{variant:?} {name}: {e:.2e}");
            assert!(e < 1e-3, "{variant:?} {name}: {e:e}");
        }
    }
}
