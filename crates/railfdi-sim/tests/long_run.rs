//! The whole chain on a long record, generated on the fly and never
//! stored: track input → vehicle simulator → CCF-coefficient detector →
//! its monitor. At checkpoints the running coefficients must equal those of
//! a fresh detector on the last few seconds (no drift of the running sums),
//! the healthy running must raise no alarm, and the heap must not grow.
//!
//! `cargo test --release -p railfdi-sim --test long_run -- --ignored --nocapture`
//! runs 10⁸ frames (about 28 h of running at 1 kHz).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering};

use railfdi_detect::{
    Calibration, Detector, DetectorConfig, DetectorKind, Frame, IndicatorSeries, Rule,
    WindowMonitor,
};
use railfdi_vehicle::excitation::WhiteVelocityTrack;
use railfdi_vehicle::simulate::{Accelerations, SimConfig, Simulator, WheelInput};
use railfdi_vehicle::{Bogie, DamperId, VehicleModel, VehicleParams};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// The system allocator, counting the bytes held.
struct Counting;

static HELD: AtomicIsize = AtomicIsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        HELD.fetch_add(layout.size() as isize, Ordering::Relaxed);
        // SAFETY: forwarded unchanged to the system allocator
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        HELD.fetch_sub(layout.size() as isize, Ordering::Relaxed);
        // SAFETY: forwarded unchanged to the system allocator
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Frames kept for the fresh recompute at a checkpoint: a 2 s window, the
/// lags and the notch's ring-down fit in 4 s.
const TAIL: usize = 4000;

/// The white-velocity track of [`WhiteVelocityTrack`] (same filter, rails
/// and delays), one sample at a time: the long record never exists whole.
struct StreamTrack {
    rng: ChaCha8Rng,
    a: f64,
    sigma_w: f64,
    dt: f64,
    fraction: f64,
    /// Low-passed velocity and displacement of the left rail and of the
    /// independent part.
    state: [(f64, f64); 2],
    /// The last `delays[3] + 1` samples of (left z, left v, right z, right v).
    history: Vec<[f64; 4]>,
    delays: [usize; 4],
    next: usize,
}

impl StreamTrack {
    fn new(p: &VehicleParams, seed: u64) -> Self {
        let t = WhiteVelocityTrack::default();
        let a = (-2.0 * std::f64::consts::PI * t.lowpass_hz / t.sample_rate_hz).exp();
        let delays = t.wheelset_delays(p);
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            a,
            sigma_w: t.velocity_rms_mps * ((1.0 + a) / (1.0 - a)).sqrt(),
            dt: 1.0 / t.sample_rate_hz,
            fraction: t.right_rail_fraction,
            state: [(0.0, 0.0); 2],
            history: vec![[0.0; 4]; delays[3] + 1],
            delays,
            next: 0,
        }
    }

    fn next_input(&mut self) -> WheelInput {
        for (y, z) in &mut self.state {
            let g: f64 = self.rng.sample(StandardNormal);
            let y_new = self.a * *y + (1.0 - self.a) * self.sigma_w * g;
            *z += 0.5 * self.dt * (*y + y_new);
            *y = y_new;
        }
        let [(vl, zl), (ve, ze)] = self.state;
        let n = self.history.len();
        self.history[self.next % n] = [zl, vl, zl + self.fraction * ze, vl + self.fraction * ve];
        let mut w = WheelInput::default();
        for id in DamperId::ALL {
            let h = self.history[(self.next + n - self.delays[id.wheelset()]) % n];
            let (z, v) = if id.corner.y_sign() > 0.0 {
                (h[0], h[1])
            } else {
                (h[2], h[3])
            };
            w.displacement_m[id.index()] = z;
            w.velocity_mps[id.index()] = v;
        }
        self.next += 1;
        w
    }
}

/// What a long run found.
struct LongRun {
    frames: u64,
    alarms: usize,
    worst_deviation: f64,
    heap_growth_bytes: isize,
    checkpoints: usize,
}

