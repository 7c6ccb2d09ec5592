//! The track families of the suite: the spectra of the catalogue, and
//! tracks outside it (spectra of the FRA/ERRI shape with drawn constants,
//! jointed track, track with isolated defects).

use std::fmt;
use std::str::FromStr;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use railfdi_track::{IsolatedDefects, LineConfig, RailJoints, TrackFeatures, TrackSpectrum};

/// A family of tracks the suite runs on.
#[derive(Debug, Clone, PartialEq)]
pub enum SuiteTrack {
    /// One spectrum, as it is (a catalogue name, or any other).
    Spectrum(TrackSpectrum),
    /// The FRA/ERRI shape (`A Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²))`) with its
    /// constants drawn for each condition ([`SuiteTrack::resolve`]): no
    /// catalogue has them, as no real line is in one.
    RandomShape,
    /// A spectrum with dipped rail joints ([`RailJoints::typical`]: square
    /// joints every 25 m, 1.5 mm over 1 m), at a phase drawn per run.
    Joints(TrackSpectrum),
    /// A spectrum with isolated defects ([`IsolatedDefects::typical`]: two
    /// per km, 1-3 mm deep, 1-3 m long, on one rail or both).
    Defects(TrackSpectrum),
    /// A line as a surveyed one is, drawn for each condition
    /// ([`LineConfig::drawn`]: a cross-level of its own shape at 0.01-1.5
    /// of the vertical's density and correlated with it, quality changing
    /// along the line, heavy-tailed amplitudes, corrugation, joints and
    /// defects in half the draws). Each recording is its own stretch of the
    /// vehicle's line: calibrated on one, monitored on others. Without
    /// `corrugation` the same lines with none (`line-no-corrugation`: what
    /// the corrugation's response costs).
    Line {
        /// Whether the drawn corrugation is laid.
        corrugation: bool,
    },
}

/// Range of the drawn roughness `A`, m²·rad/m (log-uniform): from below
/// ERRI low (4.0e-7) to FRA class 1 (`k A_v` = 3.0e-5).
pub const RANDOM_ROUGHNESS_M2_RAD_PER_M: (f64, f64) = (3e-7, 3e-5);
/// Range of the drawn critical wavenumber `Ω_c`, rad/m (log-uniform):
/// about half to twice the FRA/ERRI 0.82 rad/m.
pub const RANDOM_CRITICAL_RAD_PER_M: (f64, f64) = (0.4, 1.6);
/// Range of the drawn low corner `Ω_r`, rad/m (log-uniform), for the half
/// of the draws that have one (ERRI's is 0.0206; FRA has none).
pub const RANDOM_LOW_CORNER_RAD_PER_M: (f64, f64) = (0.01, 0.05);

/// Names of the families outside the catalogue, as [`SuiteTrack::from_str`]
/// takes them (`+joints` and `+defects` go after any catalogue name).
pub const OFF_CATALOGUE_EXAMPLES: [&str; 4] = ["random", "line", "fra4+joints", "fra4+defects"];

