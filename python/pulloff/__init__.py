"""pulloff: equilibrium paths and pull-off of adhering elastic spheres in humid air.

The Python face of the `pulloff` Rust crate: the meniscus model of Sun, Müftü, Gu & Wan (2018)
and the classical ones (JKR, DMT, Bradley, Maugis–Dugdale, Grobelny, Lennard-Jones), traced by
pseudo-arclength continuation. SI units throughout (N, m, Pa, K; angles in degrees); forces
are compressive positive, so pull-offs are negative.

Functions:

- :func:`pulloff` — pull-off forces (fixed load and fixed grips, and under springs) over numpy
  arrays of inputs, broadcast together.
- :func:`path` — the whole equilibrium path at one set of inputs, with landmarks and stability.
- :func:`force_curve` — the whole force curve an AFM records under springs: approach, snap-in,
  loading, retract, snap-off, and the energy the loop dissipates.
- :func:`locus` — pull-offs against one parameter by continuing the folds themselves.
- :func:`run` — a scene (dict or JSON file) as ``pulloff run`` runs it: returns what
  results.json holds.
- :func:`fit` — model parameters fitted to measured pull-offs (the scene's ``fit`` study).

Invalid inputs raise :class:`ValueError` with the message the ``pulloff`` command prints for
the same scene (the field's JSON path in a scene, its value, what is allowed), plus the element
index for array inputs; a numerical failure raises :class:`ContinuationError`.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _pulloff
from ._pulloff import ContinuationError

__all__ = [
    "ContinuationError",
    "pulloff",
    "path",
    "force_curve",
    "locus",
    "run",
    "fit",
    "fit_curve",
    "models",
    "MODELS",
]

ContinuationError.__module__ = "pulloff"

#: Model kinds, as scenes name them.
MODELS = tuple(kind for kind, _ in _pulloff.models())

ArrayLike = Union[float, int, Sequence[float], np.ndarray]
Model = Union[str, Mapping[str, Any]]
Film = Union[None, float, Mapping[str, Any]]


def models() -> Dict[str, str]:
    """The model families pulloff knows: ``{kind: one-line summary}``."""
    return dict(_pulloff.models())


def _model_json(model: Model, molecular_film: Film, geometry: Optional[str]) -> str:
    """The scene's model object ``{"kind": ..., options}`` as JSON text."""
    if isinstance(model, str):
        obj: Dict[str, Any] = {"kind": model}
    elif isinstance(model, Mapping):
        obj = dict(model)
    else:
        raise TypeError(
            f"model: expected a model kind (one of {', '.join(MODELS)}) or a scene model "
            f"object such as {{'kind': 'meniscus'}}, got {type(model).__name__}"
        )
    if molecular_film is not None:
        if isinstance(molecular_film, Mapping):
            obj["molecular_film"] = dict(molecular_film)
        elif isinstance(molecular_film, (int, float)) and not isinstance(molecular_film, bool):
            obj["molecular_film"] = {"thickness": float(molecular_film), "mode": "validity"}
        else:
            raise TypeError(
                "molecular_film: expected None, a thickness in m, or "
                "{'thickness': m, 'mode': 'validity' | 'exclude'}, got "
                f"{type(molecular_film).__name__}"
            )
    if geometry is not None and geometry != "paraboloid":
        obj["geometry"] = geometry
    try:
        return json.dumps(obj, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise ValueError(f"model: not expressible as a scene model object: {e}") from None


def _floats(name: str, value: Any) -> np.ndarray:
    """`value` as a float64 array, with a message naming the argument when it is not numbers."""
    if value is None:
        raise TypeError(f"{name}: expected a number or an array of numbers, got None")
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name}: expected a number or an array of numbers, got {value!r}")
    if isinstance(value, np.ma.MaskedArray) and np.ma.is_masked(value):
        raise ValueError(
            f"{name}: a masked array with {int(np.ma.count_masked(value))} masked values: "
            "fill them or drop them first (a mask is not a value)"
        )
    try:
        a = np.asarray(value)
    except ValueError as e:  # ragged nested lists
        raise ValueError(f"{name}: {e}") from None
    if a.dtype == object or a.dtype.kind in "USVMm":
        raise TypeError(
            f"{name}: expected a number or an array of numbers, got an array of {a.dtype}"
        )
    if a.dtype.kind == "c":
        raise TypeError(f"{name}: expected real numbers, got complex")
    if a.dtype.kind == "b":
        raise TypeError(f"{name}: expected numbers, got booleans")
    return a.astype(np.float64, copy=False)


