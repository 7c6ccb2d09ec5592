//! Generated profiles against their target spectra, in distance and in time.
//!
//! `cargo test -p railfdi-track --test spectra -- --nocapture` prints the
//! worst deviation of each case.

mod common;

use std::f64::consts::PI;

use common::{band_variance, integrate, worst_db};
use railfdi_signal::welch::{welch, Detrend, WelchConfig};
use railfdi_track::psd::SPECTRUM_NAMES;
use railfdi_track::{
    FraClass, Generator, InputVariant, ProfileConfig, Rail, SpeedProfile, TrackInput,
    TrackSpectrum, WavelengthBand,
};
use railfdi_vehicle::CheckedParams;

const SEGMENT: usize = 1 << 16;
const POINTS: usize = 1 << 20;

fn cases() -> Vec<(String, ProfileConfig)> {
    let mut out = Vec::new();
    for name in SPECTRUM_NAMES {
        let s = TrackSpectrum::from_name(name).expect("built-in");
        for g in Generator::ALL {
            let cfg = ProfileConfig {
                seed: 100 + out.len() as u64,
                ..ProfileConfig::new(s.clone(), g)
            };
            if cfg.validate().is_ok() {
                out.push((format!("{name}/{}", g.name()), cfg));
            }
        }
    }
    out
}

/// Welch in distance of the left rail, as a density per cycle/m.
fn distance_psd(cfg: &ProfileConfig) -> railfdi_signal::welch::Psd {
    let length = (POINTS - 1) as f64 * cfg.spacing_m;
    let p = cfg.generate(0.0, length).expect("valid");
    assert_eq!(p.len(), POINTS);
    let w = WelchConfig {
        detrend: Detrend::Linear,
        ..WelchConfig::new(1.0 / cfg.spacing_m, SEGMENT)
    };
    welch(&p.left.elevation_m, &w).expect("valid")
}

#[test]
fn every_generator_reproduces_its_target_within_1_db_over_the_band() {
    for (name, cfg) in cases() {
        let psd = distance_psd(&cfg);
        let (lo, hi) = cfg.band.wavenumbers_rad_per_m();
        // per cycle/m: S_f(f) = 2π S_Ω(2π f)
        let target = |f: f64| 2.0 * PI * cfg.target_density(2.0 * PI * f).expect("valid");
        let (db, at) = worst_db(&psd, target, lo / (2.0 * PI), hi / (2.0 * PI), 3, 16);
        println!(
            "{name:>20}: worst {db:+.3} dB at {:.3} rad/m",
            2.0 * PI * at
        );
        assert!(db.abs() < 1.0, "{name}: {db} dB at {at} cycles/m");
    }
}

#[test]
fn targets_follow_the_nominal_spectra_within_1_db() {
    for (name, cfg) in cases() {
        let (lo, mut hi) = cfg.band.wavenumbers_rad_per_m();
        if cfg.generator == Generator::Thesis
            && matches!(cfg.spectrum, TrackSpectrum::Thesis { .. })
        {
            // its first-order low-pass sits at the band's top
            hi /= 2.2;
        }
        for i in 0..=200 {
            let w = lo * (hi / lo).powf(i as f64 / 200.0);
            let db = 10.0
                * (cfg.target_density(w).expect("valid")
                    / cfg.spectrum.density_distance(w).expect("valid"))
                .log10();
            assert!(db.abs() < 1.0, "{name}: {db} dB at {w} rad/m");
        }
    }
}

