//! The vehicle's track response against a time simulation, and the
//! excitation identified from healthy running against the spectrum the
//! track was made from.

use std::sync::Arc;

use railfdi_sim::{identify_excitation, IdentifyConfig, Scenario};
use railfdi_track::{Generator, InputVariant, Profile, ProfileConfig, TrackSpectrum};
use railfdi_vehicle::{Bogie, CheckedParams, DamperLaw, Dof, Output, RailPattern, VehicleModel};

/// Amplitude of a sinusoid of frequency `f` in `x` (least squares).
fn amplitude(x: &[f64], fs: f64, f: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * f / fs;
    let (mut c, mut s) = (0.0, 0.0);
    for (k, v) in x.iter().enumerate() {
        c += v * (w * k as f64).cos();
        s += v * (w * k as f64).sin();
    }
    2.0 * (c * c + s * s).sqrt() / x.len() as f64
}

#[test]
fn track_response_matches_a_simulated_sine_track() {
    let params = CheckedParams::default();
    let model = VehicleModel::from_checked(params.clone());
    let ss = model.state_space(&model.healthy_damping());
    let outputs = [
        Output::Dof(Dof::BogieBounce(Bogie::Leading)),
        Output::Dof(Dof::BogiePitch(Bogie::Leading)),
        Output::Dof(Dof::BogieRoll(Bogie::Leading)),
    ];
    let v = 40.0;
    for (f, pattern) in [
        (3.0, RailPattern::Mean),
        (9.0, RailPattern::Mean),
        (21.0, RailPattern::Mean),
        (9.0, RailPattern::CrossLevel),
    ] {
        // 1 mm sine of wavelength V / f on the rails of the pattern
        let dx = 0.01;
        let n = (2400.0 / dx) as usize;
        let z: Vec<f64> = (0..n)
            .map(|i| 1e-3 * (2.0 * std::f64::consts::PI * f / v * i as f64 * dx).sin())
            .collect();
        let (left, right) = match pattern {
            RailPattern::Mean => (z.clone(), z),
            RailPattern::CrossLevel => (
                z.iter().map(|x| 0.5 * x).collect(),
                z.iter().map(|x| -0.5 * x).collect(),
            ),
        };
        let profile = Profile::from_measured(0.0, dx, left, right).expect("valid");
        let scenario = Scenario {
            damper_law: DamperLaw::Linear,
            measured: Some(Arc::new(profile)),
            duration_s: 20.0,
            ..Scenario::thesis(v, InputVariant::Consistent).expect("valid")
        };
        let [lead, _] = scenario.simulate().expect("simulates");
        let h = model
            .track_response(&ss, &outputs, pattern, v, f)
            .expect("damped");
        // the last 10 s, once the start-up transient has gone
        let tail = &lead[10_000..];
        for (k, hk) in h.iter().enumerate() {
            let x: Vec<f64> = tail.iter().map(|fr| fr.bpr()[k]).collect();
            let measured = amplitude(&x, 1000.0, f);
            let predicted = 1e-3 * hk.norm();
            println!("{f} Hz {pattern:?} channel {k}: simulated {measured:.4e}, predicted {predicted:.4e}");
            if predicted > 1e-3 * h.iter().map(|c| c.norm()).fold(0.0, f64::max) {
                assert!(
                    (measured / predicted - 1.0).abs() < 0.002,
                    "{f} Hz {pattern:?} channel {k}: {measured} vs {predicted}"
                );
            }
        }
    }
}

fn true_db_error(id: &railfdi_sim::IdentifiedExcitation, truth: &TrackSpectrum) -> f64 {
    let (lo, hi) = id.band_rad_per_m;
    (0..=50)
        .map(|k| {
            let w = lo * (hi / lo).powf(k as f64 / 50.0);
            let fit: f64 = id.vertical.spectrum.density_distance(w).expect("valid");
            let t = truth.density_distance(w).expect("valid");
            (10.0 * (fit / t).log10()).abs()
        })
        .fold(0.0, f64::max)
}

