#!/usr/bin/env python3
"""scipy.signal.lsim on the railfdi vehicle model: timing baseline and fixture.

Reads the model and input written by

    cargo run --release --example export_model -- --out target/lsim --seconds 20

and runs scipy.signal.lsim (first-order hold between samples, like the
railfdi simulator) on them.

    python3 benches/lsim_baseline.py target/lsim            # time it, compare
    python3 benches/lsim_baseline.py target/lsim --fixture tests/fixtures/lsim_linear.csv

With --fixture it writes lsim's six sensor-box outputs (full precision) to
the given CSV, which `tests/lsim_fixture.rs` compares against.
Needs numpy and scipy (pip install numpy scipy).
"""
import argparse
import sys
import time

import numpy as np
import scipy
import scipy.signal


def load(d):
    m = {k: np.loadtxt(f"{d}/{k}.csv", delimiter=",", ndmin=2) for k in "ABCD"}
    data = np.loadtxt(f"{d}/input.csv", delimiter=",", skiprows=1, ndmin=2)
    return m, data[:, 0], data[:, 1:]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--fixture")
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    m, t, u = load(a.dir)
    sys_ = scipy.signal.StateSpace(m["A"], m["B"], m["C"], m["D"])
    best = float("inf")
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        _, y, _ = scipy.signal.lsim(sys_, u, t, interp=True)
        best = min(best, time.perf_counter() - t0)
    duration = t[-1] - t[0] + (t[1] - t[0])
    print(f"scipy {scipy.__version__}, numpy {np.__version__}")
    print(f"lsim: {len(t)} samples ({duration:.1f} s simulated) in {best*1e3:.1f} ms "
          f"(best of {a.repeat}) = {duration/best:.0f}x real time")
    ours = np.loadtxt(f"{a.dir}/output.csv", delimiter=",", skiprows=1, ndmin=2)
    peak = np.max(np.abs(y), axis=0)
    err = np.max(np.abs(ours - y), axis=0) / peak
    print("max |railfdi - lsim| / peak per channel:", " ".join(f"{e:.1e}" for e in err))
    if a.fixture:
        header = "bounce1,pitch1,roll1,bounce2,pitch2,roll2"
        np.savetxt(a.fixture, y, delimiter=",", header=header, comments="", fmt="%.17e")
        print(f"wrote {a.fixture}")


if __name__ == "__main__":
    main()