def _broadcast(named: Sequence[tuple]) -> tuple:
    """The broadcast shape of the arguments and each as a float64 array of its own shape: the
    native side broadcasts them itself, so a scalar is never copied out to the full shape."""
    arrays = [_floats(n, v) for n, v in named]
    try:
        shape = np.broadcast_shapes(*(a.shape for a in arrays))
    except ValueError as e:
        raise ValueError(str(e)) from None
    return shape, arrays


def _shaped(d: Dict[str, Any], shape: tuple) -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out[k] = _shaped(v, shape)
        elif isinstance(v, np.ndarray):
            r = v.reshape(shape)
            out[k] = r[()] if shape == () else r
        else:
            out[k] = v
    return out


def _one(name: str, value: Any) -> float:
    a = _floats(name, value)
    if a.ndim != 0:
        raise ValueError(f"{name}: expected one number here, got an array of shape {a.shape}")
    return float(a)


def pulloff(
    radius: ArrayLike,
    youngs_modulus: ArrayLike,
    poisson_ratio: ArrayLike,
    relative_humidity: ArrayLike,
    *,
    contact_angle_deg: ArrayLike = 0.0,
    surface_tension: ArrayLike = 0.072,
    molecular_volume: ArrayLike = 3.0e-29,
    temperature: ArrayLike = 300.0,
    model: Model = "meniscus",
    molecular_film: Film = None,
    geometry: str = "paraboloid",
    stiffness: Optional[ArrayLike] = None,
) -> Dict[str, Any]:
    """Pull-off forces of a sphere on a rigid flat, over arrays of inputs broadcast together.

    Every numeric argument is a number or an array (SI units: radius R in m, Young's modulus E
    in Pa, Poisson's ratio ν, relative humidity 0 < RH < 1, contact angle θ in degrees, surface
    tension γ in N/m, molecular volume v_m in m³, temperature T in K, spring stiffness k in
    N/m); they are broadcast together as numpy does, and each element is one run of the model
    with the settings of a scene's ``pulloff`` study, so the numbers are those ``pulloff run``
    writes to results.json, bit for bit.

    Args:
        model: a model kind (``"meniscus"``, ``"jkr"``, ``"dmt"``, ``"bradley"``,
            ``"maugis_dugdale"``, ``"grobelny"``, ``"lennard_jones"``) or a scene model object
            with its options, e.g. ``{"kind": "lennard_jones", "equilibrium_separation": 3e-10}``.
        molecular_film: the meniscus model's molecular water film: a thickness (m, as a validity
            check: mode "validity"), or
            ``{"thickness": 8.4e-10, "mode": "validity" | "exclude"}``.
        geometry: ``"paraboloid"`` or ``"sphere"`` (meniscus, Bradley, Grobelny).
        stiffness: the spring (cantilever) the sphere is pulled through, N/m; broadcast with
            the rest. Adds the ``"spring"`` entry.

    Returns:
        ``{"fixed_load": {...}, "fixed_grips": {...}, "lambda": λ, "warnings": [...],
        "warnings_at": [...]}`` and,
        with ``stiffness``, ``"spring": {...}``. Each pull-off is a dict of arrays shaped like
        the broadcast inputs: ``force`` (N, negative in tension), ``contact_radius`` (m),
        ``approach`` (m), ``meniscus_radius`` (m). A value is NaN only where that pull-off does
        not exist (the reason is in ``warnings``), and ``meniscus_radius`` also where the model
        has no meniscus or cohesive zone (JKR, DMT). ``spring`` holds the state just before
        the jump (``force``, ``contact_radius``, ``approach``, ``meniscus_radius``) and
        ``stiffness``, ``piezo`` (Z = δ + F/k at the jump), ``landing`` (a state dict),
        ``force_drop``, ``jump_distance``, ``energy_dissipated``, ``min_force``. ``lambda`` is
        the Maugis parameter of each element. ``warnings`` are strings, one per kind of warning,
        led by the elements that carry it (``"[3]: Hertz needs a << R: ..."``, ``"[0], [1],
        [2] and 997 more (1000 elements): ..."``; no lead when the inputs are all scalars),
        each number that differs between those elements written as its range, smallest to
        largest (``"a/R = 0.12–0.31"``), and
        ``warnings_at[i]`` indexes the elements of ``warnings[i]`` (a tuple of index arrays,
        as ``numpy.nonzero`` gives: ``force[r["warnings_at"][i]]``).
        When every input is a scalar, each value is a ``numpy.float64`` (a float subclass)
        rather than a 0-d array.

    Raises:
        ValueError: an input out of range (the message names the field as a scene does, e.g.
            ``sphere.radius = -1.0: allowed a finite number > 0 (element [2] of the broadcast
            inputs)``), shapes that do not broadcast (numpy's message), an unknown model or
            option.
        TypeError: an argument that is not numbers (None, a string).
        ContinuationError: a numerical failure, naming the element and where on the path.

    The computation runs in Rust without the GIL, checking for Ctrl-C every few milliseconds;
    a scalar input is not copied out to the broadcast shape. Warnings are grouped by kind: one
    string per kind of warning per call, a number that differs between its elements written as
    its range (``"a/R = 0.12–0.31"``).

    >>> r = pulloff(5e-8, 1e9, 0.3, [0.05, 0.5])
    >>> r["fixed_load"]["force"].shape
    (2,)
    """
    model_json = _model_json(model, molecular_film, geometry)
    named = [
        ("radius", radius),
        ("youngs_modulus", youngs_modulus),
        ("poisson_ratio", poisson_ratio),
        ("relative_humidity", relative_humidity),
        ("contact_angle_deg", contact_angle_deg),
        ("surface_tension", surface_tension),
        ("molecular_volume", molecular_volume),
        ("temperature", temperature),
    ]
    if stiffness is not None:
        named.append(("stiffness", stiffness))
    shape, arrays = _broadcast(named)
    springs = arrays[8] if stiffness is not None else None
    raw = _pulloff.pulloff_many(model_json, list(shape), *arrays[:8], springs)
    warnings = raw.pop("warnings")
    at = raw.pop("warnings_at")
    out = _shaped(raw, shape)
    out["warnings"] = warnings
    out["warnings_at"] = [
        () if shape == () else (a,) if len(shape) == 1 else np.unravel_index(a, shape)
        for a in at
    ]
    return out


