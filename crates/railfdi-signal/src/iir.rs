//! Second-order IIR sections designed from analog prototypes by the
//! bilinear transform, and the thesis's band-stop prefilter (eq 3.24).
//!
//! An analog section `H(s) = (b0 s² + b1 s + b2) / (a0 s² + a1 s + a2)`
//! becomes a digital biquad by `s = K (1 − z⁻¹)/(1 + z⁻¹)` with `K = 2 f_s`
//! (as `scipy.signal.bilinear`) or, prewarped at `ω_p`,
//! `K = ω_p / tan(ω_p / (2 f_s))`, which puts the analog response at `ω_p`
//! exactly at the same digital frequency. The filter runs in direct form I
//! (four state values, five multiplies per sample, no allocation): only one
//! multiply and one subtract sit on the feedback path, which measured 1.3x
//! faster than the transposed direct form II of `scipy.signal.lfilter`
//! (`cargo bench --bench signal`, where that form is the baseline). It
//! agrees with `lfilter` to 2.9e-14 of the peak on the notch fixture and
//! 4.2e-15 on the band-pass one
//! (`cargo test -p railfdi-signal --test fixtures -- --nocapture`).
//!
//! ```
//! use railfdi_signal::iir::Biquad;
//! let mut notch = Biquad::thesis_notch(1000.0)?;
//! // a 10.5 Hz tone is cut by about 26 dB once the filter has settled
//! let fs = 1000.0;
//! let mut peak: f64 = 0.0;
//! for n in 0..4000 {
//!     let x = (2.0 * std::f64::consts::PI * 10.5 * n as f64 / fs).sin();
//!     let y = notch.process(x);
//!     if n > 3000 { peak = peak.max(y.abs()); }
//! }
//! assert!(peak < 0.06);
//! # Ok::<(), railfdi_signal::SignalError>(())
//! ```

use std::f64::consts::PI;

use crate::error::{finite, positive, SignalError};

/// An analog second-order section `(b0 s² + b1 s + b2) / (a0 s² + a1 s + a2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalogSection {
    /// Numerator `[b0, b1, b2]` (s², s, 1).
    pub numerator: [f64; 3],
    /// Denominator `[a0, a1, a2]` (s², s, 1).
    pub denominator: [f64; 3],
}

impl AnalogSection {
    /// Thesis eq 3.24: `(s² + 4.664 s + 4352) / (s² + 93.29 s + 4352)`, a
    /// band-stop centred at `√4352 / 2π = 10.50` Hz, 26 dB deep (eq 3.23
    /// with ω_n² = 4352, 2ζω_n = 93.29, η = 0.05). Its −3 dB edges are
    /// 5.44 and 20.3 Hz; the thesis quotes 7 and 20 Hz (at 7 Hz the gain is
    /// −5.9 dB).
    pub const THESIS_NOTCH: AnalogSection = AnalogSection {
        numerator: [1.0, 4.664, 4352.0],
        denominator: [1.0, 93.29, 4352.0],
    };

    /// Second-order band-pass `ω_b s / (s² + ω_b s + ω_0²)` with
    /// `ω_0² = ω_lo ω_hi` and `ω_b = ω_hi − ω_lo` (edges in Hz, -3 dB).
    pub fn bandpass(low_hz: f64, high_hz: f64) -> Result<Self, SignalError> {
        let lo = 2.0 * PI * positive("low_hz", low_hz)?;
        let hi = 2.0 * PI * positive("high_hz", high_hz)?;
        if hi <= lo {
            return Err(SignalError::NotPositive {
                field: "high_hz - low_hz",
                value: high_hz - low_hz,
            });
        }
        Ok(Self {
            numerator: [0.0, hi - lo, 0.0],
            denominator: [1.0, hi - lo, lo * hi],
        })
    }

