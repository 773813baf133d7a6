"""Fits a measured AFM force curve with every model pulloff has, and prints what each finds.

    python fit_afm_file.py CURVE [--stiffness K] [--rh RH] [--radius R] [--json OUT]

CURVE is an instrument file that afmformats reads (JPK .jpk-force, Asylum .ibw, NT-MDT .txt,
...; `pip install afmformats`, an optional dependency of this example only) or a CSV with the
columns piezo_m and force_N (lines starting with # are comments), such as
configs/data/afm_sin_curve.csv. From an instrument file the first curve is taken: Z = -height
(piezo), so that Z increases towards the surface, its force, its segments, and the cantilever's
spring constant from the file's metadata unless --stiffness is given.

The contact angle and Young's modulus are fitted (shared), and the curve's contact point,
baseline and baseline tilt (its own); R and the humidity are taken as given (instruments record
neither).
"""

import argparse
import json
import sys

import numpy as np

import pulloff


def read_instrument(path):
    """(Z, F, segment or None, spring constant or None) of the first curve in `path`."""
    try:
        import afmformats
    except ImportError:
        sys.exit(
            f"{path}: reading instrument files needs afmformats (pip install afmformats); "
            "a CSV with piezo_m and force_N needs nothing more"
        )
    curve = afmformats.load_data(path)[0]
    z = -np.asarray(curve["height (piezo)"], dtype=float)
    f = np.asarray(curve["force"], dtype=float)
    segment = None
    if "segment" in curve.columns:
        s = np.asarray(curve["segment"])
        # afmformats numbers segments 0 (approach) and 1 (retract); a file it could not split
        # has one, and the turning point of Z splits it instead.
        if len(np.unique(s)) == 2:
            segment = s.astype(bool)
    return z, f, segment, curve.metadata.get("spring constant")


def read_csv(path):
    with open(path) as handle:
        lines = [line for line in handle if line.strip() and not line.startswith("#")]
    names = lines[0].strip().split(",")
    columns = dict(zip(names, np.loadtxt(lines[1:], delimiter=",", unpack=True, ndmin=2)))
    missing = {"piezo_m", "force_N"} - set(columns)
    if missing:
        sys.exit(f"{path}: the columns {sorted(missing)} are missing (found {names})")
    return columns["piezo_m"], columns["force_N"], None, None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("curve")
    parser.add_argument("--stiffness", type=float, help="k (N/m); from the file if absent")
    parser.add_argument("--rh", type=float, default=0.4, help="relative humidity (0.4)")
    parser.add_argument("--radius", type=float, default=2e-8, help="tip radius R in m (20 nm)")
    parser.add_argument("--json", help="write the fits (results.json's records) here")
    args = parser.parse_args()

    if args.curve.lower().endswith(".csv"):
        z, f, segment, k = read_csv(args.curve)
    else:
        z, f, segment, k = read_instrument(args.curve)
    k = args.stiffness or k
    if not k:
        sys.exit("the cantilever's stiffness is not in the file: give --stiffness K (N/m)")
    fits = pulloff.fit_curve(
        z,
        f,
        stiffness=k,
        relative_humidity=args.rh,
        segment=segment,
        parameters={
            "contact_angle_deg": {"min": 0, "max": 89},
            "youngs_modulus": {"min": 1e6, "max": 1e12},
            "z_offset": {},
            "force_offset": {},
            "baseline_slope": {},
        },
        model="jkr",
        compare=["maugis_dugdale", "meniscus", "dmt"],
        radius=args.radius,
        youngs_modulus=1.5e11,
        poisson_ratio=0.27,
        contact_angle_deg=30.0,
    )
    print(f"{args.curve}: {len(z)} points, k = {k:g} N/m, RH = {args.rh:g}, R = {args.radius:g} m")
    print(f"{'model':16} {'theta (deg)':>16} {'E (MPa)':>18} {'adhesion (nN)':>14} "
          f"{'lambda':>7} {'regime':>15} {'AIC':>10}")
    for tag, record in sorted(fits.items(), key=lambda t: t[1].get("curve_fit", {}).get("aic", 0)):
        fit = record.get("curve_fit")
        if fit is None:
            print(f"{tag:16} failed: {record.get('error')}")
            continue
        p, c = fit["parameters"], fit["curves"][0]

        def pm(name, scale):
            v, se = p[name]["value"], p[name]["standard_error"]
            return f"{v * scale:.4g} ± {se * scale:.2g}" if se is not None else f"{v * scale:.4g}"

        print(f"{tag:16} {pm('contact_angle_deg', 1):>16} {pm('youngs_modulus', 1e-6):>18} "
              f"{c['adhesion_force'] * 1e9:>14.3f} {c['maugis_parameter']:>7.3g} "
              f"{c['regime']:>15} {fit['aic']:>10.1f}")
        for w in record["warnings"]:
            print(f"{'':16} warning: {w}")
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(fits, handle, indent=1)


if __name__ == "__main__":
    main()