impl SuiteTrack {
    /// The spectrum and features of this family for the condition `index`
    /// of a suite seeded `seed`: the spectrum as it is, or for
    /// [`SuiteTrack::RandomShape`] one drawn from its own stream
    /// (roughness in [`RANDOM_ROUGHNESS_M2_RAD_PER_M`], critical wavenumber
    /// in [`RANDOM_CRITICAL_RAD_PER_M`], a low corner in
    /// [`RANDOM_LOW_CORNER_RAD_PER_M`] or none, even odds).
    pub fn resolve(&self, seed: u64, index: usize) -> (TrackSpectrum, TrackFeatures) {
        match self {
            SuiteTrack::Spectrum(s) => (s.clone(), TrackFeatures::none()),
            SuiteTrack::Joints(s) => (
                s.clone(),
                TrackFeatures {
                    joints: Some(RailJoints::typical()),
                    defects: None,
                },
            ),
            SuiteTrack::Defects(s) => (
                s.clone(),
                TrackFeatures {
                    joints: None,
                    defects: Some(IsolatedDefects::typical()),
                },
            ),
            SuiteTrack::Line { .. } => (
                self.line(seed, index)
                    .map(|l| l.profile.spectrum)
                    .unwrap_or_else(TrackSpectrum::thesis_default),
                TrackFeatures::none(),
            ),
            SuiteTrack::RandomShape => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed ^ RANDOM_SHAPE_TAG);
                rng.set_stream(index as u64);
                let mut log_uniform = |(lo, hi): (f64, f64)| -> f64 {
                    (lo.ln() + (hi.ln() - lo.ln()) * rng.random::<f64>()).exp()
                };
                let roughness = log_uniform(RANDOM_ROUGHNESS_M2_RAD_PER_M);
                let critical = log_uniform(RANDOM_CRITICAL_RAD_PER_M);
                let corner = log_uniform(RANDOM_LOW_CORNER_RAD_PER_M);
                let has_corner = rng.random::<bool>();
                (
                    TrackSpectrum::Rational {
                        roughness_m2_rad_per_m: roughness,
                        low_corner_rad_per_m: if has_corner { corner } else { 0.0 },
                        critical_rad_per_m: critical,
                    },
                    TrackFeatures::none(),
                )
            }
        }
    }

    /// The line of condition `index` of a suite seeded `seed`, for
    /// [`SuiteTrack::Line`] (its mean spectrum is what
    /// [`SuiteTrack::resolve`] gives): drawn from its own seed.
    pub fn line(&self, seed: u64, index: usize) -> Option<LineConfig> {
        let SuiteTrack::Line { corrugation } = *self else {
            return None;
        };
        let line = LineConfig::drawn(seed.wrapping_mul(1_000_003) ^ (LINE_TAG + index as u64));
        Some(LineConfig {
            corrugation_rms_m: if corrugation {
                line.corrugation_rms_m
            } else {
                0.0
            },
            ..line
        })
    }

    /// The spectrum the family is built on, if it has a fixed one.
    pub fn base_spectrum(&self) -> Option<TrackSpectrum> {
        match self {
            SuiteTrack::Spectrum(s) | SuiteTrack::Joints(s) | SuiteTrack::Defects(s) => {
                Some(s.clone())
            }
            SuiteTrack::RandomShape | SuiteTrack::Line { .. } => None,
        }
    }

    /// `true` for a catalogue spectrum as it is.
    pub fn in_catalogue(&self) -> bool {
        matches!(self, SuiteTrack::Spectrum(s) if s.catalogue_name().is_some())
    }
}

/// Stream tag of the drawn spectra.
const RANDOM_SHAPE_TAG: u64 = 0x7368_6170_6573_2121;
/// Seed tag of the drawn lines.
const LINE_TAG: u64 = 0x6c69_6e65_0000_0000;

/// The catalogue name, `random`, or `NAME+joints` / `NAME+defects`.
impl fmt::Display for SuiteTrack {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SuiteTrack::Spectrum(s) => write!(f, "{s}"),
            SuiteTrack::RandomShape => f.write_str("random"),
            SuiteTrack::Line { corrugation: true } => f.write_str("line"),
            SuiteTrack::Line { corrugation: false } => f.write_str("line-no-corrugation"),
            SuiteTrack::Joints(s) => write!(f, "{s}+joints"),
            SuiteTrack::Defects(s) => write!(f, "{s}+defects"),
        }
    }
}

/// A track family name that is not one.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown track `{0}`: a spectrum ({names}), `random`, `line`, `line-no-corrugation`, or a spectrum with `+joints` or `+defects` (e.g. fra4+joints)", names = railfdi_track::psd::SPECTRUM_NAMES.join(", "))]
pub struct UnknownTrack(pub String);