#[test]
fn band_variance_is_within_5_percent_of_the_integral() {
    for (name, cfg) in cases() {
        let (lo, hi) = cfg.band.wavenumbers_rad_per_m();
        let want = integrate(|w| cfg.target_density(w).expect("valid"), lo, hi);
        let length = (POINTS - 1) as f64 * cfg.spacing_m;
        let got = if cfg.generator == Generator::Spectral {
            // the record is one whole period: its variance is the band's
            let p = cfg.generate(0.0, length).expect("valid");
            let z = &p.left.elevation_m;
            let mean = z.iter().sum::<f64>() / z.len() as f64;
            z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / z.len() as f64
        } else {
            // in-band part of each record's Hann periodogram, averaged over
            // 16 seeds: most of the band's variance sits in the few hundred
            // bins near its long-wavelength end, so one 26 km record has a
            // standard error of about 6 %
            let seeds = 16;
            let w = WelchConfig {
                detrend: Detrend::Linear,
                ..WelchConfig::new(1.0 / cfg.spacing_m, POINTS)
            };
            let in_band = |seed| {
                let p = ProfileConfig {
                    seed: cfg.seed * 1000 + seed,
                    ..cfg.clone()
                }
                .generate(0.0, length)
                .expect("valid");
                let psd = welch(&p.left.elevation_m, &w).expect("valid");
                band_variance(&psd, lo / (2.0 * PI), hi / (2.0 * PI))
            };
            // the odd seeds on a second thread: the records are long
            let (odd, even) = std::thread::scope(|scope| {
                let odd = scope.spawn(|| (1..seeds).step_by(2).map(in_band).sum::<f64>());
                let even = (0..seeds).step_by(2).map(in_band).sum::<f64>();
                (odd.join().expect("generates"), even)
            });
            (even + odd) / seeds as f64
        };
        let err = got / want - 1.0;
        println!(
            "{name:>20}: band variance {got:.4e} m², target {want:.4e} m², {:+.2} %",
            100.0 * err
        );
        assert!(err.abs() < 0.05, "{name}: {got} vs {want}");
        if cfg.generator == Generator::Spectral {
            let exact = cfg.spectrum.variance_m2(lo, hi).expect("valid");
            assert!((got / exact - 1.0).abs() < 1e-9, "{name}: {got} vs {exact}");
        }
    }
}

#[test]
fn time_domain_density_is_the_distance_density_over_speed() {
    let params = CheckedParams::default();
    let profile = ProfileConfig {
        band: WavelengthBand {
            shortest_m: 0.5,
            longest_m: 50.0,
        },
        ..ProfileConfig::new(TrackSpectrum::Fra(FraClass::Class4), Generator::Spectral)
    };
    let fs = 1000.0;
    let mut levels = Vec::new();
    for v in [25.0, 50.0] {
        let track = TrackInput {
            profile: profile.clone(),
            speed: SpeedProfile::Constant { speed_mps: v },
            sample_rate_hz: fs,
            variant: InputVariant::Consistent,
        };
        let run = track.generate(&params, 1 << 18).expect("valid");
        let z: Vec<f64> = run.inputs.iter().map(|w| w.displacement_m[0]).collect();
        let psd = welch(
            &z,
            &WelchConfig {
                detrend: Detrend::Linear,
                ..WelchConfig::new(fs, 1 << 14)
            },
        )
        .expect("valid");
        let (lo, hi) = profile.band.wavenumbers_rad_per_m();
        // per Hz: S_f(f) = 2π S_ω(2π f) = 2π S_Ω(2π f / V) / V
        let target =
            |f: f64| 2.0 * PI * profile.target_density(2.0 * PI * f / v).expect("valid") / v;
        let (db, at) = worst_db(
            &psd,
            target,
            v * lo / (2.0 * PI),
            v * hi / (2.0 * PI),
            3,
            16,
        );
        println!("{v} m/s: worst {db:+.3} dB at {at:.2} Hz");
        assert!(db.abs() < 1.0, "{v} m/s: {db} dB at {at} Hz");
        // the level at one wavelength (5 m) in time
        let f5 = v / 5.0;
        let (est, _) = psd.band_mean(0.9 * f5, 1.1 * f5).expect("bins");
        levels.push(est);
    }
    // same wavelength, twice the speed: S(ω) = S(Ω)/V halves the density
    let ratio = levels[0] / levels[1];
    println!("density ratio at 5 m wavelength, 25 vs 50 m/s: {ratio:.3}");
    assert!((ratio / 2.0 - 1.0).abs() < 0.15, "{ratio}");
}