def path(
    radius: float,
    youngs_modulus: float,
    poisson_ratio: float,
    relative_humidity: float,
    *,
    contact_angle_deg: float = 0.0,
    surface_tension: float = 0.072,
    molecular_volume: float = 3.0e-29,
    temperature: float = 300.0,
    model: Model = "meniscus",
    molecular_film: Film = None,
    geometry: str = "paraboloid",
    stiffness: Union[None, float, Sequence[float]] = None,
    start_force: float = 0.0,
) -> Dict[str, Any]:
    """The whole detachment path of one model at one set of inputs (a scene's ``path`` study).

    Same inputs as :func:`pulloff`, each one number; ``stiffness`` may be a number or a list of
    springs (N/m), ``start_force`` the load at the start (N, 0 = the paper's point A).

    Returns:
        A dict of 1-D arrays along the path: ``force`` (N), ``contact_radius``, ``approach``,
        ``meniscus_radius`` (m; NaN for a model without a meniscus), ``chart`` (the engine's
        chart of each point: ``"contact"``, ``"bridge"``, ...), ``contact_stiffness`` (dF/dδ,
        N/m; NaN where δ turns), ``stable_fixed_load``, ``stable_fixed_grips`` (bool) and
        ``stable_spring`` (bool, one column per spring), ``stiffness`` (the springs); plus
        ``landmarks`` (label → state dict with ``description``, ``fixed_load`` and
        ``fixed_grips`` roles), ``pulloff`` (``fixed_load``/``fixed_grips`` state dicts or
        None), ``spring`` (one dict per spring: the jump, where it lands, the energy lost),
        ``derived`` (λ, Kelvin radius, Maugis units, ...) and ``warnings``.

    Raises:
        ValueError, TypeError, ContinuationError: as :func:`pulloff`.
    """
    model_json = _model_json(model, molecular_film, geometry)
    args = [
        _one("radius", radius),
        _one("youngs_modulus", youngs_modulus),
        _one("poisson_ratio", poisson_ratio),
        _one("relative_humidity", relative_humidity),
        _one("contact_angle_deg", contact_angle_deg),
        _one("surface_tension", surface_tension),
        _one("molecular_volume", molecular_volume),
        _one("temperature", temperature),
    ]
    if stiffness is None:
        springs: List[float] = []
    else:
        k = _floats("stiffness", stiffness)
        if k.ndim > 1:
            raise ValueError(f"stiffness: expected a number or a 1-D list, got shape {k.shape}")
        springs = [float(v) for v in np.atleast_1d(k)]
    out = _pulloff.path_one(model_json, *args, springs, _one("start_force", start_force))
    out["chart"] = np.array(out["chart"], dtype=str)
    return out


