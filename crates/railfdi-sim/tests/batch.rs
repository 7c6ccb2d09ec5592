//! Batches of scenarios: each scenario's frames are its own single run's,
//! bit for bit, whatever shares a simulator with it (a scenario given
//! another's simulator would show it); signature runs of
//! several scenarios at once are each scenario's own.

use railfdi_sim::{simulate_batch, Scenario, SignatureRuns, SimError};
use railfdi_track::{InputVariant, SpeedProfile};
use railfdi_vehicle::{Bogie, Corner, DamperLaw, NoiseScale, SensorNoise, VehicleParams};

fn base(speed_mps: f64) -> Scenario {
    Scenario {
        duration_s: 1.5,
        ..Scenario::thesis(speed_mps, InputVariant::Consistent).expect("valid")
    }
}

#[test]
fn each_scenario_of_a_batch_is_its_own_single_run() {
    let faulty = base(50.0)
        .with_fault(Bogie::Trailing, Corner::RearLeft, 0.25, 0.4003)
        .expect("valid");
    let spread = VehicleParams {
        primary_damping_factors: [1.04, 0.97, 1.0, 1.0, 1.02, 1.0, 0.99, 1.0],
        ..VehicleParams::default()
    };
    let mut scenarios = Vec::new();
    // interleaved: six of the fault at several speeds and seeds, two
    // linear healthy ones, a noisy one, a vehicle of its own, one at a
    // varying speed, one shorter
    for (k, v) in [30.0, 40.0, 50.0, 60.0, 70.0, 45.0].into_iter().enumerate() {
        scenarios.push(Scenario {
            speed: SpeedProfile::Constant { speed_mps: v },
            seed: 100 + k as u64,
            ..faulty.clone()
        });
        if k == 1 || k == 4 {
            scenarios.push(Scenario {
                damper_law: DamperLaw::Linear,
                seed: 200 + k as u64,
                ..base(v)
            });
        }
    }
    scenarios.push(Scenario {
        noise: Some(SensorNoise {
            level: 0.05,
            scale: NoiseScale::Peak,
            seed: 0,
        }),
        ..base(55.0)
    });
    scenarios.push(Scenario {
        params: spread,
        ..base(50.0)
    });
    scenarios.push(Scenario {
        speed: SpeedProfile::Ramp {
            initial_mps: 40.0,
            final_mps: 60.0,
            start_s: 0.2,
            duration_s: 1.0,
        },
        ..faulty.clone()
    });
    scenarios.push(Scenario {
        duration_s: 0.7,
        ..faulty.clone()
    });
    let batch = simulate_batch(&scenarios).expect("simulates");
    assert_eq!(batch.len(), scenarios.len());
    for (i, (s, frames)) in scenarios.iter().zip(&batch).enumerate() {
        assert!(
            *frames == s.simulate().expect("simulates"),
            "scenario {i} differs from its single run"
        );
    }
}

#[test]
fn vehicles_over_one_track_are_each_their_own_single_run() {
    // one track (seed 7) under the nominal vehicle, a spread one, a faulty
    // one and a linear one, interleaved with runs that must not share it:
    // another seed, wheelsets elsewhere, another speed, a shorter run
    let track = Scenario {
        seed: 7,
        ..base(50.0)
    };
    let spread = VehicleParams {
        primary_stiffness_factors: [0.96, 1.03, 1.0, 1.05, 1.0, 0.98, 1.0, 1.01],
        primary_damping_factors: [1.04, 0.97, 1.0, 1.0, 1.02, 1.0, 0.99, 1.0],
        ..VehicleParams::default()
    };
    let longer_bogie = VehicleParams {
        semi_wheelbase_m: VehicleParams::default().semi_wheelbase_m + 0.1,
        ..VehicleParams::default()
    };
    let scenarios = [
        track.clone(),
        Scenario {
            seed: 8,
            ..track.clone()
        },
        Scenario {
            params: spread.clone(),
            ..track.clone()
        },
        Scenario {
            params: longer_bogie,
            ..track.clone()
        },
        track
            .with_fault(Bogie::Leading, Corner::FrontRight, 0.5, 0.0)
            .expect("valid"),
        Scenario {
            speed: SpeedProfile::Constant { speed_mps: 60.0 },
            ..track.clone()
        },
        Scenario {
            damper_law: DamperLaw::Linear,
            params: spread,
            ..track.clone()
        },
        Scenario {
            duration_s: 1.0,
            ..track.clone()
        },
        track.clone(),
    ];
    let batch = simulate_batch(&scenarios).expect("simulates");
    for (i, (s, frames)) in scenarios.iter().zip(&batch).enumerate() {
        assert!(
            *frames == s.simulate().expect("simulates"),
            "scenario {i} differs from its single run"
        );
    }
    // the nominal vehicle's run is its own: the others differ from it
    for i in 1..8 {
        assert!(batch[i] != batch[0], "scenario {i} ran the nominal vehicle");
    }
}

#[test]
fn a_scenario_that_cannot_be_simulated_is_named_by_its_index() {
    let scenarios = [
        base(50.0),
        base(60.0),
        Scenario {
            duration_s: -1.0,
            ..base(50.0)
        },
    ];
    let err = simulate_batch(&scenarios).expect_err("a negative duration");
    assert!(
        matches!(&err, SimError::InBatch { index: 2, error } if matches!(**error, SimError::NotPositive { field: "duration_s", .. })),
        "{err:?}"
    );
    assert!(
        err.to_string().starts_with("scenario 2 of the batch: "),
        "{err}"
    );
    assert!(simulate_batch(&[]).expect("nothing").is_empty());
}