#[test]
fn profile_sampling_interpolates_between_grid_points() {
    // a profile sampled at its own grid points returns the grid values
    let cfg = ProfileConfig::new(
        TrackSpectrum::Fra(FraClass::Class2),
        Generator::ShapingFilter,
    );
    let p = cfg.generate(-10.0, 100.0).expect("valid");
    for i in [0usize, 17, 1000, p.len() - 1] {
        let x = p.start_m + i as f64 * p.spacing_m;
        let s = p.sample(Rail::Right, x).expect("inside");
        assert!((s.elevation_m - p.right.elevation_m[i]).abs() < 1e-15);
        assert!((s.slope - p.right.slope[i]).abs() < 1e-12);
    }
    // midpoints: the Hermite value is close to the average of neighbours
    // and its slope integrates back to the elevation change
    let i = 500;
    let x0 = p.start_m + i as f64 * p.spacing_m;
    let n = 64;
    let h = p.spacing_m / n as f64;
    let mut z = p.left.elevation_m[i];
    for k in 0..n {
        let a = p
            .sample(Rail::Left, x0 + k as f64 * h)
            .expect("inside")
            .slope;
        let b = p
            .sample(Rail::Left, x0 + (k as f64 + 0.5) * h)
            .expect("inside")
            .slope;
        let c = p
            .sample(Rail::Left, x0 + (k + 1) as f64 * h)
            .expect("inside")
            .slope;
        z += h / 6.0 * (a + 4.0 * b + c);
    }
    assert!((z - p.left.elevation_m[i + 1]).abs() < 1e-12 * p.left.elevation_m[i].abs().max(1e-3));
    assert!(p.sample(Rail::Left, p.end_m() + 0.01).is_err());
}

#[test]
fn cross_level_option_gives_both_spectra() {
    let cfg = ProfileConfig {
        rails: railfdi_track::RailPair::CrossLevel {
            spectrum: TrackSpectrum::Fra(FraClass::Class6),
            coherence: 0.0,
        },
        seed: 5,
        ..ProfileConfig::new(TrackSpectrum::Fra(FraClass::Class3), Generator::Spectral)
    };
    let length = (POINTS - 1) as f64 * cfg.spacing_m;
    let p = cfg.generate(0.0, length).expect("valid");
    let (lo, hi) = cfg.band.wavenumbers_rad_per_m();
    let w = WelchConfig {
        detrend: Detrend::Linear,
        ..WelchConfig::new(1.0 / cfg.spacing_m, SEGMENT)
    };
    let diff: Vec<f64> = p
        .left
        .elevation_m
        .iter()
        .zip(&p.right.elevation_m)
        .map(|(l, r)| l - r)
        .collect();
    let mean: Vec<f64> = p
        .left
        .elevation_m
        .iter()
        .zip(&p.right.elevation_m)
        .map(|(l, r)| 0.5 * (l + r))
        .collect();
    for (name, x, density) in [
        ("cross-level", &diff, TrackSpectrum::Fra(FraClass::Class6)),
        ("mean", &mean, TrackSpectrum::Fra(FraClass::Class3)),
    ] {
        let psd = welch(x, &w).expect("valid");
        let target = |f: f64| 2.0 * PI * density.density_distance(2.0 * PI * f).expect("valid");
        let (db, at) = worst_db(&psd, target, lo / (2.0 * PI), hi / (2.0 * PI), 3, 16);
        println!("{name}: worst {db:+.3} dB at {:.3} rad/m", 2.0 * PI * at);
        assert!(db.abs() < 1.0, "{name}: {db} dB");
    }
    let c = cfg.cross_level_density(1.0).expect("valid");
    assert_eq!(
        c,
        TrackSpectrum::Fra(FraClass::Class6)
            .density_distance(1.0)
            .expect("valid")
    );
}