def force_curve(
    radius: float,
    youngs_modulus: float,
    poisson_ratio: float,
    relative_humidity: float,
    *,
    stiffness: Union[float, Sequence[float]],
    trigger_force: Optional[float] = None,
    contact_angle_deg: float = 0.0,
    surface_tension: float = 0.072,
    molecular_volume: float = 3.0e-29,
    temperature: float = 300.0,
    model: Model = "meniscus",
    molecular_film: Film = None,
    geometry: str = "paraboloid",
) -> Dict[str, Any]:
    """The whole force curve an AFM records under each spring (a scene's ``force_curve`` study).

    The piezo moves the spring's base in from out of reach, the tip snaps in, is pressed to
    ``trigger_force`` (N, compressive, 0 <= F < 4E*R²/3; by default twice the tension of the
    model's fixed-load pull-off), is pulled back, snaps off, and returns. Same inputs as
    :func:`path`, each one number; ``stiffness`` a number or a list of springs (N/m).

    Returns:
        ``force_curve``: one dict per spring, as results.json holds it — ``stiffness``,
        ``trigger_force``, ``approach_jump`` and ``retract_jump`` (None where there is none,
        else the state just before the jump, ``piezo``, ``at``, ``landing`` with ``on``:
        ``"contact"``, ``"bridge"`` or ``"free"``, and ``energy_dissipated`` in J),
        ``adhesion_force`` (the most tensile force on the retract), ``hysteresis_energy`` (the
        loop ∮F dZ, J; None where the cycle does not close) — and the two segments ``approach``
        and ``retract`` as dicts of 1-D arrays (``piezo``, ``force``, ``contact_radius``,
        ``approach``, ``meniscus_radius`` with NaN where a model has none, ``branch``), each
        jump as two points at one Z; plus ``derived`` and ``warnings``.

    Raises:
        ValueError, TypeError, ContinuationError: as :func:`pulloff`.
    """
    model_json = _model_json(model, molecular_film, geometry)
    args = [
        _one("radius", radius),
        _one("youngs_modulus", youngs_modulus),
        _one("poisson_ratio", poisson_ratio),
        _one("relative_humidity", relative_humidity),
        _one("contact_angle_deg", contact_angle_deg),
        _one("surface_tension", surface_tension),
        _one("molecular_volume", molecular_volume),
        _one("temperature", temperature),
    ]
    k = _floats("stiffness", stiffness)
    if k.ndim > 1:
        raise ValueError(f"stiffness: expected a number or a 1-D list, got shape {k.shape}")
    springs = [float(v) for v in np.atleast_1d(k)]
    trigger = None if trigger_force is None else _one("trigger_force", trigger_force)
    out = _pulloff.force_curve_one(model_json, *args, springs, trigger)
    for curve in out["force_curve"]:
        for segment in ("approach", "retract"):
            curve[segment]["branch"] = np.array(curve[segment]["branch"], dtype=str)
    return out


