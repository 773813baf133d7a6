#!/usr/bin/env bash
# Instructions per run of the whole `pulloff run` process, counted by callgrind: a scene of 201
# humidities against the same scene with 1, divided by 200; and of that, the engine's part (the
# model's path/pulloff call, inclusive), so that what the rest of the program costs per run
# (validation, the runner, results.json, the CSV, the summary) is the difference.
# Usage: scripts/throughput.sh [pulloff|path ...]   (default: pulloff path)
# The issue's targets: a pull-off run <= 20,000 instructions, a path run with its CSV <= 300,000.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release >/dev/null 2>&1
bin=$PWD/target/release/pulloff
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
scene() { # study points -> file
  local f="$work/$1-$2.json" rh
  if [ "$2" = 1 ]; then rh='[0.3]'; else rh="{\"from\": 0.2, \"to\": 0.3, \"points\": $2}"; fi
  printf '{"name": "tp", "sphere": {"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
  "relative_humidity": %s, "model": {"kind": "meniscus"}, "studies": [{"kind": "%s"}]}\n' "$rh" "$1" >"$f"
  echo "$f"
}
# total and engine instructions of one run of the binary on a scene
measure() { # study points -> "total engine"
  local s out total engine
  s=$(scene "$1" "$2")
  out="$work/cg.$1.$2"
  rm -rf "$work/out"
  valgrind --tool=callgrind --callgrind-out-file="$out" "$bin" run "$s" --out "$work/out" >/dev/null 2>&1
  total=$(callgrind_annotate "$out" 2>/dev/null | awk '/PROGRAM TOTALS/ {gsub(",", "", $1); print $1}')
  # The engine's part, inclusive: what examples/ops.rs times (and scripts/count_instructions.sh
  # counts) for one operation: building the model at these conditions (Meniscus::from_params)
  # and the pull-off solve (Meniscus::direct_landmarks) or the traced path (path::trace). The
  # rest (deriving the conditions, converting to SI with the validity warnings, the runner, the
  # report) is what the program adds per run.
  local pattern
  case $1 in
    pulloff) pattern='Meniscus::from_params|Meniscus::direct_landmarks' ;;
    path) pattern='Meniscus::from_params|models/path.rs:pulloff::models::path::trace_branch' ;;
  esac
  engine=$(callgrind_annotate --inclusive=yes --threshold=100 "$out" 2>/dev/null |
    grep -v "'" | grep -E "^ *[0-9,]+ .*($pattern) \[" |
    awk '{gsub(",", "", $1); s += $1} END {print s + 0}')
  echo "$total $engine"
}
ops=("$@")
[ ${#ops[@]} -gt 0 ] || ops=(pulloff path)
printf '| run | instructions per run (whole process) | of which the engine | the rest (report, runner) | target |\n|---|---|---|---|---|\n'
for op in "${ops[@]}"; do
  read -r t1 e1 < <(measure "$op" 1)
  read -r t2 e2 < <(measure "$op" 201)
  total=$(( (t2 - t1) / 200 )); engine=$(( (e2 - e1) / 200 ))
  case $op in pulloff) target="<= 20,000";; path) target="<= 300,000 (with its CSV)";; esac
  printf '| %s | %d | %d | %d | %s |\n' "$op" "$total" "$engine" $(( total - engine )) "$target"
done
