//! The sequential statistics: what each block adds, and the recursion
//! that accumulates it.

use std::fmt;
use std::str::FromStr;

use railfdi_core::Corner;

use super::schedule::{SpeedSchedule, Whitener};
use crate::error::{field, DetectError};
use crate::isolate::Signatures;

/// A statistic on the whitened indicator vector `z` of each block
/// (`p` indicators, `T² = |z|²`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Statistic {
    /// Hotelling's `T²` of each block alone (no memory): the multivariate
    /// form of the immediate rule.
    Hotelling,
    /// CUSUM of the standardised `T²`:
    /// `S_k = max(0, S_{k−1} + (T²_k − p)/√(2p) − allowance)`; reacts to a
    /// change in any direction.
    ChiSquareCusum {
        /// Allowance per block, in standard deviations of `T²` (> 0).
        allowance: f64,
    },
    /// Multivariate EWMA of the whitened vector (Lowry et al. 1992):
    /// `s_k = r z_k + (1 − r) s_{k−1}`, statistic `(2 − r)/r · |s_k|²`
    /// (about `p` on healthy running, as `T²`). It averages about
    /// `(2 − r)/r` blocks, so a small shift that persists in one direction
    /// adds up where each block alone says little, while noise does not.
    Mewma {
        /// Smoothing `r` per block, `0 < r ≤ 1` (`r = 1` is Hotelling's).
        smoothing: f64,
    },
    /// Generalised likelihood ratio over the fault signatures: for each
    /// damper and severity `h`, with whitened change `w_h`, the CUSUM of
    /// the log-likelihood ratio `S_h = max(0, S_h + w_hᵀz − |w_h|²/2)`;
    /// the statistic is the largest `S_h`, and its `h` is the damper and
    /// severity the alarm names (detection and isolation from one
    /// likelihood).
    Glr,
}

impl Statistic {
    /// The default allowance of [`Statistic::ChiSquareCusum`].
    pub const DEFAULT_ALLOWANCE: f64 = 1.0;
    /// The default smoothing of [`Statistic::Mewma`]: about 9 blocks.
    pub const DEFAULT_SMOOTHING: f64 = 0.2;

    /// Checks the allowance.
    pub fn validate(&self) -> Result<(), DetectError> {
        match self {
            Statistic::ChiSquareCusum { allowance }
                if !(allowance.is_finite() && *allowance > 0.0) =>
            {
                Err(field(
                    "statistic",
                    format!("the allowance must be finite and > 0, got {allowance}"),
                ))
            }
            Statistic::Mewma { smoothing }
                if !(smoothing.is_finite() && *smoothing > 0.0 && *smoothing <= 1.0) =>
            {
                Err(field(
                    "statistic",
                    format!("the smoothing must be within 0 < r <= 1, got {smoothing}"),
                ))
            }
            _ => Ok(()),
        }
    }

    /// Whether the statistic needs fault signatures.
    pub fn needs_signatures(&self) -> bool {
        matches!(self, Statistic::Glr)
    }
}

/// `hotelling`, `chi2-cusum:K`, `mewma:R` or `glr`, as [`FromStr`] reads it.
impl fmt::Display for Statistic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Statistic::Hotelling => f.write_str("hotelling"),
            Statistic::ChiSquareCusum { allowance } => write!(f, "chi2-cusum:{allowance}"),
            Statistic::Mewma { smoothing } => write!(f, "mewma:{smoothing}"),
            Statistic::Glr => f.write_str("glr"),
        }
    }
}

impl FromStr for Statistic {
    type Err = DetectError;

