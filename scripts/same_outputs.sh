#!/usr/bin/env bash
# Whether a change kept every output of the shipped scenes: runs each configs/*.json with the
# `pulloff` of this checkout and with the one of git revision REF (default: HEAD, so uncommitted
# changes are compared against the last commit), and compares the two output folders byte for
# byte, except the run times in results.json ("seconds"), which differ from run to run.
#
#   scripts/same_outputs.sh [REF]        # exit 0: identical; exit 1: the differing files listed
#
# REF is built in a temporary worktree with its own target folder (a few minutes the first time;
# target/same-outputs is kept for the next call).
set -euo pipefail
cd "$(dirname "$0")/.."
ref="${1:-HEAD}"
work="$(mktemp -d)"
trap 'git worktree remove --force "$work/ref" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT

git worktree add --detach --quiet "$work/ref" "$ref"
CARGO_TARGET_DIR="$PWD/target/same-outputs" cargo build --release --quiet --bin pulloff \
  --manifest-path "$work/ref/Cargo.toml"
cargo build --release --quiet --bin pulloff

run_all() { # binary, scene folder, output folder
  for scene in "$2"/*.json; do
    name="$(basename "$scene" .json)"
    (cd "$2/.." && "$1" run "configs/$name.json" --out "$3/$name" >/dev/null)
    sed -E -i 's/"seconds":[-+0-9.eE]+/"seconds":0/g' "$3/$name/results.json"
  done
}
run_all "$PWD/target/same-outputs/release/pulloff" "$work/ref/configs" "$work/before"
run_all "${CARGO_TARGET_DIR:-$PWD/target}/release/pulloff" "$PWD/configs" "$work/after"

if diff -rq "$work/before" "$work/after"; then
  echo "same outputs: $(find "$work/after" -type f | wc -l) files of $(ls configs/*.json | wc -l) scenes identical to $ref's"
else
  echo "outputs differ from $ref's (above)" >&2
  exit 1
fi
