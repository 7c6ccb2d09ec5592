//! Wheel inputs: geometric delays at constant and varying speed, the
//! `thesis` variant, determinism and bad input.

use railfdi_track::{
    wheelset_offsets_m, FraClass, Generator, InputVariant, ProfileConfig, SpeedPoint, SpeedProfile,
    TrackError, TrackInput, TrackSpectrum, WavelengthBand,
};
use railfdi_vehicle::{Bogie, CheckedParams, Corner, DamperId, VehicleParams, WheelInput};

const FS: f64 = 1000.0;

fn id(bogie: Bogie, corner: Corner) -> usize {
    DamperId::new(bogie, corner).index()
}

/// Catmull-Rom interpolation of a uniformly sampled series at time `t`.
fn interp(x: &[f64], t: f64) -> f64 {
    let u = t * FS;
    let i = u.floor() as usize;
    let s = u - i as f64;
    let p = |k: isize| x[(i as isize + k).clamp(0, x.len() as isize - 1) as usize];
    let (p0, p1, p2, p3) = (p(-1), p(0), p(1), p(2));
    0.5 * (2.0 * p1
        + (-p0 + p2) * s
        + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * s * s
        + (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * s * s * s)
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// For every sample, the following wheel's input against the leading
/// wheel's input at the time it passed the same point: worst error relative
/// to the RMS, for displacement and for velocity divided by speed.
fn delay_errors(
    track: &TrackInput,
    lead: usize,
    follower: usize,
    offset: f64,
    samples: usize,
) -> (f64, f64) {
    let p = CheckedParams::default();
    let run = track.generate(&p, samples).expect("valid");
    let kin = track.speed.kinematics().expect("valid");
    let z_lead: Vec<f64> = run.inputs.iter().map(|w| w.displacement_m[lead]).collect();
    let slope_lead: Vec<f64> = run
        .inputs
        .iter()
        .zip(&run.speed_mps)
        .map(|(w, v)| w.velocity_mps[lead] / v)
        .collect();
    let (mut ez, mut es) = (0.0f64, 0.0f64);
    for (n, w) in run.inputs.iter().enumerate() {
        let t_pass = kin
            .time_at_distance(run.distance_m[n] - offset)
            .expect("reached");
        // skip the start, before the leading wheel had been there
        if run.distance_m[n] < offset + 0.1 || t_pass * FS > (samples - 3) as f64 {
            continue;
        }
        ez = ez.max((w.displacement_m[follower] - interp(&z_lead, t_pass)).abs());
        es = es
            .max((w.velocity_mps[follower] / run.speed_mps[n] - interp(&slope_lead, t_pass)).abs());
    }
    (ez / rms(&z_lead), es / rms(&slope_lead))
}

fn fra4() -> ProfileConfig {
    ProfileConfig {
        band: WavelengthBand {
            shortest_m: 1.0,
            longest_m: 100.0,
        },
        spacing_m: 0.05,
        ..ProfileConfig::new(TrackSpectrum::Fra(FraClass::Class4), Generator::Spectral)
    }
}

#[test]
fn following_wheels_see_the_leading_wheel_track_later_at_constant_speed() {
    let p = VehicleParams::default();
    let off = wheelset_offsets_m(&p);
    // 37 m/s: 2 L_bx / V = 67.57 ms, not a whole number of samples
    let track = TrackInput {
        profile: fra4(),
        speed: SpeedProfile::Constant { speed_mps: 37.0 },
        sample_rate_hz: FS,
        variant: InputVariant::Consistent,
    };
    let rl = id(Bogie::Leading, Corner::RearLeft);
    let tfl = id(Bogie::Trailing, Corner::FrontLeft);
    let trl = id(Bogie::Trailing, Corner::RearLeft);
    for (wheel, offset) in [(rl, off[1]), (tfl, off[2]), (trl, off[3])] {
        let lead = id(Bogie::Leading, Corner::FrontLeft);
        let (ez, es) = delay_errors(&track, lead, wheel, offset, 4000);
        println!("constant 37 m/s, wheel {wheel}: displacement {ez:.2e}, slope {es:.2e} of RMS");
        // Catmull-Rom in time at 37 samples per metre of track
        assert!(ez < 2e-4 && es < 5e-3, "{ez} {es}");
    }
    assert!((off[1] / 37.0 - 2.0 * p.semi_wheelbase_m / 37.0).abs() < 1e-15);
    assert!((p.wheelset_delay_s(37.0) - off[1] / 37.0).abs() < 1e-15);
    assert!((p.bogie_gap_delay_s(37.0) - (off[2] - off[1]) / 37.0).abs() < 1e-15);
}

#[test]
fn following_wheels_see_the_leading_wheel_track_later_under_a_speed_ramp() {
    let p = VehicleParams::default();
    let off = wheelset_offsets_m(&p);
    for speed in [
        SpeedProfile::Ramp {
            initial_mps: 20.0,
            final_mps: 60.0,
            start_s: 0.5,
            duration_s: 3.0,
        },
        // braking
        SpeedProfile::Table(vec![
            SpeedPoint {
                time_s: 0.0,
                speed_mps: 70.0,
            },
            SpeedPoint {
                time_s: 2.0,
                speed_mps: 30.0,
            },
            SpeedPoint {
                time_s: 4.0,
                speed_mps: 25.0,
            },
        ]),
    ] {
        let track = TrackInput {
            profile: fra4(),
            speed,
            sample_rate_hz: FS,
            variant: InputVariant::Consistent,
        };
        let fl = id(Bogie::Leading, Corner::FrontLeft);
        let fr = id(Bogie::Leading, Corner::FrontRight);
        let rr = id(Bogie::Leading, Corner::RearRight);
        let trl = id(Bogie::Trailing, Corner::RearLeft);
        for (lead, wheel, offset) in [(fr, rr, off[1]), (fl, trl, off[3])] {
            let (ez, es) = delay_errors(&track, lead, wheel, offset, 4500);
            println!(
                "{:?}: wheel {wheel}: displacement {ez:.2e}, slope {es:.2e}",
                track.speed
            );
            assert!(ez < 2e-4 && es < 5e-3, "{ez} {es}");
        }
    }
}

#[test]
fn right_wheels_follow_the_right_rail() {
    // with no independent part the two rails are the same track
    let track = TrackInput {
        profile: ProfileConfig {
            rails: railfdi_track::RailPair::IndependentDifference { fraction: 0.0 },
            ..fra4()
        },
        speed: SpeedProfile::Constant { speed_mps: 50.0 },
        sample_rate_hz: FS,
        variant: InputVariant::Consistent,
    };
    let run = track
        .generate(&CheckedParams::default(), 500)
        .expect("valid");
    for w in &run.inputs {
        for b in [Bogie::Leading, Bogie::Trailing] {
            assert_eq!(
                w.displacement_m[id(b, Corner::FrontLeft)],
                w.displacement_m[id(b, Corner::FrontRight)]
            );
            assert_eq!(
                w.velocity_mps[id(b, Corner::RearLeft)],
                w.velocity_mps[id(b, Corner::RearRight)]
            );
        }
    }
    // with 10 % the right rail differs by about 10 % of the left's RMS
    let run = TrackInput {
        profile: fra4(),
        ..track
    }
    .generate(&CheckedParams::default(), 20_000)
    .expect("valid");
    let fl = id(Bogie::Leading, Corner::FrontLeft);
    let fr = id(Bogie::Leading, Corner::FrontRight);
    let d: Vec<f64> = run
        .inputs
        .iter()
        .map(|w| w.displacement_m[fr] - w.displacement_m[fl])
        .collect();
    let l: Vec<f64> = run.inputs.iter().map(|w| w.displacement_m[fl]).collect();
    let ratio = rms(&d) / rms(&l);
    assert!((0.03..0.3).contains(&ratio), "{ratio}");
}

#[test]
fn thesis_variant_delays_are_whole_samples_at_50_mps() {
    // dx = V / fs and wheel spacings of 50 and 380 samples: exact copies
    let track = TrackInput::thesis(50.0, InputVariant::Thesis).expect("valid");
    let run = track
        .generate(&CheckedParams::default(), 2000)
        .expect("valid");
    let fl = id(Bogie::Leading, Corner::FrontLeft);
    let rl = id(Bogie::Leading, Corner::RearLeft);
    let tfl = id(Bogie::Trailing, Corner::FrontLeft);
    for n in 0..1500 {
        let a = &run.inputs[n];
        let (b, c) = (&run.inputs[n + 50], &run.inputs[n + 380]);
        assert!(
            (b.velocity_mps[rl] - a.velocity_mps[fl]).abs()
                < 1e-9 * a.velocity_mps[fl].abs().max(1e-6)
        );
        assert!((c.displacement_m[tfl] - a.displacement_m[fl]).abs() < 1e-12);
    }
    // the dampers' velocity is white: its RMS is sqrt(A_v V π fs)
    let v: Vec<f64> = run.inputs.iter().map(|w| w.velocity_mps[fl]).collect();
    let want =
        (railfdi_track::psd::THESIS_DEFAULT_ROUGHNESS * 50.0 * std::f64::consts::PI * FS).sqrt();
    assert!((rms(&v) / want - 1.0).abs() < 0.05, "{} vs {want}", rms(&v));
    // the consistent input is the low-passed one: about 0.01 m/s RMS
    let run = TrackInput::thesis(50.0, InputVariant::Consistent)
        .expect("valid")
        .generate(&CheckedParams::default(), 20_000)
        .expect("valid");
    let v: Vec<f64> = run.inputs.iter().map(|w| w.velocity_mps[fl]).collect();
    assert!((rms(&v) / 0.01 - 1.0).abs() < 0.05, "{}", rms(&v));
}

fn generate_all(seed: u64) -> Vec<Vec<WheelInput>> {
    let p = CheckedParams::default();
    Generator::ALL
        .iter()
        .map(|g| {
            let spectrum = if *g == Generator::Thesis {
                TrackSpectrum::thesis_default()
            } else {
                TrackSpectrum::Erri(railfdi_track::ErriLevel::High)
            };
            TrackInput {
                profile: ProfileConfig {
                    seed,
                    ..ProfileConfig::new(spectrum, *g)
                },
                speed: SpeedProfile::Ramp {
                    initial_mps: 30.0,
                    final_mps: 45.0,
                    start_s: 0.0,
                    duration_s: 1.0,
                },
                sample_rate_hz: FS,
                variant: InputVariant::Consistent,
            }
            .generate(&p, 3000)
            .expect("valid")
            .inputs
        })
        .collect()
}

#[test]
fn same_seed_same_output_across_runs_and_threads() {
    let here = generate_all(7);
    assert_eq!(here, generate_all(7));
    let others: Vec<_> = (0..4)
        .map(|_| std::thread::spawn(|| generate_all(7)))
        .collect();
    for h in others {
        assert_eq!(h.join().expect("thread ran"), here);
    }
    assert_ne!(generate_all(8), here);
}

#[test]
fn bad_input_is_named() {
    let p = CheckedParams::default();
    let good = TrackInput {
        profile: fra4(),
        speed: SpeedProfile::Constant { speed_mps: 50.0 },
        sample_rate_hz: FS,
        variant: InputVariant::Consistent,
    };
    let err = |t: TrackInput| t.generate(&p, 10).expect_err("rejected");
    assert_eq!(
        err(TrackInput {
            speed: SpeedProfile::Constant { speed_mps: -3.0 },
            ..good.clone()
        }),
        TrackError::NotPositive {
            field: "speed_mps",
            value: -3.0
        }
    );
    let inverted = ProfileConfig {
        band: WavelengthBand {
            shortest_m: 50.0,
            longest_m: 1.0,
        },
        ..fra4()
    };
    assert_eq!(
        err(TrackInput {
            profile: inverted,
            ..good.clone()
        }),
        TrackError::WavelengthBand {
            shortest_m: 50.0,
            longest_m: 1.0
        }
    );
    let nan = ProfileConfig::new(
        TrackSpectrum::Thesis {
            roughness_m2_rad_per_m: f64::NAN,
        },
        Generator::Thesis,
    );
    assert!(matches!(
        err(TrackInput { profile: nan, ..good.clone() }),
        TrackError::NotPositive { field: "roughness_m2_rad_per_m", value } if value.is_nan()
    ));
    assert!(matches!(
        err(TrackInput {
            profile: ProfileConfig {
                spacing_m: 0.5,
                ..fra4()
            },
            ..good.clone()
        }),
        TrackError::Spacing { .. }
    ));
    assert!(matches!(
        err(TrackInput {
            profile: ProfileConfig::new(TrackSpectrum::Fra(FraClass::Class1), Generator::Thesis),
            ..good.clone()
        }),
        TrackError::Unsupported {
            generator: "thesis",
            ..
        }
    ));
    assert_eq!(
        err(TrackInput {
            variant: InputVariant::Thesis,
            ..good.clone()
        }),
        TrackError::VariantNeedsThesisGenerator
    );
    assert!(matches!(
        err(TrackInput {
            sample_rate_hz: 0.0,
            ..good.clone()
        }),
        TrackError::NotPositive {
            field: "sample_rate_hz",
            ..
        }
    ));
    // a bad vehicle cannot reach the track: its parameters do not check
    let bad_vehicle = VehicleParams {
        semi_wheelbase_m: -1.0,
        ..VehicleParams::default()
    };
    assert!(bad_vehicle.check().is_err());
}

/// Every contact's input is the profile's own value at that wheel's
/// position ([`Profile::sample`]), bit for bit: its elevation, and the
/// speed times its slope (consistent) or its white slope (thesis), at
/// constant and varying speed.
#[test]
fn each_contact_reads_the_profile_at_its_wheel_s_position() {
    use railfdi_track::{wheel::contact_layout, wheel_inputs, Kinematics};
    let params = CheckedParams::default();
    let offsets = wheelset_offsets_m(&params);
    let varying = SpeedProfile::Table(vec![
        SpeedPoint {
            time_s: 0.0,
            speed_mps: 20.0,
        },
        SpeedPoint {
            time_s: 1.5,
            speed_mps: 61.3,
        },
    ]);
    let cases = [
        (
            ProfileConfig::new(TrackSpectrum::Fra(FraClass::Class4), Generator::Spectral),
            InputVariant::Consistent,
        ),
        (
            ProfileConfig::thesis(40.0, FS).expect("valid"),
            InputVariant::Consistent,
        ),
        (
            ProfileConfig::thesis(40.0, FS).expect("valid"),
            InputVariant::Thesis,
        ),
    ];
    for (profile, variant) in cases {
        for speed in [SpeedProfile::Constant { speed_mps: 37.0 }, varying.clone()] {
            let samples = 1500;
            let run = TrackInput {
                profile: profile.clone(),
                speed: speed.clone(),
                sample_rate_hz: FS,
                variant,
            }
            .generate(&params, samples)
            .expect("valid");
            let kin: Kinematics = speed.kinematics().expect("valid");
            for (n, w) in run.inputs.iter().enumerate() {
                let (s, v) = kin.at(n as f64 / FS);
                assert_eq!(run.distance_m[n], s);
                assert_eq!(run.speed_mps[n], v);
                for (k, (wheelset, rail)) in contact_layout().into_iter().enumerate() {
                    let x = run
                        .profile
                        .sample(rail, s - offsets[wheelset])
                        .expect("inside");
                    let slope = match variant {
                        InputVariant::Consistent => x.slope,
                        InputVariant::Thesis => x.white_slope.expect("thesis generator"),
                    };
                    assert_eq!(w.displacement_m[k].to_bits(), x.elevation_m.to_bits());
                    assert_eq!(w.velocity_mps[k].to_bits(), (v * slope).to_bits());
                }
            }
            // the same from the profile alone
            let again =
                wheel_inputs(&run.profile, &speed, &params, FS, samples, variant).expect("inside");
            assert_eq!(again, run.inputs);
        }
    }
}

/// A measured profile has no white slope, so the thesis variant on it is
/// refused with its own error, not a panic; no sample at all is no error.
#[test]
fn the_thesis_variant_on_a_measured_profile_is_refused() {
    use railfdi_track::{wheel_inputs, Profile};
    let params = CheckedParams::default();
    let z: Vec<f64> = (0..4000).map(|i| 1e-3 * (0.01 * i as f64).sin()).collect();
    let start_m = -wheelset_offsets_m(&params)[3];
    let profile = Profile::from_measured(start_m, 0.025, z.clone(), z).expect("valid");
    let speed = SpeedProfile::Constant { speed_mps: 30.0 };
    let got = wheel_inputs(&profile, &speed, &params, FS, 100, InputVariant::Thesis);
    assert_eq!(got, Err(TrackError::VariantNeedsThesisGenerator));
    let none = wheel_inputs(&profile, &speed, &params, FS, 0, InputVariant::Thesis);
    assert_eq!(none, Ok(Vec::new()));
    let consistent =
        wheel_inputs(&profile, &speed, &params, FS, 100, InputVariant::Consistent).expect("inside");
    assert_eq!(consistent.len(), 100);
}
