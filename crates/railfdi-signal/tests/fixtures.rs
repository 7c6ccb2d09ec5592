//! Against NumPy/SciPy: coefficients and outputs of the biquads
//! (`scipy.signal.bilinear` + `lfilter`), Butterworth cascades
//! (`butter` + `sosfilt`), `numpy.correlate`, a NumPy
//! running coefficient, and `scipy.signal.welch`. The fixtures and the
//! script that made them are in `tests/fixtures/`.

use railfdi_signal::ccf::SlidingCcf;
use railfdi_signal::correlate::cross_correlation;
use railfdi_signal::iir::{AnalogSection, Biquad, BiquadCoefficients, Cascade3};
use railfdi_signal::welch::{welch, Detrend, WelchConfig};

fn read(name: &str) -> Vec<Vec<f64>> {
    let path = format!("{}/tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or_else(|e| panic!("{path}: {v}: {e}")))
                .collect()
        })
        .collect()
}

fn column(rows: &[Vec<f64>], i: usize) -> Vec<f64> {
    rows.iter().map(|r| r[i]).collect()
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

#[test]
fn biquad_coefficients_match_scipy_bilinear() {
    for row in read("biquad_coefficients.csv") {
        let section = if row[0] == 0.0 {
            AnalogSection::THESIS_NOTCH
        } else {
            AnalogSection::bandpass(20.0, 60.0).expect("valid")
        };
        let warp = (row[2] > 0.0).then_some(row[2]);
        let c = BiquadCoefficients::bilinear(&section, row[1], warp).expect("valid");
        let want_a0 = row[6];
        for i in 0..3 {
            assert!(
                rel(c.b[i], row[3 + i] / want_a0, 1.0) < 1e-12,
                "{row:?} b{i}: {}",
                c.b[i]
            );
            assert!(
                rel(c.a[i], row[6 + i] / want_a0, 1.0) < 1e-12,
                "{row:?} a{i}: {}",
                c.a[i]
            );
        }
    }
}

#[test]
fn filtered_signal_matches_scipy_lfilter() {
    let rows = read("filtered.csv");
    let x = column(&rows, 0);
    for (col, mut f) in [
        (1, Biquad::thesis_notch(1000.0).expect("valid")),
        (
            2,
            Biquad::from_analog(&AnalogSection::bandpass(20.0, 60.0).expect("valid"), 1000.0)
                .expect("valid"),
        ),
    ] {
        let want = column(&rows, col);
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut got = x.clone();
        f.process_in_place(&mut got);
        let worst = got
            .iter()
            .zip(&want)
            .map(|(g, w)| rel(*g, *w, scale))
            .fold(0.0, f64::max);
        println!("column {col}: worst error {worst:.2e} of peak");
        // measured 2.9e-14 (notch) and 4.2e-15 (band-pass)
        assert!(worst < 1e-13, "column {col}: {worst}");
    }
}

#[test]
fn lowpass_cascade_matches_scipy_butter() {
    let rows = read("lowpass.csv");
    let x = column(&rows, 0);
    for (col, cutoff_hz, sections) in [(1, 80.0, 2), (2, 30.0, 3)] {
        let want = column(&rows, col);
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let coefficients: Vec<BiquadCoefficients> =
            Biquad::lowpass_cascade(cutoff_hz, sections, 1000.0)
                .expect("valid")
                .iter()
                .map(|b| *b.coefficients())
                .collect();
        let mut cascade = Cascade3::new(&coefficients).expect("valid");
        let worst = x
            .iter()
            .zip(&want)
            .map(|(v, w)| rel(cascade.process([*v, 0.0, -*v])[0], *w, scale))
            .fold(0.0, f64::max);
        println!(
            "order {}, {cutoff_hz} Hz: worst error {worst:.2e} of peak",
            2 * sections
        );
        assert!(worst < 1e-12, "column {col}: {worst}");
    }
}

#[test]
fn full_correlation_matches_numpy_correlate() {
    let x = column(&read("correlate_x.csv"), 0);
    let y = column(&read("correlate_y.csv"), 0);
    let want = read("correlate_full.csv");
    let r = cross_correlation(&x, &y).expect("valid");
    assert_eq!(r.values.len(), want.len());
    assert_eq!(r.first_lag, want[0][0] as i64);
    let scale = want.iter().fold(0.0f64, |m, v| m.max(v[1].abs()));
    for w in &want {
        let got = r.at(w[0] as i64).expect("in range");
        assert!(
            rel(got, w[1], scale) < 1e-12,
            "lag {}: {got} vs {}",
            w[0],
            w[1]
        );
    }
}

#[test]
fn running_coefficient_matches_numpy() {
    let x = column(&read("correlate_x.csv"), 0);
    let y = column(&read("running_ccf_y.csv"), 0);
    let want = read("running_ccf.csv");
    let mut ccf = SlidingCcf::new(64, 2, &[(0, 1)], &[-7, 0, 7]).expect("valid");
    let mut rows = want.iter().peekable();
    for k in 0..x.len() {
        ccf.push(&[x[k], y[k]]).expect("finite");
        if let Some(w) = rows.peek() {
            if w[0] as usize == k {
                for lag in 0..3 {
                    let got = ccf.coefficient(0, lag).expect("ready");
                    assert!(
                        (got - w[1 + lag]).abs() < 1e-12,
                        "k {k} lag {lag}: {got} vs {}",
                        w[1 + lag]
                    );
                }
                rows.next();
            } else {
                assert!(!ccf.is_ready(), "ready early at {k}");
            }
        }
    }
    assert!(rows.next().is_none());
}

#[test]
fn welch_matches_scipy() {
    let x = column(&read("filtered.csv"), 0);
    let want = read("welch.csv");
    for (col, detrend) in [(1, Detrend::Mean), (2, Detrend::Linear)] {
        let cfg = WelchConfig {
            detrend,
            ..WelchConfig::new(1000.0, 256)
        };
        let p = welch(&x, &cfg).expect("valid");
        assert_eq!(p.density.len(), want.len());
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v[col]));
        for (i, w) in want.iter().enumerate() {
            assert!((p.frequency_hz[i] - w[0]).abs() < 1e-9);
            assert!(
                rel(p.density[i], w[col], scale) < 1e-12,
                "bin {i}: {} vs {}",
                p.density[i],
                w[col]
            );
        }
    }
    // odd segment length and a custom overlap
    let want = read("welch_odd.csv");
    let cfg = WelchConfig {
        overlap: 100,
        ..WelchConfig::new(1000.0, 255)
    };
    let p = welch(&x[..4001], &cfg).expect("valid");
    assert_eq!(p.density.len(), want.len());
    let scale = want.iter().fold(0.0f64, |m, v| m.max(v[1]));
    for (i, w) in want.iter().enumerate() {
        assert!(rel(p.density[i], w[1], scale) < 1e-12, "odd bin {i}");
    }
}