    /// Butterworth low-pass of order `2 × sections`, -3 dB at `cutoff_hz`,
    /// as its second-order sections `ω_c² / (s² + (ω_c / Q_k) s + ω_c²)`
    /// with `Q_k = 1 / (2 sin((2k − 1) π / (2n)))`, the least damped
    /// first. Transformed with the prewarp at `cutoff_hz` (as
    /// [`Biquad::lowpass_cascade`] does), the digital cascade is
    /// `scipy.signal.butter(n, cutoff_hz, fs=…, output="sos")` (tested
    /// against it). Errors: a cutoff not positive and finite, or zero or
    /// more than [`Cascade3::MAX_SECTIONS`] sections.
    pub fn butterworth_lowpass(cutoff_hz: f64, sections: usize) -> Result<Vec<Self>, SignalError> {
        let w = 2.0 * PI * positive("cutoff_hz", cutoff_hz)?;
        if sections == 0 || sections > Cascade3::MAX_SECTIONS {
            return Err(SignalError::Length {
                field: "sections",
                value: sections,
                reason: "a cascade has 1 to 3 sections",
            });
        }
        let n = 2 * sections;
        Ok((1..=sections)
            .map(|k| {
                let q = 1.0 / (2.0 * ((2 * k - 1) as f64 * PI / (2 * n) as f64).sin());
                Self {
                    numerator: [0.0, 0.0, w * w],
                    denominator: [1.0, w / q, w * w],
                }
            })
            .collect())
    }

    /// Response at `s = jω`, as (real, imaginary).
    pub fn response(&self, omega_rad_per_s: f64) -> (f64, f64) {
        let w = omega_rad_per_s;
        let [b0, b1, b2] = self.numerator;
        let [a0, a1, a2] = self.denominator;
        let (nr, ni) = (b2 - b0 * w * w, b1 * w);
        let (dr, di) = (a2 - a0 * w * w, a1 * w);
        let d = dr * dr + di * di;
        ((nr * dr + ni * di) / d, (ni * dr - nr * di) / d)
    }

    /// Highest natural frequency of numerator and denominator, Hz
    /// (`√(c2/c0) / 2π` where both are positive).
    fn highest_natural_hz(&self) -> f64 {
        let nat = |c: [f64; 3]| {
            if c[0] != 0.0 && c[2] / c[0] > 0.0 {
                (c[2] / c[0]).sqrt() / (2.0 * PI)
            } else {
                0.0
            }
        };
        nat(self.numerator).max(nat(self.denominator))
    }
}

/// Digital biquad coefficients, normalised so that `a0 = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BiquadCoefficients {
    /// `[b0, b1, b2]`.
    pub b: [f64; 3],
    /// `[1, a1, a2]`.
    pub a: [f64; 3],
}

impl BiquadCoefficients {
    /// Bilinear transform of `section` at sample rate `sample_rate_hz`,
    /// optionally prewarped at `prewarp_hz`. Errors: a non-positive or
    /// non-finite rate, a non-finite coefficient, a zero `a0`, a prewarp or
    /// natural frequency at or above Nyquist, or a section whose digital
    /// `a0` vanishes.
    pub fn bilinear(
        section: &AnalogSection,
        sample_rate_hz: f64,
        prewarp_hz: Option<f64>,
    ) -> Result<Self, SignalError> {
        let fs = positive("sample_rate_hz", sample_rate_hz)?;
        for (i, c) in section.numerator.iter().enumerate() {
            finite(["b0", "b1", "b2"][i], *c)?;
        }
        for (i, c) in section.denominator.iter().enumerate() {
            finite(["a0", "a1", "a2"][i], *c)?;
        }
        if section.denominator == [0.0; 3] {
            return Err(SignalError::NotFinite {
                field: "denominator (all zero)",
                value: 0.0,
            });
        }
        let nyquist = fs / 2.0;
        let above = |what, f: f64| SignalError::AboveNyquist {
            what,
            frequency_hz: f,
            nyquist_hz: nyquist,
            sample_rate_hz: fs,
        };
        let nat = section.highest_natural_hz();
        if nat >= nyquist {
            return Err(above("natural frequency", nat));
        }
        let k = match prewarp_hz {
            None => 2.0 * fs,
            Some(f) => {
                let f = positive("prewarp_hz", f)?;
                if f >= nyquist {
                    return Err(above("prewarp frequency", f));
                }
                let w = 2.0 * PI * f;
                w / (w / (2.0 * fs)).tan()
            }
        };
        let k2 = k * k;
        let digital = |c: [f64; 3]| {
            [
                c[0] * k2 + c[1] * k + c[2],
                2.0 * (c[2] - c[0] * k2),
                c[0] * k2 - c[1] * k + c[2],
            ]
        };
        let b = digital(section.numerator);
        let a = digital(section.denominator);
        if a[0] == 0.0 || !a[0].is_finite() {
            return Err(SignalError::NotFinite {
                field: "digital a0",
                value: a[0],
            });
        }
        Ok(Self {
            b: b.map(|v| v / a[0]),
            a: [1.0, a[1] / a[0], a[2] / a[0]],
        })
    }

