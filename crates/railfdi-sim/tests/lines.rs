//! Identification on synthetic lines as surveyed ones are
//! ([`railfdi_track::LineConfig::drawn`]): each rail's spectrum and the
//! cross-level against the stretch's own, and the fault deltas simulated
//! on what was identified against those on the true line.

use std::f64::consts::PI;
use std::sync::Arc;

use railfdi_detect::{Bogie, CalibratorConfig};
use railfdi_signal::welch::{welch, Detrend, WelchConfig};
use railfdi_sim::{
    identify_excitation, IdentifiedExcitation, IdentifyConfig, Scenario, SignatureRuns,
};
use railfdi_track::{InputVariant, LineConfig, Profile};
use railfdi_vehicle::{CheckedParams, SensorNoise};

const SPEED_MPS: f64 = 50.0;

/// The lines of the test: the first of the drawn family.
const LINES: std::ops::Range<u64> = 1..7;

/// A stretch of `line` long enough for `duration_s` at [`SPEED_MPS`].
fn stretch(line: &LineConfig, start_m: f64, duration_s: f64, seed: u64) -> Profile {
    line.stretch(start_m, SPEED_MPS * duration_s + 60.0, seed)
        .expect("a valid line")
}

fn on(profile: &Profile, duration_s: f64, noise: bool) -> Scenario {
    Scenario {
        measured: Some(Arc::new(profile.clone())),
        duration_s,
        noise: noise.then(|| SensorNoise::thesis(7)),
        ..Scenario::thesis(SPEED_MPS, InputVariant::Consistent).expect("valid")
    }
}

/// Welch density of `x` sampled at `dx` m, per cycle/m.
fn distance_psd(x: &[f64], dx: f64) -> railfdi_signal::welch::Psd {
    let cfg = WelchConfig {
        detrend: Detrend::Linear,
        ..WelchConfig::new(1.0 / dx, 1 << 15)
    };
    welch(x, &cfg).expect("valid")
}

/// Mean density of `psd` over `[w / 2^(1/12), w 2^(1/12)]` rad/m, in
/// m²/(rad/m).
fn band_density(psd: &railfdi_signal::welch::Psd, w: f64) -> f64 {
    let (lo, hi) = (w * 2f64.powf(-1.0 / 12.0), w * 2f64.powf(1.0 / 12.0));
    // per cycle/m to per rad/m
    psd.band_mean(lo / (2.0 * PI), hi / (2.0 * PI))
        .expect("bins in the band")
        .0
        / (2.0 * PI)
}

/// The leading bogie's excitation identified from `frames` of the thesis
/// vehicle at 1 kHz.
fn identify(frames: &[railfdi_detect::Frame]) -> IdentifiedExcitation {
    identify_excitation(
        frames,
        1000.0,
        &CheckedParams::default(),
        Bogie::Leading,
        &IdentifyConfig::default(),
    )
    .expect("identifies")
}

