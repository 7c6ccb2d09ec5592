#!/usr/bin/env bash
# Isolation through the command line only, as a user would run it: for each
# track spectrum and speed, `calibrate` on 300 s of healthy running of each
# bogie, then `detect` on 60 s runs with each of the 8 dampers at 50 % from
# 10 s (bilinear dampers, 2.5 % sensor noise). Prints, per condition, how
# many of the 8 faults were detected, isolated to the right damper, and
# isolated with the remaining damping within 0.15.
#
#   bash scripts/cli_isolation_sweep.sh [calibrate options, e.g. --signatures consistent or --rule hotelling]
#   SPECS="thesis fra4" bash scripts/cli_isolation_sweep.sh   # some tracks only
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --bin railfdi --quiet
B="$PWD/target/release/railfdi"
SIG=("$@")
W="$(mktemp -d)"
trap 'rm -rf "$W"' EXIT
cd "$W"
for spec in ${SPECS:-thesis fra4 fra6 erri-high}; do
  for v in 30 50 70; do
    common="[speed]\nconstant_mps = $v.0\n[track]\nspectrum = \"$spec\"\n[noise]\nlevel = 0.025\n"
    printf "duration_s = 300.0\nseed = 41\n$common" > h.toml
    "$B" simulate --config h.toml --out h.csv > /dev/null
    "$B" calibrate --input h.csv --out c1.toml "${SIG[@]}" > /dev/null
    "$B" calibrate --input h.csv --out c2.toml --bogie 2 "${SIG[@]}" > /dev/null
    det=0; right=0; sev=0
    for b in leading trailing; do
      for c in FL FR RL RR; do
        printf "duration_s = 60.0\nseed = 43\n${common}[[faults]]\nbogie = \"$b\"\ncorner = \"$c\"\nremaining = 0.5\nonset_s = 10.0\n" > f.toml
        "$B" simulate --config f.toml --out f.csv > /dev/null
        cal=c1.toml; [ "$b" = trailing ] && cal=c2.toml
        out="$("$B" detect --input f.csv --calibration "$cal")"
        if grep -q "^alarm at" <<< "$out"; then det=$((det + 1)); fi
        iso="$(sed -nE 's/^isolated: ([A-Z]+) damper, remaining damping about ([0-9]+) %.*/\1 \2/p' <<< "$out")"
        if [ -n "$iso" ]; then
          read -r corner pct <<< "$iso"
          if [ "$corner" = "$c" ]; then
            right=$((right + 1))
            if [ "$pct" -ge 35 ] && [ "$pct" -le 65 ]; then sev=$((sev + 1)); fi
          fi
        fi
      done
    done
    echo "$spec at $v m/s: detected $det/8, right damper $right/8, right and within 0.15 $sev/8"
  done
done