    /// Gain `|H(e^{jω/fs})|` at `frequency_hz`.
    pub fn gain(&self, frequency_hz: f64, sample_rate_hz: f64) -> f64 {
        let th = 2.0 * PI * frequency_hz / sample_rate_hz;
        let eval = |c: [f64; 3]| {
            let re = c[0] + c[1] * th.cos() + c[2] * (2.0 * th).cos();
            let im = -c[1] * th.sin() - c[2] * (2.0 * th).sin();
            (re * re + im * im).sqrt()
        };
        eval(self.b) / eval(self.a)
    }
}

/// A streaming biquad (direct form I): coefficients, the last two inputs
/// and the last two outputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    coef: BiquadCoefficients,
    x1: f64,
    x2: f64,
    y1: f64,
    y2: f64,
}

impl Biquad {
    /// A filter with the given coefficients, state zero.
    pub fn new(coef: BiquadCoefficients) -> Self {
        Self {
            coef,
            x1: 0.0,
            x2: 0.0,
            y1: 0.0,
            y2: 0.0,
        }
    }

    /// The analog section by the bilinear transform (no prewarp).
    pub fn from_analog(section: &AnalogSection, sample_rate_hz: f64) -> Result<Self, SignalError> {
        BiquadCoefficients::bilinear(section, sample_rate_hz, None).map(Self::new)
    }

    /// The thesis's band-stop (eq 3.24) at `sample_rate_hz`, bilinear
    /// transform without prewarp, as the thesis's discrete simulation.
    /// Errors if the notch (10.5 Hz) is not below Nyquist.
    pub fn thesis_notch(sample_rate_hz: f64) -> Result<Self, SignalError> {
        Self::from_analog(&AnalogSection::THESIS_NOTCH, sample_rate_hz)
    }

    /// The Butterworth low-pass of [`AnalogSection::butterworth_lowpass`]
    /// at `sample_rate_hz`, each section prewarped at `cutoff_hz` so the
    /// cascade is -3 dB there exactly. Errors as that and as
    /// [`BiquadCoefficients::bilinear`] (a cutoff at or above Nyquist).
    pub fn lowpass_cascade(
        cutoff_hz: f64,
        sections: usize,
        sample_rate_hz: f64,
    ) -> Result<Vec<Self>, SignalError> {
        AnalogSection::butterworth_lowpass(cutoff_hz, sections)?
            .iter()
            .map(|s| {
                BiquadCoefficients::bilinear(s, sample_rate_hz, Some(cutoff_hz)).map(Self::new)
            })
            .collect()
    }

    /// The coefficients.
    pub fn coefficients(&self) -> &BiquadCoefficients {
        &self.coef
    }

    /// One sample in, one out.
    #[inline]
    pub fn process(&mut self, x: f64) -> f64 {
        let BiquadCoefficients { b, a } = self.coef;
        // everything but the a1 y1 term is off the feedback path
        let y = (b[0] * x + b[1] * self.x1 + b[2] * self.x2 - a[2] * self.y2) - a[1] * self.y1;
        self.x2 = self.x1;
        self.x1 = x;
        self.y2 = self.y1;
        self.y1 = y;
        y
    }

    /// Filters `x` in place, continuing from the current state.
    pub fn process_in_place(&mut self, x: &mut [f64]) {
        let BiquadCoefficients { b, a } = self.coef;
        let (mut x1, mut x2, mut y1, mut y2) = (self.x1, self.x2, self.y1, self.y2);
        for v in x.iter_mut() {
            let y = (b[0] * *v + b[1] * x1 + b[2] * x2 - a[2] * y2) - a[1] * y1;
            x2 = x1;
            x1 = *v;
            y2 = y1;
            y1 = y;
            *v = y;
        }
        (self.x1, self.x2, self.y1, self.y2) = (x1, x2, y1, y2);
    }

    /// Filters `input` into `output` (same length), continuing from the
    /// current state.
    pub fn process_into(&mut self, input: &[f64], output: &mut [f64]) -> Result<(), SignalError> {
        if input.len() != output.len() {
            return Err(SignalError::Mismatch {
                what: "biquad input and output",
                left: input.len(),
                right: output.len(),
            });
        }
        output.copy_from_slice(input);
        self.process_in_place(output);
        Ok(())
    }

    /// Zero state.
    pub fn reset(&mut self) {
        (self.x1, self.x2, self.y1, self.y2) = (0.0, 0.0, 0.0, 0.0);
    }
}