    /// `hotelling`, `chi2-cusum` (allowance 1), `chi2-cusum:K` (K > 0),
    /// `mewma` (smoothing 0.2), `mewma:R` (0 < R <= 1) or `glr`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || DetectError::UnknownName {
            what: "sequential statistic",
            value: s.to_string(),
            expected:
                "hotelling, chi2-cusum, chi2-cusum:K (K > 0), mewma, mewma:R (0 < R <= 1) or glr",
        };
        let st = match s.trim().split_once(':') {
            None => match s.trim() {
                "hotelling" => Statistic::Hotelling,
                "chi2-cusum" => Statistic::ChiSquareCusum {
                    allowance: Self::DEFAULT_ALLOWANCE,
                },
                "mewma" => Statistic::Mewma {
                    smoothing: Self::DEFAULT_SMOOTHING,
                },
                "glr" => Statistic::Glr,
                _ => return Err(bad()),
            },
            Some(("chi2-cusum", k)) => Statistic::ChiSquareCusum {
                allowance: k.trim().parse().map_err(|_| bad())?,
            },
            Some(("mewma", r)) => Statistic::Mewma {
                smoothing: r.trim().parse().map_err(|_| bad())?,
            },
            _ => return Err(bad()),
        };
        st.validate().map_err(|_| bad())?;
        Ok(st)
    }
}

/// One fault hypothesis of the GLR: a damper, its remaining damping, and
/// the change of the mean indicator vector it causes.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultHypothesis {
    /// The damper.
    pub corner: Corner,
    /// Remaining damping fraction.
    pub remaining: f64,
    /// Change of the mean indicator vector against healthy.
    pub change: Vec<f64>,
    /// The change at each of the calibration's hypothesis speeds
    /// ([`super::SequentialCalibration::hypothesis_speeds_mps`]),
    /// interpolated at each block's speed; empty: `change` at every speed.
    pub over_speed: Vec<Vec<f64>>,
}

impl FaultHypothesis {
    /// The hypotheses of a set of signatures: every corner at every
    /// signature level (the simulated faulty mean less the simulated
    /// healthy mean: changes, not levels) and halfway between neighbouring
    /// levels, linearly interpolated, so a fault between two levels is near
    /// one hypothesis. Nothing milder than the mildest level: the smaller a
    /// hypothesis' change, the smaller its drift `|w|²/2`, and the more a
    /// slight persistent error of the healthy baseline along it would look
    /// like evidence.
    pub fn from_signatures(signatures: &Signatures) -> Vec<Self> {
        let healthy = signatures.healthy();
        let levels = signatures.levels();
        let mut out = Vec::new();
        for (c, corner) in Corner::ALL.into_iter().enumerate() {
            let mut previous: Option<(f64, Vec<f64>)> = None;
            for (l, level) in levels.iter().enumerate() {
                let change: Vec<f64> = signatures.points()[c][l]
                    .iter()
                    .zip(healthy)
                    .map(|(x, h)| x - h)
                    .collect();
                if let Some((above, before)) = &previous {
                    out.push(FaultHypothesis {
                        corner,
                        remaining: 0.5 * (above + level),
                        change: before
                            .iter()
                            .zip(&change)
                            .map(|(a, b)| 0.5 * (a + b))
                            .collect(),
                        over_speed: Vec::new(),
                    });
                }
                out.push(FaultHypothesis {
                    corner,
                    remaining: *level,
                    change: change.clone(),
                    over_speed: Vec::new(),
                });
                previous = Some((*level, change));
            }
        }
        out
    }

    /// The hypotheses of `reference` ([`FaultHypothesis::from_signatures`]),
    /// each with its change at every speed of `family`
    /// ([`FaultHypothesis::over_speed`], in the family's speed order), so
    /// a block is judged against the changes at its own speed. Errors: a
    /// family of other indicators or levels than `reference`.
    pub fn over_family(
        reference: &Signatures,
        family: &crate::SignatureFamily,
    ) -> Result<Vec<Self>, DetectError> {
        let first = &family.members()[0];
        if first.names() != reference.names() || first.levels() != reference.levels() {
            return Err(field(
                "signature family",
                "other indicators or levels than the signatures the GLR's hypotheses come from",
            ));
        }
        let mut out = Self::from_signatures(reference);
        for member in family.members() {
            for (h, m) in out.iter_mut().zip(Self::from_signatures(member)) {
                h.over_speed.push(m.change);
            }
        }
        Ok(out)
    }

