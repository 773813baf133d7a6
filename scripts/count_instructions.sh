#!/usr/bin/env bash
# Instructions per operation of examples/ops.rs, counted by callgrind: (N = 201 − N = 1) / 200
# for `path`, `pulloff` and `cycle`, (N = 3 − N = 1) / 2 for `locus`, at RH = 5, 50 and 95 %.
# Usage: scripts/count_instructions.sh [OP ...]   (default: path pulloff cycle locus)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --example ops >/dev/null 2>&1
bin=${CARGO_TARGET_DIR:-target}/release/examples/ops
count() { # op rh n -> instructions
  local out
  out=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" "$3" 2>&1 >/dev/null | grep -o 'refs: *[0-9,]*' | tr -dc 0-9)
  echo "$out"
}
ops=("$@")
[ ${#ops[@]} -gt 0 ] || ops=(path pulloff cycle locus)
printf '| operation | RH | instructions per operation | error |\n|---|---|---|---|\n'
for op in "${ops[@]}"; do
  if [ "$op" = locus ]; then rhs=(0.5); lo=1; hi=3; else rhs=(0.05 0.5 0.95); lo=1; hi=201; fi
  for rh in "${rhs[@]}"; do
    a=$(count "$op" "$rh" $lo); b=$(count "$op" "$rh" $hi)
    err=$("$bin" "$op" "$rh" 1 | tail -1 | awk '{print $NF}')
    printf '| %s | %s | %d | %s |\n' "$op" "$rh" $(( (b - a) / (hi - lo) )) "$err"
  done
done