/// One biquad design on three channels (bounce, pitch, roll), each with
/// its own state, the states side by side in four lanes (the fourth
/// unused) so that a frame's three outputs are formed together: the same
/// operations, in the same order, as three [`Biquad`]s, so the same bits
/// (tested).
///
/// ```
/// use railfdi_signal::iir::{Biquad, Biquad3};
/// let one = Biquad::thesis_notch(1000.0)?;
/// let (mut three, mut each) = (Biquad3::new(*one.coefficients()), [one; 3]);
/// for n in 0..100 {
///     let x = [(n as f64).sin(), (0.3 * n as f64).cos(), 0.01 * n as f64];
///     let y = three.process(x);
///     for c in 0..3 {
///         assert_eq!(y[c], each[c].process(x[c]));
///     }
/// }
/// # Ok::<(), railfdi_signal::SignalError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad3 {
    coef: BiquadCoefficients,
    x1: [f64; 4],
    x2: [f64; 4],
    y1: [f64; 4],
    y2: [f64; 4],
}

impl Biquad3 {
    /// Three channels through `coef`, states zero.
    pub fn new(coef: BiquadCoefficients) -> Self {
        Self {
            coef,
            x1: [0.0; 4],
            x2: [0.0; 4],
            y1: [0.0; 4],
            y2: [0.0; 4],
        }
    }

    /// The coefficients.
    pub fn coefficients(&self) -> &BiquadCoefficients {
        &self.coef
    }

    /// The state, lane by lane: the last inputs `x[n−1]`, `x[n−2]` and
    /// outputs `y[n−1]`, `y[n−2]` (the fourth lane zero), for a caller
    /// that runs the same recursion over a block in its own registers and
    /// hands the state back with [`set_state`](Self::set_state).
    pub fn state(&self) -> [[f64; 4]; 4] {
        [self.x1, self.x2, self.y1, self.y2]
    }

    /// Sets the state, in [`state`](Self::state)'s order.
    pub fn set_state(&mut self, [x1, x2, y1, y2]: [[f64; 4]; 4]) {
        (self.x1, self.x2, self.y1, self.y2) = (x1, x2, y1, y2);
    }

    /// One frame of the three channels in, one out.
    #[inline(always)]
    pub fn process(&mut self, x: [f64; 3]) -> [f64; 3] {
        let BiquadCoefficients { b, a } = self.coef;
        let x = [x[0], x[1], x[2], 0.0];
        let mut y = [0.0; 4];
        // lane by lane as `Biquad::process`, written over four lanes so
        // that the compiler forms them in one vector
        for c in 0..4 {
            y[c] = (b[0] * x[c] + b[1] * self.x1[c] + b[2] * self.x2[c] - a[2] * self.y2[c])
                - a[1] * self.y1[c];
        }
        self.x2 = self.x1;
        self.x1 = x;
        self.y2 = self.y1;
        self.y1 = y;
        [y[0], y[1], y[2]]
    }

    /// Clears the three states.
    pub fn reset(&mut self) {
        *self = Self::new(self.coef);
    }
}

/// Up to [`MAX_SECTIONS`](Self::MAX_SECTIONS) biquad designs in series on
/// the three channels, each section a [`Biquad3`]: the output of one is
/// the input of the next, so a cascade is the same bits as its sections
/// one after another (tested). `Copy`, with no allocation, for a caller
/// that keeps its state in locals over a loop.
///
/// ```
/// use railfdi_signal::iir::{Biquad, Cascade3};
/// let mut sections = vec![Biquad::thesis_notch(1000.0)?];
/// sections.extend(Biquad::lowpass_cascade(80.0, 2, 1000.0)?);
/// let coefficients: Vec<_> = sections.iter().map(|s| *s.coefficients()).collect();
/// let mut cascade = Cascade3::new(&coefficients)?;
/// assert_eq!(cascade.len(), 3);
/// // the DC gain of a notch and a low-pass is one
/// let mut y = [0.0; 3];
/// for _ in 0..5000 {
///     y = cascade.process([1.0, 2.0, -1.0]);
/// }
/// assert!((y[1] - 2.0).abs() < 1e-9);
/// # Ok::<(), railfdi_signal::SignalError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cascade3 {
    sections: [Biquad3; Cascade3::MAX_SECTIONS],
    len: usize,
}

