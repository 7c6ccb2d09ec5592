//! The linear simulator against scipy.signal.lsim on the same model and
//! input. Fixture made by `benches/lsim_baseline.py` (see its docstring):
//!
//! ```text
//! cargo run --release --example export_model -- --out target/lsim --seconds 0.5
//! python3 benches/lsim_baseline.py target/lsim --fixture tests/fixtures/lsim_linear.csv
//! ```

use railfdi::vehicle::excitation::WhiteVelocityTrack;
use railfdi::vehicle::{SimConfig, Simulator, VehicleModel, VehicleParams};

#[test]
fn linear_simulator_matches_scipy_lsim() {
    let text = include_str!("fixtures/lsim_linear.csv");
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|v| v.trim().parse().expect("fixture holds numbers"))
                .collect()
        })
        .collect();
    assert_eq!(rows.len(), 500);

    let model = VehicleModel::new(VehicleParams::default()).expect("valid");
    let track = WhiteVelocityTrack {
        seed: 7,
        ..WhiteVelocityTrack::default()
    };
    let inputs = track.generate(model.params(), rows.len()).expect("valid");
    let r = Simulator::new(&model, SimConfig::default())
        .and_then(|mut s| s.run(&inputs))
        .expect("valid");
    let [b1, b2] = &r.bogies;
    let ours = [
        &b1.bounce, &b1.pitch, &b1.roll, &b2.bounce, &b2.pitch, &b2.roll,
    ];
    let mut worst = 0.0f64;
    for (ch, series) in ours.iter().enumerate() {
        let peak = rows.iter().fold(0.0_f64, |m, row| m.max(row[ch].abs()));
        let err = rows
            .iter()
            .zip(series.iter())
            .fold(0.0_f64, |m, (row, y)| m.max((row[ch] - y).abs()));
        worst = worst.max(err / peak);
        // measured 1.9e-13 of peak
        assert!(err / peak < 1e-12, "channel {ch}: {:e}", err / peak);
    }
    println!("worst deviation from lsim: {worst:.1e} of peak");
}