/// Worst deviation (dB) of the spectrum identified from 240 s of the
/// leading bogie on each of `spectra` at 30 and 70 m/s, the run's dampers,
/// noise and seed as in `like`.
fn worst_identified_db(spectra: &[&str], like: &Scenario) -> f64 {
    let spectra: Vec<TrackSpectrum> = spectra
        .iter()
        .map(|name| name.parse().expect("catalogue"))
        .collect();
    worst_identified_db_of(&spectra, like)
}

fn worst_identified_db_of(spectra: &[TrackSpectrum], like: &Scenario) -> f64 {
    let mut worst = 0.0f64;
    for truth in spectra {
        let name = truth.to_string();
        for v in [30.0, 70.0] {
            let scenario = Scenario {
                profile: ProfileConfig::new(truth.clone(), Generator::Spectral),
                duration_s: 240.0,
                ..Scenario::thesis(v, InputVariant::Consistent).expect("valid")
            };
            let scenario = Scenario {
                damper_law: like.damper_law,
                noise: like.noise,
                seed: like.seed,
                ..scenario
            };
            let [lead, _] = scenario.simulate().expect("simulates");
            let id = identify_excitation(
                &lead,
                1000.0,
                &CheckedParams::default(),
                Bogie::Leading,
                &IdentifyConfig::default(),
            )
            .expect("identifies");
            let err = true_db_error(&id, truth);
            worst = worst.max(err);
            println!(
                "{name} at {v} m/s: fit {:?}, rms {:.2} dB, {}, cross-level ratio {:.4}, worst {err:.2} dB",
                id.vertical.fit, id.vertical.fit_rms_db, id.vertical.estimator.name(), id.cross_level_ratio
            );
        }
    }
    worst
}

#[test]
fn identified_spectra_lie_within_2_db_of_the_truth() {
    let like = Scenario {
        damper_law: DamperLaw::Linear,
        seed: 3,
        ..Scenario::thesis(50.0, InputVariant::Consistent).expect("valid")
    };
    let worst = worst_identified_db(&railfdi_track::psd::SPECTRUM_NAMES, &like);
    println!("worst deviation over all: {worst:.2} dB");
    // measured 0.19 dB (the estimator's target is 2 dB)
    assert!(worst <= 0.4, "{worst}");
}

#[test]
fn a_fit_at_the_bound_of_its_corner_is_reported_and_used_only_if_it_fits() {
    // the thesis track, A / Ω²: no corner in any band, the fit's at the
    // upper bound, where the shape is that power law; FRA 4 has its corner
    for (name, at_bound) in [("thesis", true), ("fra4", false)] {
        let [lead, _] = Scenario {
            profile: ProfileConfig::new(name.parse().expect("catalogue"), Generator::Spectral),
            duration_s: 240.0,
            ..Scenario::thesis(50.0, InputVariant::Consistent).expect("valid")
        }
        .simulate()
        .expect("simulates");
        let id = identify_excitation(
            &lead,
            1000.0,
            &CheckedParams::default(),
            Bogie::Leading,
            &IdentifyConfig::default(),
        )
        .expect("identifies");
        let summary = id.summary();
        println!("{name}: {summary}");
        assert_eq!(id.vertical.fit_at_bound, at_bound, "{name}");
        assert_eq!(summary.contains("at the bound"), at_bound, "{summary}");
        // within 1 dB rms: the fit is simulated on, bound or not
        assert!(id.vertical.fit_rms_db <= railfdi_sim::MAX_FIT_RMS_DB);
        assert_eq!(id.vertical.estimator, railfdi_sim::Estimator::Fit);
        assert!(id.vertical.band_deviation_db.len() == id.bands.len());
        // the thesis rails: right = left + 10 % of an independent track,
        // a cross-level of the same shape at 0.01 and uncorrelated
        assert!(
            (id.cross_level_ratio / 0.01 - 1.0).abs() < 0.2,
            "{}",
            id.cross_level_ratio
        );
        assert!(id.coherence.abs() < 0.1, "{}", id.coherence);
    }
}

