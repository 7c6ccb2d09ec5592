//! Calibrate on a healthy recording, monitor another: `cargo run --example calibrate_and_monitor`.
use railfdi::detect::{Bogie, Bogie::Trailing, Calibrator, CalibratorConfig, DamperId, Monitor};
use railfdi::sim::{Scenario, SimulatedSignatures};
use railfdi::vehicle::{excitation::InputVariant, CheckedParams, Corner::RearLeft};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut healthy = Scenario::thesis(50.0, InputVariant::Consistent)?; // 20 s at 50 m/s
    (healthy.duration_s, healthy.seed) = (300.0, 2);
    let faulty = Scenario::thesis(50.0, InputVariant::Consistent)?;
    let faulty = faulty.with_fault(Trailing, RearLeft, 0.5, 5.0)?; // 50 % left from 5 s
    let signatures = SimulatedSignatures::new(CheckedParams::default(), "the thesis vehicle");
    let mut calibrator = Calibrator::new(CalibratorConfig::default(), Some(&signatures))?;
    for (bogie, frames) in Bogie::ALL.into_iter().zip(healthy.simulate()?) {
        calibrator.push(bogie, &frames)?;
    }
    let (mut monitor, mut events) = (Monitor::new(&calibrator.finish()?.calibration)?, Vec::new());
    for (bogie, frames) in Bogie::ALL.into_iter().zip(faulty.simulate()?) {
        monitor.push_frames(bogie, 0.0, &frames, &mut events)?;
    }
    let found = monitor.finding();
    let (damper, remaining) = (found.damper(), found.remaining().unwrap_or(1.0));
    assert!(damper == Some(DamperId::new(Trailing, RearLeft)) && (remaining - 0.5).abs() < 0.15);
    Ok(())
}
