"""Tests of the pulloff Python package: closed forms, the command's own results to the last bit,
broadcasting, errors and their messages, a 100,000-humidity call, threads."""

import json
import math
import re
import os
import shutil
import subprocess
import tempfile
import threading

import numpy as np
import pytest

import pulloff

R, E, NU = 5e-8, 1e9, 0.3
GAMMA = 0.072
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def cli():
    """The `pulloff` command built by cargo (PULLOFF_CLI, else target/release/pulloff)."""
    exe = os.environ.get("PULLOFF_CLI") or os.path.join(ROOT, "target", "release", "pulloff")
    if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
        pytest.skip(f"the pulloff command is not built ({exe}); run cargo build --release")
    return exe


def run_cli(scene, *args):
    """Runs `pulloff run` on `scene` into a temporary folder; returns results.json parsed."""
    exe = cli()
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "scene.json")
        with open(path, "w") as f:
            json.dump(scene, f)
        out = os.path.join(d, "out")
        p = subprocess.run([exe, "run", path, "--out", out, *args], capture_output=True, text=True)
        assert p.returncode in (0, 1), p.stderr
        with open(os.path.join(out, "results.json")) as f:
            return json.load(f)


def check_cli(scene):
    """What `pulloff check` prints on stderr for `scene` (and its exit code)."""
    exe = cli()
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "scene.json")
        with open(path, "w") as f:
            json.dump(scene, f)
        p = subprocess.run([exe, "check", path], capture_output=True, text=True)
        return p.returncode, p.stderr.strip()


def scene_of(rh, model=None, compare=(), liquid=None, sphere=None, studies=None, **extra):
    s = {
        "name": "py",
        "sphere": sphere or {"radius": R, "youngs_modulus": E, "poisson_ratio": NU},
        "relative_humidity": rh,
        "model": model or {"kind": "meniscus"},
        "compare": list(compare),
        "studies": studies or [{"kind": "pulloff"}],
    }
    if liquid is not None:
        s["liquid"] = liquid
    s.update(extra)
    return s


def hexes(values):
    return [float(v).hex() for v in np.ravel(values)]


# Closed forms, written out here independently of the crate.


@pytest.mark.parametrize("radius", [1e-9, 5e-8, 1e-6])
@pytest.mark.parametrize("modulus", [1e6, 1e9, 1e12])
@pytest.mark.parametrize("angle", [0.0, 45.0, 85.0])
def test_jkr_closed_form(radius, modulus, angle):
    w = 2 * GAMMA * math.cos(math.radians(angle))  # the work of adhesion 2 gamma cos(theta)
    e_star = modulus / (1 - NU**2)
    r = pulloff.pulloff(radius, modulus, NU, 0.4, contact_angle_deg=angle, model="jkr")
    load, grips = r["fixed_load"], r["fixed_grips"]
    assert load["force"] == pytest.approx(-1.5 * math.pi * radius * w, rel=1e-12)
    assert grips["force"] == pytest.approx(-5 / 6 * math.pi * radius * w, rel=1e-12)
    a_c = (9 * math.pi * w * radius**2 / (8 * e_star)) ** (1 / 3)
    assert load["contact_radius"] == pytest.approx(a_c, rel=1e-12)
    assert math.isnan(load["meniscus_radius"])  # JKR has no meniscus


@pytest.mark.parametrize("radius", [1e-9, 5e-8, 1e-6])
@pytest.mark.parametrize("angle", [0.0, 60.0])
def test_dmt_closed_form(radius, angle):
    w = 2 * GAMMA * math.cos(math.radians(angle))
    r = pulloff.pulloff(radius, E, NU, [0.1, 0.5, 0.9], contact_angle_deg=angle, model="dmt")
    np.testing.assert_allclose(r["fixed_load"]["force"], -2 * math.pi * radius * w, rtol=1e-12)
    np.testing.assert_array_equal(r["fixed_load"]["contact_radius"], 0.0)


def test_the_meniscus_pulls_beyond_the_point_contact_force():
    rh = np.linspace(0.01, 0.99, 50)
    f = pulloff.pulloff(R, E, NU, rh)["fixed_load"]["force"]
    assert np.all(-f > 4 * math.pi * R * GAMMA * (1 - 1e-12))


# The command's own results, to the last bit.

RH = [0.01, 0.05, 0.2, 0.35, 0.5, 0.8, 0.95, 0.999]
MODELS = [
    {"kind": "meniscus"},
    {"kind": "jkr"},
    {"kind": "dmt"},
    {"kind": "maugis_dugdale"},
    {"kind": "bradley"},
    {"kind": "grobelny"},
    {"kind": "meniscus", "molecular_film": {"thickness": 8.4e-10, "mode": "exclude"}},
    {"kind": "meniscus", "geometry": "sphere"},
]


@pytest.fixture(scope="module")
def cli_results():
    scene = scene_of(
        RH,
        model=MODELS[0],
        compare=MODELS[1:],
        liquid={"contact_angle_deg": 20.0},
        studies=[{"kind": "pulloff", "stiffness": 2.0}],
    )
    return run_cli(scene)


