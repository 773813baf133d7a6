"""The explorer (web/dist, built by web/build.sh) driven headless in Chromium through
`pulloff serve`, against the `pulloff` command: the numbers shown, the URL, every input, the
messages for invalid values, the downloaded scene, a dropped measured curve, no console errors.

Environment: PULLOFF_CLI (default target/release/pulloff), CHROMIUM (default /usr/bin/chromium),
WEB_DIST (default web/dist). Writes target/explorer.png and target/explorer-timing.json.
"""

import json
import math
import os
import statistics
import subprocess
import sys
from pathlib import Path

import pytest
from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[2]
CLI = os.environ.get("PULLOFF_CLI", str(ROOT / "target" / "release" / "pulloff"))
DIST = os.environ.get("WEB_DIST", str(ROOT / "web" / "dist"))
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
OUTPUTS = [
    "fixed-load-force",
    "fixed-load-contact-radius",
    "fixed-load-approach",
    "fixed-grips-force",
    "fixed-grips-approach",
    "jump-force",
    "adhesion-force",
    "hysteresis-energy",
    "lambda",
]


@pytest.fixture(scope="module")
def server():
    proc = subprocess.Popen(
        [CLI, "serve", DIST, "--port", "0"], stdout=subprocess.PIPE, text=True
    )
    line = proc.stdout.readline()
    url = next(w for w in line.split() if w.startswith("http://"))
    yield url
    proc.terminate()
    proc.wait()


@pytest.fixture(scope="module")
def browser():
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield b
        b.close()


class Page:
    """A page of the explorer and every console error or uncaught exception it had."""

    def __init__(self, browser, server, query=""):
        self.page = browser.new_page(viewport={"width": 1500, "height": 1300}, accept_downloads=True)
        self.errors = []
        self.page.on("console", lambda m: m.type == "error" and self.errors.append(m.text))
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.goto(server + ("?" + query if query else ""))
        self.page.wait_for_selector("body[data-ready=true]", timeout=30000)

    def outputs(self):
        out = {}
        for id in OUTPUTS:
            v = self.page.get_attribute("#" + id, "data-value")
            out[id] = None if v is None else float(v)
        return out

    def set(self, id, value):
        """Types `value` into the input `id` and commits it (the change event)."""
        if self.page.evaluate(f"document.getElementById('{id}').tagName") == "SELECT":
            self.page.select_option("#" + id, value)
        else:
            self.page.fill("#" + id, value)
            self.page.dispatch_event("#" + id, "change")

    def message(self):
        box = self.page.locator("#message")
        return box.text_content() if box.is_visible() else None

    def scene(self):
        return self.page.evaluate("JSON.stringify(window.explorer.scene())")

    def close(self):
        errors = self.errors
        self.page.close()
        assert errors == [], errors


