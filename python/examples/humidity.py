"""Pull-off force against relative humidity, notebook style: the meniscus model beside JKR,
DMT and Maugis–Dugdale for a 50 nm sphere (E = 1 GPa, nu = 0.3) in water vapour at 300 K.

    python python/examples/humidity.py [--out pulloff_vs_rh.png]

Plots with matplotlib if it is installed, else prints a table.
"""

# %% Inputs
import argparse

import numpy as np

import pulloff

ap = argparse.ArgumentParser(description="pull-off force against relative humidity")
ap.add_argument("--out", default="pulloff_vs_rh.png", help="the figure (PNG) to write")
ap.add_argument("--points", type=int, default=500)
args = ap.parse_args()

radius, modulus, poisson = 5e-8, 1e9, 0.3
rh = np.linspace(0.01, 0.99, args.points)

# %% Pull-off forces, one call per model (numpy in, numpy out)
curves = {}
for model in ["meniscus", "jkr", "dmt", "maugis_dugdale"]:
    r = pulloff.pulloff(radius, modulus, poisson, rh, model=model)
    curves[model] = -r["fixed_load"]["force"]  # tension, N

# The point-contact meniscus force 4 pi R gamma, which the meniscus model exceeds.
point_contact = 4 * np.pi * radius * 0.072

# %% Plot, or a table
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    plt = None

if plt is not None:
    fig, ax = plt.subplots(figsize=(6, 4))
    for model, f in curves.items():
        ax.plot(rh * 100, f * 1e9, label=model)
    ax.axhline(point_contact * 1e9, color="grey", lw=0.8, ls=":", label=r"$4\pi R\gamma$")
    ax.set_xlabel("relative humidity (%)")
    ax.set_ylabel("pull-off force under fixed load, $-F^\\dagger$ (nN)")
    ax.set_title(f"R = {radius * 1e9:.0f} nm, E = {modulus / 1e9:.0f} GPa")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out, dpi=150)
    print(f"wrote {args.out}")
else:
    print("matplotlib is not installed: a table instead (nN)")
    print(f"{'RH':>6} " + " ".join(f"{m:>15}" for m in curves))
    for i in range(0, len(rh), max(1, len(rh) // 20)):
        print(f"{rh[i]:6.3f} " + " ".join(f"{curves[m][i] * 1e9:15.4f}" for m in curves))