impl Cascade3 {
    /// Most sections a cascade holds.
    pub const MAX_SECTIONS: usize = 3;

    /// The sections `coefficients` in order, states zero. Errors if there
    /// are none or more than [`MAX_SECTIONS`](Self::MAX_SECTIONS).
    pub fn new(coefficients: &[BiquadCoefficients]) -> Result<Self, SignalError> {
        if coefficients.is_empty() || coefficients.len() > Self::MAX_SECTIONS {
            return Err(SignalError::Length {
                field: "sections",
                value: coefficients.len(),
                reason: "a cascade has 1 to 3 sections",
            });
        }
        let identity = BiquadCoefficients {
            b: [1.0, 0.0, 0.0],
            a: [1.0, 0.0, 0.0],
        };
        let mut sections = [Biquad3::new(identity); Self::MAX_SECTIONS];
        for (s, c) in sections.iter_mut().zip(coefficients) {
            *s = Biquad3::new(*c);
        }
        Ok(Self {
            sections,
            len: coefficients.len(),
        })
    }

    /// How many sections.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Never: a cascade has at least one section.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The sections, in order.
    pub fn sections(&self) -> &[Biquad3] {
        &self.sections[..self.len]
    }

    /// The sections, in order, mutable (to hand state in and out).
    pub fn sections_mut(&mut self) -> &mut [Biquad3] {
        &mut self.sections[..self.len]
    }

    /// One frame of the three channels through every section.
    #[inline(always)]
    pub fn process(&mut self, mut x: [f64; 3]) -> [f64; 3] {
        for s in &mut self.sections[..self.len] {
            x = s.process(x);
        }
        x
    }