def run(scene_text, tmp_path, name="scene"):
    path = tmp_path / f"{name}.json"
    path.write_text(scene_text)
    out = tmp_path / f"{name}-out"
    r = subprocess.run([CLI, "run", str(path), "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return json.loads((out / "results.json").read_text())


def close(a, b, rel=1e-12):
    if a is None or b is None:
        return a is None and b is None
    return a == b or abs(a - b) <= rel * max(abs(a), abs(b))


def expected(results):
    """The shown outputs as results.json of the main model has them."""
    runs = results["runs"]
    path = next(r for r in runs if r["study"] == "path")
    curve = next(r for r in runs if r["study"] == "force_curve")["force_curve"][0]
    p = path["pulloff"]
    fl, fg = p.get("fixed_load"), p.get("fixed_grips")
    spring = (p.get("spring") or [None])[0]
    return {
        "fixed-load-force": fl and fl["force"],
        "fixed-load-contact-radius": fl and fl["contact_radius"],
        "fixed-load-approach": fl and fl["approach"],
        "fixed-grips-force": fg and fg["force"],
        "fixed-grips-approach": fg and fg["approach"],
        "jump-force": spring and spring["force"],
        "adhesion-force": curve["adhesion_force"],
        "hysteresis-energy": curve["hysteresis_energy"],
        "lambda": path["derived"]["lambda"],
    }


@pytest.mark.parametrize(
    "query",
    [
        "",
        "model=jkr&stiffness=10&compare=dmt,meniscus",
        "radius=2e-8&youngs_modulus=1.5e11&poisson_ratio=0.27&contact_angle_deg=30&relative_humidity=0.5&stiffness=0.1",
        "model=maugis_dugdale&relative_humidity=0.05&stiffness=40",
        "model=bradley&geometry=sphere&relative_humidity=0.7",
        "model=meniscus&molecular_film_thickness=8.4e-10&molecular_film_mode=exclude&relative_humidity=0.8",
    ],
)
def test_the_numbers_shown_are_the_commands(browser, server, tmp_path, query):
    page = Page(browser, server, query)
    shown = page.outputs()
    with page.page.expect_download() as d:
        page.page.click("#download-scene")
    scene_path = tmp_path / "downloaded.json"
    d.value.save_as(scene_path)
    results = run(scene_path.read_text(), tmp_path)
    want = expected(results)
    # The same code compiled twice (x86-64, wasm32): bit for bit but where the two libm differ in
    # the last bit (7.6e-16 at worst, Maugis-Dugdale, seen 2026-12-21).
    for id in OUTPUTS:
        assert close(shown[id], want[id], 1e-13), (id, shown[id], want[id])
    assert sum(v is not None for v in shown.values()) >= 6, shown
    # Labels are shown as the command writes them, and no number reads NaN or undefined.
    spring = (next(r for r in results["runs"] if r["study"] == "path")["pulloff"].get("spring") or [None])[0]
    if query == "":
        assert spring and spring.get("at") == "C-D", spring  # the default view has its jump in C-D
    if spring and spring.get("at"):
        assert page.page.text_content("#jump-at") == spring["at"]
        assert page.page.get_attribute("#jump-at", "data-value") == spring["at"]
    text = page.page.text_content("#results")
    assert not any(w in text for w in ["NaN", "undefined", "Infinity"]), text
    page.close()


def test_the_url_holds_the_view(browser, server):
    query = "radius=1e-7&youngs_modulus=3e9&relative_humidity=0.45&model=jkr&compare=meniscus&stiffness=2"
    page = Page(browser, server, query)
    for id, v in [("radius", "1e-7"), ("youngs_modulus", "3e9"), ("relative_humidity", "0.45"), ("stiffness", "2")]:
        assert page.page.input_value("#" + id) == v
    assert page.page.input_value("#model") == "jkr"
    assert page.page.is_checked("#compare-meniscus")
    first = page.outputs()
    page.set("contact_angle_deg", "20")
    url = page.page.url
    assert "contact_angle_deg=20" in url and "model=jkr" in url, url
    changed = page.outputs()
    page.close()
    again = Page(browser, server, url.split("?", 1)[1])
    assert again.outputs() == changed
    assert changed != first
    again.close()


# For each input: a new value, the outputs it must change and those it must leave alone.
INPUTS = [
    ("relative_humidity", "0.6", ["fixed-load-force", "lambda"], []),
    ("radius", "1e-7", ["fixed-load-force", "fixed-load-contact-radius", "lambda"], []),
    ("youngs_modulus", "5e9", ["fixed-load-contact-radius", "lambda"], []),
    ("poisson_ratio", "0.1", ["fixed-load-contact-radius", "lambda"], []),
    ("contact_angle_deg", "40", ["fixed-load-force", "lambda"], []),
    ("surface_tension", "0.05", ["fixed-load-force", "lambda"], []),
    ("temperature", "330", ["fixed-load-force", "lambda"], []),
    ("molecular_volume", "2e-29", ["fixed-load-force", "lambda"], []),
    ("stiffness", "10", ["jump-force"], ["fixed-load-force", "fixed-grips-approach", "lambda"]),
    ("trigger_force", "3e-7", [], ["fixed-load-force", "jump-force", "adhesion-force", "lambda"]),
    ("model", "maugis_dugdale", ["fixed-load-force", "fixed-grips-approach"], ["lambda"]),
]


@pytest.mark.parametrize("id,value,changes,keeps", INPUTS, ids=[i[0] for i in INPUTS])
def test_each_input_changes_what_it_should(browser, server, id, value, changes, keeps):
    page = Page(browser, server)
    before = page.outputs()
    page.set(id, value)
    assert page.message() is None
    after = page.outputs()
    for o in changes:
        assert after[o] != before[o], (o, before[o], after[o])
    for o in keeps:
        assert after[o] == before[o], (o, before[o], after[o])
    scene = json.loads(page.scene())
    if id == "trigger_force":
        assert scene["studies"][1]["trigger_force"] == float(value)
    page.close()


@pytest.mark.parametrize(
    "id,value",
    [
        ("radius", "-1"),
        ("radius", "abc"),
        ("youngs_modulus", "1e20"),
        ("poisson_ratio", "0.7"),
        ("relative_humidity", "1"),
        ("contact_angle_deg", "95"),
        ("temperature", "0"),
        ("stiffness", "0"),
        ("stiffness", "1e400"),
        ("stiffness", "abc"),
        ("trigger_force", "1"),
        ("molecular_film_thickness", "1"),
    ],
)
def test_an_invalid_value_shows_the_check_message(browser, server, tmp_path, id, value):
    page = Page(browser, server)
    good = page.outputs()
    page.set(id, value)
    shown = page.message()
    path = tmp_path / "invalid.json"
    path.write_text(page.scene())
    r = subprocess.run([CLI, "check", str(path)], capture_output=True, text=True)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert shown == r.stderr.strip().removeprefix("error: "), (shown, r.stderr)
    # The box the message names is marked, and only it.
    marked = page.page.evaluate("[...document.querySelectorAll('.invalid')].map((e) => e.id)")
    assert marked == [id], (marked, shown)
    assert page.outputs() == good  # the last valid view stays
    # Put right, the message goes.
    page.set(id, {"trigger_force": "", "molecular_film_thickness": ""}.get(id, "0.3" if id != "radius" else "5e-8"))
    if id in ("radius", "trigger_force", "molecular_film_thickness"):
        assert page.message() is None
    page.close()


def test_a_dropped_curve_is_fitted_as_the_command_fits_it(browser, server, tmp_path):
    query = "radius=2e-8&youngs_modulus=1.5e11&poisson_ratio=0.27&contact_angle_deg=30&relative_humidity=0.4&model=jkr&stiffness=1.1841"
    page = Page(browser, server, query)
    page.page.set_input_files("#curve-file", str(ROOT / "configs" / "data" / "afm_sin_curve.csv"))
    page.page.wait_for_selector("#fit-summary", timeout=60000)
    theta = float(page.page.get_attribute("#fit-summary", "data-value"))
    scene = page.page.evaluate("JSON.stringify(window.explorer.lastFitScene)")
    results = run(scene, tmp_path, "fit")
    fit = next(r for r in results["runs"] if r["study"] == "fit")
    want = fit["curve_fit"]["parameters"]["contact_angle_deg"]["value"]
    # The same fit compiled twice, for x86-64 and for wasm32: their libm differ in the last bits,
    # the trust region then takes slightly different steps and stops where its tolerance holds
    # (2e-6 degrees apart, seen 2026-12-21), so 1e-12 is not asked of a fitted value; the
    # difference must stay far below what the data determine (a thousandth of the standard error).
    se = fit["curve_fit"]["parameters"]["contact_angle_deg"]["standard_error"]
    assert close(theta, want, 1e-6) and abs(theta - want) < 1e-3 * se, (theta, want, se)
    assert 0 < theta < 89
    page.page.click("#fit button")
    assert float(page.page.input_value("#contact_angle_deg")) == pytest.approx(theta, rel=1e-5)
    page.close()


def slider_timings(page, compare):
    """The medians over 100 moves of each slider (after 20 to warm up): the engine, the plots,
    the redraw (`update` from start to end) and the whole input event (its handler included)."""
    page.page.goto(server_url(page) + (f"?compare={compare}" if compare else ""))
    page.page.wait_for_selector("body[data-ready=true]")
    report = {}
    for slider in ["relative_humidity", "stiffness", "radius", "youngs_modulus"]:
        event = page.page.evaluate(
            """(id) => { const s = document.getElementById(id + '-slider'); const v0 = Number(s.value);
               window.explorer.timings.splice(0); const event = [];
               for (let i = 0; i < 120; i++) {
                 s.value = String(Math.min(1000, Math.max(0, v0 + (i % 24) * 4 - 48)));
                 const t0 = performance.now();
                 s.dispatchEvent(new Event('input'));
                 event.push(performance.now() - t0);
               }
               return event.slice(20); }""",
            slider,
        )
        t = page.page.evaluate("window.explorer.timings.splice(0)")[20:]
        assert len(t) == 100 and all(math.isfinite(x["total"]) for x in t)
        report[slider] = {k: statistics.median(x[k] for x in t) for k in ["engine", "draw", "total"]}
        report[slider]["event"] = statistics.median(event)
        report[slider]["event_p90"] = sorted(event)[89]
        report[slider]["locus_recomputed"] = sum(x["locus"] for x in t)
    return report


def server_url(page):
    return page.page.url.split("?", 1)[0]


def test_the_page_as_shown_and_how_fast_it_redraws(browser, server):
    """Writes target/explorer.png (looked at by eye) and target/explorer-timing.json: the time
    of each redraw as sliders move, the meniscus model alone and with two models compared
    (reported in the README; not asserted: the machine is shared)."""
    page = Page(browser, server, "compare=jkr,maugis_dugdale")
    page.page.screenshot(path=str(ROOT / "target" / "explorer.png"), full_page=True)
    report = slider_timings(page, None)
    report["compared_with_jkr_and_maugis_dugdale"] = slider_timings(page, "jkr,maugis_dugdale")
    wasm = Path(DIST) / "pkg" / "pulloff_web_bg.wasm"
    report["wasm_bytes"] = wasm.stat().st_size
    (ROOT / "target" / "explorer-timing.json").write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps(report, indent=2), file=sys.stderr)
    assert report["wasm_bytes"] <= 2_000_000
    page.close()


@pytest.mark.parametrize(
    "query",
    ["model=toString&compare=constructor,__proto__,jkr,jkr", "model=__proto__&geometry=foo&unstable=bar"],
)
def test_a_crafted_url_is_read_as_far_as_it_makes_sense(browser, server, query):
    page = Page(browser, server, query)
    scene = json.loads(page.scene())
    assert scene["model"]["kind"] == "meniscus"
    assert [m["kind"] for m in scene["compare"]] == (["jkr"] if "jkr" in query else [])
    assert page.page.input_value("#unstable") == "fixed_load"
    assert page.outputs()["fixed-load-force"] is not None
    page.close()


def test_runs_that_all_fail_leave_an_empty_plot_and_say_why(browser, server):
    page = Page(browser, server, "radius=1e-10&model=meniscus&geometry=sphere")
    assert "failed" in page.page.text_content("#warnings")
    assert "nothing to draw" in page.page.text_content("#plot-path")
    # And back to a view that draws.
    page.set("radius", "5e-8")
    assert page.page.locator("#plot-path canvas").count() == 1
    page.close()


def test_a_dragged_slider_writes_the_url_ten_times_a_second_and_its_last_value(browser, server):
    """Chromium ignores history writes past 200 in 10 s: a drag (an input event a frame) writes
    the URL at most every 100 ms, and the last value always, at the latest 100 ms on or when the
    slider is let go (its change event)."""
    page = Page(browser, server)
    writes = page.page.evaluate(
        """async () => {
             let n = 0;
             const replace = history.replaceState.bind(history);
             history.replaceState = (...a) => { n++; replace(...a); };
             const s = document.getElementById('radius-slider');
             const t0 = performance.now();
             for (let i = 0; i < 60; i++) {
               s.value = String(500 + i);
               s.dispatchEvent(new Event('input'));
             }
             const elapsed = performance.now() - t0;
             const during = n;
             await new Promise((r) => setTimeout(r, 250));
             return { during, after: n, elapsed, url: location.search,
                      box: document.getElementById('radius').value };
           }"""
    )
    assert writes["during"] <= 2 + writes["elapsed"] / 100, writes
    # The last move was held back and written by the trailing write, or (when it came 100 ms or
    # more after the write before it) written at once.
    assert 0 <= writes["after"] - writes["during"] <= 1, writes
    assert f"radius={writes['box']}" in writes["url"], writes
    # Let go at once: the change event writes the held-back value without waiting.
    url = page.page.evaluate(
        """() => { const s = document.getElementById('radius-slider');
                   s.value = '700'; s.dispatchEvent(new Event('input'));
                   s.value = '701'; s.dispatchEvent(new Event('input'));
                   s.dispatchEvent(new Event('change'));
                   return [location.search, document.getElementById('radius').value]; }"""
    )
    assert f"radius={url[1]}" in url[0], url
    page.close()


def test_typing_in_a_box_recomputes_without_a_commit(browser, server, tmp_path):
    """A value typed (the input event, as Playwright's fill gives it) is taken at once, as the
    command computes it; committing it (Enter, leaving the box) computes nothing again."""
    page = Page(browser, server)
    before = page.outputs()
    page.page.fill("#radius", "1e-7")
    assert "radius=1e-7" in page.page.url, page.page.url
    shown = page.outputs()
    assert shown["fixed-load-force"] != before["fixed-load-force"]
    want = expected(run(page.scene(), tmp_path))
    for id in OUTPUTS:
        assert close(shown[id], want[id], 1e-13), (id, shown[id], want[id])
    n = page.page.evaluate("window.explorer.timings.length")
    page.page.dispatch_event("#radius", "change")
    page.page.press("#radius", "Enter")
    assert page.page.evaluate("window.explorer.timings.length") == n
    # Half typed: the message shows, the last whole value's view stays.
    page.page.fill("#trigger_force", "1e")
    assert page.message() is not None and "trigger_force" in page.message()
    assert page.outputs() == shown
    page.close()


def test_the_url_keeps_options_a_compared_model_takes(browser, server):
    page = Page(browser, server, "model=meniscus&geometry=sphere&molecular_film_thickness=1e-9")
    page.set("model", "jkr")
    page.page.check("#compare-meniscus")
    page.page.dispatch_event("#compare-meniscus", "change")
    url = page.page.url
    assert "geometry=sphere" in url and "molecular_film_thickness=1e-9" in url, url
    scene = json.loads(page.scene())
    page.close()
    again = Page(browser, server, url.split("?", 1)[1])
    assert json.loads(again.scene()) == scene
    again.close()


def test_a_bad_row_of_a_dropped_curve_is_named_by_its_line_in_the_file(browser, server, tmp_path):
    lines = (ROOT / "configs" / "data" / "afm_sin_curve.csv").read_text().splitlines()
    header = next(i for i, l in enumerate(lines) if l.strip() and not l.startswith("#"))
    # A comment and a blank line more before the data, and a force that is not a number on the
    # file's line 40 (1-based).
    lines[header + 1:header + 1] = ["# a note the instrument wrote", ""]
    cells = lines[39].split(",")
    force = next(j for j, h in enumerate(lines[header].split(",")) if h.strip().startswith("force"))
    cells[force] = "nan"
    lines[39] = ",".join(cells)
    path = tmp_path / "bad_row.csv"
    path.write_text("\n".join(lines) + "\n")
    page = Page(browser, server, "")
    page.page.set_input_files("#curve-file", str(path))
    page.page.wait_for_function("document.getElementById('fit').textContent.length > 0", timeout=60000)
    text = page.page.text_content("#fit")
    assert text.startswith("bad_row.csv, line 40: invalid scene: studies[0].data[31].force_N = "), text
    page.close()
