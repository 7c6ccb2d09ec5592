//! Features laid on top of a random profile: dipped rail joints at a fixed
//! pitch and a few isolated defects (SPEC §7's tracks outside the
//! catalogue).
//!
//! Every feature is a cosine dip of depth `d` and length `L` centred at
//! `x₀`: for `|x − x₀| < L/2`,
//!
//! ```text
//! z(x)     = −(d/2) (1 + cos(2π (x − x₀) / L))
//! dz/dx(x) =  (π d / L) sin(2π (x − x₀) / L)
//! ```
//!
//! and nothing outside, so elevation and slope are continuous and the
//! vehicle's damper velocity (`V dz/dx`) has no jump. Features are added
//! to the generated grid's elevations and slopes (and to the thesis
//! generator's white slope, so the `thesis` input variant sees them too).
//! Their positions depend only on the seed and the absolute distance, not
//! on where a profile starts or how long it is: two profiles of one
//! configuration that overlap carry the same features where they overlap.
//!
//! ```
//! use railfdi_track::{FraClass, Generator, ProfileConfig, Rail, RailJoints, TrackFeatures,
//!                     TrackSpectrum};
//! let joints = RailJoints { phase_m: 10.0, ..RailJoints::typical() };
//! let plain = ProfileConfig::new(TrackSpectrum::Fra(FraClass::Class4), Generator::Spectral);
//! let jointed = ProfileConfig {
//!     features: TrackFeatures { joints: Some(joints), defects: None },
//!     ..plain.clone()
//! };
//! let (a, b) = (plain.generate(0.0, 100.0)?, jointed.generate(0.0, 100.0)?);
//! // 1.5 mm lower at the joint at 35 m, untouched between joints
//! let dip = |x| -> Result<f64, railfdi_track::TrackError> {
//!     Ok(b.sample(Rail::Left, x)?.elevation_m - a.sample(Rail::Left, x)?.elevation_m)
//! };
//! assert!((dip(35.0)? + 1.5e-3).abs() < 1e-12);
//! assert_eq!(dip(47.5)?, 0.0);
//! # Ok::<(), railfdi_track::TrackError>(())
//! ```

use std::f64::consts::PI;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{non_negative, positive, TrackError};
use crate::profile::RailProfile;

/// Dipped rail joints of jointed track: one dip per rail every `pitch_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RailJoints {
    /// Distance between joints along a rail, m (rail lengths).
    pub pitch_m: f64,
    /// Depth of each dip, m.
    pub depth_m: f64,
    /// Length of each dip, m (at least 4 grid spacings, less than the
    /// pitch).
    pub length_m: f64,
    /// Position of the left rail's joint nearest the origin, m (in
    /// `[0, pitch)`; any finite value works, taken modulo the pitch).
    pub phase_m: f64,
    /// Offset of the right rail's joints from the left's, m: 0 for square
    /// joints (both rails at once: bounce and pitch), half the pitch for
    /// staggered ones (roll too).
    pub stagger_m: f64,
}

impl RailJoints {
    /// Square joints every 25 m (rail length common in Europe), dipped
    /// 1.5 mm over 1 m, the first at the origin.
    pub const fn typical() -> Self {
        Self {
            pitch_m: 25.0,
            depth_m: 1.5e-3,
            length_m: 1.0,
            phase_m: 0.0,
            stagger_m: 0.0,
        }
    }

    fn check(&self, spacing_m: f64) -> Result<(), TrackError> {
        let pitch = positive("joints.pitch_m", self.pitch_m)?;
        depth("joints.depth_m", self.depth_m)?;
        let length = positive("joints.length_m", self.length_m)?;
        finite("joints.phase_m", self.phase_m)?;
        finite("joints.stagger_m", self.stagger_m)?;
        if length >= pitch {
            return Err(feature(
                "joints.length_m",
                format!("a dip of {length} m does not fit between joints {pitch} m apart"),
            ));
        }
        resolved("joints.length_m", length, spacing_m)
    }
}

/// Isolated defects (a dipped weld, a wet spot, a failed sleeper): dips of
/// random depth and length at random places, on one rail or both.
///
/// The track is cut into cells of [`DEFECT_CELL_M`]; each cell holds one
/// defect with probability `per_km · cell / 1000`, at a uniform position in
/// it, on the left rail, the right rail or both (one in three each), with
/// depth and length uniform in their ranges. Each cell draws from its own
/// random stream, so a defect's place does not depend on the profile's
/// start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsolatedDefects {
    /// Mean number of defects per km (at most 1000 / [`DEFECT_CELL_M`]).
    pub per_km: f64,
    /// Shallowest defect, m.
    pub min_depth_m: f64,
    /// Deepest defect, m.
    pub max_depth_m: f64,
    /// Shortest defect, m (at least 4 grid spacings).
    pub min_length_m: f64,
    /// Longest defect, m (at most half a cell).
    pub max_length_m: f64,
}

