//! Signal processing for bogie-frame accelerations (thesis 3.3-3.6, 5.2).
//!
//! Streaming kernels take one sample or frame at a time, allocate nothing
//! per sample and do O(1) work per sample; each has a batch form.
//!
//! * [`iir`]: biquads from analog sections by the bilinear transform, the
//!   thesis band-stop (eq 3.24), a band-pass.
//! * [`sliding`]: sliding mean, variance, RMS (eq 5.16-5.19), drift-free.
//! * [`ccf`]: running CCF values and coefficients at chosen lags and pairs
//!   (eq 3.13, 3.42-3.44), drift-free; [`ccf::BogieCcf`] is the fixed
//!   bounce/pitch/roll × (−T, 0, +T) kernel of the thesis, 60 M frames/s.
//! * [`correlate`]: full cross-correlation by FFT, and directly.
//! * [`rv`]: relative variance with front/rear alignment (eq 5.20-5.23).
//! * [`resample`]: time to distance resampling at varying speed.
//! * [`welch`]: Welch PSD estimate, SciPy's conventions.
//!
//! Non-finite input: streaming kernels reject the sample or frame with
//! [`SignalError::NonFinite`] (giving its index among all samples offered)
//! and leave their state as it was, so no window is ever poisoned; the
//! caller decides whether that is a gap (reset) or a value to substitute.
//! Batch functions reject the whole input.
//!
//! ```
//! use railfdi_signal::ccf::SlidingCcf;
//! use railfdi_signal::iir::Biquad;
//! // thesis scheme: notch each channel, then running CCF coefficients of
//! // bounce/pitch at lags -50, 0, +50 over 2 s at 1 kHz
//! let mut notch = [Biquad::thesis_notch(1000.0)?; 2];
//! let mut ccf = SlidingCcf::new(2000, 2, &[(0, 1)], &[-50, 0, 50])?;
//! for n in 0..2100 {
//!     let t = n as f64 / 1000.0;
//!     let frame = [(40.0 * t).sin(), (40.0 * t).cos()];
//!     ccf.push(&[notch[0].process(frame[0]), notch[1].process(frame[1])])?;
//! }
//! let c0 = ccf.coefficient(0, 1).unwrap();
//! assert!(c0.abs() < 0.2); // sine and cosine: uncorrelated at lag 0
//! # Ok::<(), railfdi_signal::SignalError>(())
//! ```

pub mod ccf;
pub mod correlate;
mod error;
pub mod iir;
pub mod resample;
pub mod rv;
pub mod sliding;
pub mod welch;

pub use error::SignalError;