@pytest.mark.parametrize("m", range(len(MODELS)))
def test_bit_for_bit_with_the_command(cli_results, m):
    spec = dict(MODELS[m])
    kind = spec.pop("kind")
    tag = {6: "meniscus-film-exclude-8.4e-10", 7: "meniscus-sphere"}.get(m, kind)
    runs = [r for r in cli_results["runs"] if r["model"] == tag]
    assert [r["relative_humidity"] for r in runs] == RH
    # The exact sphere refuses RH = 0.999 (the meniscus is taller than the sphere): a failed run
    # for the command, a ValueError for pulloff() (tested below); compare the others.
    failed = [r["relative_humidity"] for r in runs if "error" in r]
    assert failed == ([0.999] if tag == "meniscus-sphere" else [])
    runs = [r for r in runs if "error" not in r]
    py = pulloff.pulloff(
        R, E, NU, [r["relative_humidity"] for r in runs], contact_angle_deg=20.0, stiffness=2.0,
        model={"kind": kind, **spec}
    )
    for key in ["fixed_load", "fixed_grips"]:
        for q in ["force", "contact_radius", "approach", "meniscus_radius"]:
            want = []
            for r in runs:
                state = r["pulloff"][key]
                v = None if state is None else state.get(q)
                want.append(float("nan") if v is None else v)
            assert hexes(py[key][q]) == hexes(want), (key, q)
    for q in ["force", "approach", "piezo", "energy_dissipated"]:
        want = []
        for r in runs:
            spring = r["pulloff"].get("spring") or [{}]
            v = spring[0].get(q)
            want.append(float("nan") if v is None else v)
        assert hexes(py["spring"][q]) == hexes(want), ("spring", q)
    # The same warnings: each kind once, with the elements that carry it and the range of its
    # numbers, which holds each element's own.
    for mine, theirs in zip(per_element(py, len(runs)), runs):
        want = theirs.get("warnings", [])
        assert len(mine) == len(want), (mine, want)
        for w in want:
            assert sum(covers(g, w) for g in mine) == 1, (w, mine)


LEAD = re.compile(r"^\[[0-9, ]*\](, \[[0-9, ]*\])*( and [0-9]+ more \([0-9]+ elements\))?: ")


def per_element(r, n):
    """The warnings of each of the `n` elements of a 1-D call, sorted, without their leads."""
    out = [[] for _ in range(n)]
    assert len(r["warnings"]) == len(r["warnings_at"])
    for text, (at,) in zip(r["warnings"], r["warnings_at"]):
        lead = LEAD.match(text)
        assert lead, text
        for i in at:
            out[i].append(text[lead.end():])
    return [sorted(w) for w in out]


NUMBER = r"(-?[0-9]+(?:\.[0-9]+)?(?:[eE][-+]?[0-9]+)?)"
RANGE = re.compile(NUMBER + "\u2013" + NUMBER)


def covers(group, one):
    """Whether the grouped warning `group` (without its lead) is of the kind of the one-element
    warning `one`, each number of `one` inside its range ("a/R = 0.12\u20130.31") or equal."""
    parts = RANGE.split(group)
    texts, lows, highs = parts[0::3], parts[1::3], parts[2::3]
    m = re.fullmatch(NUMBER.join(re.escape(t) for t in texts), one)
    return bool(m) and all(float(lo) <= float(v) <= float(hi)
                           for lo, hi, v in zip(lows, highs, m.groups()))


def test_run_returns_what_results_json_holds():
    scene = scene_of([0.05, 0.5], compare=[{"kind": "jkr"}],
                     studies=[{"kind": "path"}, {"kind": "pulloff"}],
                     plots=[{"kind": "path", "x": "force", "y": "contact_radius"}])
    ours = pulloff.run(scene)
    theirs = run_cli(scene)
    for r in ours["runs"] + theirs["runs"]:
        r["stats"].pop("seconds", None)
    assert ours == theirs


def test_run_writes_only_with_out(tmp_path):
    before = set(os.listdir(tempfile.gettempdir()))
    scene = scene_of(0.3)
    r = pulloff.run(scene)
    assert r["failures"] == 0 and len(r["runs"]) == 1
    after = set(os.listdir(tempfile.gettempdir()))
    assert not [n for n in after - before if "pulloff-python" in n]
    out = tmp_path / "set"
    r2 = pulloff.run(scene, out=out)
    assert (out / "results.json").exists()
    with open(out / "results.json") as f:
        assert json.load(f) == r2


def test_run_of_a_scene_file_finds_its_data():
    r = pulloff.run(os.path.join(ROOT, "configs", "fit_example.json"))
    fits = {x["model"]: x for x in r["runs"]}
    assert set(fits) == {"meniscus", "jkr", "maugis_dugdale"}


def test_run_keeps_data_files_inside_root(tmp_path):
    with open(os.path.join(ROOT, "configs", "fit_example.json")) as f:
        scene = json.load(f)
    scene["compare"], scene["plots"] = [], []
    inside = tmp_path / "inside"
    (inside / "data").mkdir(parents=True)
    shutil.copy(os.path.join(ROOT, "configs", "data", "fit_example.csv"), inside / "data" / "d.csv")
    secret = tmp_path / "secret.csv"
    secret.write_text("relative_humidity,force\nTOPSECRET,1\n")
    (inside / "data" / "link.csv").symlink_to(secret)

    def with_data(name):
        s = json.loads(json.dumps(scene))
        s["studies"][0]["data"] = name
        return s

    # Inside the root: runs, from a dict (paths from the current folder) or a scene file.
    ok = pulloff.run(with_data(str(inside / "data" / "d.csv")), root=inside)
    assert "error" not in ok["runs"][0]
    (inside / "scene.json").write_text(json.dumps(with_data("data/d.csv")))
    again = pulloff.run(inside / "scene.json", root=inside)["runs"][0]["fit"]
    assert again["parameters"] == ok["runs"][0]["fit"]["parameters"]
    # Outside it, by a path, a '..' or a symbolic link: refused, naming the field, without the
    # file's contents.
    for scene_file, name in [(None, str(secret)), ("scene.json", "../secret.csv"),
                             ("scene.json", "data/link.csv"), (None, str(inside / "data/link.csv")),
                             ("scene.json", "data/missing.csv")]:
        s = with_data(name)
        if scene_file:
            (inside / scene_file).write_text(json.dumps(s))
            s = inside / scene_file
        with pytest.raises(ValueError, match=r"^invalid scene: studies\[0\]\.data = ") as e:
            pulloff.run(s, root=inside)
        assert "TOPSECRET" not in str(e.value) and "inside root" in str(e.value)
    with pytest.raises(ValueError, match="^root = "):
        pulloff.run(with_data(str(secret)), root=tmp_path / "nowhere")