/// Length of the cells that hold at most one isolated defect each, m.
pub const DEFECT_CELL_M: f64 = 100.0;

/// Deepest dip a feature may have, m: track with a 50 mm dip is closed,
/// not measured, and a larger number is more likely a unit slip (mm for m).
pub const MAX_DIP_DEPTH_M: f64 = 0.05;

impl IsolatedDefects {
    /// Two defects per km, 1-3 mm deep, 1-3 m long.
    pub const fn typical() -> Self {
        Self {
            per_km: 2.0,
            min_depth_m: 1e-3,
            max_depth_m: 3e-3,
            min_length_m: 1.0,
            max_length_m: 3.0,
        }
    }

    fn check(&self, spacing_m: f64) -> Result<(), TrackError> {
        let most = 1000.0 / DEFECT_CELL_M;
        let per_km = non_negative("defects.per_km", self.per_km)?;
        if per_km > most {
            return Err(feature(
                "defects.per_km",
                format!("{per_km} per km; at most {most} (one per {DEFECT_CELL_M} m cell)"),
            ));
        }
        let lo = depth("defects.min_depth_m", self.min_depth_m)?;
        let hi = depth("defects.max_depth_m", self.max_depth_m)?;
        if hi < lo {
            return Err(feature(
                "defects.max_depth_m",
                format!("{hi} m is below min_depth_m = {lo} m"),
            ));
        }
        let lo = positive("defects.min_length_m", self.min_length_m)?;
        let hi = positive("defects.max_length_m", self.max_length_m)?;
        if hi < lo {
            return Err(feature(
                "defects.max_length_m",
                format!("{hi} m is below min_length_m = {lo} m"),
            ));
        }
        if hi > DEFECT_CELL_M / 2.0 {
            return Err(feature(
                "defects.max_length_m",
                format!("{hi} m; at most half a {DEFECT_CELL_M} m cell"),
            ));
        }
        resolved("defects.min_length_m", lo, spacing_m)
    }
}

/// What is laid on top of the random profile. The default is nothing.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrackFeatures {
    /// Dipped rail joints.
    pub joints: Option<RailJoints>,
    /// Isolated defects.
    pub defects: Option<IsolatedDefects>,
}

impl TrackFeatures {
    /// No features.
    pub const fn none() -> Self {
        Self {
            joints: None,
            defects: None,
        }
    }

    /// `true` if nothing is laid on the profile.
    pub fn is_empty(&self) -> bool {
        self.joints.is_none() && self.defects.is_none()
    }

    /// Checks every field against a grid of `spacing_m`: positive pitch,
    /// lengths and rates in range, dips at least 4 grid spacings long.
    pub fn check(&self, spacing_m: f64) -> Result<(), TrackError> {
        if let Some(j) = &self.joints {
            j.check(spacing_m)?;
        }
        if let Some(d) = &self.defects {
            d.check(spacing_m)?;
        }
        Ok(())
    }

    /// Every dip reaching into `[start_m, end_m]`, drawn from `seed`.
    pub fn dips(&self, seed: u64, start_m: f64, end_m: f64) -> Vec<Dip> {
        let mut out = Vec::new();
        if let Some(j) = &self.joints {
            for (rails, offset) in [(OnRails::Left, 0.0), (OnRails::Right, j.stagger_m)] {
                let phase = j.phase_m + offset;
                let first = ((start_m - j.length_m / 2.0 - phase) / j.pitch_m).ceil();
                let last = ((end_m + j.length_m / 2.0 - phase) / j.pitch_m).floor();
                let mut n = first;
                while n <= last {
                    out.push(Dip {
                        centre_m: phase + n * j.pitch_m,
                        depth_m: j.depth_m,
                        length_m: j.length_m,
                        rails,
                    });
                    n += 1.0;
                }
            }
        }
        if let Some(d) = &self.defects {
            let p = d.per_km * DEFECT_CELL_M / 1000.0;
            let first = ((start_m - d.max_length_m) / DEFECT_CELL_M).floor() as i64;
            let last = ((end_m + d.max_length_m) / DEFECT_CELL_M).floor() as i64;
            for cell in first..=last {
                let mut rng = ChaCha8Rng::seed_from_u64(seed ^ DEFECT_SEED_TAG);
                rng.set_stream(cell as u64);
                let (present, at, which, depth, length): (f64, f64, f64, f64, f64) = (
                    rng.random(),
                    rng.random(),
                    rng.random(),
                    rng.random(),
                    rng.random(),
                );
                if present >= p {
                    continue;
                }
                let rails = if which < 1.0 / 3.0 {
                    OnRails::Left
                } else if which < 2.0 / 3.0 {
                    OnRails::Right
                } else {
                    OnRails::Both
                };
                out.push(Dip {
                    centre_m: (cell as f64 + at) * DEFECT_CELL_M,
                    depth_m: d.min_depth_m + depth * (d.max_depth_m - d.min_depth_m),
                    length_m: d.min_length_m + length * (d.max_length_m - d.min_length_m),
                    rails,
                });
            }
        }
        out
    }