#[test]
fn csd_matches_scipy() {
    let rows = read("filtered.csv");
    let (x, y) = (column(&rows, 0), column(&rows, 1));
    for (file, len, cfg) in [
        ("csd.csv", x.len(), WelchConfig::new(1000.0, 256)),
        (
            "csd_odd.csv",
            4001,
            WelchConfig {
                overlap: 100,
                detrend: Detrend::Linear,
                ..WelchConfig::new(1000.0, 255)
            },
        ),
    ] {
        let want = read(file);
        let p = railfdi_signal::welch::csd(&x[..len], &y[..len], &cfg).expect("valid");
        assert_eq!(p.density.len(), want.len(), "{file}");
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v[1].hypot(v[2])));
        for (i, w) in want.iter().enumerate() {
            assert!((p.frequency_hz[i] - w[0]).abs() < 1e-9);
            let d = p.density[i];
            assert!(
                rel(d.re, w[1], scale) < 1e-12 && rel(d.im, w[2], scale) < 1e-12,
                "{file} bin {i}: {d} vs {} {}",
                w[1],
                w[2]
            );
        }
    }
    // the auto-spectrum is Welch's
    let cfg = WelchConfig::new(1000.0, 256);
    let auto = railfdi_signal::welch::csd(&x, &x, &cfg).expect("valid");
    let p = welch(&x, &cfg).expect("valid");
    for (a, b) in auto.density.iter().zip(&p.density) {
        assert!((a.re - b).abs() <= 1e-15 * b.abs().max(1e-30) && a.im.abs() < 1e-15 * b);
    }
    assert!(railfdi_signal::welch::csd(&x, &x[1..], &cfg).is_err());
}