def test_run_records_a_numerical_failure_instead_of_raising():
    # At RH = 0.999 the meniscus is taller than this 20 nm sphere, which the exact-sphere
    # geometry refuses (tests/scenes/one_run_fails.json); the other run is still there.
    scene = scene_of([0.3, 0.999], model={"kind": "meniscus", "geometry": "sphere"},
                     sphere={"radius": 2e-8, "youngs_modulus": E, "poisson_ratio": NU},
                     studies=[{"kind": "path"}])
    r = pulloff.run(scene)
    assert r["failures"] == 1
    assert "error" not in r["runs"][0] and "z* =" in r["runs"][1]["error"]
    # The same inputs to pulloff() raise: the model refuses them (a ValueError, with the reason).
    with pytest.raises(ValueError, match=r"^pulloff / meniscus-sphere at RH = 0.999 \(element \[1\]"):
        pulloff.pulloff(2e-8, E, NU, [0.3, 0.999], geometry="sphere")


# Broadcasting.


def test_broadcasting_shapes():
    radius = np.array([[2e-8], [5e-8], [1e-7]])
    rh = np.linspace(0.1, 0.9, 4)
    r = pulloff.pulloff(radius, E, NU, rh)
    for key in ["fixed_load", "fixed_grips"]:
        for q, v in r[key].items():
            assert v.shape == (3, 4), (key, q)
    assert r["lambda"].shape == (3, 4)
    # Each element is the scalar call's, bit for bit.
    for i in range(3):
        for j in range(4):
            one = pulloff.pulloff(float(radius[i, 0]), E, NU, float(rh[j]))
            assert one["fixed_load"]["force"].hex() == float(r["fixed_load"]["force"][i, j]).hex()


def test_scalars_give_numpy_floats():
    r = pulloff.pulloff(R, E, NU, 0.3)
    f = r["fixed_load"]["force"]
    assert isinstance(f, np.float64) and isinstance(f, float)
    assert all(not w.startswith("[") for w in r["warnings"])
    r0 = pulloff.pulloff(R, E, NU, np.array(0.3))
    assert r0["fixed_load"]["force"] == f


def test_warnings_are_grouped_by_text():
    rh = np.full((300, 2), 0.4)
    r = pulloff.pulloff(R, E, NU, rh, model="dmt")
    assert len(r["warnings"]) < 10
    note = [i for i, w in enumerate(r["warnings"]) if "constant-force branch" in w]
    assert len(note) == 1
    text = r["warnings"][note[0]]
    assert text.startswith("[0, 0], [0, 1], [1, 0] and 597 more (600 elements): dmt: ")
    rows, cols = r["warnings_at"][note[0]]
    assert len(rows) == 600 and r["fixed_grips"]["force"][rows, cols].shape == (600,)


def test_warnings_are_grouped_by_kind_with_the_range_of_their_numbers():
    # Each humidity's a/R, z*, ... differ: one warning per kind, its numbers as ranges.
    rh = np.linspace(0.01, 0.99, 100_000)
    r = pulloff.pulloff(R, E, NU, rh)
    kinds = [LEAD.sub("", w) for w in r["warnings"]]
    assert len(kinds) < 20, kinds[:20]
    assert any(RANGE.search(k) for k in kinds), kinds
    assert sum(len(a) for (a,) in r["warnings_at"]) >= 100_000
    # Each element's own warnings (a scalar call) are each of exactly one of those kinds, at
    # that element.
    for i in [0, 1, 4_999, 50_000, 99_999]:
        at = [k for k, (a,) in zip(kinds, r["warnings_at"]) if i in set(a.tolist())]
        own = pulloff.pulloff(R, E, NU, rh[i])["warnings"]
        assert len(own) == len(at), (i, own, at)
        for w in own:
            assert sum(covers(k, w) for k in at) == 1, (i, w, at)


MEMORY = r"""
import resource
import numpy as np
import pulloff

rh = np.linspace(0.01, 0.99, 1_000_000)
pulloff.pulloff(5e-8, 1e9, 0.3, rh[::1000])
with open("/proc/self/statm") as f:
    before = int(f.read().split()[1]) * resource.getpagesize()
r = pulloff.pulloff(5e-8, 1e9, 0.3, rh, contact_angle_deg=20.0)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
arrays = [v for d in (r["fixed_load"], r["fixed_grips"]) for v in d.values()] + [r["lambda"]]
print(peak - before, sum(a.nbytes for a in arrays))
"""


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="reads /proc (Linux)")
def test_memory_stays_within_the_outputs():
    # A million humidities, the rest scalars: the scalars are not copied out to a million each,
    # so the call's peak memory is about its output arrays (9 float64 arrays) and no more.
    import sys

    p = subprocess.run([sys.executable, "-c", MEMORY], capture_output=True, text=True,
                       cwd=tempfile.gettempdir())
    assert p.returncode == 0, p.stderr
    grown, outputs = map(int, p.stdout.split())
    assert outputs == 9 * 8 * 1_000_000
    assert grown <= 2.5 * outputs, (grown / outputs)


def test_empty_arrays():
    r = pulloff.pulloff(R, E, NU, np.array([]))
    assert r["fixed_load"]["force"].shape == (0,)
    assert r["warnings"] == []
    r = pulloff.pulloff(np.zeros((0, 3)) + R, E, NU, [0.1, 0.2, 0.3])
    assert r["fixed_grips"]["approach"].shape == (0, 3)


def test_stiffness_broadcasts():
    r = pulloff.pulloff(R, E, NU, [0.3, 0.6], stiffness=[[1.0], [10.0]])
    assert r["spring"]["force"].shape == (2, 2)
    np.testing.assert_array_equal(r["spring"]["stiffness"], [[1, 1], [10, 10]])
    assert np.all(np.isfinite(r["spring"]["force"]))