#[test]
fn signature_runs_of_several_scenarios_are_each_scenarios_own() {
    let levels = [0.5, 0.0];
    let requests: Vec<(Scenario, Bogie)> = [
        (30.0, Bogie::Leading),
        (50.0, Bogie::Trailing),
        (70.0, Bogie::Leading),
    ]
    .into_iter()
    .map(|(v, b)| {
        (
            Scenario {
                duration_s: 0.5,
                seed: 7,
                ..base(v)
            },
            b,
        )
    })
    .collect();
    let many = SignatureRuns::simulate_many(&requests, &levels).expect("simulates");
    assert_eq!(many.len(), requests.len());
    // each request's runs as documented: the healthy run at seed + 1, then
    // corner by corner and level by level, faults from t = 0
    let frames_of = |s: Scenario, bogie: Bogie| {
        let [lead, trail] = s.simulate().expect("simulates");
        if bogie == Bogie::Leading {
            lead
        } else {
            trail
        }
    };
    for ((scenario, bogie), runs) in requests.iter().zip(&many) {
        assert_eq!(runs.bogie, *bogie);
        assert_eq!(runs.levels, levels);
        let healthy = Scenario {
            seed: scenario.seed + 1,
            ..scenario.clone()
        };
        assert!(runs.healthy == frames_of(healthy, *bogie));
        let mut seed = scenario.seed + 1;
        for (c, corner) in Corner::ALL.into_iter().enumerate() {
            for (k, level) in levels.iter().enumerate() {
                seed += 1;
                let s = Scenario {
                    seed,
                    ..scenario
                        .with_fault(*bogie, corner, *level, 0.0)
                        .expect("valid")
                };
                assert!(
                    runs.faulty[c][k] == frames_of(s, *bogie),
                    "corner {c}, level {k}"
                );
            }
        }
        let alone = SignatureRuns::simulate(scenario, *bogie, &levels).expect("simulates");
        assert!(alone.healthy == runs.healthy && alone.faulty == runs.faulty);
    }
}

#[test]
fn signature_runs_name_the_request_that_fails_and_one_request_its_error() {
    let good = (base(50.0), Bogie::Leading);
    let bad = (
        Scenario {
            sample_rate_hz: f64::NAN,
            ..base(50.0)
        },
        Bogie::Trailing,
    );
    let err = SignatureRuns::simulate_many(&[good.clone(), bad.clone()], &[0.5])
        .expect_err("a NaN sample rate");
    assert!(
        matches!(&err, SimError::InBatch { index: 1, error } if matches!(**error, SimError::NotPositive { field: "sample_rate_hz", .. })),
        "{err:?}"
    );
    let alone = SignatureRuns::simulate(&bad.0, bad.1, &[0.5]).expect_err("a NaN sample rate");
    assert!(
        matches!(
            alone,
            SimError::NotPositive {
                field: "sample_rate_hz",
                ..
            }
        ),
        "{alone:?}"
    );
}

#[test]
fn signatures_of_several_detectors_at_once_are_each_detector_s_own() {
    use railfdi_detect::{DetectorConfig, DetectorKind, Signatures};
    let levels = [0.5];
    let runs = SignatureRuns::simulate(
        &Scenario {
            duration_s: 4.5,
            ..base(50.0)
        },
        Bogie::Leading,
        &levels,
    )
    .expect("simulates");
    let kinds = [
        DetectorKind::CcfCoefficient,
        DetectorKind::Rms,
        DetectorKind::RelativeVariance,
    ];
    let makes: Vec<_> = kinds
        .iter()
        .map(|k| move || k.build_default(DetectorConfig::default()))
        .collect();
    let makes: Vec<&railfdi_sim::MakeDetector<'_>> = makes
        .iter()
        .map(|m| m as &railfdi_sim::MakeDetector<'_>)
        .collect();
    // the reference: noise added to a copy, each detector's whole series
    let sigma = [0.02, 0.01, 0.03];
    let mut noisy = runs.clone();
    noisy.add_sensor_noise(sigma, 99).expect("valid");
    let series_of = |make: &railfdi_sim::MakeDetector<'_>, r: &SignatureRuns| {
        let run = |f: &[railfdi_detect::Frame]| make().expect("builds").run(f);
        let faulty = r
            .faulty
            .each_ref()
            .map(|l| l.iter().map(|f| run(f)).collect());
        Signatures::from_runs(&run(&r.healthy), &faulty, &levels).expect("signatures")
    };
    let together = runs
        .signatures_of(&makes, Some((sigma, 99)))
        .expect("signatures");
    let clean = runs.signatures_of(&makes, None).expect("signatures");
    for (k, make) in makes.iter().enumerate() {
        assert!(
            together[k] == series_of(make, &noisy),
            "{:?} with noise",
            kinds[k]
        );
        assert!(clean[k] == series_of(make, &runs), "{:?} clean", kinds[k]);
        assert!(clean[k] == runs.signatures(make).expect("signatures"));
        assert!(
            clean[k] != together[k],
            "{:?}: the noise was not added",
            kinds[k]
        );
    }
    let err = runs
        .signatures_of(&makes, Some(([0.0, f64::NAN, 0.0], 1)))
        .expect_err("a NaN sigma");
    assert!(
        matches!(
            err,
            SimError::NoiseSigma {
                channel: "pitch",
                ..
            }
        ),
        "{err:?}"
    );
}
