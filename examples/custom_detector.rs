//! A detector defined outside the library, running beside the built-ins
//! through the same calls: the `Detector` trait, calibration, alarms and
//! signature isolation; then registered as a plug-in, calibrated on a
//! vehicle by the library's `Calibrator`, stored as a calibration file
//! holds it, loaded by its name and monitored.
//!
//! `cargo run --release --example custom_detector`: the custom detector
//! measures the share of each corner's vibration energy that lies in the
//! band of the bogie modes (8-16 Hz, thesis Table 2.2), a normalised
//! indicator: a weaker damper lets its corner resonate more. It takes its
//! frames through the built-ins' input stage (`InputStage`: finite values,
//! a usable speed, the prefilter, the wheelbase lag), so a bad frame is a
//! gap exactly as for them.

use std::process::ExitCode;

use railfdi::detect::{
    plugin, Calibration, Calibrator, CalibratorConfig, DetectError, Detector, DetectorConfig,
    DetectorKind, Frame, InputStage, Monitor, Prefilter, Rule, StoredVehicleCalibration, Timing,
    VehicleCalibration, WindowMonitor,
};
use railfdi::signal::iir::{AnalogSection, Biquad};
use railfdi::signal::sliding::SlidingMoments;
use railfdi::sim::{calibrate_signatures, Scenario, SimulatedSignatures};
use railfdi::track::InputVariant;
use railfdi::vehicle::{Bogie, CheckedParams, Corner, DamperId};

/// Share of each corner's mean-square acceleration in the 8-16 Hz band.
#[derive(Debug, Clone)]
struct ModeBandShare {
    stage: InputStage,
    band: [Biquad; 4],
    band_ms: [SlidingMoments; 4],
    total_ms: [SlidingMoments; 4],
    out: [f64; 4],
    names: Vec<String>,
}

impl ModeBandShare {
    fn new(config: &DetectorConfig) -> Result<Self, DetectError> {
        // the band filter is the detector's own; the stage only checks
        let stage = InputStage::new(DetectorConfig {
            prefilter: Prefilter::None,
            ..*config
        })?;
        let section = AnalogSection::bandpass(8.0, 16.0)?;
        let filter = Biquad::from_analog(&section, config.sample_rate_hz)?;
        let window = SlidingMoments::new(config.window_samples())?;
        Ok(Self {
            stage,
            band: [filter; 4],
            band_ms: std::array::from_fn(|_| window.clone()),
            total_ms: std::array::from_fn(|_| window.clone()),
            out: [0.0; 4],
            names: ["fl", "fr", "rl", "rr"]
                .iter()
                .map(|c| format!("mode_share_{c}"))
                .collect(),
        })
    }
}

impl Detector for ModeBandShare {
    fn name(&self) -> &str {
        "mode_band_share"
    }

    fn indicator_names(&self) -> &[String] {
        &self.names
    }

    fn timing(&self) -> Timing {
        self.stage.timing()
    }

    fn push(&mut self, frame: &Frame) -> Result<Option<&[f64]>, DetectError> {
        let prepared = match self.stage.prepare(frame) {
            Ok(p) => p,
            Err(e) => {
                // the built-ins' policy: a bad frame is a gap
                self.reset();
                return Err(e);
            }
        };
        let corners = self.stage.config().geometry.to_corners(prepared.bpr);
        for (i, c) in corners.into_iter().enumerate() {
            let b = self.band[i].process(c);
            self.band_ms[i].push(b)?;
            self.total_ms[i].push(c)?;
        }
        if !self.total_ms[0].is_full() {
            return Ok(None);
        }
        for i in 0..4 {
            let band = self.band_ms[i].rms().unwrap_or(0.0);
            let total = self.total_ms[i].rms().unwrap_or(0.0);
            self.out[i] = if total > 0.0 {
                (band / total).powi(2)
            } else {
                f64::NAN
            };
        }
        Ok(Some(&self.out))
    }

