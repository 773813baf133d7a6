#!/usr/bin/env bash
# Peak memory (RSS) and time of a pull-off sweep over N humidities (default a million) through
# `pulloff run`, with a pull-off plot, measured by /usr/bin/time -v; the outputs (about 1.5 kB a
# run in results.json) go to a temporary folder, removed afterwards.
# Usage: scripts/rss.sh [N] [DIR]   (DIR: where the temporary output goes; default the system's)
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-1000000}
cargo build --release >/dev/null 2>&1
work=$(mktemp -d "${2:-${TMPDIR:-/tmp}}/pulloff-rss.XXXXXX")
trap 'rm -rf "$work"' EXIT
cat >"$work/sweep.json" <<SCENE
{"name": "sweep", "sphere": {"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
 "relative_humidity": {"from": 0.01, "to": 0.99, "points": $n}, "model": {"kind": "meniscus"},
 "studies": [{"kind": "pulloff"}], "plots": [{"kind": "pulloff", "panels": ["force", "contact_radius"]}]}
SCENE
/usr/bin/time -v target/release/pulloff run "$work/sweep.json" --out "$work/out" >"$work/stdout" 2>"$work/time"
rss=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$work/time")
wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$work/time")
user=$(awk -F': ' '/User time/ {print $2}' "$work/time")
size=$(du -sm "$work/out" | cut -f1)
printf '| humidities | peak RSS | wall time | user time | output |\n|---|---|---|---|---|\n'
printf '| %d | %.1f MB | %s | %s s | %d MB |\n' "$n" "$(echo "$rss / 1024" | bc -l)" "$wall" "$user" "$size"
