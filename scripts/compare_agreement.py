#!/usr/bin/env python3
"""Do two `railfdi compare` runs agree within their sampling error?

    python3 scripts/compare_agreement.py A/summary.csv B/summary.csv

For every detector and fault level of the two `summary.csv` files, each
share counted over runs (detection, isolation, blind isolation, blind end
to end) is tested for a difference by Fisher's exact test on the two
counts. Prints the six closest calls and how many differ at p < 0.05
(about 5 % of them would by chance). Needs scipy.
"""
import csv
import sys

from scipy.stats import fisher_exact

SHARES = ["detection_rate", "isolation_accuracy", "blind_isolation_accuracy", "blind_end_to_end"]


def load(path):
    with open(path, newline="") as f:
        return {(r["detector"], r["level"]): r for r in csv.DictReader(f)}


def main(a_path, b_path):
    a, b = load(a_path), load(b_path)
    tests = []
    for key in sorted(a.keys() & b.keys()):
        na, nb = int(a[key]["runs"]), int(b[key]["runs"])
        for share in SHARES:
            ka = round(float(a[key][share]) * na)
            kb = round(float(b[key][share]) * nb)
            p = fisher_exact([[ka, na - ka], [kb, nb - kb]])[1]
            tests.append((p, key, share, ka, na, kb, nb))
    tests.sort()
    for p, (detector, level), share, ka, na, kb, nb in tests[:6]:
        print(f"p = {p:.3f}  {detector} {level} {share}: {ka}/{na} against {kb}/{nb}")
    differ = sum(1 for t in tests if t[0] < 0.05)
    print(f"{differ} of {len(tests)} shares differ at p < 0.05 (about {0.05 * len(tests):.1f} would by chance)")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