def test_nan_only_where_a_pulloff_does_not_exist():
    # Maugis-Dugdale has no fixed-grips fold below lambda = 0.937947; the film-excluded meniscus
    # no meniscus below z* = h_m.
    r = pulloff.pulloff(R, E, NU, [0.3, 0.9], model="maugis_dugdale")
    assert np.isfinite(r["fixed_grips"]["force"][0]) and np.isnan(r["fixed_grips"]["force"][1])
    assert any(w.startswith("[1]: maugis_dugdale: no fixed-grips pull-off") for w in r["warnings"])
    r = pulloff.pulloff(R, E, NU, [0.1, 0.5], molecular_film={"thickness": 8.4e-10, "mode": "exclude"})
    assert np.isnan(r["fixed_load"]["force"][0]) and np.isfinite(r["fixed_load"]["force"][1])
    assert any(w.startswith("[0]: z* =") and "no pull-off" in w for w in r["warnings"])


def test_a_hundred_thousand_humidities():
    rh = np.linspace(0.01, 0.99, 100_000)
    r = pulloff.pulloff(R, E, NU, rh)
    f = r["fixed_load"]["force"]
    assert f.shape == (100_000,)
    assert np.all(np.isfinite(f))
    assert np.all(np.isfinite(r["fixed_grips"]["approach"]))
    # The tension at pull-off falls with humidity towards 4 pi R gamma.
    assert np.all(np.diff(f) > 0)
    for i in [0, 12_345, 99_999]:
        one = pulloff.pulloff(R, E, NU, float(rh[i]))
        assert one["fixed_load"]["force"].hex() == float(f[i]).hex()


# Errors and their messages.

BAD = [
    ({"radius": -1.0}, "sphere.radius = -1.0: allowed a finite number > 0"),
    ({"radius": 2.0}, "sphere.radius = 2.0: allowed 1e-10 <= value <= 1e0 m"),
    ({"youngs_modulus": 1e14}, "sphere.youngs_modulus = 100000000000000.0: allowed 1e3 <= value <= 1e13 Pa"),
    ({"poisson_ratio": 0.7}, "sphere.poisson_ratio = 0.7: allowed -1 < poisson_ratio <= 0.5"),
    ({"relative_humidity": 1.5}, "relative_humidity = 1.5: allowed 0 < relative_humidity < 1"),
    ({"relative_humidity": 0.0}, "relative_humidity = 0.0: allowed 0 < relative_humidity < 1"),
    ({"contact_angle_deg": 90.0}, None),
    ({"temperature": 5000.0}, None),
    ({"surface_tension": -0.1}, None),
    ({"molecular_volume": 1.0}, None),
    ({"stiffness": -1.0}, "studies[0].stiffness = -1.0: allowed a stiffness in N/m, 1e-12 <= k <= 1e12"),
    ({"model": "hertz"}, None),
    ({"model": "jkr", "geometry": "sphere"}, None),
    ({"molecular_film": 1e-3}, None),
]


def kwargs_and_scene(bad):
    kw = {"radius": R, "youngs_modulus": E, "poisson_ratio": NU, "relative_humidity": 0.5}
    kw.update(bad)
    sphere = {k: kw[k] for k in ["radius", "youngs_modulus", "poisson_ratio"]}
    liquid = {k: kw[k] for k in ["contact_angle_deg", "surface_tension", "molecular_volume"] if k in kw}
    model = {"kind": kw.get("model", "meniscus")}
    if "geometry" in kw:
        model["geometry"] = kw["geometry"]
    if "molecular_film" in kw:
        model["molecular_film"] = {"thickness": kw["molecular_film"], "mode": "validity"}
    study = {"kind": "pulloff"}
    if "stiffness" in kw:
        study["stiffness"] = kw["stiffness"]
    scene = scene_of(kw["relative_humidity"], model=model, liquid=liquid or None, sphere=sphere,
                     studies=[study])
    if "temperature" in kw:
        scene["temperature"] = kw["temperature"]
    return kw, scene


@pytest.mark.parametrize("bad,message", BAD)
def test_errors_carry_the_commands_message(bad, message):
    kw, scene = kwargs_and_scene(bad)
    args = [kw.pop(k) for k in ["radius", "youngs_modulus", "poisson_ratio", "relative_humidity"]]
    with pytest.raises(ValueError) as e:
        pulloff.pulloff(*args, **kw)
    code, stderr = check_cli(scene)
    assert code == 2
    assert stderr == f"error: invalid scene: {e.value}"
    if message is not None:
        assert str(e.value) == message


def test_errors_name_the_element():
    with pytest.raises(ValueError) as e:
        pulloff.pulloff(R, E, NU, [[0.1, 0.2], [0.3, float("nan")]])
    assert str(e.value) == (
        "relative_humidity = NaN: allowed 0 < relative_humidity < 1 "
        "(element [1, 1] of the broadcast inputs)"
    )
    with pytest.raises(ValueError, match=r"sphere.radius = inf: allowed a finite number > 0 \(element \[2\]"):
        pulloff.pulloff([R, R, float("inf")], E, NU, 0.5)


def test_a_bad_value_is_reported_before_another_elements_failure():
    # Element [0] fails in the model (the meniscus taller than this 20 nm sphere), element [2]
    # is out of range: the bad value is what is reported, as if every element were checked first.
    with pytest.raises(ValueError, match=r"^relative_humidity = 1.5: .*\(element \[2\]"):
        pulloff.pulloff(2e-8, E, NU, [0.999, 0.3, 1.5], geometry="sphere")
    with pytest.raises(ValueError, match=r"^pulloff / meniscus-sphere at RH = 0.999 \(element \[0\]"):
        pulloff.pulloff(2e-8, E, NU, [0.999, 0.3, 0.5], geometry="sphere")