    /// Adds every dip to the rails on the grid `start_m + i · spacing_m`.
    pub(crate) fn apply(
        &self,
        seed: u64,
        start_m: f64,
        spacing_m: f64,
        left: &mut RailProfile,
        right: &mut RailProfile,
    ) {
        let n = left.elevation_m.len();
        if n == 0 || self.is_empty() {
            return;
        }
        let end_m = start_m + (n - 1) as f64 * spacing_m;
        for dip in self.dips(seed, start_m, end_m) {
            let from = ((dip.centre_m - dip.length_m / 2.0 - start_m) / spacing_m).ceil();
            let to = ((dip.centre_m + dip.length_m / 2.0 - start_m) / spacing_m).floor();
            let from = from.max(0.0) as usize;
            let to = (to.min((n - 1) as f64)).max(-1.0);
            if to < from as f64 {
                continue;
            }
            for i in from..=to as usize {
                let (z, slope) = dip.at(start_m + i as f64 * spacing_m);
                for (rail, on) in [
                    (&mut *left, dip.rails.left()),
                    (&mut *right, dip.rails.right()),
                ] {
                    if on {
                        rail.elevation_m[i] += z;
                        rail.slope[i] += slope;
                        if let Some(w) = rail.white_slope.as_mut() {
                            w[i] += slope;
                        }
                    }
                }
            }
        }
    }
}

/// Seed tag of the isolated defects' streams (the profile's own random
/// numbers use the seed as it is).
const DEFECT_SEED_TAG: u64 = 0x6465_6665_6374_7321;

/// Which rails a dip is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnRails {
    /// Left rail only.
    Left,
    /// Right rail only.
    Right,
    /// Both rails.
    Both,
}

impl OnRails {
    fn left(self) -> bool {
        matches!(self, OnRails::Left | OnRails::Both)
    }

    fn right(self) -> bool {
        matches!(self, OnRails::Right | OnRails::Both)
    }
}

/// One cosine dip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dip {
    /// Centre, m.
    pub centre_m: f64,
    /// Depth, m.
    pub depth_m: f64,
    /// Length, m.
    pub length_m: f64,
    /// Rails it is on.
    pub rails: OnRails,
}

impl Dip {
    /// Elevation (m) and slope of the dip at `x_m`.
    pub fn at(&self, x_m: f64) -> (f64, f64) {
        let s = x_m - self.centre_m;
        if s.abs() >= self.length_m / 2.0 {
            return (0.0, 0.0);
        }
        let phase = 2.0 * PI * s / self.length_m;
        (
            -0.5 * self.depth_m * (1.0 + phase.cos()),
            PI * self.depth_m / self.length_m * phase.sin(),
        )
    }
}

fn depth(field: &'static str, value: f64) -> Result<f64, TrackError> {
    let d = non_negative(field, value)?;
    if d > MAX_DIP_DEPTH_M {
        return Err(feature(
            field,
            format!("{d} m; at most {MAX_DIP_DEPTH_M} m (give metres, not millimetres)"),
        ));
    }
    Ok(d)
}

fn finite(field: &'static str, value: f64) -> Result<f64, TrackError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(feature(field, format!("{value} is not finite")))
    }
}

fn resolved(field: &'static str, length_m: f64, spacing_m: f64) -> Result<(), TrackError> {
    if length_m < 4.0 * spacing_m {
        return Err(feature(
            field,
            format!(
                "a dip of {length_m} m is not resolved by a {spacing_m} m grid (need 4 points)"
            ),
        ));
    }
    Ok(())
}

