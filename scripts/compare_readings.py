#!/usr/bin/env python3
"""How far do two `railfdi compare` runs' blind readings differ, run by run?

    python3 scripts/compare_readings.py A/runs.csv B/runs.csv [C/runs.csv ...]

The runs of A are matched to those of each later file by run, detector and
bogie (the files must come from the same suite: same conditions, runs and
seeds). For every detector, over A's faulty runs, prints how many were
isolated right blind and how many also read the remaining damping within
0.15 of the fault's level (A -> B), and the mean and largest |difference|
of the blind remaining-damping reading between the two. Needs only the
standard library.
"""
import csv
import sys
from collections import defaultdict

WITHIN = 0.15


def load(path):
    with open(path, newline="") as f:
        return {(r["run"], r["detector"], r["bogie"]): r for r in csv.DictReader(f)}


def isolated(row):
    return row["isolated_blind"] == row["fault_corner"]


def within(row):
    reading = row["remaining_blind"]
    return isolated(row) and reading != "" and abs(float(reading) - float(row["fault_level"])) <= WITHIN


def compare(a, b):
    per = defaultdict(lambda: {"runs": 0, "iso": [0, 0], "within": [0, 0], "diff": []})
    for key, ra in a.items():
        if not ra["fault_corner"]:
            continue
        rb = b.get(key)
        if rb is None:
            sys.exit(f"run {key} of the first file is missing from the other")
        d = per[ra["detector"]]
        d["runs"] += 1
        d["iso"][0] += isolated(ra)
        d["iso"][1] += isolated(rb)
        d["within"][0] += within(ra)
        d["within"][1] += within(rb)
        if ra["remaining_blind"] and rb["remaining_blind"]:
            d["diff"].append(abs(float(ra["remaining_blind"]) - float(rb["remaining_blind"])))
    return per


def main(first, others):
    a = load(first)
    for other in others:
        print(f"== {first} -> {other}")
        print(f"{'detector':28s} {'runs':>5s} {'isolated':>11s} {'within 0.15':>11s} {'mean |diff|':>11s} {'max':>6s}")
        for det, d in sorted(compare(a, load(other)).items()):
            diffs = d["diff"]
            mean = sum(diffs) / len(diffs) if diffs else float("nan")
            top = max(diffs) if diffs else float("nan")
            iso = f"{d['iso'][0]}->{d['iso'][1]}"
            win = f"{d['within'][0]}->{d['within'][1]}"
            print(f"{det:28s} {d['runs']:5d} {iso:>11s} {win:>11s} {mean:11.4f} {top:6.3f}")


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2:])