    /// Clears every section's state.
    pub fn reset(&mut self) {
        for s in &mut self.sections[..self.len] {
            s.reset();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three channels side by side give three biquads' bits, for a notch
    /// and a band-pass, across a reset.
    #[test]
    fn three_lanes_are_three_biquads() {
        let band = AnalogSection::bandpass(0.5, 60.0).expect("valid");
        for one in [
            Biquad::thesis_notch(1000.0).expect("valid"),
            Biquad::from_analog(&band, 1000.0).expect("valid"),
        ] {
            let mut three = Biquad3::new(*one.coefficients());
            let mut each = [one; 3];
            let mut state = 7u64;
            for n in 0..3000 {
                if n == 1700 {
                    three.reset();
                    each.iter_mut().for_each(Biquad::reset);
                }
                let mut x = [0.0; 3];
                for v in &mut x {
                    state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
                    *v = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                }
                let y = three.process(x);
                for c in 0..3 {
                    assert_eq!(y[c].to_bits(), each[c].process(x[c]).to_bits());
                }
            }
        }
    }

    /// A cascade is its sections one after another, to the bit, across a
    /// reset; the Butterworth cascade is -3 dB at its cutoff.
    #[test]
    fn a_cascade_is_its_sections_in_series() {
        let mut designs = vec![Biquad::thesis_notch(1000.0).expect("valid")];
        designs.extend(Biquad::lowpass_cascade(60.0, 2, 1000.0).expect("valid"));
        let coefficients: Vec<_> = designs.iter().map(|d| *d.coefficients()).collect();
        let gain: f64 = coefficients[1..]
            .iter()
            .map(|c| c.gain(60.0, 1000.0))
            .product();
        assert!((gain - 0.5f64.sqrt()).abs() < 1e-12, "{gain}");
        let mut cascade = Cascade3::new(&coefficients).expect("valid");
        let mut each: Vec<[Biquad; 3]> = designs.iter().map(|d| [*d; 3]).collect();
        for n in 0..2000 {
            if n == 1500 {
                cascade.reset();
                each.iter_mut().flatten().for_each(Biquad::reset);
            }
            let x = [(n as f64).sin(), (0.3 * n as f64).cos(), 0.01 * n as f64];
            let y = cascade.process(x);
            for c in 0..3 {
                let want = each.iter_mut().fold(x[c], |v, s| s[c].process(v));
                assert_eq!(y[c].to_bits(), want.to_bits());
            }
        }
        assert!(Cascade3::new(&[]).is_err());
        assert!(Cascade3::new(&[coefficients[0]; 4]).is_err());
        assert!(AnalogSection::butterworth_lowpass(60.0, 0).is_err());
        assert!(Biquad::lowpass_cascade(600.0, 2, 1000.0).is_err());
    }

    /// A state handed out and set on another filter of the same design
    /// continues the first one's output to the last bit.
    #[test]
    fn a_state_set_elsewhere_continues_the_filter() {
        let c = *Biquad::thesis_notch(1000.0).expect("valid").coefficients();
        let x = |n: usize| [(n as f64).sin(), (0.3 * n as f64).cos(), 0.01 * n as f64];
        let mut first = Biquad3::new(c);
        for n in 0..50 {
            first.process(x(n));
        }
        let mut second = Biquad3::new(c);
        second.set_state(first.state());
        assert_eq!(second, first);
        for n in 50..100 {
            assert_eq!(second.process(x(n)), first.process(x(n)));
        }
        assert_ne!(Biquad3::new(c).state(), first.state());
    }

    #[test]
    fn notch_gain_at_dc_centre_and_edges() {
        let c = *Biquad::thesis_notch(1000.0).expect("valid").coefficients();
        assert!((c.gain(0.0, 1000.0) - 1.0).abs() < 1e-12);
        // analog depth at ω_n is η = 4.664 / 93.29 = 0.05 (−26 dB); the
        // bilinear transform moves the centre by (10.5 / 1000)² relative
        let centre = (4352f64).sqrt() / (2.0 * PI);
        let g = c.gain(centre, 1000.0);
        assert!((g - 4.664 / 93.29).abs() < 2e-3, "{g}");
        // -3 dB edges of the analog band-stop: ω² − ω_n² = ±93.29 ω
        for edge in [
            (-93.29 + (93.29f64.powi(2) + 4.0 * 4352.0).sqrt()) / 2.0,
            (93.29 + (93.29f64.powi(2) + 4.0 * 4352.0).sqrt()) / 2.0,
        ] {
            let (re, im) = AnalogSection::THESIS_NOTCH.response(edge);
            // |H|² = (1 + η²)/2 there, η = 0.05
            let want = ((1.0 + (4.664f64 / 93.29).powi(2)) / 2.0).sqrt();
            assert!((re.hypot(im) - want).abs() < 1e-12);
        }
        let lo = (-93.29 + (93.29f64.powi(2) + 4.0 * 4352.0).sqrt()) / 2.0 / (2.0 * PI);
        assert!((lo - 5.435).abs() < 0.001, "{lo}");
    }

    #[test]
    fn prewarp_pins_the_notch_centre() {
        let centre = (4352f64).sqrt() / (2.0 * PI);
        let fs = 60.0; // coarse, so the unwarped notch is visibly off
        let plain =
            BiquadCoefficients::bilinear(&AnalogSection::THESIS_NOTCH, fs, None).expect("valid");
        let warped = BiquadCoefficients::bilinear(&AnalogSection::THESIS_NOTCH, fs, Some(centre))
            .expect("valid");
        let analog = 4.664 / 93.29;
        assert!((warped.gain(centre, fs) - analog).abs() < 1e-9);
        assert!((plain.gain(centre, fs) - analog).abs() > 1e-3);
    }

    #[test]
    fn streaming_equals_batch() {
        let x: Vec<f64> = (0..1000).map(|i| ((i * 37) % 101) as f64 - 50.0).collect();
        let mut a = Biquad::thesis_notch(1000.0).expect("valid");
        let mut b = a;
        let streamed: Vec<f64> = x.iter().map(|v| a.process(*v)).collect();
        let mut batch = x.clone();
        b.process_in_place(&mut batch[..400]);
        b.process_in_place(&mut batch[400..]);
        assert_eq!(streamed, batch);
    }

    #[test]
    fn bad_designs_are_named() {
        assert!(matches!(
            Biquad::thesis_notch(20.0),
            Err(SignalError::AboveNyquist {
                what: "natural frequency",
                ..
            })
        ));
        assert!(matches!(
            Biquad::thesis_notch(0.0),
            Err(SignalError::NotPositive {
                field: "sample_rate_hz",
                ..
            })
        ));
        let bad = AnalogSection {
            numerator: [1.0, f64::NAN, 1.0],
            denominator: [1.0, 1.0, 1.0],
        };
        assert!(matches!(
            Biquad::from_analog(&bad, 100.0),
            Err(SignalError::NotFinite { field: "b1", .. })
        ));
        assert!(matches!(
            BiquadCoefficients::bilinear(&AnalogSection::THESIS_NOTCH, 100.0, Some(60.0)),
            Err(SignalError::AboveNyquist {
                what: "prewarp frequency",
                ..
            })
        ));
    }
}
