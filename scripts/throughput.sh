#!/usr/bin/env bash
# Instructions per run of the whole `pulloff run` process, counted by callgrind: a scene of 201
# humidities against the same scene with 1, divided by 200; and of that, the engine's part (the
# model's path/pulloff call, inclusive), so that what the rest of the program costs per run
# (validation, the runner, results.json, the CSV, the summary) is the difference.
# Usage: scripts/throughput.sh [pulloff|path|pulloff:MODEL ...]   (default: pulloff path
# pulloff:maugis_dugdale pulloff:dmt); MODEL is a scene's model kind, the meniscus by default.
# The issue's targets: a pull-off run <= 20,000 instructions, a path run with its CSV <= 300,000;
# a Maugis-Dugdale pull-off run <= 25,000, a DMT one <= 20,000.
# On one thread (--threads 1; THREADS=N for N): callgrind runs threads one at a time, so on more
# the count includes the pool's waiting for work, which depends on timing (about 1,000 a run).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release >/dev/null 2>&1
bin=${CARGO_TARGET_DIR:-$PWD/target}/release/pulloff
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
scene() { # study points model -> file
  local f="$work/$1-$2-$3.json" rh
  if [ "$2" = 1 ]; then rh='[0.3]'; else rh="{\"from\": 0.2, \"to\": 0.3, \"points\": $2}"; fi
  printf '{"name": "tp", "sphere": {"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
  "relative_humidity": %s, "model": {"kind": "%s"}, "studies": [{"kind": "%s"}]}\n' "$rh" "$3" "$1" >"$f"
  echo "$f"
}
# total and engine instructions of one run of the binary on a scene
measure() { # study points model -> "total engine"
  local s out total engine
  s=$(scene "$1" "$2" "$3")
  out="$work/cg.$1.$2.$3"
  rm -rf "$work/out"
  valgrind --tool=callgrind --callgrind-out-file="$out" "$bin" run "$s" --out "$work/out" --threads "${THREADS:-1}" >/dev/null 2>&1
  total=$(callgrind_annotate "$out" 2>/dev/null | awk '/PROGRAM TOTALS/ {gsub(",", "", $1); print $1}')
  # The engine's part, inclusive: what examples/ops.rs times (and scripts/count_instructions.sh
  # counts) for one operation: building the model at these conditions (Meniscus::from_params)
  # and the pull-off solve (Meniscus::direct_landmarks) or the traced path (path::trace). The
  # rest (deriving the conditions, converting to SI with the validity warnings, the runner, the
  # report) is what the program adds per run.
  # Another model's part is its whole Model::pulloff call, inclusive (with deriving the
  # conditions and the SI conversion, which the meniscus's count leaves to the rest).
  local pattern
  case $1:$3 in
    pulloff:meniscus) pattern='Meniscus::from_params|Meniscus::direct_landmarks' ;;
    path:meniscus) pattern='Meniscus::from_params|models/path.rs:pulloff::models::path::trace_branch' ;;
    *) pattern="<pulloff::models::[a-z_]+::[A-Za-z]+Model as pulloff::models::Model>::$1" ;;
  esac
  engine=$(callgrind_annotate --inclusive=yes --threshold=100 "$out" 2>/dev/null |
    grep -v "'" | grep -E "^ *[0-9,]+ .*($pattern) \[" |
    awk '{gsub(",", "", $1); s += $1} END {print s + 0}')
  echo "$total $engine"
}
ops=("$@")
[ ${#ops[@]} -gt 0 ] || ops=(pulloff path pulloff:maugis_dugdale pulloff:dmt)
printf '| run | instructions per run (whole process) | of which the engine | the rest (report, runner) | target |\n|---|---|---|---|---|\n'
for op in "${ops[@]}"; do
  study=${op%%:*}; model=meniscus
  [ "$study" = "$op" ] || model=${op#*:}
  read -r t1 e1 < <(measure "$study" 1 "$model")
  read -r t2 e2 < <(measure "$study" 201 "$model")
  total=$(( (t2 - t1) / 200 )); engine=$(( (e2 - e1) / 200 ))
  case $op in
    pulloff) target="<= 20,000";; path) target="<= 300,000 (with its CSV)";;
    pulloff:maugis_dugdale) target="<= 25,000";; pulloff:dmt) target="<= 20,000";; *) target="";;
  esac
  printf '| %s | %d | %d | %d | %s |\n' "$op" "$total" "$engine" $(( total - engine )) "$target"
done