fn feature(field: &'static str, reason: String) -> TrackError {
    TrackError::Feature { field, reason }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize) -> RailProfile {
        RailProfile {
            elevation_m: vec![0.0; n],
            slope: vec![0.0; n],
            white_slope: None,
        }
    }

    #[test]
    fn a_dip_is_continuous_and_its_slope_is_its_derivative() {
        let d = Dip {
            centre_m: 3.0,
            depth_m: 2e-3,
            length_m: 1.2,
            rails: OnRails::Both,
        };
        assert_eq!(d.at(2.4), (0.0, 0.0));
        assert!((d.at(3.0).0 + 2e-3).abs() < 1e-18);
        let h = 1e-6;
        for x in [2.45, 2.7, 3.0, 3.31, 3.55] {
            let numeric = (d.at(x + h).0 - d.at(x - h).0) / (2.0 * h);
            assert!((numeric - d.at(x).1).abs() < 1e-9, "{x}");
        }
        // continuous at the edges: elevation and slope go to 0
        let edge = d.at(2.4 + 1e-9);
        assert!(edge.0.abs() < 1e-18 && edge.1.abs() < 1e-10, "{edge:?}");
    }

    #[test]
    fn joints_sit_at_their_pitch_and_stagger() {
        let f = TrackFeatures {
            joints: Some(RailJoints {
                phase_m: 5.0,
                stagger_m: 12.5,
                ..RailJoints::typical()
            }),
            defects: None,
        };
        let dips = f.dips(1, 0.0, 60.0);
        let left: Vec<f64> = dips
            .iter()
            .filter(|d| d.rails == OnRails::Left)
            .map(|d| d.centre_m)
            .collect();
        let right: Vec<f64> = dips
            .iter()
            .filter(|d| d.rails == OnRails::Right)
            .map(|d| d.centre_m)
            .collect();
        assert_eq!(left, vec![5.0, 30.0, 55.0]);
        // the right rail's nearest joint before 0 is at -7.5: outside
        assert_eq!(right, vec![17.5, 42.5]);
        let (mut l, mut r) = (grid(2401), grid(2401));
        f.apply(1, 0.0, 0.025, &mut l, &mut r);
        // 30 m is point 1200: the bottom of a left dip, nothing on the right
        assert!((l.elevation_m[1200] + 1.5e-3).abs() < 1e-15);
        assert_eq!(r.elevation_m[1200], 0.0);
        assert!((r.elevation_m[700] + 1.5e-3).abs() < 1e-15);
    }

    #[test]
    fn defects_come_at_their_rate_and_do_not_depend_on_the_start() {
        let f = TrackFeatures {
            joints: None,
            defects: Some(IsolatedDefects::typical()),
        };
        let long = f.dips(7, 0.0, 1_000_000.0);
        // 2 per km over 1000 km (Poisson-like, sd ≈ 42)
        assert!((1800..2200).contains(&long.len()), "{}", long.len());
        for d in &long {
            assert!((1e-3..=3e-3).contains(&d.depth_m));
            assert!((1.0..=3.0).contains(&d.length_m));
        }
        let both = long.iter().filter(|d| d.rails == OnRails::Both).count();
        assert!((500..850).contains(&both), "{both}");
        // a window of the track sees the same defects as the long draw
        let window = f.dips(7, 52_340.0, 53_900.0);
        let expected: Vec<Dip> = long
            .iter()
            .copied()
            .filter(|d| {
                d.centre_m + d.length_m / 2.0 > 52_340.0 && d.centre_m - d.length_m / 2.0 < 53_900.0
            })
            .collect();
        let inside: Vec<Dip> = window
            .iter()
            .copied()
            .filter(|d| {
                d.centre_m + d.length_m / 2.0 > 52_340.0 && d.centre_m - d.length_m / 2.0 < 53_900.0
            })
            .collect();
        assert_eq!(inside, expected);
        assert_ne!(f.dips(8, 0.0, 10_000.0), f.dips(7, 0.0, 10_000.0));
    }

    #[test]
    fn bad_features_are_named() {
        let short = TrackFeatures {
            joints: Some(RailJoints {
                length_m: 0.05,
                ..RailJoints::typical()
            }),
            defects: None,
        };
        assert!(matches!(
            short.check(0.025),
            Err(TrackError::Feature {
                field: "joints.length_m",
                ..
            })
        ));
        let long = TrackFeatures {
            joints: Some(RailJoints {
                length_m: 30.0,
                ..RailJoints::typical()
            }),
            defects: None,
        };
        assert!(long.check(0.025).is_err());
        let dense = TrackFeatures {
            joints: None,
            defects: Some(IsolatedDefects {
                per_km: 11.0,
                ..IsolatedDefects::typical()
            }),
        };
        assert!(matches!(
            dense.check(0.025),
            Err(TrackError::Feature {
                field: "defects.per_km",
                ..
            })
        ));
        let upside = TrackFeatures {
            joints: None,
            defects: Some(IsolatedDefects {
                max_depth_m: 0.5e-3,
                ..IsolatedDefects::typical()
            }),
        };
        assert!(upside.check(0.025).is_err());
        let nan = TrackFeatures {
            joints: Some(RailJoints {
                phase_m: f64::NAN,
                ..RailJoints::typical()
            }),
            defects: None,
        };
        assert!(nan.check(0.025).is_err());
        let millimetres = TrackFeatures {
            joints: Some(RailJoints {
                depth_m: 1.5,
                ..RailJoints::typical()
            }),
            defects: None,
        };
        let e = millimetres.check(0.025).expect_err("in mm").to_string();
        assert!(
            e.contains("joints.depth_m") && e.contains("millimetres"),
            "{e}"
        );
        assert!(TrackFeatures::none().check(0.025).is_ok());
    }
}