def test_many_elements_on_every_core_keep_the_order_of_one_at_a_time():
    # 20,000 elements span several chunks of rayon's pool: the values are those of single
    # calls, and of two bad elements far apart the first in C order is the one reported.
    rh = np.linspace(0.02, 0.98, 20_000)
    many = pulloff.pulloff(R, E, NU, rh)
    for i in (0, 4_999, 12_345, 19_999):
        one = pulloff.pulloff(R, E, NU, float(rh[i]))
        assert many["fixed_load"]["force"][i] == one["fixed_load"]["force"]
        assert many["fixed_grips"]["approach"][i] == one["fixed_grips"]["approach"]
    bad = rh.copy()
    bad[17_000], bad[3_000] = 1.5, 2.5
    with pytest.raises(ValueError, match=r"^relative_humidity = 2.5: .*\(element \[3000\]"):
        pulloff.pulloff(R, E, NU, bad)


def test_shapes_that_do_not_broadcast_are_numpys_message():
    with pytest.raises(ValueError) as e:
        pulloff.pulloff([R, 2 * R], E, NU, [0.1, 0.2, 0.3])
    with pytest.raises(ValueError) as want:
        np.broadcast_shapes((2,), (), (), (3,), (), (), (), ())
    assert str(e.value) == str(want.value)


@pytest.mark.parametrize("value", [None, "big", b"x", ["a", "b"], {"r": 1}])
def test_wrong_types_are_type_errors(value):
    with pytest.raises(TypeError, match="^radius: expected"):
        pulloff.pulloff(value, E, NU, 0.5)


def test_ragged_lists_are_value_errors():
    with pytest.raises(ValueError, match="^relative_humidity: "):
        pulloff.pulloff(R, E, NU, [[0.1], [0.2, 0.3]])


def test_continuation_error_is_a_runtime_error():
    assert issubclass(pulloff.ContinuationError, RuntimeError)
    assert pulloff.ContinuationError.__module__ == "pulloff"


def test_model_names():
    assert set(pulloff.MODELS) >= {"meniscus", "jkr", "dmt", "bradley", "maugis_dugdale", "grobelny"}
    with pytest.raises(ValueError, match='^model.kind = "jrk": allowed one of "meniscus"'):
        pulloff.pulloff(R, E, NU, 0.5, model="jrk")
    with pytest.raises(TypeError):
        pulloff.pulloff(R, E, NU, 0.5, model=3)


# Paths and loci.


def test_path_has_its_landmarks_and_stability():
    p = pulloff.path(R, E, NU, 0.05, stiffness=[1.0, 10.0])
    n = len(p["force"])
    assert n > 10
    for k in ["contact_radius", "approach", "meniscus_radius", "chart", "contact_stiffness",
              "stable_fixed_load", "stable_fixed_grips"]:
        assert len(p[k]) == n, k
    assert p["stable_spring"].shape == (n, 2)
    assert list(p["landmarks"]) == ["A", "C", "D", "H"]
    assert p["landmarks"]["C"]["fixed_load"] and p["landmarks"]["H"]["fixed_grips"]
    assert set(p["chart"]) == {"contact", "bridge"}
    assert p["stable_fixed_load"][0] and not p["stable_fixed_load"][-1]
    c = pulloff.pulloff(R, E, NU, 0.05)["fixed_load"]
    assert p["pulloff"]["fixed_load"]["force"] == pytest.approx(c["force"], rel=1e-12)
    assert len(p["spring"]) == 2 and p["spring"][0]["stiffness"] == 1.0


def test_path_is_the_commands_csv():
    exe = cli()
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "scene.json")
        with open(path, "w") as f:
            json.dump(scene_of(0.2, studies=[{"kind": "path"}]), f)
        subprocess.run([exe, "run", path, "--out", os.path.join(d, "out")], check=True,
                       capture_output=True)
        (csv,) = [n for n in os.listdir(os.path.join(d, "out")) if n.startswith("path_")]
        with open(os.path.join(d, "out", csv)) as f:
            rows = [line.rstrip("\n").split(",") for line in f][1:]
    p = pulloff.path(R, E, NU, 0.2)
    assert [r[0] for r in rows] == list(p["chart"])
    assert hexes([float(r[1]) for r in rows]) == hexes(p["force"])
    assert hexes([float(r[3]) for r in rows]) == hexes(p["approach"])
    assert [r[6] == "1" for r in rows] == list(p["stable_fixed_load"])


def test_force_curve_is_the_commands_record_and_csv():
    exe = cli()
    ks = [1.0, 100.0, 200.0]
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "scene.json")
        with open(path, "w") as f:
            json.dump(scene_of(0.05, compare=[{"kind": "jkr"}],
                               studies=[{"kind": "force_curve", "stiffness": ks}]), f)
        subprocess.run([exe, "run", path, "--out", os.path.join(d, "out")], check=True,
                       capture_output=True)
        with open(os.path.join(d, "out", "results.json")) as f:
            runs = json.load(f)["runs"]
        csvs = {}
        for r in runs:
            for c in r["force_curve"]:
                with open(os.path.join(d, "out", c["csv"])) as f:
                    csvs[c["csv"]] = [line.rstrip("\n").split(",") for line in f][1:]
    for r, model in zip(runs, ["meniscus", "jkr"]):
        py = pulloff.force_curve(R, E, NU, 0.05, stiffness=ks, model=model)
        assert len(py["force_curve"]) == len(r["force_curve"]) == 3
        for mine, theirs in zip(py["force_curve"], r["force_curve"]):
            for key in ["stiffness", "trigger_force", "adhesion_force", "hysteresis_energy"]:
                assert mine[key] == theirs[key], key
            for key in ["approach_jump", "retract_jump"]:
                if theirs[key] is None:
                    assert mine[key] is None
                    continue
                for field in ["piezo", "force", "approach", "contact_radius", "energy_dissipated"]:
                    assert mine[key][field] == theirs[key][field], (key, field)
                assert mine[key]["at"] == theirs[key]["at"]
                assert mine[key]["landing"]["on"] == theirs[key]["landing"]["on"]
                assert mine[key]["landing"]["force"] == theirs[key]["landing"]["force"]
            rows = csvs[theirs["csv"]]
            approach = [row for row in rows if row[0] == "approach"]
            retract = [row for row in rows if row[0] == "retract"]
            for segment, table in [("approach", approach), ("retract", retract)]:
                assert hexes([float(row[1]) for row in table]) == hexes(mine[segment]["piezo"])
                assert hexes([float(row[2]) for row in table]) == hexes(mine[segment]["force"])
                assert [row[6] for row in table] == list(mine[segment]["branch"])
    # The meniscus model's snap-in at H (Z = -z*) under k = 1 N/m, none under 200 N/m.
    m = pulloff.force_curve(R, E, NU, 0.05, stiffness=ks)
    z_star = m["derived"]["meniscus_height"]
    assert m["force_curve"][0]["approach_jump"]["piezo"] == pytest.approx(-z_star, rel=1e-12)
    assert m["force_curve"][2]["approach_jump"] is None


