//! Set-ups shared by the noisy-signature tests.

use railfdi_detect::{DetectorConfig, DetectorKind, Frame};
use railfdi_sim::{MakeDetector, Scenario, SignatureRuns};
use railfdi_track::InputVariant;
use railfdi_vehicle::Bogie;

/// The thesis set-up at 50 m/s for `duration_s`: a healthy run and one
/// per corner at 50 % remaining on the leading bogie.
pub(crate) fn runs(duration_s: f64) -> SignatureRuns {
    let scenario = Scenario {
        duration_s,
        ..Scenario::thesis(50.0, InputVariant::Consistent).expect("valid")
    };
    SignatureRuns::simulate(&scenario, Bogie::Leading, &[0.5]).expect("simulates")
}

/// Noise of `share` of each channel's standard deviation on the healthy
/// run, times `weights`.
pub(crate) fn sigma(runs: &SignatureRuns, share: f64, weights: [f64; 3]) -> [f64; 3] {
    let n = runs.healthy.len() as f64;
    let sd = |get: fn(&Frame) -> f64| {
        let mean = runs.healthy.iter().map(get).sum::<f64>() / n;
        (runs
            .healthy
            .iter()
            .map(|f| (get(f) - mean).powi(2))
            .sum::<f64>()
            / n)
            .sqrt()
    };
    [
        weights[0] * share * sd(|f| f.bounce_mps2),
        weights[1] * share * sd(|f| f.pitch_radps2),
        weights[2] * share * sd(|f| f.roll_radps2),
    ]
}

/// `f` given a default detector of each of `kinds`.
pub(crate) fn with_makes<T>(
    kinds: &[DetectorKind],
    f: impl FnOnce(&[&MakeDetector<'_>]) -> T,
) -> T {
    let makes: Vec<_> = kinds
        .iter()
        // the thesis's prefilters: the CCF coefficient behind the notch
        // alone, where white sensor noise moves it most, so what the
        // noise machinery must show is clearest (behind the shipped
        // low-pass the same noise moves it several times less)
        .map(|k| move || k.build_thesis(DetectorConfig::default()))
        .collect();
    let makes: Vec<&MakeDetector<'_>> = makes.iter().map(|m| m as &MakeDetector<'_>).collect();
    f(&makes)
}