#[test]
fn spectra_outside_the_catalogue_are_identified_within_2_db() {
    let like = Scenario {
        damper_law: DamperLaw::Linear,
        seed: 5,
        ..Scenario::thesis(50.0, InputVariant::Consistent).expect("valid")
    };
    // a smooth track with a low critical wavenumber, and a rough one with an
    // ERRI-like low corner and a high critical wavenumber: constants no
    // catalogue has
    let spectra = [
        TrackSpectrum::Rational {
            roughness_m2_rad_per_m: 1.5e-6,
            low_corner_rad_per_m: 0.0,
            critical_rad_per_m: 0.45,
        },
        TrackSpectrum::Rational {
            roughness_m2_rad_per_m: 8e-6,
            low_corner_rad_per_m: 0.04,
            critical_rad_per_m: 1.5,
        },
    ];
    let worst = worst_identified_db_of(&spectra, &like);
    println!("worst deviation off the catalogue: {worst:.2} dB");
    // measured 0.26 dB (the estimator's target is 2 dB)
    assert!(worst <= 0.5, "{worst}");
}

#[test]
fn bilinear_dampers_and_sensor_noise_move_the_estimate_little() {
    use railfdi_vehicle::{NoiseScale, SensorNoise};
    let like = Scenario {
        damper_law: DamperLaw::bilinear_thesis(),
        noise: Some(SensorNoise {
            level: 0.025,
            scale: NoiseScale::Peak,
            seed: 0,
        }),
        seed: 4,
        ..Scenario::thesis(50.0, InputVariant::Consistent).expect("valid")
    };
    let worst = worst_identified_db(&["thesis", "fra4", "erri-high"], &like);
    println!("worst deviation, bilinear, 2.5 % noise: {worst:.2} dB");
    // measured 0.28 dB
    assert!(worst <= 0.5, "{worst}");
}

#[test]
fn a_varying_speed_is_identified_segment_by_segment() {
    // each 4 s segment at its own speed: a 30 -> 70 m/s ramp over 240 s
    // (0.17 m/s², 1.3 % a segment) sees the true spectrum as well as a
    // steady run does, and over a wider band of wavenumbers
    let params = CheckedParams::default();
    for name in ["thesis", "fra4", "erri-high"] {
        let truth: TrackSpectrum = name.parse().expect("catalogue");
        let [ramp, _] = Scenario {
            profile: ProfileConfig::new(truth.clone(), Generator::Spectral),
            duration_s: 240.0,
            damper_law: DamperLaw::Linear,
            seed: 8,
            speed: railfdi_track::SpeedProfile::Ramp {
                initial_mps: 30.0,
                final_mps: 70.0,
                start_s: 0.0,
                duration_s: 240.0,
            },
            ..Scenario::thesis(50.0, InputVariant::Consistent).expect("valid")
        }
        .simulate()
        .expect("simulates");
        let id = identify_excitation(
            &ramp,
            1000.0,
            &params,
            Bogie::Leading,
            &IdentifyConfig::default(),
        )
        .expect("identifies");
        let err = true_db_error(&id, &truth);
        let (lo, hi) = id.speed_range_mps;
        println!(
            "{name} on a 30-70 m/s ramp: segments at {lo:.1}-{hi:.1} m/s, band {:.2}-{:.2} rad/m, worst {err:.2} dB, cross-level {:.4}",
            id.band_rad_per_m.0, id.band_rad_per_m.1, id.cross_level_ratio
        );
        assert!(lo < 32.0 && hi > 68.0, "{lo} {hi}");
        // a steady 50 m/s run sees 0.25-5.0 rad/m
        assert!(id.band_rad_per_m.0 < 0.19 && id.band_rad_per_m.1 > 8.0);
        // measured 0.08-0.31 dB (steady runs: 0.19 dB)
        assert!(err <= 0.6, "{name}: {err} dB");
        assert!((id.cross_level_ratio - 0.01).abs() < 0.002);
    }
}

#[test]
fn a_short_record_or_one_whose_speed_never_settles_is_refused() {
    let params = CheckedParams::default();
    let base = Scenario::thesis(50.0, InputVariant::Consistent).expect("valid");
    let [short, _] = Scenario {
        duration_s: 10.0,
        ..base.clone()
    }
    .simulate()
    .expect("simulates");
    let cfg = IdentifyConfig::default();
    let e = identify_excitation(&short, 1000.0, &params, Bogie::Leading, &cfg).expect_err("short");
    assert!(e.to_string().contains("need at least 8 segments"), "{e}");
    // a speed that swings by 24 m/s every 4 s: no segment within 10 %
    let table: Vec<railfdi_track::SpeedPoint> = (0..=20)
        .map(|k| railfdi_track::SpeedPoint {
            time_s: 2.0 * k as f64,
            speed_mps: if k % 2 == 0 { 38.0 } else { 62.0 },
        })
        .collect();
    let [swing, _] = Scenario {
        duration_s: 40.0,
        speed: railfdi_track::SpeedProfile::Table(table),
        ..base
    }
    .simulate()
    .expect("simulates");
    let e = identify_excitation(&swing, 1000.0, &params, Bogie::Leading, &cfg).expect_err("swing");
    assert!(
        e.to_string()
            .contains("changes by at most 10 % within them"),
        "{e}"
    );
}