def test_force_curve_refuses_bad_input():
    with pytest.raises(ValueError, match=r"studies\[0\]\.trigger_force = -1e-9: allowed .*0 <= trigger_force"):
        pulloff.force_curve(R, E, NU, 0.05, stiffness=1.0, trigger_force=-1e-9)
    with pytest.raises(ValueError, match=r"studies\[0\]\.stiffness\[0\] = 0.0"):
        pulloff.force_curve(R, E, NU, 0.05, stiffness=0.0)
    with pytest.raises(ValueError, match="grobelny"):
        pulloff.force_curve(R, E, NU, 0.05, stiffness=1.0, model="grobelny")


def test_path_of_a_value_model_is_refused():
    with pytest.raises(ValueError, match="grobelny"):
        pulloff.path(R, E, NU, 0.3, model="grobelny")


def test_locus_agrees_with_pulloff():
    rh = np.linspace(0.05, 0.95, 7)
    l = pulloff.locus(R, E, NU, values=rh)
    assert l["continued"]
    asked = l["values"][l["requested"]]
    np.testing.assert_array_equal(np.sort(asked), rh)
    direct = pulloff.pulloff(R, E, NU, asked)
    np.testing.assert_allclose(l["fixed_load"]["force"][l["requested"]],
                               direct["fixed_load"]["force"], rtol=1e-9)
    np.testing.assert_allclose(l["fixed_grips"]["approach"][l["requested"]],
                               direct["fixed_grips"]["approach"], rtol=1e-9)


def test_locus_over_the_modulus_and_its_errors():
    e = np.geomspace(1e8, 1e11, 5)
    l = pulloff.locus(R, E, NU, 0.3, parameter="youngs_modulus", values=e)
    direct = pulloff.pulloff(R, e, NU, 0.3)
    np.testing.assert_allclose(l["fixed_load"]["force"][l["requested"]],
                               direct["fixed_load"]["force"], rtol=1e-9)
    with pytest.raises(ValueError, match=r"relative_humidity = 1.2: .* \(values\[1\]\)"):
        pulloff.locus(R, E, NU, values=[0.1, 1.2])
    with pytest.raises(ValueError, match="each value listed once"):
        pulloff.locus(R, E, NU, values=[0.1, 0.1])
    with pytest.raises(ValueError, match="studies\\[0\\].parameter"):
        pulloff.locus(R, E, NU, 0.3, parameter="humidity", values=[0.1])
    with pytest.raises(TypeError):
        pulloff.locus(R, E, NU, parameter="radius", values=[1e-8])


# Fits.


def test_fit_recovers_the_truth_of_the_example_data():
    # configs/data/fit_example.csv: synthetic pull-offs of theta = 20 deg, R = 50 nm, 2 % noise.
    data = os.path.join(ROOT, "configs", "data", "fit_example.csv")
    fits = pulloff.fit(8e-8, E, NU, 0.5, data=data, contact_angle_deg=40.0,
                       parameters={"contact_angle_deg": {"min": 0, "max": 89},
                                   "radius": {"min": 1e-9, "max": 1e-6}},
                       compare=["jkr"])
    assert set(fits) == {"meniscus", "jkr"}
    p = fits["meniscus"]["fit"]["parameters"]
    assert p["contact_angle_deg"]["value"] == pytest.approx(20, abs=5)
    assert p["radius"]["value"] == pytest.approx(5e-8, rel=0.2)


def test_fit_takes_columns():
    rh = np.linspace(0.1, 0.9, 9)
    truth = pulloff.pulloff(6e-8, E, NU, rh)["fixed_load"]["force"]
    fits = pulloff.fit(5e-8, E, NU, 0.5, data={"relative_humidity": rh, "force": truth},
                       parameters={"radius": {"min": 1e-8, "max": 1e-7}})
    assert fits["meniscus"]["fit"]["parameters"]["radius"]["value"] == pytest.approx(6e-8, rel=1e-6)


