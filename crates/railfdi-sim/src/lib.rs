//! Simulated runs for calibrating and testing detectors: a [`Scenario`]
//! (vehicle, damper law, faults, track, speed, sensor noise, seed) becomes
//! the sensor-box frames of both bogies, and [`SignatureRuns`] simulate the
//! healthy and faulty runs behind a set of fault signatures.
//! [`simulate_batch`] and [`SignatureRuns::simulate_many`] simulate many at
//! once, scenarios of one vehicle and fault schedule sharing a simulator.
//!
//! This crate sits between the models (`railfdi-vehicle`, `railfdi-track`)
//! and the detectors (`railfdi-detect`), which never simulate: they are
//! given indicator runs ([`railfdi_detect::Signatures::from_runs`]).
//!
//! ```
//! use railfdi_detect::{DetectorConfig, DetectorKind};
//! use railfdi_sim::Scenario;
//! use railfdi_track::InputVariant;
//! use railfdi_vehicle::{Bogie, Corner};
//! // the thesis set-up at 50 m/s, 4 s, front-left damper at 50 % from 1 s
//! let base = Scenario { duration_s: 4.0, ..Scenario::thesis(50.0, InputVariant::Consistent)? };
//! let [leading, trailing] = base.with_fault(Bogie::Leading, Corner::FrontLeft, 0.5, 1.0)?.simulate()?;
//! assert_eq!((leading.len(), trailing.len()), (4000, 4000));
//! let mut det = DetectorKind::CcfCoefficient.build_default(DetectorConfig::default())?;
//! let series = det.run(&leading);
//! // one row per frame once the 2 s window and the longest lag (0.25 s, at
//! // the 10 m/s minimum speed) are full
//! assert_eq!(series.len(), 4000 - 2000 - 250);
//! # Ok::<(), railfdi_sim::SimError>(())
//! ```

mod error;
pub mod identify;
pub mod scenario;
pub mod signatures;

pub use error::SimError;
pub use identify::{
    floor_density, identify_excitation, noise_above_floor, signature_speeds_mps, AccelerationBin,
    BandEstimate, ComponentEstimate, Estimator, ExcitationEstimator, IdentifiedExcitation,
    IdentifyConfig, FIT_CRITICAL_RANGE_RAD_PER_M, FLOOR_BAND, FLOOR_RESOLVED, MAX_FIT_RMS_DB,
    SIGNATURE_FAMILY_MIN_SPREAD, SIGNATURE_SEED, SIGNATURE_SPEED_STEP_MPS,
};
pub use scenario::{
    calibrate_signatures, healthy_blocks, simulate_batch, MakeDetector, NoiseEstimateBase,
    NoiseResponse, Scenario, SignatureRuns, SpreadRuns, MAX_RUN_SAMPLES, MIN_NOISE_PREFIX_ROWS,
    MIN_PROFILE_NYQUIST_HZ, MIN_SPREAD_RUN_S, SPREAD_RUN_S, SPREAD_VEHICLES,
};
pub use signatures::{SignatureTrack, SimulatedSignatures, PREDICTION_RUN_S, SIGNATURE_LEVELS};