    /// The change at `speed_mps` into `out`: [`FaultHypothesis::over_speed`]
    /// interpolated linearly between the two `speeds_mps` around it (the
    /// nearest end beyond them), or `change` when there is none.
    pub(crate) fn change_at(&self, speeds_mps: &[f64], speed_mps: f64, out: &mut [f64]) {
        if self.over_speed.is_empty() || speeds_mps.len() != self.over_speed.len() {
            out.copy_from_slice(&self.change);
            return;
        }
        let last = speeds_mps.len() - 1;
        let (a, b, t) =
            if speed_mps.partial_cmp(&speeds_mps[0]) != Some(std::cmp::Ordering::Greater) {
                (0, 0, 0.0)
            } else if speed_mps >= speeds_mps[last] {
                (last, last, 0.0)
            } else {
                let k = speeds_mps.partition_point(|x| *x <= speed_mps) - 1;
                (
                    k,
                    k + 1,
                    (speed_mps - speeds_mps[k]) / (speeds_mps[k + 1] - speeds_mps[k]),
                )
            };
        for (i, o) in out.iter_mut().enumerate() {
            *o = (1.0 - t) * self.over_speed[a][i] + t * self.over_speed[b][i];
        }
    }
}

/// What each block adds to a statistic's tracks: one track for Hotelling
/// and the χ² CUSUM, one per hypothesis for the GLR, one per whitened
/// component for the MEWMA.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Kernel {
    statistic: Statistic,
    p: usize,
    /// The GLR's baseline margin ([`super::SequentialConfig::baseline_margin`]).
    margin: f64,
    whitener: Whitener,
    z: Vec<f64>,
    w: Vec<f64>,
    d: Vec<f64>,
    /// The last block's squared whitened distance from what explains it
    /// best ([`Kernel::unexplained`]).
    unexplained: f64,
}

impl Kernel {
    /// The kernel of `statistic` over `p` indicators; the GLR's
    /// increments lose `margin` standard errors of the baseline's mean
    /// along each hypothesis.
    pub(crate) fn new(statistic: Statistic, p: usize, margin: f64) -> Self {
        Self {
            statistic,
            p,
            margin,
            whitener: Whitener::new(p),
            z: vec![0.0; p],
            w: vec![0.0; p],
            d: vec![0.0; p],
            unexplained: 0.0,
        }
    }

    /// For the GLR, the last block's squared whitened distance from the
    /// nearest of the segments from healthy running to each hypothesis'
    /// change: what neither healthy running nor any fault between none and
    /// a hypothesis explains (χ² with `p` degrees of freedom at most, on
    /// healthy running). 0 for the other statistics, which have no
    /// hypotheses to explain a change.
    pub(crate) fn unexplained(&self) -> f64 {
        self.unexplained
    }

    /// Tracks of the statistic.
    pub(crate) fn width(statistic: Statistic, hypotheses: usize, p: usize) -> usize {
        match statistic {
            Statistic::Glr => hypotheses,
            Statistic::Mewma { .. } => p,
            _ => 1,
        }
    }

    /// The block's increments into `out` (`width` values), the GLR's
    /// changes at the block's speed (`hypothesis_speeds_mps`,
    /// [`FaultHypothesis::change_at`]); `false` if the schedule cannot
    /// whiten at this speed.
    pub(crate) fn increments(
        &mut self,
        schedule: &SpeedSchedule,
        hypotheses: &[FaultHypothesis],
        hypothesis_speeds_mps: &[f64],
        speed_mps: f64,
        values: &[f64],
        out: &mut [f64],
    ) -> bool {
        if !self.whitener.set_speed(schedule, speed_mps) {
            return false;
        }
        self.whitener.whiten(values, &mut self.z);
        let t2: f64 = self.z.iter().map(|z| z * z).sum();
        let p = self.p as f64;
        match self.statistic {
            Statistic::Hotelling => out[0] = t2,
            Statistic::ChiSquareCusum { allowance } => {
                out[0] = (t2 - p) / (2.0 * p).sqrt() - allowance;
            }
            Statistic::Mewma { .. } => out[..self.p].copy_from_slice(&self.z),
            Statistic::Glr => {
                // the baseline's mean error along `w` has a standard
                // deviation of |w| √(mean_error) in whitened units: a
                // persistent error within `margin` of those makes no drift
                let error = self.margin * self.whitener.mean_error().sqrt();
                let mut nearest = t2;
                for (o, h) in out.iter_mut().zip(hypotheses) {
                    h.change_at(hypothesis_speeds_mps, speed_mps, &mut self.d);
                    self.whitener.whiten_change(&self.d, &mut self.w);
                    let wz: f64 = self.w.iter().zip(&self.z).map(|(a, b)| a * b).sum();
                    let ww: f64 = self.w.iter().map(|a| a * a).sum();
                    *o = wz - 0.5 * ww - error * ww.sqrt();
                    // |z − s w|² at the nearest s in [0, 1]
                    if ww > 0.0 {
                        let s = (wz / ww).clamp(0.0, 1.0);
                        nearest = nearest.min(t2 - 2.0 * s * wz + s * s * ww);
                    }
                }
                self.unexplained = nearest.max(0.0);
                return true;
            }
        }
        self.unexplained = 0.0;
        true
    }
}

