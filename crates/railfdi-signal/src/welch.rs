//! Welch's averaged-periodogram estimate of a one-sided power spectral
//! density, with the conventions of `scipy.signal.welch` (periodic Hann
//! window, `scaling = "density"`, one-sided, mean over segments).

use std::f64::consts::PI;

use realfft::num_complex::Complex;
use realfft::RealFftPlanner;

use crate::error::{positive, SignalError};

/// What is removed from each segment before windowing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Detrend {
    /// Nothing.
    None,
    /// The segment mean (SciPy's default, `"constant"`).
    #[default]
    Mean,
    /// The least-squares straight line (`"linear"`).
    Linear,
}

/// Settings of a Welch estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WelchConfig {
    /// Sample rate of the signal, Hz (or samples per metre for a profile
    /// in distance: the frequencies are then in cycles per metre).
    pub sample_rate_hz: f64,
    /// Samples per segment (`nperseg`), at least 2.
    pub segment_len: usize,
    /// Samples shared by consecutive segments (`noverlap`), below
    /// `segment_len`.
    pub overlap: usize,
    /// Detrending of each segment.
    pub detrend: Detrend,
}

impl WelchConfig {
    /// Half-overlapping segments of `segment_len` samples, mean removed.
    pub fn new(sample_rate_hz: f64, segment_len: usize) -> Self {
        Self {
            sample_rate_hz,
            segment_len,
            overlap: segment_len / 2,
            detrend: Detrend::Mean,
        }
    }
}

/// A one-sided density estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Psd {
    /// Bin frequencies `k fs / segment_len`, `k = 0..=segment_len/2`, Hz.
    pub frequency_hz: Vec<f64>,
    /// Density in (signal unit)² per Hz; its sum times the resolution is
    /// the signal's (windowed) variance.
    pub density: Vec<f64>,
    /// Number of segments averaged.
    pub segments: usize,
}

impl Psd {
    /// Bin spacing, Hz.
    pub fn resolution_hz(&self) -> f64 {
        self.frequency_hz.get(1).copied().unwrap_or(0.0)
    }

    /// Mean density over the bins with `low <= f < high` (Hz), and how many
    /// bins that was; `None` if no bin falls in the range.
    pub fn band_mean(&self, low_hz: f64, high_hz: f64) -> Option<(f64, usize)> {
        let mut sum = 0.0;
        let mut n = 0;
        for (f, d) in self.frequency_hz.iter().zip(&self.density) {
            if *f >= low_hz && *f < high_hz {
                sum += d;
                n += 1;
            }
        }
        (n > 0).then(|| (sum / n as f64, n))
    }
}

/// Welch estimate of the one-sided density of `x`.
///
/// Errors: a sample rate that is not finite and positive, a segment shorter
/// than 2 samples or longer than the signal, an overlap not below the
/// segment length, or a non-finite sample (reported with its index).
pub fn welch(x: &[f64], config: &WelchConfig) -> Result<Psd, SignalError> {
    let mut segments = Segments::new(x.len(), config)?;
    check_finite(x)?;
    let mut acc = vec![0.0; segments.bins()];
    let count = segments.each(x, |_, spectrum| {
        for (a, c) in acc.iter_mut().zip(spectrum) {
            *a += c.norm_sqr();
        }
    })?;
    let scale = segments.scale(count);
    let density = acc
        .iter()
        .enumerate()
        .map(|(k, a)| a * scale * segments.one_sided(k))
        .collect();
    Ok(Psd {
        frequency_hz: segments.frequencies(),
        density,
        segments: count,
    })
}

/// A one-sided cross-spectral density estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossPsd {
    /// Bin frequencies, Hz, as [`Psd::frequency_hz`].
    pub frequency_hz: Vec<f64>,
    /// `P_xy = E[conj(X) Y]` per Hz, in (x unit)(y unit)/Hz.
    pub density: Vec<Complex<f64>>,
    /// Number of segments averaged.
    pub segments: usize,
}

