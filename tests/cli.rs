//! The `pulloff` binary on scenes: outputs, closed forms in results.json, and bad input.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn pulloff(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pulloff"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("pulloff-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn results_json_holds_the_closed_forms() {
    let out = scratch("closed");
    let o = pulloff(&[
        "run",
        "tests/scenes/closed_forms.json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(results["scene"], "closed_forms");
    let runs = results["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2 * 4 * 2, "one run per (study, model, RH)");
    let (r, gamma, theta) = (2e-7, 0.072, 20f64.to_radians());
    let gc = gamma * theta.cos();
    let (e_star, w) = (5e9 / (1.0 - 0.25 * 0.25), 2.0 * gc);
    for run in runs {
        let model = run["model"].as_str().unwrap();
        let load = &run["pulloff"]["fixed_load"];
        let grips = &run["pulloff"]["fixed_grips"];
        let z_star = num(&run["derived"]["meniscus_height"]);
        // The Kelvin radius at 295 K.
        let rh = num(&run["relative_humidity"]);
        let r_k = gamma * 3.0e-29 / (1.380649e-23 * 295.0 * (1.0 / rh).ln());
        assert!(rel(z_star, 2.0 * r_k * theta.cos()) < 1e-12);
        match model {
            "jkr" => {
                assert!(rel(num(&load["force"]), -3.0 * PI * r * gc) < 1e-10);
                let a = (9.0 * PI * w * r * r / (8.0 * e_star)).cbrt();
                assert!(rel(num(&load["contact_radius"]), a) < 1e-10);
                assert!(rel(num(&grips["force"]), -5.0 / 3.0 * PI * r * gc) < 1e-10);
            }
            "dmt" => {
                assert!(rel(num(&load["force"]), -4.0 * PI * r * gc) < 1e-10);
            }
            "meniscus" | "bradley" => {
                assert!(num(&load["force"]) <= -4.0 * PI * r * gc * (1.0 - 1e-12));
                assert!(rel(num(&grips["approach"]), -z_star) < 1e-10);
                assert!(num(&grips["force"]).abs() < 1e-10 * 4.0 * PI * r * gc);
                let d = run["landmarks"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|l| l["name"] == "D")
                    .unwrap();
                assert!(rel(num(&d["force"]), -4.0 * PI * r * gc) < 1e-10);
            }
            other => panic!("unexpected model {other}"),
        }
        // A path takes continuation steps; a pull-off run may find its landmarks directly.
        if run["study"] == "path" {
            assert!(run["stats"]["steps"].as_u64().unwrap() > 0);
        }
        assert!(run["stats"]["residual_evaluations"].as_u64().unwrap() > 0);
        assert!(run["stats"]["seconds"].as_f64().unwrap() >= 0.0);
        match run["study"].as_str().unwrap() {
            "path" => {
                let csv = out.join(run["csv"].as_str().unwrap());
                let text = std::fs::read_to_string(csv).unwrap();
                assert!(text.starts_with(
                    "chart,force_N,contact_radius_m,approach_m,meniscus_radius_m,\
                     stiffness_N_per_m,stable_fixed_load,stable_fixed_grips\n"
                ));
                assert!(text.lines().count() > 10);
                assert!(!text.contains("NaN") && !text.contains("inf"));
            }
            "pulloff" => assert!(run.get("csv").is_none(), "a pull-off study writes no CSV"),
            other => panic!("unexpected study {other}"),
        }
    }
    let text = std::fs::read_to_string(out.join("results.json")).unwrap();
    assert!(!text.contains("NaN") && !text.contains("Infinity"));
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn every_shipped_scene_runs_and_writes_its_figure() {
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let mut names: Vec<_> = std::fs::read_dir(&configs)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    names.sort();
    assert!(names.len() >= 6, "{names:?}");
    for path in names {
        let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
        let out = scratch(&format!("config-{stem}"));
        let o = pulloff(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            o.status.success(),
            "{stem}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(out.join("results.json").exists(), "{stem}");
        let svgs = std::fs::read_dir(&out)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .path()
                    .extension()
                    .is_some_and(|x| x == "svg")
            })
            .count();
        assert!(svgs >= 1, "{stem} writes a plot");
        if stem.starts_with("fig") {
            assert!(out.join(format!("{stem}.svg")).exists(), "{stem}.svg");
        }
        let check = pulloff(&["check", path.to_str().unwrap()]);
        assert!(check.status.success());
        std::fs::remove_dir_all(&out).unwrap();
    }
}

const GOOD: &str = r#"{
  "name": "bad",
  "sphere": {"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
  "relative_humidity": [0.05, 0.35],
  "model": {"kind": "meniscus"},
  "studies": [{"kind": "path"}]
}"#;

fn refused(name: &str, scene: &str, expected: &[&str]) {
    let dir = scratch(&format!("bad-{name}"));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("scene.json");
    std::fs::write(&file, scene).unwrap();
    let out = dir.join("out");
    let o = pulloff(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{name}: {stderr}");
    for e in expected {
        assert!(stderr.contains(e), "{name}: {stderr:?} should name {e:?}");
    }
    assert!(!out.exists(), "{name}: no output for an invalid scene");
    let o = pulloff(&["check", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_scenes_exit_2_naming_the_field_and_write_nothing() {
    refused(
        "unknown",
        &GOOD.replace(
            "\"poisson_ratio\": 0.3",
            "\"poisson_ratio\": 0.3, \"colour\": 1",
        ),
        &["sphere", "unknown field `colour`"],
    );
    refused(
        "rh",
        &GOOD.replace("[0.05, 0.35]", "[0.05, 1.2]"),
        &["relative_humidity[1]", "1.2", "0 < relative_humidity < 1"],
    );
    refused(
        "modulus",
        &GOOD.replace("1e9", "-1"),
        &["sphere.youngs_modulus", "-1", "> 0"],
    );
    refused("nan", &GOOD.replace("5e-8", "NaN"), &["sphere.radius"]);
    refused(
        "empty",
        &GOOD.replace("[0.05, 0.35]", "[]"),
        &["relative_humidity", "non-empty"],
    );
    refused(
        "kind",
        &GOOD.replace("\"path\"", "\"everything\""),
        &["studies[0]"],
    );
}

#[test]
fn a_missing_file_exits_2() {
    let o = pulloff(&[
        "run",
        "no/such/scene.json",
        "--out",
        "/tmp/never-written-by-pulloff",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("no/such/scene.json"), "{stderr}");
    assert!(!Path::new("/tmp/never-written-by-pulloff").exists());
}

#[test]
fn schema_describes_the_scene() {
    let o = pulloff(&["schema"]);
    assert!(o.status.success());
    let schema: Value = serde_json::from_slice(&o.stdout).unwrap();
    let props = &schema["properties"];
    for field in [
        "name",
        "sphere",
        "relative_humidity",
        "model",
        "studies",
        "plots",
    ] {
        assert!(props.get(field).is_some(), "schema lacks {field}");
    }
}

#[test]
fn pulloff_locus_runs_match_pulloff_runs_at_the_scene_humidities() {
    let out = scratch("locus");
    let o = pulloff(&[
        "run",
        "tests/scenes/locus.json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let runs = results["runs"].as_array().unwrap();
    let loci: Vec<_> = runs
        .iter()
        .filter(|r| r["study"] == "pulloff_locus")
        .collect();
    assert_eq!(loci.len(), 4, "one locus run per model");
    for locus in loci {
        let model = locus["model"].as_str().unwrap();
        assert_eq!(locus["parameter"], "relative_humidity");
        let entries = locus["locus"].as_array().unwrap();
        let requested: Vec<_> = entries
            .iter()
            .filter(|e| e["source"] == "requested")
            .collect();
        assert_eq!(requested.len(), 7, "{model}: every scene humidity");
        if model != "dmt" {
            assert!(
                entries.iter().any(|e| e["source"] == "continuation"),
                "{model}: where the continuation landed"
            );
        }
        for e in requested {
            let rh = num(&e["relative_humidity"]);
            let direct = runs
                .iter()
                .find(|r| {
                    r["study"] == "pulloff"
                        && r["model"] == model
                        && num(&r["relative_humidity"]) == rh
                })
                .unwrap();
            for which in ["fixed_load", "fixed_grips"] {
                let (a, b) = (&e[which], &direct["pulloff"][which]);
                assert_eq!(a.is_null(), b.is_null(), "{model} {which} at RH {rh}");
                if a.is_null() {
                    continue;
                }
                for q in ["force", "contact_radius", "approach"] {
                    let (x, y) = (num(&a[q]), num(&b[q]));
                    let scale = y.abs().max(1e-12 * num(&b["force"]).abs().max(1e-30));
                    assert!(
                        (x - y).abs() <= 1e-9 * scale.max(1e-15),
                        "{model} {which} {q} at RH {rh}: locus {x} vs run {y}"
                    );
                }
            }
        }
        let csv = std::fs::read_to_string(out.join(locus["csv"].as_str().unwrap())).unwrap();
        assert!(csv.starts_with("source,relative_humidity,fixed_load_force_N"));
        assert_eq!(csv.lines().count(), entries.len() + 1);
    }
    // Maugis-Dugdale's fixed-grips fold ends inside this humidity range, and says where.
    let md = runs
        .iter()
        .find(|r| r["study"] == "pulloff_locus" && r["model"] == "maugis_dugdale")
        .unwrap();
    let end = md["locus_events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["name"] == "fold reaches a = 0")
        .unwrap();
    assert!((num(&end["lambda"]) - 0.937947).abs() < 1e-5);
    assert!(out.join("locus.svg").exists());
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_failing_run_is_reported_and_the_others_are_written() {
    let out = scratch("one-fails");
    let o = pulloff(&[
        "run",
        "tests/scenes/one_run_fails.json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "a numerical failure exits 1");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("RH = 0.999") && stderr.contains("z* ="),
        "{stderr}"
    );
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let runs = results["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    assert_eq!(results["failures"], 1);
    let ok = runs.iter().find(|r| r["relative_humidity"] == 0.3).unwrap();
    assert!(ok.get("error").is_none());
    assert!(out.join(ok["csv"].as_str().unwrap()).exists());
    let bad = runs
        .iter()
        .find(|r| r["relative_humidity"] == 0.999)
        .unwrap();
    // The run is named by study, model tag (the exact-sphere meniscus is "meniscus-sphere")
    // and humidity.
    assert!(bad["error"]
        .as_str()
        .unwrap()
        .contains("path / meniscus-sphere / RH = 0.999"));
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn an_engine_failure_says_where_on_the_path() {
    let out = scratch("collapse");
    let o = pulloff(&[
        "run",
        "tests/scenes/step_collapse.json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let err = results["runs"][0]["error"].as_str().unwrap();
    for needle in [
        "step size collapsed",
        "arclength",
        "force =",
        "contact_radius =",
        "last good point",
    ] {
        assert!(err.contains(needle), "{err}");
    }
    // The failed run is still written, with no numbers where it has none.
    assert!(results["runs"][0]["pulloff"].is_null() || results["runs"][0].get("pulloff").is_none());
    let text = std::fs::read_to_string(out.join("results.json")).unwrap();
    assert!(!text.contains("NaN") && !text.contains("null,\n      \"contact_radius\""));
    std::fs::remove_dir_all(&out).unwrap();
}

/// The pull-off table carries each spring's jump beside results.json's record of it, cell for
/// cell; the humidities of a linear range are the decimals meant (0.15, not 0.15000000000000002).
#[test]
fn the_pulloff_table_holds_each_springs_jump_and_tidy_humidities() {
    let dir = scratch("spring-table");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("springs.json");
    std::fs::write(
        &scene,
        r#"{"name": "springs", "sphere": {"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
  "relative_humidity": {"from": 0.05, "to": 0.65, "points": 13}, "model": {"kind": "meniscus"},
  "studies": [{"kind": "pulloff", "stiffness": [1, 100, 1000]}]}"#,
    )
    .unwrap();
    let out = dir.join("out");
    let o = pulloff(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let results = std::fs::read_to_string(out.join("results.json")).unwrap();
    let results: Value = serde_json::from_str(&results).unwrap();
    let table = std::fs::read_to_string(out.join(results["tables"][0].as_str().unwrap())).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
    };
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let runs = results["runs"].as_array().unwrap();
    assert_eq!(rows.len(), 13);
    // Written as typed: 0.05 + 0.05 i, the shortest decimal of each.
    let meant = [
        "0.05", "0.1", "0.15", "0.2", "0.25", "0.3", "0.35", "0.4", "0.45", "0.5", "0.55", "0.6",
        "0.65",
    ];
    let mut at_seen = Vec::new();
    for ((row, run), rh) in rows.iter().zip(runs).zip(meant) {
        assert_eq!(row[column("relative_humidity")], rh);
        assert_eq!(run["relative_humidity"].to_string(), rh);
        for spring in run["pulloff"]["spring"].as_array().unwrap() {
            let k = num(&spring["stiffness"]);
            let k = if k == 1.0 {
                "k1"
            } else if k == 100.0 {
                "k100"
            } else {
                "k1000"
            };
            let cell = |q: &str| row[column(&format!("{k}_{q}"))];
            let same = |q: &str, v: &Value| {
                let c: f64 = cell(q).parse().unwrap();
                assert_eq!(c.to_bits(), num(v).to_bits(), "{k}_{q} at RH {rh}");
            };
            same("jump_force_N", &spring["force"]);
            same("jump_approach_m", &spring["approach"]);
            same("piezo_m", &spring["piezo"]);
            same("force_drop_N", &spring["force_drop"]);
            same("jump_distance_m", &spring["jump_distance"]);
            same("energy_dissipated_J", &spring["energy_dissipated"]);
            same("min_force_N", &spring["min_force"]);
            assert_eq!(cell("at"), spring["at"].as_str().unwrap());
            at_seen.push((rh, k, cell("at").to_string()));
        }
    }
    // At RH = 5 % (docs/physics.md, "Loading through a spring"): k = 1 N/m jumps inside C-D,
    // 100 N/m at the corner D (65 to 130 N/m), 1000 N/m follows the bridge to H.
    let at_5 = |k: &str| {
        at_seen
            .iter()
            .find(|(rh, kk, _)| *rh == "0.05" && *kk == k)
            .map(|t| t.2.as_str())
    };
    assert_eq!(
        (at_5("k1"), at_5("k100"), at_5("k1000")),
        (Some("C-D"), Some("D"), Some("H"))
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_locus_over_another_parameter_says_its_humidity_and_carries_both_pull_offs() {
    let dir = scratch("locus-rh");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = r#"{"name": "k", "sphere": {"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
        "relative_humidity": [0.05, 0.5], "model": {"kind": "meniscus"}, "compare": [{"kind": "jkr"}],
        "studies": [{"kind": "pulloff_locus", "parameter": "stiffness", "from": 1, "to": 1000, "points": 4, "spacing": "log"},
                    {"kind": "pulloff_locus", "parameter": "radius", "from": 2e-8, "to": 8e-8, "points": 3},
                    {"kind": "pulloff_locus"},
                    {"kind": "pulloff"}]}"#;
    std::fs::write(dir.join("k.json"), scene).unwrap();
    let out = dir.join("out");
    let o = pulloff(&[
        "run",
        dir.join("k.json").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let runs = results["runs"].as_array().unwrap();
    // The pull-offs at RH 5 % (the scene's first humidity), from the pull-off study.
    let at_first = |model: &str| {
        runs.iter()
            .find(|r| {
                r["study"] == "pulloff" && r["model"] == model && r["relative_humidity"] == 0.05
            })
            .unwrap()["pulloff"]["fixed_load"]["force"]
            .clone()
    };
    for r in runs.iter().filter(|r| r["study"] == "pulloff_locus") {
        match r["parameter"].as_str().unwrap() {
            "relative_humidity" => assert!(r.get("relative_humidity").is_none(), "{r}"),
            other => assert_eq!(r["relative_humidity"], 0.05, "{other}: {r}"),
        }
        if r["parameter"] == "stiffness" {
            let expected = at_first(r["model"].as_str().unwrap());
            for e in r["locus"].as_array().unwrap() {
                // F_C does not depend on the spring: every entry carries it, bit for bit.
                assert_eq!(e["fixed_load"]["force"], expected, "{e}");
            }
        }
    }
}

/// Every file of an output folder, with the run times ("seconds") masked.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let path = e.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let mut bytes = std::fs::read(&path).unwrap();
            if name == "results.json" {
                let text = String::from_utf8(bytes).unwrap();
                let mut masked = String::new();
                let mut rest = text.as_str();
                while let Some(at) = rest.find("\"seconds\":") {
                    let (head, tail) = rest.split_at(at + "\"seconds\":".len());
                    masked.push_str(head);
                    masked.push('0');
                    let end = tail
                        .find(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c)))
                        .unwrap_or(tail.len());
                    rest = &tail[end..];
                }
                masked.push_str(rest);
                bytes = masked.into_bytes();
            }
            (name, bytes)
        })
        .collect();
    files.sort();
    files
}

#[test]
fn the_files_are_the_same_on_one_thread_and_on_several() {
    // Paths, pull-offs with springs and force curves of three models at 17 humidities: more runs
    // than one chunk of the pool takes at a time on 3 threads, so chunks are handed over in turn.
    let mut dirs = Vec::new();
    // Then a fit study's four models, fitted side by side (configs/fit_curve.json).
    for (scene, tag) in [
        ("configs/afm.json", "threads"),
        ("configs/fit_curve.json", "fit-threads"),
    ] {
        for threads in ["1", "3"] {
            let out = scratch(&format!("{tag}{threads}"));
            let o = pulloff(&[
                "run",
                scene,
                "--out",
                out.to_str().unwrap(),
                "--threads",
                threads,
            ]);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            dirs.push(out);
        }
    }
    let (fit_one, fit_three) = (outputs(&dirs[2]), outputs(&dirs[3]));
    assert_eq!(
        fit_one.len(),
        7,
        "the manifest, results.json, fit.svg and a CSV a model: {:?}",
        fit_one.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for (a, b) in fit_one.iter().zip(&fit_three) {
        assert!(a.1 == b.1, "{} differs between --threads 1 and 3", a.0);
    }
    let (one, three) = (outputs(&dirs[0]), outputs(&dirs[1]));
    assert!(one.len() > 60, "{} files", one.len());
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&one), names(&three));
    for (a, b) in one.iter().zip(&three) {
        assert!(a.1 == b.1, "{} differs between --threads 1 and 3", a.0);
    }
    // And a bad count is refused as input.
    let o = pulloff(&["run", "configs/afm.json", "--threads", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--threads"));
}