/// Worst and rms deviation (dB) of the identified left rail, right rail
/// and cross-level from `truth`'s over the identified bands.
fn rail_errors(id: &IdentifiedExcitation, truth: &Profile) -> [(f64, f64); 3] {
    let (l, r) = (&truth.left.elevation_m, &truth.right.elevation_m);
    let c: Vec<f64> = l.iter().zip(r).map(|(a, b)| a - b).collect();
    let truths = [l, r, &c].map(|x| distance_psd(x, truth.spacing_m));
    let rho = id.coherence;
    let mut dev = [Vec::new(), Vec::new(), Vec::new()];
    for b in &id.bands {
        let w = b.omega_rad_per_m;
        let sm = id.vertical.spectrum.density_distance(w).expect("valid");
        let sc = id.cross_level.spectrum.density_distance(w).expect("valid");
        let joint = rho * (sm * sc).sqrt();
        let identified = [sm + sc / 4.0 + joint, sm + sc / 4.0 - joint, sc];
        for (k, psd) in truths.iter().enumerate() {
            let t = band_density(psd, w);
            dev[k].push(10.0 * (identified[k] / t).log10());
        }
        println!(
            "    {w:.3} rad/m: left {:+.2}, right {:+.2}, cross {:+.2} dB (band ρ {:+.2}{})",
            dev[0].last().copied().unwrap_or(0.0),
            dev[1].last().copied().unwrap_or(0.0),
            dev[2].last().copied().unwrap_or(0.0),
            b.coherence,
            if b.cross_level_observed {
                ""
            } else {
                ", roll's wheelsets cancel"
            }
        );
    }
    dev.map(|d| {
        let worst = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let rms = (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
        (worst, rms)
    })
}

#[test]
fn each_rail_and_the_cross_level_are_identified_within_1_db_on_drawn_lines() {
    let mut worst_rms = 0.0f64;
    for seed in LINES {
        let line = LineConfig::drawn(seed);
        let truth = stretch(&line, 0.0, 300.0, 1);
        let [lead, _] = on(&truth, 300.0, true).simulate().expect("simulates");
        let id = identify(&lead);
        let errors = rail_errors(&id, &truth);
        println!(
            "line {seed}: {:?}\n  {}\n  left {:.2}/{:.2} dB, right {:.2}/{:.2} dB, cross-level {:.2}/{:.2} dB (worst/rms)",
            line.profile.rails,
            id.summary(),
            errors[0].0, errors[0].1, errors[1].0, errors[1].1, errors[2].0, errors[2].1
        );
        for (_, rms) in errors {
            worst_rms = worst_rms.max(rms);
        }
    }
    assert!(worst_rms <= 1.0, "{worst_rms} dB");
}

/// Relative error of the identified fault deltas against the true line's,
/// per damper at 50 %: the move of the indicators that carry the
/// decision (those moving at least half the most-moved one's, in noise
/// units) as one vector, as isolation sees it; and the same between two
/// stretches of the true line (how far the line itself spreads).
fn delta_errors(line: &LineConfig, seed: u64) -> Vec<(f64, f64)> {
    let vehicle = CheckedParams::default();
    let spec = CalibratorConfig::default().spec();
    let make = || spec.build();
    let duration_s = 300.0;
    let calibration = stretch(line, 0.0, 300.0, 1);
    let [lead, _] = on(&calibration, 300.0, false)
        .simulate()
        .expect("simulates");
    let id = identify(&lead);
    let runs = |start_m: f64, stretch_seed: u64| {
        SignatureRuns::simulate(
            &on(
                &stretch(line, start_m, duration_s, stretch_seed),
                duration_s,
                false,
            ),
            Bogie::Leading,
            &[0.5],
        )
        .expect("simulates")
        .signatures(&make)
        .expect("signatures")
    };
    // the true line, twice: two stretches far from the calibration's
    let (truth, again) = (runs(20_000.0, 2), runs(40_000.0, 3));
    let identified = Scenario {
        duration_s,
        ..id.signature_scenario(SPEED_MPS, 1000.0, vehicle.clone().into_inner())
            .expect("valid")
    };
    let mut id_runs =
        SignatureRuns::simulate(&identified, Bogie::Leading, &[0.5]).expect("simulates");
    // as the calibrator's signatures: what the recording's floor holds above
    // the simulation's (here corrugation's response) as white noise
    let sigma = id.sensor_noise(&id_runs.healthy, 1000.0).expect("a floor");
    id_runs.add_sensor_noise(sigma, 5).expect("valid");
    let simulated = id_runs.signatures(&make).expect("signatures");
    (0..4)
        .map(|corner| {
            let delta = |s: &railfdi_detect::Signatures| -> Vec<f64> {
                s.points()[corner][0]
                    .iter()
                    .zip(s.healthy())
                    .zip(s.scale())
                    .map(|((p, h), sc)| (p - h) / sc)
                    .collect()
            };
            let (dt, di, da) = (delta(&truth), delta(&simulated), delta(&again));
            let largest = dt.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let pick: Vec<usize> = (0..dt.len()).filter(|&k| dt[k].abs() >= 0.5 * largest).collect();
            let off = |x: &[f64]| {
                let d = pick.iter().map(|&k| (x[k] - dt[k]).powi(2)).sum::<f64>();
                let n = pick.iter().map(|&k| dt[k] * dt[k]).sum::<f64>();
                (d / n).sqrt()
            };
            let moves: Vec<_> = pick
                .iter()
                .map(|&k| format!("{} {:+.2}/{:+.2}", truth.names()[k], dt[k], di[k]))
                .collect();
            println!(
                "line {seed} corner {corner}: error {:.3} (the line's own {:.3}); true/identified {}",
                off(&di),
                off(&da),
                moves.join(", ")
            );
            (off(&di), off(&da))
        })
        .collect()
}

#[test]
fn fault_deltas_on_the_identified_excitation_are_those_on_the_true_line() {
    let (mut worst, mut worst_jointed) = (0.0f64, 0.0f64);
    for seed in LINES {
        let line = LineConfig::drawn(seed);
        let jointed = line.profile.features.joints.is_some();
        for (error, _) in delta_errors(&line, seed) {
            if jointed {
                worst_jointed = worst_jointed.max(error);
            } else {
                worst = worst.max(error);
            }
        }
    }
    println!("worst {worst:.3}; on jointed lines {worst_jointed:.3}");
    // with the shipped prefilter (the notch and a 40 Hz low-pass): 0.175
    // measured (line 5, rear right), where the true line's own spread from
    // one stretch to another is 0.145 at that damper and up to 0.168 at
    // others: a 300 s run cannot show 15 %, its own spread is as large.
    // Behind the notch alone (`Prefilter::Notch`) the worst is 0.151
    // (line 3, its 17 µm corrugation added to the signatures as white
    // noise read off the floor). The bound sits just above what is
    // measured
    assert!(worst <= 0.18, "{worst}");
    // periodic joints are not identified: the random track simulated on
    // carries their power as broadband irregularity, and a fault moves the
    // indicators by up to a quarter more on it than on the jointed line
    assert!(worst_jointed <= 0.3, "{worst_jointed}");
}
