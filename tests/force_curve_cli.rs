//! The `force_curve` study at the command line: its records in results.json and its CSVs
//! (approach then retract, the jumps as vertical segments), the loop area by the trapezoid rule
//! on the CSV's points against the jumps' energies, and bad input refused with exit 2 naming
//! the field, the value and the allowed range, nothing written.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("force-curve-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn pulloff(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pulloff"))
        .args(args)
        .output()
        .unwrap()
}

/// R = 50 nm, E = 1 GPa, ν = 0.3 with `fields` (JSON members, without braces).
fn scene(fields: &str) -> String {
    format!(
        r#"{{"name": "fc", "sphere": {{"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3}},
  {fields}}}"#
    )
}

fn run(name: &str, text: &str) -> (PathBuf, Output) {
    let dir = scratch(name);
    let file = dir.join("scene.json");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let o = pulloff(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    (out, o)
}

/// The CSV's rows: (segment, Z, F, branch).
fn rows(path: &Path) -> Vec<(String, f64, f64, String)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("segment,piezo_m,force_N,approach_m,contact_radius_m,meniscus_radius_m,branch")
    );
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            assert_eq!(c.len(), 7, "{l}");
            (
                c[0].to_string(),
                c[1].parse().unwrap(),
                c[2].parse().unwrap(),
                c[6].to_string(),
            )
        })
        .collect()
}