def locus(
    radius: float,
    youngs_modulus: float,
    poisson_ratio: float,
    relative_humidity: Optional[float] = None,
    *,
    parameter: str = "relative_humidity",
    values: ArrayLike,
    contact_angle_deg: float = 0.0,
    surface_tension: float = 0.072,
    molecular_volume: float = 3.0e-29,
    temperature: float = 300.0,
    model: Model = "meniscus",
    molecular_film: Film = None,
    geometry: str = "paraboloid",
) -> Dict[str, Any]:
    """Pull-offs against one parameter, by continuing the folds themselves (a scene's
    ``pulloff_locus`` study) where the model can, else point by point.

    Args:
        parameter: ``"relative_humidity"``, ``"youngs_modulus"``, ``"radius"``,
            ``"contact_angle_deg"`` or ``"stiffness"`` (N/m: the jump under a spring).
        values: the parameter's values (each once, any order); they replace that input.
        relative_humidity: required unless ``parameter`` is the humidity.

    Returns:
        ``values`` (sorted, including the points where the continuation landed), ``requested``
        (bool: a value asked for), ``fixed_load`` and ``fixed_grips`` (dicts of arrays as in
        :func:`pulloff`, NaN where a pull-off does not exist), ``lambda``, ``spring`` (a
        stiffness locus), ``events`` (cusps, a fold leaving the model's domain), ``continued``
        (whether the folds were continued) and ``warnings``.
    """
    model_json = _model_json(model, molecular_film, geometry)
    if parameter == "relative_humidity":
        if relative_humidity is not None:
            raise ValueError(
                "relative_humidity: allowed absent (None): a humidity locus runs over values"
            )
        base_rh = 0.5
    else:
        if relative_humidity is None:
            raise TypeError(f"relative_humidity: required for a locus over {parameter}")
        base_rh = _one("relative_humidity", relative_humidity)
    if not isinstance(parameter, str):
        raise TypeError(f"parameter: expected a string, got {type(parameter).__name__}")
    v = _floats("values", values)
    if v.ndim != 1:
        v = v.reshape(-1) if v.ndim == 0 else v
        if v.ndim != 1:
            raise ValueError(f"values: expected a 1-D array, got shape {v.shape}")
    return _pulloff.locus_one(
        model_json,
        parameter,
        np.ascontiguousarray(v),
        _one("radius", radius),
        _one("youngs_modulus", youngs_modulus),
        _one("poisson_ratio", poisson_ratio),
        base_rh,
        _one("contact_angle_deg", contact_angle_deg),
        _one("surface_tension", surface_tension),
        _one("molecular_volume", molecular_volume),
        _one("temperature", temperature),
    )