#[test]
fn the_model_s_acceleration_spectra_from_the_identified_track_match_the_recording() {
    // the bins `calibrate --svg` draws: with linear dampers and no noise the
    // model is the one that made the record, so the prediction from the
    // fitted spectrum lies on the measured density in every channel, bin by
    // bin to within the Welch estimate's own scatter
    for name in ["thesis", "fra4"] {
        let truth: TrackSpectrum = name.parse().expect("catalogue");
        let scenario = Scenario {
            profile: ProfileConfig::new(truth.clone(), Generator::Spectral),
            duration_s: 240.0,
            damper_law: DamperLaw::Linear,
            seed: 5,
            ..Scenario::thesis(50.0, InputVariant::Consistent).expect("valid")
        };
        let [lead, _] = scenario.simulate().expect("simulates");
        let id = identify_excitation(
            &lead,
            1000.0,
            &CheckedParams::default(),
            Bogie::Leading,
            &IdentifyConfig::default(),
        )
        .expect("identifies");
        // 2-40 Hz in 0.25 Hz bins
        assert_eq!(id.acceleration.len(), 153, "{name}");
        for (k, channel) in ["bounce", "pitch", "roll"].iter().enumerate() {
            let db: Vec<f64> = id
                .acceleration
                .iter()
                .map(|b| 10.0 * (b.measured[k] / b.predicted[k]).log10())
                .collect();
            let median = {
                let mut s: Vec<f64> = db.iter().map(|d| d.abs()).collect();
                s.sort_by(f64::total_cmp);
                s[s.len() / 2]
            };
            let far: Vec<f64> = id
                .acceleration
                .iter()
                .zip(&db)
                .filter(|(_, d)| d.abs() > 3.0)
                .map(|(b, _)| b.frequency_hz)
                .collect();
            println!("{name} {channel}: median |dev| {median:.2} dB, off by > 3 dB at {far:?} Hz");
            assert!(median < 0.5, "{name} {channel}: {median}");
            // the only bins off are the wheelbase's zeros, where the
            // prediction goes to 0 and the Welch bin leaks from its
            // neighbours: bounce and roll where the wheelsets are in
            // antiphase (odd multiples of V / 2L), pitch in phase (V / L)
            let wheelbase_m = 2.0 * CheckedParams::default().semi_wheelbase_m;
            let step = id.speed_mps / wheelbase_m;
            for f in &far {
                let at = if k == 1 { f / step } else { f / step - 0.5 };
                assert!(
                    (at - at.round()).abs() * step <= 0.3,
                    "{name} {channel}: {f} Hz is no wheelbase zero"
                );
            }
        }
    }
}

/// Frames with white Gaussian noise of `sigma` (bounce, pitch, roll) added.
fn with_noise(
    frames: &[railfdi_detect::Frame],
    sigma: [f64; 3],
    seed: u64,
) -> Vec<railfdi_detect::Frame> {
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    frames
        .iter()
        .map(|f| {
            let mut g = || -> f64 { StandardNormal.sample(&mut rng) };
            railfdi_detect::Frame {
                bounce_mps2: f.bounce_mps2 + sigma[0] * g(),
                pitch_radps2: f.pitch_radps2 + sigma[1] * g(),
                roll_radps2: f.roll_radps2 + sigma[2] * g(),
                ..*f
            }
        })
        .collect()
}

