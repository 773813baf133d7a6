"""Speed of pulloff.pulloff over 100,000 humidities (numpy in, numpy out): the median of
several runs, after one warm-up call (the meniscus model's fold tables are built once per
process and decade of lambda). Beside the meniscus row, a vectorised numpy Newton solver of the
same fold condition (written here, not a dependency) over the same humidities, and how far its
forces are from pulloff's.

    python python/bench.py [--points N] [--repeats K]

The meniscus model, JKR, DMT and Maugis-Dugdale, each by its direct pull-off route (no path).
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


BOLTZMANN = 1.380649e-23
_J = np.arange(1, 14)
_SIGN = (-1.0) ** (_J - 1)


def _h(t):
    """H(t) = t + (t^2 - 1) arctan t (docs/physics.md (12), (32): f(A, u) = A^2 H(u/A)) and its
    first two derivatives; below t = 0.2 from the series (15), (16), as the closed form cancels."""
    small = t < 0.2
    ts = np.where(small, t, 0.1)[..., None]
    p = ts ** (2 * _J)
    h_s = (_SIGN * 4 * _J / (4 * _J * _J - 1.0) * p).sum(-1) * ts[..., 0]
    d_s = (_SIGN * 4 * _J / (2 * _J - 1.0) * p).sum(-1)
    dd_s = (_SIGN * 8 * _J * _J / (2 * _J - 1.0) * p).sum(-1) / ts[..., 0]
    tl = np.where(small, 1.0, t)
    at, q = np.arctan(tl), 1 + tl * tl
    h_l = tl + (tl * tl - 1) * at
    d_l = 2 * tl * at + 2 * tl * tl / q
    dd_l = 2 * at + 2 * tl / q + 4 * tl / (q * q)
    return np.where(small, h_s, h_l), np.where(small, d_s, d_l), np.where(small, dd_s, dd_l)


def numpy_pulloff(radius, youngs_modulus, poisson_ratio, rh, gamma=0.072, vm=3.0e-29, t=300.0):
    """The paraboloid meniscus model's fixed-load pull-off (the fold C, docs/physics.md (33)) by
    Newton in numpy, every element at once, contact angle 0: lambda f(A, u) = 2 gives
    A = sqrt(2/(lambda H(s))) for s = u/A, and the fold dP/dA = 0 along it,
    3 A H'(s) = pi lambda s (s H'(s) - 2 H(s)), is one equation in s, solved in ln s from the
    small- and large-s asymptotes. Returns the force (N)."""
    e_star = youngs_modulus / (1 - poisson_ratio**2)
    k = 4 * e_star / 3
    log_inverse = np.where(rh >= 0.5, -np.log1p(rh - 1), -np.log(rh))
    kelvin = gamma * vm / (BOLTZMANN * t * log_inverse)
    w = 2 * gamma
    lam = 2 * (gamma / kelvin) * np.cbrt(radius / (np.pi * w * k * k))
    x = np.log(np.maximum((9 * np.sqrt(1.5 / lam) / (np.pi * lam)) ** (2 / 7),
                          6 / (np.pi * lam) ** 1.5))
    for _ in range(60):
        s = np.exp(x)
        h, dh, ddh = _h(s)
        a = np.sqrt(2 / (lam * h))
        g = 3 * a * dh - np.pi * lam * s * (s * dh - 2 * h)
        dg = 3 * a * (ddh - dh * dh / (2 * h)) - np.pi * lam * (s * s * ddh - 2 * h)
        step = np.clip(-g / (s * dg), -1, 1)
        x += step
        # The force is flat in s at its fold: steps stall at ~3e-10 where it no longer moves.
        if np.all(np.abs(step) < 1e-9):
            break
    s = np.exp(x)
    a = np.sqrt(2 / (lam * _h(s)[0]))
    return (a**3 - 0.5 * np.pi * lam * a * a * s * s) * np.pi * w * radius


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    rh = np.linspace(0.01, 0.99, args.points)
    pulloff.pulloff(5e-8, 1e9, 0.3, rh[:: max(1, args.points // 1000)])
    cases = [
        ("meniscus", {}),
        ("jkr", {"model": "jkr"}),
        ("dmt", {"model": "dmt"}),
        ("maugis_dugdale", {"model": "maugis_dugdale"}),
    ]
    for name, kw in cases:
        times = []
        for _ in range(args.repeats):
            t = time.perf_counter()
            r = pulloff.pulloff(5e-8, 1e9, 0.3, rh, **kw)
            times.append(time.perf_counter() - t)
        assert r["fixed_load"]["force"].shape == rh.shape
        print(
            f"pulloff.pulloff over {args.points:,} humidities ({name}, Python, numpy in/out): "
            f"median {statistics.median(times):.3f} s, "
            f"{statistics.median(times) / args.points * 1e6:.2f} us an element (min "
            f"{min(times):.3f}, max {max(times):.3f}, {args.repeats} runs, "
            f"{len(r['warnings']):,} warnings)"
        )
        if name == "meniscus":
            times = []
            for _ in range(args.repeats):
                t = time.perf_counter()
                f = numpy_pulloff(5e-8, 1e9, 0.3, rh)
                times.append(time.perf_counter() - t)
            rel = np.abs(f / r["fixed_load"]["force"] - 1)
            print(
                f"numpy Newton on the same fold over {args.points:,} humidities (meniscus, "
                f"bench.py): median {statistics.median(times):.3f} s (min {min(times):.3f}, "
                f"max {max(times):.3f}, {args.repeats} runs; force within {rel.max():.1e} "
                "of pulloff's)"
            )


if __name__ == "__main__":
    main()
