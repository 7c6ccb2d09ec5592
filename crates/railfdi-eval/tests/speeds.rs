//! Monitoring beyond the recorded speeds: a vehicle calibrated on a steady
//! 50 m/s recording with its healthy baseline predicted over 30-70 m/s
//! monitors at 30 m/s, stays quiet there when healthy, and names a faulty
//! damper there, each alarm saying its speed was predicted.

use railfdi_detect::pipeline::Event;
use railfdi_detect::{Bogie, CalibratorConfig, Monitor};
use railfdi_eval::condition::Condition;
use railfdi_eval::shipped::{calibrate_vehicle, SensorFloor};
use railfdi_vehicle::{Corner, DamperLaw};

fn fra4(speed_mps: f64) -> Condition {
    let track: railfdi_eval::tracks::SuiteTrack = "fra4".parse().expect("a catalogue name");
    let (spectrum, features) = track.resolve(46, 0);
    Condition {
        speed_mps,
        track,
        spectrum,
        features,
        line: None,
        damper: DamperLaw::Linear,
        varying_mps: None,
    }
}

#[test]
fn a_vehicle_recorded_at_one_speed_is_monitored_at_another() {
    let mut own = fra4(50.0)
        .steady_scenario(300.0, 11)
        .expect("valid")
        .simulate()
        .expect("simulates");
    let floor = SensorFloor::from_peaks(0.015, &own);
    floor.apply(&mut own, 11);
    let config = CalibratorConfig {
        monitored_speeds_mps: Some((30.0, 70.0)),
        bogies: vec![Bogie::Leading],
        ..CalibratorConfig::default()
    };
    let cal = calibrate_vehicle(&config, 1000.0, &[(Bogie::Leading, &own[0])]).expect("fits");
    let q = cal
        .bogie(Bogie::Leading)
        .and_then(|b| b.sequential())
        .expect("a sequential decision");
    assert_eq!(
        q.schedule.predicted_mps(),
        Some((30.0, 70.0)),
        "{}",
        q.summary()
    );
    assert_eq!(q.hypothesis_speeds_mps, [30.0, 40.0, 50.0, 60.0, 70.0]);
    let run = |seed: u64, fault: Option<Corner>| {
        let scenario = fra4(30.0).steady_scenario(120.0, seed).expect("valid");
        let scenario = match fault {
            Some(c) => scenario
                .with_fault(Bogie::Leading, c, 0.2, 20.0)
                .expect("valid"),
            None => scenario,
        };
        let mut frames = scenario.simulate().expect("simulates");
        floor.apply(&mut frames, seed);
        let mut m = Monitor::new(&cal).expect("valid");
        let mut events = Vec::new();
        m.push_frames(Bogie::Leading, 0.0, &frames[0], &mut events)
            .expect("runs");
        let q = m
            .pipeline(Bogie::Leading)
            .and_then(|p| p.sequential())
            .expect("sequential");
        let predicted = (
            q.blocks_used(),
            q.blocks_predicted(),
            q.blocks_out_of_range(),
        );
        (events, m.finding(), predicted)
    };
    // healthy at 30 m/s: every block monitored, at a predicted speed, and
    // no alarm
    let (events, _, (used, predicted, out)) = run(21, None);
    assert!(
        used > 50 && predicted == used && out == 0,
        "{used} {predicted} {out}"
    );
    assert!(
        !events.iter().any(|e| matches!(e, Event::Alarm(_))),
        "{events:?}"
    );
    // the front-left damper at 20 % from 20 s: an alarm that says its
    // speed was predicted, and the damper named
    let (events, finding, _) = run(22, Some(Corner::FrontLeft));
    let alarm = events
        .iter()
        .find_map(|e| match e {
            Event::Alarm(a) => Some(a.clone()),
            _ => None,
        })
        .expect("an alarm");
    assert!(alarm.speed_predicted && alarm.time_s > 20.0, "{alarm:?}");
    let damper = finding.damper().expect("isolated");
    assert_eq!(
        (damper.bogie, damper.corner),
        (Bogie::Leading, Corner::FrontLeft),
        "{finding:?}"
    );
}