/// How [`Recursion`] accumulates.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Memory {
    /// Each block alone.
    None,
    /// CUSUMs, one per track.
    Cusum,
    /// One exponentially weighted mean of the tracks as a vector.
    Ewma {
        /// Smoothing per block.
        r: f64,
    },
}

/// The recursion over blocks: the tracks' values, and where each track's
/// current rise began (the change-time estimate).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Recursion {
    memory: Memory,
    tracks: Vec<f64>,
    since: Vec<usize>,
    /// the MEWMA's last statistic
    last: f64,
}

impl Recursion {
    pub(crate) fn new(statistic: Statistic, width: usize) -> Self {
        Self {
            memory: match statistic {
                Statistic::Hotelling => Memory::None,
                Statistic::Mewma { smoothing } => Memory::Ewma { r: smoothing },
                Statistic::ChiSquareCusum { .. } | Statistic::Glr => Memory::Cusum,
            },
            tracks: vec![0.0; width],
            since: vec![0; width],
            last: 0.0,
        }
    }

    /// Adds a block's increments (`block`: its number or frame); returns
    /// the statistic, the track that gives it, and the `block` its rise
    /// began at.
    pub(crate) fn step(&mut self, increments: &[f64], block: usize) -> (f64, usize, usize) {
        if let Memory::Ewma { r } = self.memory {
            let mut norm = 0.0;
            for (s, z) in self.tracks.iter_mut().zip(increments) {
                *s = r * z + (1.0 - r) * *s;
                norm += *s * *s;
            }
            // a rise begins where the statistic was at or below its
            // healthy mean, the dimension
            if self.last <= self.tracks.len() as f64 {
                self.since[0] = block;
            }
            self.last = (2.0 - r) / r * norm;
            return (self.last, 0, self.since[0]);
        }
        let mut best = (f64::NEG_INFINITY, 0usize);
        for (i, (t, x)) in self.tracks.iter_mut().zip(increments).enumerate() {
            if self.memory == Memory::Cusum {
                if *t <= 0.0 {
                    self.since[i] = block;
                }
                *t = (*t + x).max(0.0);
            } else {
                *t = *x;
                self.since[i] = block;
            }
            if *t > best.0 {
                best = (*t, i);
            }
        }
        (best.0, best.1, self.since[best.1])
    }

    pub(crate) fn reset(&mut self) {
        self.tracks.iter_mut().for_each(|t| *t = 0.0);
        self.since.iter_mut().for_each(|s| *s = 0);
        self.last = 0.0;
    }
}

/// Rising and clearing edges of a statistic against a threshold: an
/// excursion starts when the statistic exceeds it and ends once it has
/// stayed at or below it for `rearm` blocks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Excursions {
    rearm: usize,
    active: bool,
    below: usize,
}

/// An edge of [`Excursions`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Edge {
    Rise,
    Clear,
}

impl Excursions {
    pub(crate) fn new(rearm: usize) -> Self {
        Self {
            rearm: rearm.max(1),
            active: false,
            below: 0,
        }
    }

    pub(crate) fn step(&mut self, above: bool) -> Option<Edge> {
        if above {
            self.below = 0;
            if !self.active {
                self.active = true;
                return Some(Edge::Rise);
            }
        } else if self.active {
            self.below += 1;
            if self.below >= self.rearm {
                self.active = false;
                return Some(Edge::Clear);
            }
        }
        None
    }