def run(
    scene: Union[Mapping[str, Any], str, "os.PathLike[str]"],
    out: Union[None, str, "os.PathLike[str]"] = None,
    *,
    root: Union[None, str, "os.PathLike[str]"] = None,
) -> Dict[str, Any]:
    """Runs a scene as ``pulloff run SCENE.json [--out DIR]`` does and returns the results:
    exactly what results.json holds, parsed.

    Args:
        scene: the scene as a dict (the JSON format of README "Scenes"), or the path of a scene
            file (a fit's data file is then found beside it; for a dict, relative to the
            current folder).
        out: a folder to write the whole output set into (results.json, CSVs, SVGs), replacing
            it as the command does; by default nothing is kept (the set is staged in the
            system's temporary folder, read, and removed).
        root: a folder every data file of the scene must lie in (a fit's ``data`` given as a
            file name), once resolved with symbolic links followed: a scene from elsewhere
            cannot make the run read any other file. A path outside it is refused before it is
            read, with a ValueError naming the field (``studies[0].data``) and the paths, never
            the file's contents. By default any path is read.

    A run that fails numerically does not raise: as in results.json, it is recorded with its
    error, and ``"failures"`` counts them.

    Raises:
        ValueError: an invalid scene, with the command's message (``invalid scene: ...``), or
            a data file outside ``root``.
        OSError: the scene file cannot be read or the outputs cannot be written.
    """
    target = None if out is None else os.fspath(out)
    folder = None if root is None else os.fspath(root)
    if isinstance(scene, Mapping):
        try:
            text = json.dumps(scene, allow_nan=False)
        except ValueError as e:
            # json.dumps says "Circular reference detected" for a dict that contains itself, and
            # "Out of range float values …" for NaN and infinities: each told as what it is.
            why = (
                "a dict or list that contains itself (JSON is a tree)"
                if "ircular" in str(e)
                else "a NaN or infinite number (JSON has neither)"
            )
            raise ValueError(f"invalid scene: (text): {why}: {e}") from None
        except TypeError as e:
            raise TypeError(f"scene: not JSON: {e}") from None
        return json.loads(_pulloff.run_scene(text, None, target, folder))
    if isinstance(scene, (str, os.PathLike)):
        return json.loads(_pulloff.run_scene(None, os.fspath(scene), target, folder))
    raise TypeError(f"scene: expected a dict or a file path, got {type(scene).__name__}")


def fit(
    radius: float,
    youngs_modulus: float,
    poisson_ratio: float,
    relative_humidity: float,
    *,
    data: Union[str, "os.PathLike[str]", Mapping[str, ArrayLike], Iterable[Mapping[str, float]]],
    parameters: Mapping[str, Mapping[str, float]],
    observable: Union[str, Mapping[str, Any]] = "fixed_load",
    contact_angle_deg: float = 0.0,
    surface_tension: float = 0.072,
    molecular_volume: float = 3.0e-29,
    temperature: float = 300.0,
    model: Model = "meniscus",
    molecular_film: Film = None,
    geometry: str = "paraboloid",
    compare: Sequence[Model] = (),
) -> Dict[str, Any]:
    """Fits model parameters to measured values (a scene's ``fit`` study), for the model and
    every model of ``compare``.

    Args:
        data: the measurements: a dict of columns (``{"relative_humidity": [...], "force":
            [...], "sigma": [...]}``: the variable that differs between measurements, the
            measured ``force`` (N) or ``distance`` (m), optionally ``sigma``), a list of such
            rows, or the path of a CSV file with those names in its header.
        parameters: the parameters to adjust, e.g. ``{"contact_angle_deg": {"min": 0, "max":
            89}, "radius": {"initial": 5e-8, "min": 1e-9, "max": 1e-6}}``.
        observable: ``"fixed_load"`` (pull-off force), ``"fixed_grips"`` (rupture distance) or
            ``{"stiffness": k, "quantity": "jump_force" | "snap_off_distance"}``.
        relative_humidity: the humidity of the inputs (the data may vary it row by row).

    Returns:
        ``{model tag: fit record}``, each record as results.json holds it: ``fit.parameters``
        (value, standard error, bounds), correlations, χ², AIC, BIC, residuals, warnings, or
        ``error`` if the fit failed.
    """
    def model_object(m: Model) -> Dict[str, Any]:
        return json.loads(_model_json(m, None, None))

    main = json.loads(_model_json(model, molecular_film, geometry))
    if isinstance(compare, (str, Mapping)):
        compare = (compare,)
    if isinstance(data, (str, os.PathLike)):
        rows: Any = os.path.abspath(os.fspath(data))
    elif isinstance(data, Mapping):
        columns = {k: np.atleast_1d(_floats(f"data[{k!r}]", v)) for k, v in data.items()}
        for k, c in columns.items():
            if c.ndim != 1:
                raise ValueError(f"data[{k!r}]: a column is 1-D, got an array of shape {c.shape}")
        lengths = {len(c) for c in columns.values()}
        if len(lengths) > 1:
            raise ValueError(
                "data: the columns differ in length: "
                + ", ".join(f"{k} has {len(c)}" for k, c in columns.items())
            )
        n = lengths.pop() if lengths else 0
        rows = [{k: float(c[i]) for k, c in columns.items()} for i in range(n)]
    else:
        rows = []
        for i, r in enumerate(data):
            if not isinstance(r, Mapping):
                raise TypeError(
                    f"data[{i}]: a row is a dict of column names to numbers, got "
                    f"{type(r).__name__}"
                )
            rows.append({k: _one(f"data[{i}][{k!r}]", v) for k, v in r.items()})
    # JSON has no NaN: a non-finite value is named here, by its row and column.
    for i, r in enumerate(rows if isinstance(rows, list) else []):
        for k, v in r.items():
            if not np.isfinite(v):
                raise ValueError(f"data[{i}][{k!r}] = {v}: allowed a finite number")
    if not isinstance(parameters, Mapping):
        raise TypeError(
            "parameters: expected a dict such as {\"radius\": {\"min\": 1e-9, \"max\": 1e-6}}, "
            f"got {type(parameters).__name__}"
        )
    for k, v in parameters.items():
        if not isinstance(v, Mapping):
            raise TypeError(
                f"parameters[{k!r}]: expected a dict of min, max and an optional initial, got "
                f"{type(v).__name__}"
            )
    liquid = {"contact_angle_deg": _one("contact_angle_deg", contact_angle_deg)}
    g, vm = _one("surface_tension", surface_tension), _one("molecular_volume", molecular_volume)
    if g != 0.072:
        liquid["surface_tension"] = g
    if vm != 3.0e-29:
        liquid["molecular_volume"] = vm
    scene = {
        "name": "python-fit",
        "sphere": {
            "radius": _one("radius", radius),
            "youngs_modulus": _one("youngs_modulus", youngs_modulus),
            "poisson_ratio": _one("poisson_ratio", poisson_ratio),
        },
        "liquid": liquid,
        "temperature": _one("temperature", temperature),
        "relative_humidity": _one("relative_humidity", relative_humidity),
        "model": main,
        "compare": [model_object(m) for m in compare],
        "studies": [
            {
                "kind": "fit",
                "observable": observable,
                "data": rows,
                "parameters": {k: dict(v) for k, v in parameters.items()},
            }
        ],
    }
    results = run(scene)
    return {r["model"]: r for r in results["runs"]}