    fn reset(&mut self) {
        self.stage.reset();
        self.band.iter_mut().for_each(Biquad::reset);
        self.band_ms.iter_mut().for_each(SlidingMoments::reset);
        self.total_ms.iter_mut().for_each(SlidingMoments::reset);
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

type Factory = Box<dyn Fn() -> Result<Box<dyn Detector>, DetectError>>;

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let config = DetectorConfig::default();
    let base = Scenario::thesis(50.0, InputVariant::Thesis)?;
    let [healthy, _] = Scenario {
        duration_s: 600.0,
        seed: 1000,
        ..base.clone()
    }
    .simulate()?;
    let [faulty, _] = Scenario {
        seed: 77,
        ..base.with_fault(Bogie::Leading, Corner::FrontRight, 0.5, 5.0)?
    }
    .simulate()?;
    let detectors: Vec<(&str, Factory)> = vec![
        (
            "mode_band_share (custom)",
            Box::new(move || Ok(Box::new(ModeBandShare::new(&config)?) as Box<dyn Detector>)),
        ),
        (
            "ccf_coefficient",
            Box::new(move || DetectorKind::CcfCoefficient.build_default(config)),
        ),
        (
            "relative_variance",
            Box::new(move || DetectorKind::RelativeVariance.build_default(config)),
        ),
    ];
    println!("FR damper of the leading bogie to 50 % at t = 5 s, 50 m/s, thesis input\n");
    println!("| detector | healthy level | alarm after onset | isolated | remaining |");
    println!("| --- | --- | --- | --- | --- |");
    for (label, make) in &detectors {
        let cal = Calibration::fit(&make()?.run(&healthy), Rule::Immediate, 0.01)?;
        let sig = calibrate_signatures(
            make.as_ref(),
            &Scenario {
                seed: 5000,
                ..base.clone()
            },
            Bogie::Leading,
            &[0.75, 0.5, 0.25, 0.0],
        )?;
        let series = make()?.run(&faulty);
        let alarm = WindowMonitor::new(cal.clone())?
            .scan(&series)?
            .into_iter()
            .find(|a| a.time_s >= 5.0)
            .map_or("none".to_string(), |a| format!("{:.2} s", a.time_s - 5.0));
        let iso = sig
            .isolate_after(&series, 5.0)?
            .ok_or("the run ends within a window of the onset")?
            .isolation;
        let level: Vec<String> = cal
            .baseline
            .mean
            .iter()
            .take(4)
            .map(|m| format!("{m:.3}"))
            .collect();
        println!(
            "| {label} | {} | {alarm} | {} | {:.2} |",
            level.join(" "),
            iso.corner,
            iso.remaining
        );
    }
    as_a_plugin(&base)
}

/// The custom detector as a plug-in: registered by name, calibrated on
/// both bogies of a healthy run, written to TOML, read back (the name
/// finds the registered factory) and monitoring a faulty run.
fn as_a_plugin(base: &Scenario) -> Result<(), Box<dyn std::error::Error>> {
    let kind = plugin::register("mode_band_share", Prefilter::None, |config| {
        Ok(Box::new(ModeBandShare::new(&config)?) as Box<dyn Detector>)
    })?;
    let signatures = SimulatedSignatures::new(CheckedParams::default(), "the thesis vehicle");
    let mut calibrator = Calibrator::new(
        CalibratorConfig {
            detector: kind,
            ..CalibratorConfig::default()
        },
        Some(&signatures),
    )?;
    let healthy = Scenario {
        duration_s: 300.0,
        seed: 1000,
        ..base.clone()
    };
    for (bogie, frames) in Bogie::ALL.into_iter().zip(healthy.simulate()?) {
        calibrator.push(bogie, &frames)?;
    }
    let text = toml::to_string(&calibrator.finish()?.calibration.to_stored())?;
    assert!(text.contains("kind = \"mode_band_share\""));
    let loaded = VehicleCalibration::try_from(toml::from_str::<StoredVehicleCalibration>(&text)?)?;
    let mut monitor = Monitor::new(&loaded)?;
    let faulty = Scenario {
        seed: 77,
        ..base.with_fault(Bogie::Leading, Corner::FrontRight, 0.5, 5.0)?
    };
    let mut events = Vec::new();
    for (bogie, frames) in Bogie::ALL.into_iter().zip(faulty.simulate()?) {
        monitor.push_frames(bogie, 0.0, &frames, &mut events)?;
    }
    let found = monitor.finding();
    println!("\nas a plug-in, calibrated on both bogies, stored and loaded: {found:?}");
    let want = DamperId::new(Bogie::Leading, Corner::FrontRight);
    if found.damper() != Some(want) {
        return Err(format!("the plug-in found {found:?}, not the {want} damper").into());
    }
    Ok(())
}
