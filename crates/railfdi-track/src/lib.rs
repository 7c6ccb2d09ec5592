//! Vertical track irregularity for railway vehicle simulation (thesis 2.6,
//! SPEC §3): spectra, random profiles in distance, speed profiles and the
//! wheel-rail inputs of the vehicle crate.
//!
//! Conventions: wavenumber `Ω` in rad/m, angular frequency `ω = V Ω` in
//! rad/s. Every density here is one-sided, so the variance of the profile
//! over a band is `∫ S(Ω) dΩ` over that band (Ω > 0), and in time
//! `S(ω) = S(Ω) / V` (thesis eq 2.36) gives the same variance.
//!
//! * [`psd`]: the thesis spectra (eq 2.37, 2.38), FRA classes 1-6, ERRI B176.
//! * [`profile`]: three generators (thesis scheme, shaping filter,
//!   spectral) and the left/right rail pair, in distance.
//! * [`tabulated`]: a spectrum through banded values (a measured line's).
//! * [`line`](mod@line): a synthetic line as a surveyed one is (quality changing
//!   along it, heavy tails, a cross-level of its own, corrugation).
//! * [`features`]: dipped rail joints and isolated defects on top.
//! * [`speed`]: constant, ramp or tabulated speed; exact distance.
//! * [`wheel`]: displacement and velocity under each wheel with the
//!   geometric delays, for the consistent input or the `thesis` variant.
//!
//! ```
//! use railfdi_track::{FraClass, Generator, InputVariant, ProfileConfig, SpeedProfile,
//!                     TrackInput, TrackSpectrum};
//! use railfdi_vehicle::CheckedParams;
//! // FRA class 4 track, accelerating from 20 to 40 m/s over 5 s, 1 kHz
//! let track = TrackInput {
//!     profile: ProfileConfig::new(TrackSpectrum::Fra(FraClass::Class4), Generator::Spectral),
//!     speed: SpeedProfile::Ramp { initial_mps: 20.0, final_mps: 40.0, start_s: 0.0, duration_s: 5.0 },
//!     sample_rate_hz: 1000.0,
//!     variant: InputVariant::Consistent,
//! };
//! let run = track.generate(&CheckedParams::default(), 5000)?;
//! assert!((run.speed_mps[4999] - 39.996).abs() < 1e-9);
//! # Ok::<(), railfdi_track::TrackError>(())
//! ```

mod error;
pub mod features;
pub mod line;
pub mod profile;
pub mod psd;
pub mod speed;
pub mod tabulated;
pub mod wheel;

pub use error::TrackError;
pub use features::{IsolatedDefects, RailJoints, TrackFeatures, MAX_DIP_DEPTH_M};
pub use line::{LineConfig, CORRUGATION_WAVELENGTHS_M};
pub use profile::{
    CheckedProfile, Generator, Profile, ProfileConfig, Rail, RailPair, RailProfile, RailSample,
    WavelengthBand, MIN_MEASURED_POINTS,
};
pub use psd::{ErriLevel, FraClass, TrackSpectrum};
pub use speed::{Kinematics, SpeedPoint, SpeedProfile};
pub use tabulated::{TabulatedSpectrum, MIN_TABULATED_POINTS};
pub use wheel::{
    run_on_profile, wheel_inputs, wheelset_offsets_m, InputVariant, TrackInput, TrackRun, WheelRun,
};
