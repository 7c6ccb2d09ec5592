#!/usr/bin/env python3
"""Do two `railfdi compare` runs agree within their sampling error?

    python3 scripts/compare_agreement.py A/summary.csv B/summary.csv

For every variant in both `summary.csv` files, each share counted over
recordings (end to end of the severe faults, moderate faults detected
within 60 s, faults detected, right damper of the detected, true remaining
damping inside the interval, faulty recordings with an alarm on the
healthy bogie, fresh recordings with an alarm) is tested for a difference
by Fisher's exact test on the two counts. Prints the six closest calls and
how many differ at p < 0.05 (about 5 % of them would by chance). Needs
scipy.
"""
import csv
import sys

from scipy.stats import fisher_exact

# (successes, out of)
SHARES = [
    ("severe_end_to_end", "severe"),
    ("moderate_within_60_s", "moderate"),
    ("detected", "faulty"),
    ("right_damper", "detected"),
    ("interval_covers", "right_damper"),
    ("other_bogie_alarmed", "faulty"),
    ("fresh_recordings_alarmed", "fresh_recordings"),
]


def load(path):
    with open(path, newline="") as f:
        return {row["variant"]: row for row in csv.DictReader(f)}


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    a, b = load(sys.argv[1]), load(sys.argv[2])
    tests = []
    for variant in sorted(set(a) & set(b)):
        for hit, total in SHARES:
            ka, na = int(a[variant][hit]), int(a[variant][total])
            kb, nb = int(b[variant][hit]), int(b[variant][total])
            if na == 0 or nb == 0:
                continue
            _, p = fisher_exact([[ka, na - ka], [kb, nb - kb]])
            tests.append((p, variant, hit, ka, na, kb, nb))
    tests.sort()
    for p, variant, hit, ka, na, kb, nb in tests[:6]:
        print(f"{variant:40} {hit:26} {ka}/{na} vs {kb}/{nb}: p = {p:.3f}")
    differ = sum(1 for t in tests if t[0] < 0.05)
    print(f"{differ} of {len(tests)} shares differ at p < 0.05")


if __name__ == "__main__":
    main()
