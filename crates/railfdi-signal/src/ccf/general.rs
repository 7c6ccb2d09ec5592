//! [`SlidingCcf`]: running CCF values and coefficients for any channel
//! pairs and lags.

use crate::error::SignalError;
use crate::sliding::RebasedSum;

#[derive(Debug, Clone, Copy, PartialEq)]
struct ProductTerm {
    x: usize,
    y: usize,
    x_delay: usize,
    y_delay: usize,
    /// offsets into the per-frame value scratch: new x, new y, old x, old y
    slots: [usize; 4],
    /// offsets into the energy-delay list for x and y
    energy_slots: [usize; 2],
}

/// Running CCF values and coefficients for chosen pairs and lags.
#[derive(Debug, Clone, PartialEq)]
pub struct SlidingCcf {
    window: usize,
    channels: usize,
    lags: Vec<i64>,
    pairs: Vec<(usize, usize)>,
    terms: Vec<ProductTerm>,
    products: Vec<RebasedSum>,
    energies: Vec<RebasedSum>,
    /// distinct delays the products read (`d` and `d + window`)
    delays: Vec<usize>,
    /// per-frame scratch: the value of every channel at every delay,
    /// `values[delay_index * channels + ch]`
    values: Vec<f64>,
    /// distinct delays the energies are read at
    energy_delays: Vec<usize>,
    /// ring of past `1 / sqrt(zero-delay energy)`, `[slot * channels + ch]`
    /// (NaN for a silent window)
    inv_ring: Vec<f64>,
    inv_mask: usize,
    /// ring of past frames, `history[slot * channels + ch]`
    history: Vec<f64>,
    mask: usize,
    max_lag: usize,
    frames: u64,
    offered: u64,
    since_rebase: usize,
    rejected: u64,
}

impl SlidingCcf {
    /// `channels` channels per frame, the products of each `(x, y)` pair at
    /// each lag in samples (a positive lag pairs `x` with earlier `y`
    /// samples: `R_xy(m)` peaks at `m > 0` when `x` is `y` delayed by `m`;
    /// a rear-wheelset response is the front one delayed, eq 3.14) over
    /// `window` frames. Errors: no pairs or lags, a channel index out of
    /// range, a window shorter than 2 or not longer than the largest |lag|.
    pub fn new(
        window: usize,
        channels: usize,
        pairs: &[(usize, usize)],
        lags: &[i64],
    ) -> Result<Self, SignalError> {
        if window < 2 {
            return Err(SignalError::Length {
                field: "window",
                value: window,
                reason: "a correlation needs at least 2 samples",
            });
        }
        if pairs.is_empty() || lags.is_empty() {
            return Err(SignalError::Length {
                field: if pairs.is_empty() { "pairs" } else { "lags" },
                value: 0,
                reason: "at least one is needed",
            });
        }
        for &(x, y) in pairs {
            for ch in [x, y] {
                if ch >= channels {
                    return Err(SignalError::Channel {
                        channel: ch,
                        channels,
                    });
                }
            }
        }
        let mut max_lag = 0usize;
        for &m in lags {
            let a = m.unsigned_abs();
            if a >= window as u64 {
                return Err(SignalError::LagTooLong {
                    lag: m,
                    lag_abs: a,
                    window,
                });
            }
            max_lag = max_lag.max(a as usize);
        }
        fn index_of(list: &mut Vec<usize>, d: usize) -> usize {
            match list.iter().position(|v| *v == d) {
                Some(i) => i,
                None => {
                    list.push(d);
                    list.len() - 1
                }
            }
        }
        let mut delays: Vec<usize> = Vec::new();
        let mut energy_delays: Vec<usize> = Vec::new();
        let mut terms = Vec::with_capacity(pairs.len() * lags.len());
        for &(x, y) in pairs {
            for &m in lags {
                let a = m.unsigned_abs() as usize;
                let (x_delay, y_delay) = if m >= 0 { (0, a) } else { (a, 0) };
                let slots = [
                    index_of(&mut delays, x_delay) * channels + x,
                    index_of(&mut delays, y_delay) * channels + y,
                    index_of(&mut delays, x_delay + window) * channels + x,
                    index_of(&mut delays, y_delay + window) * channels + y,
                ];
                let energy_slots = [
                    index_of(&mut energy_delays, x_delay),
                    index_of(&mut energy_delays, y_delay),
                ];
                terms.push(ProductTerm {
                    x,
                    y,
                    x_delay,
                    y_delay,
                    slots,
                    energy_slots,
                });
            }
        }
        let slots = (window + max_lag + 1).next_power_of_two();
        let inv_slots = (max_lag + 1).next_power_of_two();
        Ok(Self {
            window,
            channels,
            lags: lags.to_vec(),
            pairs: pairs.to_vec(),
            products: vec![RebasedSum::default(); terms.len()],
            terms,
            energies: vec![RebasedSum::default(); channels],
            values: vec![0.0; delays.len() * channels],
            delays,
            energy_delays,
            inv_ring: vec![f64::NAN; inv_slots * channels],
            inv_mask: inv_slots - 1,
            history: vec![0.0; slots * channels],
            mask: slots - 1,
            max_lag,
            frames: 0,
            offered: 0,
            since_rebase: 0,
            rejected: 0,
        })
    }

    /// Window, frames.
    pub fn window(&self) -> usize {
        self.window
    }

    /// The lags, in the order of the lag index.
    pub fn lags(&self) -> &[i64] {
        &self.lags
    }

    /// The pairs, in the order of the pair index.
    pub fn pairs(&self) -> &[(usize, usize)] {
        &self.pairs
    }