#[test]
fn the_sensor_noise_is_read_off_the_floor_above_the_track_s_response() {
    // FRA class 4 at 20 and 80 m/s (the track's response reaches furthest
    // up at the higher speed), linear and bilinear dampers (whose kinks
    // reach up to the floor band: the simulation must share the law),
    // noise of its own size on each channel
    for (v, law) in [
        (20.0, DamperLaw::Linear),
        (80.0, DamperLaw::Linear),
        (20.0, DamperLaw::bilinear_thesis()),
    ] {
        let scenario = Scenario {
            damper_law: law,
            profile: ProfileConfig::new("fra4".parse().expect("catalogue"), Generator::Spectral),
            duration_s: 120.0,
            seed: 8,
            ..Scenario::thesis(v, InputVariant::Consistent).expect("valid")
        };
        let [clean, _] = scenario.simulate().expect("simulates");
        let params = CheckedParams::default();
        let identify = |frames: &[railfdi_detect::Frame]| {
            identify_excitation(
                frames,
                1000.0,
                &params,
                Bogie::Leading,
                &IdentifyConfig::default(),
            )
            .expect("identifies")
        };
        // what the signatures would be simulated on: the identified track
        let id = identify(&clean);
        let [simulated, _] = Scenario {
            seed: 9,
            damper_law: law,
            ..id.signature_scenario(v, 1000.0, params.clone().into_inner())
                .expect("valid")
        }
        .simulate()
        .expect("simulates");
        let none = id.sensor_noise(&simulated, 1000.0).expect("estimates");
        let truth = [0.05, 0.02, 0.004];
        let noisy = identify(&with_noise(&clean, truth, 1));
        let got = noisy.sensor_noise(&simulated, 1000.0).expect("estimates");
        println!("{v} m/s: none -> {none:?}, {truth:?} -> {got:.4?}");
        for k in 0..3 {
            // bilinear roll: the kinks' own content in the floor band
            // (1.9e-7 per Hz of the 2.2e-7 recorded) is more than half the
            // recording's floor, so the noise is not resolved
            if k == 2 && law != DamperLaw::Linear {
                assert_eq!(got[k], 0.0, "{v} m/s channel {k}: {got:?}");
            } else {
                assert!(
                    (got[k] / truth[k] - 1.0).abs() < 0.03,
                    "{v} m/s channel {k}: {got:?}"
                );
            }
            assert!(none[k] < 0.02 * truth[k], "{v} m/s channel {k}: {none:?}");
        }
    }
}

