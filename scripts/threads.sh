#!/usr/bin/env bash
# Wall time of a 50,000-humidity pull-off sweep under four cantilevers (the meniscus model,
# R = 50 nm, E = 1 GPa, k = 0.1, 1, 10 and 40 N/m: every run traces its spring's jump) with
# `pulloff run --threads 1` and with every core, measured side by side: the two alternate, three
# times each, and the medians and their ratio are printed. Wall-clock time on a shared machine is
# noisy: run it on an idle one, and read the ratio, not the seconds. (A sweep of bare pull-offs
# spends most of its wall time writing results.json, ~1.4 kB a run, so it measures the disk.)
# Usage: scripts/threads.sh [POINTS] [THREADS] [bare]    (default 50000 and every core; `bare`
# drops the cantilevers: the issue's 400,000-humidity sweep of plain pull-offs is
# `scripts/threads.sh 400000 2 bare`)
set -euo pipefail
cd "$(dirname "$0")/.."
points="${1:-50000}"
threads="${2:-$(nproc)}"
study='{"kind": "pulloff", "stiffness": [0.1, 1, 10, 40]}'
[ "${3:-}" = bare ] && study='{"kind": "pulloff"}'
cargo build --release --quiet --bin pulloff
bin=${CARGO_TARGET_DIR:-$PWD/target}/release/pulloff
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat >"$work/sweep.json" <<JSON
{"name": "sweep", "sphere": {"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
 "relative_humidity": {"from": 0.05, "to": 0.95, "points": $points},
 "model": {"kind": "meniscus"}, "studies": [$study]}
JSON
time_of() { # threads -> seconds
  local start end
  start=$(date +%s.%N)
  "$bin" run "$work/sweep.json" --out "$work/out$1" --threads "$1" >/dev/null
  end=$(date +%s.%N)
  awk -v a="$start" -v b="$end" 'BEGIN { print b - a }'
}
one=() many=()
for _ in 1 2 3; do
  one+=("$(time_of 1)")
  many+=("$(time_of "$threads")")
done
sed -E -i 's/"seconds":[-+0-9.eE]+/"seconds":0/g' "$work/out1/results.json" "$work/out$threads/results.json"
diff -rq "$work/out1" "$work/out$threads" >/dev/null && same=identical || same=DIFFERENT
median() { printf '%s\n' "$@" | sort -g | sed -n 2p; }
m1=$(median "${one[@]}")
mn=$(median "${many[@]}")
printf '%s humidities: --threads 1 %.2f s, --threads %s %.2f s (medians of 3, alternating): %.2fx; files %s\n' \
  "$points" "$m1" "$threads" "$mn" "$(awk -v a="$m1" -v b="$mn" 'BEGIN { print a / b }')" "$same"
