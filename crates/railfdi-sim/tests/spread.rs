//! Vehicles spread within their tolerances: the runs a spread map is
//! fitted on, and what the map does for a vehicle whose springs and
//! dampers are not the nominal ones.

use railfdi_detect::{
    DetectorConfig, DetectorKind, DetectorSpec, Signatures, DEFAULT_SPREAD_RIDGE,
};
use railfdi_sim::{Scenario, SignatureRuns, SimError, SpreadRuns};
use railfdi_track::{Generator, InputVariant, ProfileConfig};
use railfdi_vehicle::{Bogie, Corner, DamperLaw, VehicleParams};

const LEVELS: [f64; 4] = [0.75, 0.5, 0.25, 0.0];

fn base(duration_s: f64, seed: u64) -> Scenario {
    Scenario {
        damper_law: DamperLaw::Linear,
        profile: ProfileConfig::new("fra4".parse().expect("catalogue"), Generator::Spectral),
        duration_s,
        seed,
        ..Scenario::thesis(50.0, InputVariant::Consistent).expect("valid")
    }
}

#[test]
fn spread_vehicles_lie_within_the_tolerance_on_the_nominal_s_track() {
    let b = base(4.0, 3);
    let runs = SpreadRuns::simulate(&b, Bogie::Trailing, &[0.5], 0.05, 3, 9).expect("simulates");
    assert_eq!(runs.vehicles.len(), 3);
    assert!(runs
        .vehicles
        .iter()
        .all(|r| r.bogie == Bogie::Trailing && r.levels == [0.5]));
    // the nominal's runs are those of `SignatureRuns::simulate`
    let nominal = SignatureRuns::simulate(&b, Bogie::Trailing, &[0.5]).expect("simulates");
    assert_eq!(runs.nominal.healthy, nominal.healthy);
    assert_eq!(runs.nominal.faulty, nominal.faulty);
    // different vehicles on the same track: close, not alike
    let gap = |a: &SignatureRuns| {
        a.healthy
            .iter()
            .zip(&nominal.healthy)
            .map(|(x, y)| (x.bounce_mps2 - y.bounce_mps2).abs())
            .sum::<f64>()
            / nominal
                .healthy
                .iter()
                .map(|y| y.bounce_mps2.abs())
                .sum::<f64>()
    };
    for v in &runs.vehicles {
        assert!(gap(v) > 1e-4 && gap(v) < 0.2, "{}", gap(v));
    }
    assert_ne!(runs.vehicles[0].healthy, runs.vehicles[1].healthy);
    // the same draw again is the same; no tolerance is the nominal vehicle
    let again = SpreadRuns::simulate(&b, Bogie::Trailing, &[0.5], 0.05, 3, 9).expect("simulates");
    assert_eq!(again.vehicles[2].faulty, runs.vehicles[2].faulty);
    let none = SpreadRuns::simulate(&b, Bogie::Trailing, &[0.5], 0.0, 2, 9).expect("simulates");
    assert_eq!(none.vehicles[1].healthy, nominal.healthy);
    for (tolerance, vehicles) in [(0.5, 2), (-0.01, 2), (f64::NAN, 2), (0.05, 1)] {
        let e = SpreadRuns::simulate(&b, Bogie::Leading, &[0.5], tolerance, vehicles, 1)
            .expect_err("refused");
        assert!(matches!(e, SimError::Spread { .. }), "{e}");
    }
}

/// Rear right faults at 50 % on vehicles spread by ±5 %, read with the
/// nominal signatures, scatter widely (and read too healthy on average);
/// the map fitted on twelve spread vehicles' 20 s runs carries each
/// vehicle's healthy offset (from 60 s of its own running) into its
/// signatures and takes most of the error away.
#[test]
fn a_spread_map_reads_a_spread_vehicle_s_severity() {
    let spec = DetectorSpec::with_default_prefilter(
        DetectorKind::CcfCoefficient,
        DetectorConfig::default(),
    );
    let make = || spec.build();
    let nominal = SignatureRuns::simulate(&base(65.0, 5), Bogie::Leading, &LEVELS)
        .expect("simulates")
        .signatures(&make)
        .expect("signatures");
    let map = SpreadRuns::simulate(&base(20.0, 50), Bogie::Leading, &LEVELS, 0.05, 12, 11)
        .expect("simulates")
        .map(&make, DEFAULT_SPREAD_RIDGE)
        .expect("fits");
    assert_eq!(map.vehicles(), 12);
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut err_nominal, mut err_own) = (0.0, 0.0);
    let tests = 16;
    for k in 0..tests {
        let mut factor = || 1.0 + 0.05 * (2.0 * uniform() - 1.0);
        let params = VehicleParams {
            primary_stiffness_factors: std::array::from_fn(|_| factor()),
            primary_damping_factors: std::array::from_fn(|_| factor()),
            ..VehicleParams::default()
        };
        let run = |duration_s: f64, seed: u64| Scenario {
            params: params.clone(),
            ..base(duration_s, seed)
        };
        let [healthy, _] = run(60.0, 900 + k).simulate().expect("simulates");
        let own = make().expect("builds").run(&healthy);
        let (own_mean, _) = own.mean_between(0.0, f64::INFINITY);
        let [faulty, _] = run(60.0, 950 + k)
            .with_fault(Bogie::Leading, Corner::RearRight, 0.5, 0.0)
            .expect("valid")
            .simulate()
            .expect("simulates");
        let series = make().expect("builds").run(&faulty);
        let adapted = map
            .shift(&nominal, &own_mean)
            .expect("shift")
            .apply(&nominal)
            .expect("applies");
        let read = |sig: &Signatures| {
            let found = sig
                .isolate_after(&series, 0.0)
                .expect("isolates")
                .expect("rows")
                .isolation;
            (found.corner, found.remaining)
        };
        let (c0, r0) = read(&nominal);
        let (c1, r1) = read(&adapted);
        println!("vehicle {k}: nominal signatures {c0:?} {r0:.3}, its own {c1:?} {r1:.3}");
        assert_eq!(c1, Corner::RearRight);
        err_nominal += (r0 - 0.5).powi(2);
        err_own += (r1 - 0.5).powi(2);
    }
    let (rms_nominal, rms_own) = (
        (err_nominal / tests as f64).sqrt(),
        (err_own / tests as f64).sqrt(),
    );
    println!("rms error of the remaining damping: nominal {rms_nominal:.3}, own {rms_own:.3}");
    assert!(rms_own < 0.4 * rms_nominal, "{rms_own} vs {rms_nominal}");
    assert!(rms_own < 0.06, "{rms_own}");
}