    /// Frames accepted since the start or the last [`SlidingCcf::reset`].
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Frames offered to [`SlidingCcf::push`] in all, accepted or not.
    pub fn offered(&self) -> u64 {
        self.offered
    }

    /// Frames rejected (non-finite) so far.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// `true` once `window + max |lag|` frames are in.
    pub fn is_ready(&self) -> bool {
        self.frames >= (self.window + self.max_lag) as u64
    }

    /// Adds one frame of `channels` values.
    #[inline]
    pub fn push(&mut self, frame: &[f64]) -> Result<(), SignalError> {
        self.offered += 1;
        if frame.len() != self.channels {
            return Err(SignalError::Mismatch {
                what: "frame length and channel count",
                left: frame.len(),
                right: self.channels,
            });
        }
        if let Some(&value) = frame.iter().find(|v| !v.is_finite()) {
            self.rejected += 1;
            return Err(SignalError::NonFinite {
                index: self.offered - 1,
                value,
            });
        }
        let c = self.channels;
        let t = self.frames as usize;
        let mask = self.mask;
        let slot = (t & mask) * c;
        self.history[slot..slot + c].copy_from_slice(frame);
        // gather each channel at each delay once, then every product term
        // reads the small scratch
        for (vals, d) in self.values.chunks_exact_mut(c).zip(&self.delays) {
            let base = (t.wrapping_sub(*d) & mask) * c;
            vals.copy_from_slice(&self.history[base..base + c]);
        }
        let h = &self.history;
        let v = &self.values;
        for (term, sum) in self.terms.iter().zip(self.products.iter_mut()) {
            let [xn, yn, xo, yo] = term.slots;
            sum.step(v[xn] * v[yn], v[xo] * v[yo]);
        }
        let old_slot = (t.wrapping_sub(self.window) & mask) * c;
        for (ch, e) in self.energies.iter_mut().enumerate() {
            let v = h[slot + ch];
            let o = h[old_slot + ch];
            e.step(v * v, o * o);
        }
        self.since_rebase += 1;
        if self.since_rebase == self.window {
            self.since_rebase = 0;
            self.products.iter_mut().for_each(RebasedSum::rebase);
            self.energies.iter_mut().for_each(RebasedSum::rebase);
        }
        let islot = (t & self.inv_mask) * c;
        for (inv, e) in self.inv_ring[islot..islot + c]
            .iter_mut()
            .zip(&self.energies)
        {
            *inv = if e.running > 0.0 {
                1.0 / e.running.sqrt()
            } else {
                f64::NAN
            };
        }
        self.frames += 1;
        Ok(())
    }

    /// `1 / sqrt(Σ x²)` of channel `ch` over the window ending `delay`
    /// frames before the newest.
    #[inline]
    fn inv_energy(&self, ch: usize, delay: usize) -> f64 {
        let t = (self.frames as usize).wrapping_sub(1);
        let slot = t.wrapping_sub(delay) & self.inv_mask;
        self.inv_ring[slot * self.channels + ch]
    }

    /// CCF value `R_xy(m)` of pair `pair` at lag index `lag`, once ready.
    pub fn value(&self, pair: usize, lag: usize) -> Option<f64> {
        if !self.is_ready() || lag >= self.lags.len() {
            return None;
        }
        self.products
            .get(pair * self.lags.len() + lag)
            .map(|s| s.running)
    }

    /// Coefficient `C_xy(m)` of pair `pair` at lag index `lag`, once ready;
    /// `None` also when either energy is zero (a silent channel).
    pub fn coefficient(&self, pair: usize, lag: usize) -> Option<f64> {
        if !self.is_ready() || lag >= self.lags.len() {
            return None;
        }
        let i = pair * self.lags.len() + lag;
        let term = self.terms.get(i)?;
        let c = self.products[i].running
            * self.inv_energy(term.x, term.x_delay)
            * self.inv_energy(term.y, term.y_delay);
        (!c.is_nan()).then_some(c)
    }

    /// All coefficients, pair-major (`out[pair * lags + lag]`); `false` (and
    /// `out` untouched) until ready or if `out` has the wrong length. A
    /// silent channel gives NaN for its entries.
    #[inline]
    pub fn coefficients_into(&self, out: &mut [f64]) -> bool {
        if !self.is_ready() || out.len() != self.terms.len() {
            return false;
        }
        // ring offsets of the energy delays (a handful), computed once
        let mut base = [0usize; 8];
        let newest = (self.frames as usize).wrapping_sub(1);
        let many = self.energy_delays.len() > base.len();
        if !many {
            for (b, d) in base.iter_mut().zip(&self.energy_delays) {
                *b = (newest.wrapping_sub(*d) & self.inv_mask) * self.channels;
            }
        }
        let inv = &self.inv_ring;
        for ((o, term), sum) in out.iter_mut().zip(&self.terms).zip(&self.products) {
            let (ix, iy) = if many {
                (
                    self.inv_energy(term.x, term.x_delay),
                    self.inv_energy(term.y, term.y_delay),
                )
            } else {
                (
                    inv[base[term.energy_slots[0]] + term.x],
                    inv[base[term.energy_slots[1]] + term.y],
                )
            };
            *o = sum.running * ix * iy;
        }
        true
    }

    /// Forgets every frame: readiness is counted afresh; [`Self::offered`]
    /// and [`Self::rejected`] keep counting.
    pub fn reset(&mut self) {
        self.history.iter_mut().for_each(|v| *v = 0.0);
        self.inv_ring.iter_mut().for_each(|v| *v = f64::NAN);
        self.products
            .iter_mut()
            .for_each(|s| *s = RebasedSum::default());
        self.energies
            .iter_mut()
            .for_each(|s| *s = RebasedSum::default());
        self.since_rebase = 0;
        self.frames = 0;
    }
}
