#!/usr/bin/env python3
"""The minimum Rust version that really builds the locked dependencies: the highest
`rust-version` any package in the lock declares. Fails unless Cargo.toml's `rust-version`
equals it (the toolchain here cannot be downgraded to try older compilers)."""
import json
import subprocess
import sys


def version(v):
    parts = [int(x) for x in v.split(".")]
    return tuple(parts + [0] * (3 - len(parts)))


meta = json.loads(
    subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--locked"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
)
own = next(p for p in meta["packages"] if p["name"] == "pulloff")
deps = [(p["rust_version"], p["name"]) for p in meta["packages"] if p["name"] != "pulloff" and p.get("rust_version")]
highest = max(deps, key=lambda d: version(d[0]))
declared = own.get("rust_version")
print(f"highest rust-version among locked packages: {highest[0]} ({highest[1]}); Cargo.toml: {declared}")
if declared is None or version(declared) != version(highest[0]):
    sys.exit("Cargo.toml's rust-version does not match the locked dependencies")