/// `fra4`, `random`, `erri-high+joints`, `thesis+defects`, ...
impl FromStr for SuiteTrack {
    type Err = UnknownTrack;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let name = s.trim();
        if name == "random" {
            return Ok(SuiteTrack::RandomShape);
        }
        if name == "line" {
            return Ok(SuiteTrack::Line { corrugation: true });
        }
        if name == "line-no-corrugation" {
            return Ok(SuiteTrack::Line { corrugation: false });
        }
        let unknown = || UnknownTrack(s.to_string());
        let spectrum = |n: &str| TrackSpectrum::from_name(n).ok_or_else(unknown);
        if let Some(base) = name.strip_suffix("+joints") {
            return Ok(SuiteTrack::Joints(spectrum(base)?));
        }
        if let Some(base) = name.strip_suffix("+defects") {
            return Ok(SuiteTrack::Defects(spectrum(base)?));
        }
        Ok(SuiteTrack::Spectrum(spectrum(name)?))
    }
}

/// The default suite's tracks: every catalogue spectrum, then
/// [`OFF_CATALOGUE_EXAMPLES`].
pub fn default_tracks() -> Vec<SuiteTrack> {
    railfdi_track::psd::SPECTRUM_NAMES
        .iter()
        .chain(OFF_CATALOGUE_EXAMPLES.iter())
        .map(|n| n.parse().expect("the built-in names parse"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for t in default_tracks() {
            assert_eq!(t.to_string().parse::<SuiteTrack>(), Ok(t));
        }
        assert_eq!(default_tracks().len(), 13);
        assert!("fra9+joints".parse::<SuiteTrack>().is_err());
        assert!("fra4+rust".parse::<SuiteTrack>().is_err());
        let e = "fra4+rust"
            .parse::<SuiteTrack>()
            .expect_err("not a track")
            .to_string();
        assert!(e.contains("fra4+rust") && e.contains("+joints"), "{e}");
    }

    #[test]
    fn line_conditions_draw_their_own_lines() {
        let line = SuiteTrack::Line { corrugation: true };
        let a = line.line(1, 0).expect("a line");
        let b = line.line(1, 1).expect("a line");
        assert_ne!(a, b);
        assert_eq!(line.line(1, 0), Some(a.clone()));
        assert_ne!(line.line(2, 0), Some(a.clone()));
        assert!(SuiteTrack::RandomShape.line(1, 0).is_none());
        assert_eq!(line.resolve(1, 0).0, a.profile.spectrum);
        assert_eq!("line".parse::<SuiteTrack>(), Ok(line.clone()));
        // the same lines without their corrugation
        let smooth: SuiteTrack = "line-no-corrugation".parse().expect("a name");
        assert_eq!(smooth.to_string(), "line-no-corrugation");
        let s = smooth.line(1, 0).expect("a line");
        assert_eq!(s.corrugation_rms_m, 0.0);
        assert!(a.corrugation_rms_m > 0.0);
        assert_eq!(
            LineConfig {
                corrugation_rms_m: a.corrugation_rms_m,
                ..s
            },
            a
        );
    }

    #[test]
    fn drawn_spectra_are_in_their_ranges_and_differ_by_condition() {
        let mut seen = Vec::new();
        let mut with_corner = 0;
        for i in 0..200 {
            let (s, f) = SuiteTrack::RandomShape.resolve(1, i);
            assert!(f.is_empty());
            s.validate().expect("a valid spectrum");
            let TrackSpectrum::Rational {
                roughness_m2_rad_per_m: a,
                low_corner_rad_per_m: r,
                critical_rad_per_m: c,
            } = s
            else {
                panic!("{s:?}")
            };
            let inside = |x: f64, (lo, hi): (f64, f64)| (lo..=hi).contains(&x);
            assert!(inside(a, RANDOM_ROUGHNESS_M2_RAD_PER_M));
            assert!(inside(c, RANDOM_CRITICAL_RAD_PER_M));
            if r > 0.0 {
                assert!(inside(r, RANDOM_LOW_CORNER_RAD_PER_M));
                with_corner += 1;
            }
            assert_eq!(SuiteTrack::RandomShape.resolve(1, i).0, s);
            seen.push(a);
        }
        assert!((70..130).contains(&with_corner), "{with_corner}");
        seen.sort_by(f64::total_cmp);
        seen.dedup();
        assert_eq!(seen.len(), 200);
        assert_ne!(
            SuiteTrack::RandomShape.resolve(1, 0),
            SuiteTrack::RandomShape.resolve(2, 0)
        );
    }
}