#[test]
fn signatures_with_the_identified_sensor_noise_read_a_noisy_vehicle_s_severity() {
    use railfdi_detect::{DetectorConfig, DetectorKind, DetectorSpec};
    use railfdi_sim::SignatureRuns;
    use railfdi_vehicle::Corner;
    // behind the notch alone (the thesis's prefilter), where the noise
    // biases clean signatures most: behind the shipped low-pass clean
    // signatures read 0.486 for 0.5, the noise mostly filtered out
    let spec = DetectorSpec {
        kind: DetectorKind::CcfCoefficient,
        config: DetectorConfig {
            prefilter: DetectorKind::CcfCoefficient.thesis_prefilter(),
            ..DetectorConfig::default()
        },
    };
    let make = || spec.build();
    let base = Scenario {
        damper_law: DamperLaw::Linear,
        profile: ProfileConfig::new("fra4".parse().expect("catalogue"), Generator::Spectral),
        duration_s: 65.0,
        seed: 10,
        ..Scenario::thesis(50.0, InputVariant::Consistent).expect("valid")
    };
    // the vehicle's sensors: 2.5 % of each channel's peak on a healthy
    // stretch, a fixed standard deviation from then on
    let [stretch, _] = Scenario {
        duration_s: 120.0,
        seed: 20,
        ..base.clone()
    }
    .simulate()
    .expect("simulates");
    let peak = |k: usize| stretch.iter().fold(0.0f64, |m, f| m.max(f.bpr()[k].abs()));
    let sigma = [0.025 * peak(0), 0.025 * peak(1), 0.025 * peak(2)];
    let healthy = with_noise(&stretch, sigma, 21);
    // signature runs on the nominal vehicle, clean and with the noise the
    // healthy recording shows (on its own track, as a user's calibration)
    let mut runs =
        SignatureRuns::simulate(&base, Bogie::Leading, &[0.75, 0.5, 0.25, 0.0]).expect("simulates");
    let clean = runs.signatures(&make).expect("signatures");
    let id = identify_excitation(
        &healthy,
        1000.0,
        &CheckedParams::default(),
        Bogie::Leading,
        &IdentifyConfig::default(),
    )
    .expect("identifies");
    let estimated = id.sensor_noise(&runs.healthy, 1000.0).expect("estimates");
    runs.add_sensor_noise(estimated, 7).expect("valid sigma");
    let noisy = runs.signatures(&make).expect("signatures");
    let (mut read_clean, mut read_noisy) = (0.0, 0.0);
    for k in 0..3 {
        let [faulty, _] = Scenario {
            seed: 70 + k,
            ..base.clone()
        }
        .with_fault(Bogie::Leading, Corner::FrontLeft, 0.5, 5.0)
        .expect("valid")
        .simulate()
        .expect("simulates");
        let series = make()
            .expect("builds")
            .run(&with_noise(&faulty, sigma, 40 + k));
        for (sig, read) in [(&clean, &mut read_clean), (&noisy, &mut read_noisy)] {
            let iso = sig
                .isolate_after(&series, 5.0)
                .expect("isolates")
                .expect("rows")
                .isolation;
            assert_eq!(iso.corner, Corner::FrontLeft);
            *read += iso.remaining / 3.0;
        }
    }
    println!("sigma {sigma:?}, estimated {estimated:?}; 50 % read as {read_clean:.3} with clean signatures, {read_noisy:.3} with the noise");
    for k in 0..3 {
        assert!(
            (estimated[k] / sigma[k] - 1.0).abs() < 0.05,
            "{estimated:?} against {sigma:?}"
        );
    }
    // measured: 0.423 clean, 0.492 with the estimated noise (seeds 30 and
    // 50 for the faulty runs: 0.418/0.488, 0.425/0.495)
    assert!(read_clean < 0.46, "{read_clean}");
    assert!((read_noisy - 0.5).abs() < 0.03, "{read_noisy}");
}

#[test]
fn sensor_noise_of_a_bad_size_is_refused_by_channel() {
    use railfdi_sim::{SignatureRuns, SimError};
    let scenario = Scenario {
        duration_s: 1.0,
        ..Scenario::thesis(50.0, InputVariant::Consistent).expect("valid")
    };
    let mut runs = SignatureRuns::simulate(&scenario, Bogie::Leading, &[0.5]).expect("simulates");
    let before = runs.healthy.clone();
    for (sigma, channel) in [([-1.0, 0.0, 0.0], "bounce"), ([0.0, 0.0, f64::NAN], "roll")] {
        match runs.add_sensor_noise(sigma, 1) {
            Err(SimError::NoiseSigma { channel: c, .. }) => assert_eq!(c, channel),
            other => panic!("{other:?}"),
        }
    }
    // nothing was added by the refused calls; zero noise adds nothing
    assert_eq!(runs.healthy, before);
    runs.add_sensor_noise([0.0; 3], 1).expect("valid");
    assert_eq!(runs.healthy, before);
    runs.add_sensor_noise([0.1, 0.0, 0.0], 1).expect("valid");
    assert_ne!(runs.healthy, before);
    assert!(runs
        .healthy
        .iter()
        .zip(&before)
        .all(|(a, b)| a.pitch_radps2 == b.pitch_radps2));
}

#[test]
fn noise_is_read_off_a_floor_only_where_it_stands_clear_of_the_simulation_s() {
    use railfdi_sim::{noise_above_floor, FLOOR_RESOLVED};
    // σ² = excess · fs / 2: 2e-6 per Hz at 1 kHz is σ² = 1e-3
    let sigma = noise_above_floor([2.0e-6 + 1e-12, 4e-6, 1e-6], [1e-12, 2.5e-6, 0.0], 1000.0);
    assert!((sigma[0] - 1e-3f64.sqrt()).abs() < 1e-12, "{sigma:?}");
    // under FLOOR_RESOLVED times the simulation's: not resolved
    const { assert!(4e-6 < FLOOR_RESOLVED * 2.5e-6) };
    assert_eq!(sigma[1], 0.0);
    assert!((sigma[2] - 0.5e-3f64.sqrt()).abs() < 1e-12, "{sigma:?}");
}