/// Runs `frames` frames of healthy running at 50 m/s after calibrating on
/// the first 600 s, with a checkpoint every `every` frames.
fn long_run(frames: u64, every: u64) -> LongRun {
    let model = VehicleModel::new(VehicleParams::default()).expect("valid");
    let mut sim = Simulator::new(&model, SimConfig::default()).expect("valid");
    let cfg = DetectorConfig::default();
    let build = || {
        DetectorKind::CcfCoefficient
            .build_default(cfg)
            .expect("valid")
    };
    let mut detector: Box<dyn Detector> = build();
    let mut track = StreamTrack::new(model.params(), 1);
    let mut acc = Accelerations::default();
    let mut tail = vec![Frame::default(); TAIL];
    let calibration_frames = 600_000u64;
    let mut healthy = IndicatorSeries::new(detector.indicator_names().to_vec(), detector.timing());
    let mut monitor: Option<WindowMonitor> = None;
    let mut last = [0.0; 9];
    let (mut alarms, mut worst, mut checkpoints) = (0usize, 0.0f64, 0usize);
    let mut heap: Option<(isize, isize)> = None;
    let mut k = 0u64;
    while k < frames {
        {
            let input = track.next_input();
            sim.push(&input, &mut acc).expect("finite");
            let b = acc.bogie(Bogie::Leading);
            let frame = Frame {
                speed_mps: 50.0,
                bounce_mps2: b.bounce_mps2,
                pitch_radps2: b.pitch_radps2,
                roll_radps2: b.roll_radps2,
            };
            tail[(k % TAIL as u64) as usize] = frame;
            if let Some(v) = detector.push(&frame).expect("a good frame") {
                last.copy_from_slice(v);
                match &mut monitor {
                    None => healthy.push_row(k as usize, 50.0, v),
                    Some(m) => {
                        alarms += usize::from(m.update(k as usize, v).expect("9 values").is_some())
                    }
                }
            }
            k += 1;
            if k == calibration_frames {
                let c = Calibration::fit(&healthy, Rule::Immediate, 0.01).expect("calibrates");
                monitor = Some(WindowMonitor::new(c).expect("valid"));
                healthy = IndicatorSeries::new(Vec::new(), detector.timing());
            }
            if k > calibration_frames && k.is_multiple_of(every) {
                // a fresh detector on the last 4 s, in time order
                let mut fresh = build();
                let mut recomputed = None;
                for j in 0..TAIL as u64 {
                    let f = tail[((k + j) % TAIL as u64) as usize];
                    recomputed = fresh.push(&f).expect("good").map(<[f64]>::to_vec);
                }
                let recomputed = recomputed.expect("a full window");
                for (a, b) in last.iter().zip(&recomputed) {
                    // coefficients lie within ±1: the deviation is relative
                    // to their scale
                    worst = worst.max((a - b).abs());
                }
                drop(fresh);
                checkpoints += 1;
                let held = HELD.load(Ordering::Relaxed);
                heap = Some(match heap {
                    None => (held, held),
                    Some((lo, hi)) => (lo.min(held), hi.max(held)),
                });
            }
        }
    }
    LongRun {
        frames: k,
        alarms,
        worst_deviation: worst,
        heap_growth_bytes: heap.map_or(0, |(lo, hi)| hi - lo),
        checkpoints,
    }
}

fn check(r: &LongRun) {
    println!(
        "{} frames: {} checkpoints, worst deviation from a fresh recompute {:.1e}, {} alarms, heap varied by {} bytes",
        r.frames, r.checkpoints, r.worst_deviation, r.alarms, r.heap_growth_bytes
    );
    assert!(r.checkpoints >= 3);
    // measured 8.3e-16 over 3·10^6 frames; a plain add/subtract running
    // sum drifts by about 1e-8 on the same kind of signal
    // (railfdi-signal's properties test), so this tells the two apart
    assert!(r.worst_deviation < 1e-13, "{}", r.worst_deviation);
    assert_eq!(r.alarms, 0);
    assert_eq!(r.heap_growth_bytes, 0, "the chain's memory grew");
}

#[test]
fn three_million_frames_through_the_whole_chain() {
    check(&long_run(3_000_000, 500_000));
}

#[test]
#[ignore = "10^8 frames, about a minute in release; run by hand, result in BENCHMARKS.md"]
fn a_hundred_million_frames_through_the_whole_chain() {
    check(&long_run(100_000_000, 10_000_000));
}