def test_fit_curve_gives_the_commands_numbers_for_the_measured_curve():
    # configs/data/afm_sin_curve.csv (a measured curve, no segment column): fitted through
    # fit_curve from numpy columns and by `pulloff run configs/fit_curve.json`, the same numbers.
    with open(os.path.join(ROOT, "configs", "data", "afm_sin_curve.csv")) as f:
        lines = [line for line in f if not line.startswith("#")]
    data = dict(zip(lines[0].strip().split(","),
                    np.loadtxt(lines[1:], delimiter=",", unpack=True)))
    parameters = {"contact_angle_deg": {"min": 0, "max": 89},
                  "youngs_modulus": {"min": 1e6, "max": 1e12},
                  "z_offset": {}, "force_offset": {}, "baseline_slope": {}}
    fits = pulloff.fit_curve(data["piezo_m"], data["force_N"], stiffness=1.1841,
                             relative_humidity=0.4, parameters=parameters, model="jkr",
                             compare="maugis_dugdale", radius=2e-8, youngs_modulus=1.5e11,
                             poisson_ratio=0.27, contact_angle_deg=30.0)
    assert set(fits) == {"jkr", "maugis_dugdale"}
    with open(os.path.join(ROOT, "configs", "fit_curve.json")) as f:
        scene = json.load(f)
    scene["compare"] = [{"kind": "maugis_dugdale"}]
    scene["plots"] = []
    scene["studies"][0]["data"] = os.path.join(ROOT, "configs", "data", "afm_sin_curve.csv")
    want = {r["model"]: r for r in run_cli(scene)["runs"]}
    for tag in ("jkr", "maugis_dugdale"):
        got, exp = fits[tag]["curve_fit"], want[tag]["curve_fit"]
        for name in ("contact_angle_deg", "youngs_modulus"):
            assert got["parameters"][name] == exp["parameters"][name]
        assert got["curves"][0]["adhesion_force"] == exp["curves"][0]["adhesion_force"]
        assert got["chi_square"] == exp["chi_square"]
    c = fits["jkr"]["curve_fit"]["curves"][0]
    assert c["adhesion_force"] < 0 and c["regime"] in ("JKR", "DMT", "Maugis-Dugdale")


def test_fit_curve_refuses_bad_input_naming_it():
    z = np.linspace(0, 1e-8, 40)
    with pytest.raises(ValueError, match="piezo and force"):
        pulloff.fit_curve(z, z[:5], stiffness=1.0, relative_humidity=0.5,
                          parameters={"z_offset": {}})
    f = np.where(z > 5e-9, 1.0, 0.0) * 1e-9
    f[3] = np.nan
    with pytest.raises(ValueError, match=r"data\[3\]\['force_N'\]"):
        pulloff.fit_curve(z, f, stiffness=1.0, relative_humidity=0.5,
                          parameters={"z_offset": {}})
    with pytest.raises(TypeError, match=r"parameters\['z_offset'\]"):
        pulloff.fit_curve(z, z, stiffness=1.0, relative_humidity=0.5,
                          parameters={"z_offset": 3})
    with pytest.raises(ValueError, match="relative_humidity"):
        pulloff.fit_curve(z, z, stiffness=1.0, relative_humidity=[0.1, 0.2],
                          parameters={"z_offset": {}})


# Threads.


def test_two_threads_at_once():
    rh = np.linspace(0.02, 0.98, 20_000)
    want = pulloff.pulloff(R, E, NU, rh)["fixed_load"]["force"]
    got = [None, None]

    def work(i):
        got[i] = pulloff.pulloff(R, E, NU, rh)["fixed_load"]["force"]

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for g in got:
        assert hexes(g) == hexes(want)


def test_ctrl_c_stops_a_long_call():
    # 200,000 humidities under a spring (each traces its path, ~30-50 us: seconds of work);
    # SIGINT after 0.2 s stops the call within milliseconds. (Without the spring the direct
    # pull-offs take 0.4 us an element: a million may end before the signal.)
    import signal
    import time

    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals are delivered to the main thread")
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.2, lambda: os.kill(os.getpid(), signal.SIGINT))
    try:
        rh = np.linspace(0.01, 0.99, 200_000)
        # What the whole call would take, from a hundredth of it timed just before.
        start = time.perf_counter()
        pulloff.pulloff(R, E, NU, rh[::100], stiffness=1.0)
        whole = 100 * (time.perf_counter() - start)
        start = time.perf_counter()
        timer.start()
        with pytest.raises(KeyboardInterrupt):
            pulloff.pulloff(R, E, NU, rh, stiffness=1.0)
        # Stopped within a fraction of it (a call that saw the signal only at its end would
        # take all of it).
        assert time.perf_counter() - start < 0.3 * whole + 0.5, whole
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, old)


# One long call (a fit, a locus) in a subprocess: its CPU time uninterrupted, then the same call
# with SIGINT a tenth of that into it. CPU time, not wall time, so that the machine's load does
# not enter; a call that only sees the signal after it finished uses all of its time again.
INTERRUPTED = r"""
import os, signal, sys, threading, time
import numpy as np
import pulloff

R, E, NU = 5e-8, 1e9, 0.3
kind = sys.argv[1]
if kind == "fit":
    # A CSV file, which the native side reads: the call is then the fit, no Python.
    rh = np.linspace(0.05, 0.95, 50_000)
    force = pulloff.pulloff(6e-8, E, NU, rh, contact_angle_deg=20.0)["fixed_load"]["force"]
    data = os.path.abspath(f"pulloff-interrupted-{os.getpid()}.csv")
    with open(data, "w") as f:
        f.write("relative_humidity,force\n")
        f.writelines(f"{h!r},{v!r}\n" for h, v in zip(rh.tolist(), force.tolist()))

    def call():
        pulloff.fit(5e-8, E, NU, 0.5, data=data,
                    parameters={"radius": {"min": 1e-8, "max": 1e-7},
                                "contact_angle_deg": {"min": 0, "max": 89}})
else:
    values = np.linspace(0.01, 0.99, 1_000_000)

    def call():
        pulloff.locus(R, E, NU, values=values)

start = time.process_time()
call()
full = time.process_time() - start
signal.signal(signal.SIGINT, signal.default_int_handler)
timer = threading.Timer(full / 10, lambda: os.kill(os.getpid(), signal.SIGINT))
start = time.process_time()
timer.start()
try:
    call()
    print("finished", full)
except KeyboardInterrupt:
    print("interrupted", full, time.process_time() - start)
finally:
    if kind == "fit":
        os.remove(data)
"""