#[test]
fn records_and_csvs_of_a_force_curve_study() {
    let (out, o) = run(
        "records",
        &scene(
            r#""relative_humidity": [0.05, 0.3], "model": {"kind": "meniscus"},
  "compare": [{"kind": "jkr"}],
  "studies": [{"kind": "force_curve", "stiffness": [1, 100, 200]}],
  "plots": [{"kind": "force_curve", "stiffness": [1, 100], "file": "fc.svg"}]"#,
        ),
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let runs = results["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 4);
    let mut worst = 0f64;
    for r in runs {
        assert_eq!(r["study"], "force_curve");
        let curves = r["force_curve"].as_array().unwrap();
        assert_eq!(curves.len(), 3);
        for f in curves {
            let csv = f["csv"].as_str().unwrap();
            let rows = rows(&out.join(csv));
            // Approach first, then retract; the cycle starts and ends at one Z, out of reach.
            let first_retract = rows.iter().position(|r| r.0 == "retract").unwrap();
            assert!(rows[..first_retract].iter().all(|r| r.0 == "approach"));
            assert!(rows[first_retract..].iter().all(|r| r.0 == "retract"));
            let (start, end) = (&rows[0], &rows[rows.len() - 1]);
            assert_eq!((start.1, start.2, start.3.as_str()), (end.1, end.2, "free"));
            assert_eq!(start.2, 0.0);
            // Loading stops at the trigger: the approach's last row is the retract's first.
            let trigger = f["trigger_force"].as_f64().unwrap();
            assert_eq!(rows[first_retract - 1].2, trigger);
            assert_eq!(rows[first_retract].2, trigger);
            // Each jump is two rows at its Z: before it and its landing.
            for (key, segment) in [("approach_jump", "approach"), ("retract_jump", "retract")] {
                if f[key].is_null() {
                    continue;
                }
                let j = &f[key];
                let (z, force) = (j["piezo"].as_f64().unwrap(), j["force"].as_f64().unwrap());
                let landing = j["landing"]["force"].as_f64().unwrap();
                let found = rows.windows(2).any(|w| {
                    w[0].0 == segment
                        && w[1].0 == segment
                        && (w[0].1, w[0].2) == (z, force)
                        && (w[1].1, w[1].2) == (z, landing)
                });
                assert!(
                    found || force == landing,
                    "{csv}: {key} is not a vertical segment"
                );
            }
            // ∮F dZ on the CSV's points against the two jumps' energies.
            let energy = |key: &str| f[key]["energy_dissipated"].as_f64().unwrap_or(0.0);
            let sum = energy("approach_jump") + energy("retract_jump");
            let area: f64 = rows
                .windows(2)
                .map(|w| 0.5 * (w[0].2 + w[1].2) * (w[1].1 - w[0].1))
                .sum();
            let loop_area = f["hysteresis_energy"].as_f64().unwrap();
            if sum > 0.0 {
                worst = worst.max((area - sum).abs() / sum);
                assert!(
                    (loop_area - sum).abs() <= 3e-8 * sum,
                    "{csv}: {loop_area} vs {sum}"
                );
            } else {
                assert_eq!(loop_area, 0.0);
                assert!(area.abs() < 1e-30, "{csv}: {area}");
            }
            assert!(f["adhesion_force"].as_f64().unwrap() < 0.0);
        }
    }
    // On the path study's points (max_angle 0.15) the trapezoid rule is off by 1.2e-3 at most.
    assert!(worst < 2e-3, "trapezoid on the CSV vs the jumps: {worst:e}");
    assert!(out.join("fc.svg").exists());
    let svg = std::fs::read_to_string(out.join("fc.svg")).unwrap();
    assert!(svg.contains("snap-in (H)") && svg.contains("snap-off (C-D)"));
}

#[test]
fn a_scene_without_force_curves_writes_none() {
    let (out, o) = run(
        "none",
        &scene(
            r#""relative_humidity": 0.05, "model": {"kind": "meniscus"},
  "studies": [{"kind": "pulloff", "stiffness": [1, 10]}]"#,
        ),
    );
    assert_eq!(o.status.code(), Some(0));
    let text = std::fs::read_to_string(out.join("results.json")).unwrap();
    assert!(!text.contains("force_curve"));
}

/// `run` refuses `text` with exit 2 naming each of `expected`, and writes nothing.
fn refused(name: &str, text: &str, expected: &[&str]) {
    let (out, o) = run(name, text);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{name}: {e}");
    for x in expected {
        assert!(e.contains(x), "{name}: {e:?} should name {x:?}");
    }
    assert!(!out.exists(), "{name}: nothing is written");
}

#[test]
fn bad_force_curve_input_is_refused_naming_the_field() {
    let study = |s: &str| {
        scene(&format!(
            r#""relative_humidity": 0.05, "model": {{"kind": "meniscus"}}, "studies": [{s}]"#
        ))
    };
    // 4E*R²/3 = 4 · 1.0989e9 · 2.5e-15 / 3 = 3.663e-6 N.
    refused(
        "above-hertz",
        &study(r#"{"kind": "force_curve", "stiffness": 1, "trigger_force": 4e-6}"#),
        &[
            "studies[0].trigger_force",
            "4e-6",
            "0 <= trigger_force < 4E*R^2/3 = 3.663",
        ],
    );
    refused(
        "tensile",
        &study(r#"{"kind": "force_curve", "stiffness": 1, "trigger_force": -1e-9}"#),
        &["studies[0].trigger_force", "-1e-9", "below the landing"],
    );
    refused(
        "zero-k",
        &study(r#"{"kind": "force_curve", "stiffness": [1, 0]}"#),
        &["studies[0].stiffness[1]", "0.0", "1e-12 <= k <= 1e12"],
    );
    refused(
        "negative-k",
        &study(r#"{"kind": "force_curve", "stiffness": -3}"#),
        &["studies[0].stiffness", "-3.0", "1e-12 <= k <= 1e12"],
    );
    refused(
        "no-k",
        &study(r#"{"kind": "force_curve"}"#),
        &["studies[0]", "stiffness"],
    );
    refused(
        "nan-trigger",
        &study(r#"{"kind": "force_curve", "stiffness": 1, "trigger_force": 1e999}"#),
        &["studies[0]"],
    );
    // A force-curve plot needs the spring in a force_curve study.
    refused(
        "plot-spring",
        &scene(
            r#""relative_humidity": 0.05, "model": {"kind": "meniscus"},
  "studies": [{"kind": "force_curve", "stiffness": 1}],
  "plots": [{"kind": "force_curve", "stiffness": 2}]"#,
        ),
        &["plots[0].stiffness", "force_curve study"],
    );
}

#[test]
fn a_force_curve_whose_path_is_cut_short_fails_naming_the_setting() {
    // Three steps from the trigger reach neither the snap-off nor H: no adhesion force is read
    // off the cut path (it was its last, compressive, force), the run fails and says why.
    let (out, o) = run(
        "cut",
        &scene(
            r#""relative_humidity": 0.05, "model": {"kind": "meniscus"},
  "continuation": {"max_steps": 3},
  "studies": [{"kind": "force_curve", "stiffness": [1]}]"#,
        ),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("cut short by continuation.max_steps")
            && err.contains("raise continuation.max_steps"),
        "{err}"
    );
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert!(results["runs"][0]["force_curve"].is_null(), "{results}");
}

#[test]
fn a_model_without_a_path_is_refused_in_a_force_curve_study_at_check() {
    // Grobelny et al.'s pull-off is a formula at zero load: a force-curve study of a scene that
    // compares it is refused before any run (it used to fail every run, exit 1).
    refused(
        "grobelny",
        &scene(
            r#""relative_humidity": 0.3, "model": {"kind": "meniscus"},
  "compare": [{"kind": "grobelny"}], "studies": [{"kind": "force_curve", "stiffness": [1]}]"#,
        ),
        &[
            "studies[0].kind = \"force_curve\"",
            "grobelny has no path to trace",
            "pulloff study",
        ],
    );
    // Path and pull-off studies of the same models run (the path records Grobelny's pull-off).
    for (name, study) in [
        ("pulloff-ok", r#"{"kind": "pulloff"}"#),
        ("path-ok", r#"{"kind": "path"}"#),
    ] {
        let (_, o) = run(
            name,
            &scene(&format!(
                r#""relative_humidity": 0.3, "model": {{"kind": "meniscus"}},
  "compare": [{{"kind": "grobelny"}}], "studies": [{study}]"#
            )),
        );
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}