#[test]
fn spectral_profiles_do_not_depend_on_what_the_thread_generated_before() {
    // the spectral generator keeps FFT plans and bin amplitudes per
    // thread: profiles of several spectra, bands and spacings generated
    // in turn on one thread equal each generated first on a fresh thread
    let mut configs = Vec::new();
    for (k, spectrum) in [
        TrackSpectrum::Fra(FraClass::Class4),
        TrackSpectrum::Fra(FraClass::Class5),
        TrackSpectrum::from_name("erri-high").expect("built-in"),
    ]
    .into_iter()
    .enumerate()
    {
        let base = ProfileConfig {
            seed: 7 + k as u64,
            ..ProfileConfig::new(spectrum, Generator::Spectral)
        };
        configs.push(base.clone());
        configs.push(ProfileConfig {
            band: WavelengthBand {
                shortest_m: 0.5,
                longest_m: 50.0,
            },
            ..base.clone()
        });
        configs.push(ProfileConfig {
            spacing_m: 0.05,
            ..base
        });
    }
    let generate = |cfg: &ProfileConfig| {
        cfg.check()
            .and_then(|c| c.generate(0.0, 2000.0))
            .expect("valid profile")
    };
    let alone: Vec<_> = configs
        .iter()
        .map(|cfg| {
            let cfg = cfg.clone();
            std::thread::spawn(move || {
                cfg.check()
                    .and_then(|c| c.generate(0.0, 2000.0))
                    .expect("valid profile")
            })
            .join()
            .expect("no panic")
        })
        .collect();
    for round in 0..2 {
        for (cfg, expected) in configs.iter().zip(&alone) {
            assert!(generate(cfg) == *expected, "round {round}: {cfg:?}");
        }
    }
}

#[test]
fn a_coherent_cross_level_correlates_with_the_mean_as_asked() {
    // a cross-level of the mean's shape at 0.3 of its density, tabulated
    let fra3 = TrackSpectrum::Fra(FraClass::Class3);
    let points = (0..40)
        .map(|k| {
            let w = 0.05 * 1.2f64.powi(k);
            (w, 0.3 * fra3.density_distance(w).expect("valid"))
        })
        .collect();
    let cross = TrackSpectrum::Tabulated(std::sync::Arc::new(
        railfdi_track::TabulatedSpectrum::new(points, -2.0, -4.0).expect("valid"),
    ));
    for rho in [0.0, 0.7, -0.4] {
        let cfg = ProfileConfig {
            rails: railfdi_track::RailPair::CrossLevel {
                spectrum: cross.clone(),
                coherence: rho,
            },
            seed: 11,
            ..ProfileConfig::new(fra3.clone(), Generator::Spectral)
        };
        let p = cfg.generate(0.0, 20_000.0).expect("valid");
        // slopes: their density weighs the short wavelengths, of which 20 km
        // hold many (elevations are dominated by a few hundred 100 m waves)
        let (l, r) = (&p.left.slope, &p.right.slope);
        let mean: Vec<f64> = l.iter().zip(r).map(|(a, b)| 0.5 * (a + b)).collect();
        let diff: Vec<f64> = l.iter().zip(r).map(|(a, b)| a - b).collect();
        let centre = |x: &[f64]| {
            let m = x.iter().sum::<f64>() / x.len() as f64;
            x.iter().map(|v| v - m).collect::<Vec<_>>()
        };
        let (m, c) = (centre(&mean), centre(&diff));
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let corr = dot(&m, &c) / (dot(&m, &m) * dot(&c, &c)).sqrt();
        let ratio = dot(&c, &c) / dot(&m, &m);
        println!("ρ {rho}: correlation {corr:.3}, variance ratio {ratio:.3}");
        assert!((corr - rho).abs() < 0.01, "ρ {rho}: {corr}");
        assert!((ratio / 0.3 - 1.0).abs() < 0.02, "ρ {rho}: {ratio}");
    }
    let bad = ProfileConfig {
        rails: railfdi_track::RailPair::CrossLevel {
            spectrum: cross,
            coherence: 1.5,
        },
        ..ProfileConfig::new(fra3, Generator::Spectral)
    };
    let e = bad
        .validate()
        .expect_err("a correlation above 1")
        .to_string();
    assert!(e.contains("1.5"), "{e}");
}