@pytest.mark.parametrize("kind", ["fit", "locus"])
def test_ctrl_c_stops_a_long_fit_or_locus_inside_it(kind):
    import sys

    p = subprocess.run([sys.executable, "-c", INTERRUPTED, kind], capture_output=True, text=True,
                       cwd=tempfile.gettempdir())
    assert p.returncode == 0, p.stderr
    outcome, *times = p.stdout.split()
    assert outcome == "interrupted", p.stdout
    full, stopped = map(float, times)
    # Stopped well before the call would have finished (the signal came at a tenth of it).
    assert stopped < full / 2, (full, stopped)


def test_the_gil_is_released_while_computing():
    # While another thread computes 300,000 pull-offs, this one keeps running Python code.
    import time

    rh = np.linspace(0.01, 0.99, 300_000)
    worker = threading.Thread(target=pulloff.pulloff, args=(R, E, NU, rh))
    ticks = 0
    worker.start()
    while worker.is_alive():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    assert ticks > 20


# Arguments that are not what they seem: named, never silently converted.


def test_booleans_and_masked_arrays_are_refused():
    with pytest.raises(TypeError, match="relative_humidity: expected numbers, got booleans"):
        pulloff.pulloff(R, E, NU, np.array([True, False]))
    masked = np.ma.masked_array([0.2, 0.5, 0.7], mask=[False, True, False])
    with pytest.raises(ValueError, match="relative_humidity: a masked array with 1 masked values"):
        pulloff.pulloff(R, E, NU, masked)
    # A masked array with nothing masked is just its values.
    plain = np.ma.masked_array([0.2, 0.5], mask=[False, False])
    assert hexes(pulloff.pulloff(R, E, NU, plain)["fixed_load"]["force"]) == hexes(
        pulloff.pulloff(R, E, NU, [0.2, 0.5])["fixed_load"]["force"])


def test_bad_fit_data_and_parameters_name_the_argument():
    theta = {"contact_angle_deg": {"min": 0, "max": 89}}
    rh = [0.2, 0.4, 0.6]
    force = [-5.3e-8, -4.9e-8, -4.7e-8]
    with pytest.raises(ValueError, match=r"data\['force'\]: a column is 1-D, got an array of shape \(3, 1\)"):
        pulloff.fit(R, E, NU, 0.5, data={"relative_humidity": rh,
                                         "force": np.array(force)[:, None]}, parameters=theta)
    with pytest.raises(TypeError, match=r"data\[1\]: a row is a dict of column names to numbers, got int"):
        pulloff.fit(R, E, NU, 0.5, data=[{"relative_humidity": 0.2, "force": -5e-8}, 3],
                    parameters=theta)
    with pytest.raises(ValueError, match=r"data\[1\]\['force'\] = nan: allowed a finite number"):
        pulloff.fit(R, E, NU, 0.5, data={"relative_humidity": rh,
                                         "force": [force[0], float("nan"), force[2]]},
                    parameters=theta)
    with pytest.raises(TypeError, match=r"data\[0\]\['force'\]: expected numbers, got booleans"):
        pulloff.fit(R, E, NU, 0.5, data=[{"relative_humidity": 0.2, "force": True}],
                    parameters=theta)
    with pytest.raises(TypeError, match="parameters: expected a dict"):
        pulloff.fit(R, E, NU, 0.5, data={"relative_humidity": rh, "force": force},
                    parameters=["contact_angle_deg"])
    with pytest.raises(TypeError, match=r"parameters\['radius'\]: expected a dict of min, max"):
        pulloff.fit(R, E, NU, 0.5, data={"relative_humidity": rh, "force": force},
                    parameters={"radius": 5e-8})


def test_a_scene_that_contains_itself_or_nan_says_which():
    scene = json.loads(open(os.path.join(ROOT, "configs", "default.json")).read())
    scene["notes"] = [scene]
    with pytest.raises(ValueError, match="a dict or list that contains itself"):
        pulloff.run(scene)
    scene = json.loads(open(os.path.join(ROOT, "configs", "default.json")).read())
    scene["relative_humidity"] = [0.2, float("nan")]
    with pytest.raises(ValueError, match="a NaN or infinite number"):
        pulloff.run(scene)


@pytest.mark.parametrize("model", [
    {"kind": "meniscus", "molecular_film": {"thickness": 3e-10, "mode": "exclude"}},
    {"kind": "bradley"},
])
def test_warnings_of_text_and_of_values_group_alike_across_pieces(model):
    # Models whose pull-offs come from their runs give their warnings as texts (grouped by their
    # text with the numbers taken out); the rest as values. Either way, over many pieces of
    # elements, each kind once, its ranges exactly the lowest and highest of its elements'.
    rh = np.linspace(0.01, 0.99, 700)
    r = pulloff.pulloff(R, E, NU, rh, model=model)
    groups = [LEAD.sub("", w) for w in r["warnings"]]
    assert len(set(groups)) == len(groups), groups
    ones = [pulloff.pulloff(R, E, NU, float(x), model=model)["warnings"] for x in rh]
    for g, (at,) in zip(groups, r["warnings_at"]):
        mine = [w for i in at for w in ones[i] if covers(g, w)]
        assert len(mine) == len(at), (g, len(mine), len(at))
        # Each number's range: the lowest and highest its elements write.
        parts = RANGE.split(g)
        texts = parts[0::3]
        pattern = NUMBER.join(re.escape(t) for t in texts)
        for k, (lo, hi) in enumerate(zip(parts[1::3], parts[2::3])):
            values = [float(re.fullmatch(pattern, w).group(k + 1)) for w in mine]
            assert (float(lo), float(hi)) == (min(values), max(values)), (g, k)
    # Some kind spans more than one piece (of 64 elements).
    assert max(len(a) for (a,) in r["warnings_at"]) > 64