/// Welch estimate of the one-sided cross-spectral density of `x` and `y`
/// (the same length), with the conventions of `scipy.signal.csd`:
/// `P_xy = conj(X) Y` scaled as [`welch`] scales `|X|²`, so `P_xx` is the
/// density of `x`. If `y = h * x` (a filter of response `H`), `P_xy = H
/// P_xx`.
///
/// Errors: those of [`welch`], or `x` and `y` of different lengths.
pub fn csd(x: &[f64], y: &[f64], config: &WelchConfig) -> Result<CrossPsd, SignalError> {
    if x.len() != y.len() {
        return Err(SignalError::Length {
            field: "y",
            value: y.len(),
            reason: "must be as long as x",
        });
    }
    let mut segments = Segments::new(x.len(), config)?;
    check_finite(x)?;
    check_finite(y)?;
    let mut xs = Vec::new();
    segments.each(x, |_, spectrum| xs.extend_from_slice(spectrum))?;
    let bins = segments.bins();
    let mut acc = vec![Complex::new(0.0, 0.0); bins];
    let count = segments.each(y, |i, spectrum| {
        let xi = &xs[i * bins..(i + 1) * bins];
        for ((a, cx), cy) in acc.iter_mut().zip(xi).zip(spectrum) {
            *a += cx.conj() * cy;
        }
    })?;
    let scale = segments.scale(count);
    let density = acc
        .iter()
        .enumerate()
        .map(|(k, a)| a * (scale * segments.one_sided(k)))
        .collect();
    Ok(CrossPsd {
        frequency_hz: segments.frequencies(),
        density,
        segments: count,
    })
}

fn check_finite(x: &[f64]) -> Result<(), SignalError> {
    match x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, &value)) => Err(SignalError::NonFinite {
            index: index as u64,
            value,
        }),
        None => Ok(()),
    }
}

/// The segmentation of a signal: window, FFT and scratch.
struct Segments {
    fs: f64,
    n: usize,
    step: usize,
    detrend: Detrend,
    window: Vec<f64>,
    window_power: f64,
    fft: std::sync::Arc<dyn realfft::RealToComplex<f64>>,
    input: Vec<f64>,
    spectrum: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
}

impl Segments {
    fn new(len: usize, config: &WelchConfig) -> Result<Self, SignalError> {
        let fs = positive("sample_rate_hz", config.sample_rate_hz)?;
        let n = config.segment_len;
        if n < 2 {
            return Err(SignalError::Length {
                field: "segment_len",
                value: n,
                reason: "a segment needs at least 2 samples",
            });
        }
        if n > len {
            return Err(SignalError::Length {
                field: "segment_len",
                value: n,
                reason: "longer than the signal",
            });
        }
        if config.overlap >= n {
            return Err(SignalError::Length {
                field: "overlap",
                value: config.overlap,
                reason: "must be below segment_len",
            });
        }
        // periodic Hann, as scipy.signal.get_window("hann", n)
        let window: Vec<f64> = (0..n)
            .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / n as f64).cos())
            .collect();
        let window_power = window.iter().map(|w| w * w).sum();
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
        Ok(Self {
            fs,
            n,
            step: n - config.overlap,
            detrend: config.detrend,
            window,
            window_power,
            input: fft.make_input_vec(),
            spectrum: fft.make_output_vec(),
            scratch: fft.make_scratch_vec(),
            fft,
        })
    }

    fn bins(&self) -> usize {
        self.n / 2 + 1
    }

    /// Each segment's windowed spectrum, in order, to `f` with its index;
    /// the number of segments.
    fn each(
        &mut self,
        x: &[f64],
        mut f: impl FnMut(usize, &[Complex<f64>]),
    ) -> Result<usize, SignalError> {
        let (n, mut start, mut count) = (self.n, 0, 0);
        while start + n <= x.len() {
            self.input.copy_from_slice(&x[start..start + n]);
            detrend(&mut self.input, self.detrend);
            for (v, w) in self.input.iter_mut().zip(&self.window) {
                *v *= w;
            }
            self.fft
                .process_with_scratch(&mut self.input, &mut self.spectrum, &mut self.scratch)
                .map_err(|_| SignalError::Length {
                    field: "segment_len",
                    value: n,
                    reason: "FFT buffer mismatch",
                })?;
            f(count, &self.spectrum);
            count += 1;
            start += self.step;
        }
        Ok(count)
    }

    fn scale(&self, segments: usize) -> f64 {
        1.0 / (self.fs * self.window_power * segments as f64)
    }

    /// 2 for a bin with a negative-frequency twin (one-sided), else 1.
    fn one_sided(&self, k: usize) -> f64 {
        let last = self.bins() - 1;
        if k != 0 && !(self.n.is_multiple_of(2) && k == last) {
            2.0
        } else {
            1.0
        }
    }

    fn frequencies(&self) -> Vec<f64> {
        (0..self.bins())
            .map(|k| k as f64 * self.fs / self.n as f64)
            .collect()
    }
}