def fit_curve(
    piezo: ArrayLike,
    force: ArrayLike,
    *,
    stiffness: float,
    relative_humidity: Union[float, ArrayLike],
    parameters: Mapping[str, Mapping[str, float]],
    model: Model = "meniscus",
    compare: Sequence[Model] = (),
    segment: Optional[ArrayLike] = None,
    sigma: Union[None, float, ArrayLike] = None,
    radius: float = 5e-8,
    youngs_modulus: float = 1e9,
    poisson_ratio: float = 0.3,
    contact_angle_deg: float = 0.0,
    surface_tension: float = 0.072,
    molecular_volume: float = 3.0e-29,
    temperature: float = 300.0,
    molecular_film: Film = None,
    geometry: str = "paraboloid",
) -> Dict[str, Any]:
    """Fits whole measured force curves (a scene's ``fit`` study with the observable
    ``{"stiffness": k, "quantity": "force_curve"}``), for the model and every model of
    ``compare``.

    Args:
        piezo: Z (m) of each point, increasing towards the surface, in recorded order.
        force: F (N) of each point, compressive positive (the cantilever's force).
        stiffness: the cantilever's k (N/m).
        relative_humidity: the humidity of the curve, or one per point (several curves, each
            curve's points together, fitted jointly with per-curve offsets).
        parameters: what to fit: physical parameters with ``min`` and ``max`` (and an optional
            ``initial``), e.g. ``{"contact_angle_deg": {"min": 0, "max": 89}}``, and the
            per-curve ``z_offset``, ``force_offset``, ``baseline_slope`` as ``{}`` (bounds and
            start estimated from each curve) or with ``min`` and ``max``.
        segment: ``"approach"`` / ``"retract"`` per point (or booleans, True for the retract);
            by default the largest Z splits each curve.
        sigma: the force's standard deviation (N), one for all points or one per point.
        radius, youngs_modulus, ...: the sphere and the liquid, as in :func:`fit`; the
            parameters fitted start from them.

    Returns:
        ``{model tag: run record}`` as results.json holds it: ``curve_fit`` with the parameters
        (value, standard error, bounds), correlations, χ², AIC, BIC and per curve its offsets,
        ``adhesion_force``, ``maugis_parameter`` and ``regime``; ``warnings``; or ``error``.
    """
    z = np.atleast_1d(_floats("piezo", piezo))
    f = np.atleast_1d(_floats("force", force))
    if z.ndim != 1 or f.ndim != 1 or len(z) != len(f):
        raise ValueError(
            f"piezo and force: 1-D arrays of one length, got shapes {z.shape} and {f.shape}"
        )
    n = len(z)
    columns: Dict[str, Any] = {"piezo_m": z, "force_N": f}
    rh = np.atleast_1d(_floats("relative_humidity", relative_humidity))
    if rh.size == n and n > 1:
        columns["relative_humidity"] = rh
        scene_rh = float(rh[0])
    elif rh.size == 1:
        scene_rh = float(rh[0])
    else:
        raise ValueError(
            f"relative_humidity: one number or one per point ({n}), got {rh.size} values"
        )
    if sigma is not None:
        sd = np.atleast_1d(_floats("sigma", sigma))
        if sd.size == 1:
            sd = np.full(n, float(sd[0]))
        if sd.size != n:
            raise ValueError(f"sigma: one number or one per point ({n}), got {sd.size} values")
        columns["sigma_N"] = sd
    segments = None
    if segment is not None:
        seg = np.atleast_1d(np.asarray(segment))
        if seg.shape != (n,):
            raise ValueError(f"segment: one per point ({n}), got shape {seg.shape}")
        if seg.dtype == bool:
            segments = ["retract" if s else "approach" for s in seg]
        else:
            segments = [str(s) for s in seg]
    for name, c in columns.items():
        bad = np.flatnonzero(~np.isfinite(c))
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"data[{i}][{name!r}] = {c[i]}: allowed a finite number")
    if not isinstance(parameters, Mapping):
        raise TypeError(
            "parameters: expected a dict such as {\"contact_angle_deg\": {\"min\": 0, \"max\": "
            f"89}}, got {type(parameters).__name__}"
        )
    for k, v in parameters.items():
        if not isinstance(v, Mapping):
            raise TypeError(
                f"parameters[{k!r}]: expected a dict of min, max and an optional initial (or {{}} "
                f"for an offset), got {type(v).__name__}"
            )
    rows = []
    for i in range(n):
        row: Dict[str, Any] = {k: float(c[i]) for k, c in columns.items()}
        if segments is not None:
            row["segment"] = segments[i]
        rows.append(row)
    liquid = {"contact_angle_deg": _one("contact_angle_deg", contact_angle_deg)}
    g, vm = _one("surface_tension", surface_tension), _one("molecular_volume", molecular_volume)
    if g != 0.072:
        liquid["surface_tension"] = g
    if vm != 3.0e-29:
        liquid["molecular_volume"] = vm
    if isinstance(compare, (str, Mapping)):
        compare = (compare,)
    scene = {
        "name": "python-fit-curve",
        "sphere": {
            "radius": _one("radius", radius),
            "youngs_modulus": _one("youngs_modulus", youngs_modulus),
            "poisson_ratio": _one("poisson_ratio", poisson_ratio),
        },
        "liquid": liquid,
        "temperature": _one("temperature", temperature),
        "relative_humidity": scene_rh,
        "model": json.loads(_model_json(model, molecular_film, geometry)),
        "compare": [json.loads(_model_json(m, None, None)) for m in compare],
        "studies": [
            {
                "kind": "fit",
                "observable": {"stiffness": _one("stiffness", stiffness), "quantity": "force_curve"},
                "data": rows,
                "parameters": {k: dict(v) for k, v in parameters.items()},
            }
        ],
    }
    results = run(scene)
    return {r["model"]: r for r in results["runs"]}