    pub(crate) fn active(&self) -> bool {
        self.active
    }

    pub(crate) fn reset(&mut self) {
        self.active = false;
        self.below = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_parse_and_print() {
        for s in ["hotelling", "chi2-cusum:1.5", "mewma:0.1", "mewma:1", "glr"] {
            assert_eq!(s.parse::<Statistic>().expect(s).to_string(), s);
        }
        assert_eq!(
            "chi2-cusum".parse::<Statistic>().expect("default"),
            Statistic::ChiSquareCusum { allowance: 1.0 }
        );
        assert_eq!(
            "mewma".parse::<Statistic>().expect("default"),
            Statistic::Mewma { smoothing: 0.2 }
        );
        for bad in [
            "chi2-cusum:0",
            "chi2-cusum:x",
            "mewma:0",
            "mewma:1.5",
            "mewma:NaN",
            "cusum",
            "",
        ] {
            assert!(bad.parse::<Statistic>().is_err(), "{bad}");
        }
    }

    #[test]
    fn the_cusum_recursion_and_its_change_time() {
        let mut r = Recursion::new(Statistic::ChiSquareCusum { allowance: 1.0 }, 1);
        let steps: Vec<_> = [-1.0, 2.0, -0.5, 3.0, -10.0, 1.0]
            .iter()
            .enumerate()
            .map(|(k, x)| r.step(&[*x], k))
            .collect();
        let values: Vec<f64> = steps.iter().map(|s| s.0).collect();
        assert_eq!(values, vec![0.0, 2.0, 1.5, 4.5, 0.0, 1.0]);
        // the rise that reached 4.5 began at block 1; the last at block 5
        assert_eq!(steps[3].2, 1);
        assert_eq!(steps[5].2, 5);
    }

    #[test]
    fn the_mewma_recursion_and_its_change_time() {
        // r = 0.5: s = z/2 + s/2, statistic 3 |s|²
        let mut r = Recursion::new(Statistic::Mewma { smoothing: 0.5 }, 2);
        let steps: Vec<_> = [[2.0, 0.0], [0.0, 2.0], [2.0, 2.0], [0.0, 0.0]]
            .iter()
            .enumerate()
            .map(|(k, z)| r.step(z, k))
            .collect();
        let values: Vec<f64> = steps.iter().map(|s| s.0).collect();
        // s: (1, 0), (0.5, 1), (1.25, 1.5), (0.625, 0.75)
        assert_eq!(
            values,
            vec![3.0, 3.75, 3.0 * (1.5625 + 2.25), 3.0 * (0.390625 + 0.5625)]
        );
        // at or below the dimension (2) before block 0 only: one rise
        assert!(steps.iter().all(|s| s.2 == 0 && s.1 == 0));
        r.reset();
        assert_eq!(r.step(&[0.0, 0.0], 9), (0.0, 0, 9));
    }

    #[test]
    fn the_mewma_of_healthy_whitened_blocks_averages_the_dimension() {
        // independent N(0, I) in 9 dimensions: E[(2 − r)/r |s|²] → p
        let mut gauss = super::super::tests::gaussian(3);
        let mut r = Recursion::new(Statistic::Mewma { smoothing: 0.2 }, 9);
        let n = 200_000;
        let mut sum = 0.0;
        for k in 0..n {
            let z: Vec<f64> = (0..9).map(|_| gauss()).collect();
            let s = r.step(&z, k).0;
            if k >= 100 {
                sum += s;
            }
        }
        let mean = sum / (n - 100) as f64;
        assert!((mean - 9.0).abs() < 0.15, "{mean}");
    }

    #[test]
    fn excursions_rise_once_and_clear_after_rearm_blocks() {
        let mut e = Excursions::new(2);
        let edges: Vec<_> = [true, true, false, true, false, false, true]
            .iter()
            .map(|a| e.step(*a))
            .collect();
        assert_eq!(
            edges,
            vec![
                Some(Edge::Rise),
                None,
                None,
                None,
                None,
                Some(Edge::Clear),
                Some(Edge::Rise)
            ]
        );
    }
}
