"""Speed of pulloff.pulloff over 100,000 humidities (numpy in, numpy out): the median of
several runs, after one warm-up call (the meniscus model's fold tables are built once per
process and decade of lambda).

    python python/bench.py [--points N] [--repeats K] [--all]
"""

import argparse
import os
import statistics
import sys
import time

# The installed package, not its source folder beside this script (which has no extension).
_here = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _here]

import numpy as np  # noqa: E402

import pulloff  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--all", action="store_true",
                    help="also Maugis-Dugdale (a traced path per element: ~50 us each)")
    args = ap.parse_args()
    rh = np.linspace(0.01, 0.99, args.points)
    pulloff.pulloff(5e-8, 1e9, 0.3, rh[:: max(1, args.points // 1000)])
    cases = [
        ("meniscus", {}),
        ("jkr", {"model": "jkr"}),
    ]
    if args.all:
        cases.append(("maugis_dugdale", {"model": "maugis_dugdale"}))
    for name, kw in cases:
        times = []
        for _ in range(args.repeats):
            t = time.perf_counter()
            r = pulloff.pulloff(5e-8, 1e9, 0.3, rh, **kw)
            times.append(time.perf_counter() - t)
        assert r["fixed_load"]["force"].shape == rh.shape
        print(
            f"pulloff.pulloff over {args.points:,} humidities ({name}, Python, numpy in/out): "
            f"median {statistics.median(times):.3f} s (min {min(times):.3f}, max {max(times):.3f}, "
            f"{args.repeats} runs, {len(r['warnings']):,} warnings)"
        )


if __name__ == "__main__":
    main()