fn detrend(x: &mut [f64], how: Detrend) {
    let n = x.len() as f64;
    match how {
        Detrend::None => {}
        Detrend::Mean => {
            let mean = x.iter().sum::<f64>() / n;
            x.iter_mut().for_each(|v| *v -= mean);
        }
        Detrend::Linear => {
            // least squares on t = i - (n-1)/2, so the two unknowns decouple
            let c = (n - 1.0) / 2.0;
            let mean = x.iter().sum::<f64>() / n;
            let (mut stt, mut sty) = (0.0, 0.0);
            for (i, v) in x.iter().enumerate() {
                let t = i as f64 - c;
                stt += t * t;
                sty += t * v;
            }
            let slope = if stt > 0.0 { sty / stt } else { 0.0 };
            for (i, v) in x.iter_mut().enumerate() {
                *v -= mean + slope * (i as f64 - c);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parseval_for_a_tone_on_a_bin() {
        // amplitude 2 at bin 10 of 128: variance 2, all in a Hann main lobe
        let n = 128;
        let fs = 64.0;
        let x: Vec<f64> = (0..n * 8)
            .map(|i| 2.0 * (2.0 * PI * 10.0 * i as f64 / n as f64).cos())
            .collect();
        let p = welch(&x, &WelchConfig::new(fs, n)).expect("valid");
        let total: f64 = p.density.iter().sum::<f64>() * p.resolution_hz();
        assert!((total - 2.0).abs() < 1e-9, "{total}");
        assert_eq!(p.segments, 15);
        // Hann spreads a bin-centred tone over bins 9, 10, 11 in 1:4:1 power
        assert!((p.density[10] / p.density[9] - 4.0).abs() < 1e-9);
    }

    #[test]
    fn linear_detrend_removes_a_ramp() {
        let x: Vec<f64> = (0..512).map(|i| 3.0 + 0.1 * i as f64).collect();
        let cfg = WelchConfig {
            detrend: Detrend::Linear,
            ..WelchConfig::new(1.0, 64)
        };
        let p = welch(&x, &cfg).expect("valid");
        assert!(p.density.iter().all(|d| d.abs() < 1e-20));
    }

    #[test]
    fn bad_input_is_named() {
        let x = [0.0; 10];
        assert!(matches!(
            welch(&x, &WelchConfig::new(0.0, 4)),
            Err(SignalError::NotPositive {
                field: "sample_rate_hz",
                ..
            })
        ));
        assert!(matches!(
            welch(&x, &WelchConfig::new(1.0, 11)),
            Err(SignalError::Length {
                field: "segment_len",
                value: 11,
                ..
            })
        ));
        let y = [0.0, 1.0, f64::NAN, 0.0];
        assert!(matches!(
            welch(&y, &WelchConfig::new(1.0, 2)),
            Err(SignalError::NonFinite { index: 2, .. })
        ));
    }
}
