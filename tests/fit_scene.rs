//! The `fit` study from the command line: results.json's fit records, the CSV of residuals, the
//! figure, `pulloff synth`, and bad data refused with exit code 2, naming the row, before
//! anything runs or is written.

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
    // Under the target folder: nothing left in the system's temporary folder.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("pulloff-fit-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_example_fit_reports_parameters_errors_and_criteria() {
    let out = scratch("example");
    let o = pulloff(&[
        "run",
        "configs/fit_example.json",
        "--out",
        out.join("o").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(out.join("o/results.json")).unwrap();
    assert!(!text.contains("NaN") && !text.contains("inf"));
    let results: Value = serde_json::from_str(&text).unwrap();
    let runs = results["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 3, "one fit per model");
    let aic = |i: usize| runs[i]["fit"]["aic"].as_f64().unwrap();
    // The data were made by the meniscus model at θ = 20°, R = 50 nm with 2 % noise: its fit
    // holds the truth within two standard errors and wins by AIC.
    let m = &runs[0]["fit"];
    assert_eq!(runs[0]["model"], "meniscus");
    assert_eq!(
        m["order"],
        serde_json::json!(["contact_angle_deg", "radius"])
    );
    for (name, truth) in [("contact_angle_deg", 20.0), ("radius", 50e-9)] {
        let p = &m["parameters"][name];
        let (v, se) = (
            p["value"].as_f64().unwrap(),
            p["standard_error"].as_f64().unwrap(),
        );
        assert!((v - truth).abs() < 2.0 * se, "{p}");
    }
    assert!(aic(0) < aic(1) - 50.0 && aic(0) < aic(2) - 50.0);
    // JKR cannot separate θ from R: no standard errors, and a warning that says why.
    assert_eq!(runs[1]["model"], "jkr");
    assert!(runs[1]["fit"]["parameters"]["radius"]["standard_error"].is_null());
    assert!(runs[1]["fit"]["correlation"][0][1].is_null());
    assert!(runs[1]["warnings"].as_array().unwrap().iter().any(|w| w
        .as_str()
        .unwrap()
        .contains("only a combination of them is determined")));
    // The residuals' CSV: one row per measurement, the weighted residuals summing to χ².
    let csv = std::fs::read_to_string(out.join("o/fit_meniscus.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "relative_humidity,measured_N,sigma_N,model_N,residual_over_sigma"
    );
    let chi: f64 = lines
        .map(|l| l.split(',').nth(4).unwrap().parse::<f64>().unwrap().powi(2))
        .sum();
    let reported = m["chi_square"].as_f64().unwrap();
    assert!(
        (chi - reported).abs() < 1e-12 * reported,
        "{chi} {reported}"
    );
    assert!(out.join("o/fit.svg").exists());
}

#[test]
fn synth_is_reproducible_and_its_data_fit_back() {
    let out = scratch("synth");
    let file = out.join("data.csv");
    let run = |seed: &str| {
        let o = pulloff(&[
            "synth",
            "configs/fit_truth.json",
            "--noise",
            "0.02",
            "--seed",
            seed,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let (a, b, c) = (run("1"), run("1"), run("2"));
    assert_eq!(a, b, "same seed, same data");
    assert_ne!(a, c);
    // The shipped example data are exactly this command's output.
    let shipped = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/data/fit_example.csv"),
    )
    .unwrap();
    assert_eq!(a, shipped);
    // Noise-free data fitted back: θ alone to 1e-6.
    let o = pulloff(&[
        "synth",
        "configs/fit_truth.json",
        "--noise",
        "0",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let scene = r#"{"name": "back", "sphere": {"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
        "liquid": {"contact_angle_deg": 45}, "relative_humidity": 0.5, "model": {"kind": "meniscus"},
        "studies": [{"kind": "fit", "observable": "fixed_load", "data": "data.csv",
        "parameters": {"contact_angle_deg": {"min": 0, "max": 89}}}]}"#;
    std::fs::write(out.join("back.json"), scene).unwrap();
    let o = pulloff(&[
        "run",
        out.join("back.json").to_str().unwrap(),
        "--out",
        out.join("o").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("o/results.json")).unwrap())
            .unwrap();
    let fit = &results["runs"][0]["fit"];
    let theta = fit["parameters"]["contact_angle_deg"]["value"]
        .as_f64()
        .unwrap();
    assert!((theta - 20.0).abs() < 2e-5, "{theta}");
    assert_eq!(fit["weighted"], false);
    // A huge or tiny noise is named in shortest form, not in 301 digits.
    for (noise, said) in [
        ("1e300", "--noise = 1e300:"),
        ("-1e-300", "--noise = -1e-300:"),
    ] {
        let o = pulloff(&[
            "synth",
            "configs/fit_truth.json",
            &format!("--noise={noise}"),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(said), "{said:?} not in {err}");
    }
    // Bad options: exit 2.
    for args in [
        &["--noise", "-0.1"][..],
        &["--noise", "NaN"][..],
        &["--observable", "jump-force"][..],
        &["--observable", "jump-force", "--stiffness", "0"][..],
        // A spring with the pull-offs that take none.
        &["--stiffness", "1"][..],
        // Stiffer than 2πRp* at every humidity: the jump is the bridge's rupture, F = 0, a row
        // the fit would refuse.
        &["--observable", "jump-force", "--stiffness", "1e6"][..],
        // A folder is not a file to write.
        &["--out", "configs"][..],
    ] {
        let mut all = vec!["synth", "configs/fit_truth.json"];
        all.extend_from_slice(args);
        let o = pulloff(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("--"),
            "{args:?}"
        );
    }
    // Noise of 90 %: every pull-off still tensile (the noise never flips a sign), so the fit
    // reads every row.
    let o = pulloff(&[
        "synth",
        "configs/fit_truth.json",
        "--noise",
        "0.9",
        "--seed",
        "3",
    ]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    let forces: Vec<f64> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("relative"))
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert_eq!(forces.len(), 9);
    assert!(forces.iter().all(|&f| f < 0.0), "{forces:?}");
}

/// A scene with a fit study on `data` (written to data.csv if it is not inline JSON) and
/// `parameters`; it must be refused with exit code 2, stderr naming each of `expected`, and no
/// output folder.
fn refused(name: &str, data: &str, parameters: &str, expected: &[&str]) {
    refused_measuring(name, "\"fixed_load\"", data, parameters, expected)
}

/// As [`refused`], with the observable's JSON.
fn refused_measuring(
    name: &str,
    observable: &str,
    data: &str,
    parameters: &str,
    expected: &[&str],
) {
    let dir = scratch(name);
    let data_field = if data.trim_start().starts_with('[') || data.starts_with('"') {
        data.to_string()
    } else {
        std::fs::write(dir.join("data.csv"), data).unwrap();
        "\"data.csv\"".into()
    };
    let scene = format!(
        r#"{{"name": "{name}", "sphere": {{"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3}},
        "relative_humidity": 0.5, "model": {{"kind": "meniscus"}},
        "studies": [{{"kind": "fit", "observable": {observable}, "data": {data_field},
        "parameters": {parameters}}}]}}"#
    );
    std::fs::write(dir.join("scene.json"), scene).unwrap();
    let out = dir.join("out");
    let o = pulloff(&[
        "run",
        dir.join("scene.json").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{name}: {err}");
    for e in expected {
        assert!(err.contains(e), "{name}: {e:?} not in {err}");
    }
    assert!(!out.exists(), "{name}: output written");
}

const THETA: &str = r#"{"contact_angle_deg": {"min": 0, "max": 89}}"#;

#[test]
fn bad_data_are_refused_naming_the_row() {
    let ok = "relative_humidity,value,sigma\n0.2,-5e-8,1e-9\n0.4,-4.5e-8,1e-9\n";
    // A NaN, an infinity, a humidity outside (0, 1), a positive force, text.
    refused(
        "nan",
        &format!("{ok}0.6,NaN,1e-9\n"),
        THETA,
        &["line 4 column value", "NaN", "-1e4 <= F < 0"],
    );
    // A force no sphere within the input limits exerts, a sigma below double precision.
    refused(
        "huge",
        &format!("{ok}0.6,-5e300,1e-9\n"),
        THETA,
        &["line 4 column value = -5e300", "-1e4 <= F < 0"],
    );
    refused(
        "precise",
        &format!("{ok}0.6,-5e-8,1e-30\n"),
        THETA,
        &["line 4 column sigma = 1e-30", ">= 5e-23 (1e-15 x |value|)"],
    );
    refused(
        "inf",
        &format!("{ok}0.6,-4e-8,inf\n"),
        THETA,
        &["line 4 column sigma", "inf"],
    );
    refused(
        "rh",
        &format!("{ok}1.2,-4e-8,1e-9\n"),
        THETA,
        &["line 4 column relative_humidity = 1.2", "0 < RH < 1"],
    );
    refused(
        "sign",
        "relative_humidity,value\n0.2,5e-8\n",
        THETA,
        &["line 2 column value = ", "tension is negative"],
    );
    refused(
        "text",
        &format!("{ok}0.6,-4e-8,about 1e-9\n"),
        THETA,
        &[
            "line 4 column sigma",
            "a cell of 10 characters that is no number",
            "a number",
        ],
    );
    // Ragged rows, sigma on some rows only, a second variable, an unknown column.
    refused(
        "ragged",
        &format!("{ok}0.6,-4e-8\n"),
        THETA,
        &["line 4", "2 fields", "3 fields"],
    );
    refused(
        "mixed",
        r#"[{"relative_humidity": 0.2, "value": -5e-8, "sigma": 1e-9},
            {"relative_humidity": 0.4, "value": -4.5e-8}]"#,
        THETA,
        &["studies[0].data[1].sigma", "on every row or on none"],
    );
    refused(
        "two",
        "relative_humidity,radius,value\n0.2,5e-8,-5e-8\n",
        THETA,
        &["column radius", "one variable per data set"],
    );
    refused(
        "unknown",
        "humidity,force\n0.2,-5e-8\n",
        THETA,
        &[
            "line 1 (the header) column 1 = \"humidity\"",
            "relative_humidity, youngs_modulus",
        ],
    );
    refused(
        "twice",
        "relative_humidity,force,value\n0.2,-5e-8,-5e-8\n",
        THETA,
        &["column value", "one measured value per row"],
    );
    // An empty file, a missing one, fewer rows than parameters.
    refused(
        "empty",
        "# nothing\n",
        THETA,
        &["an empty file", "header line"],
    );
    refused(
        "missing",
        "\"nowhere.csv\"",
        THETA,
        &["studies[0].data", "nowhere.csv", "a readable CSV file"],
    );
    refused(
        "few",
        "relative_humidity,value\n0.2,-5e-8\n",
        r#"{"contact_angle_deg": {"min": 0, "max": 89}, "radius": {"min": 1e-9, "max": 1e-6}}"#,
        &[
            "studies[0].data = 1 rows",
            "at least as many rows as fitted parameters (2)",
        ],
    );
}

#[test]
fn bad_parameters_are_refused_naming_the_field() {
    let ok = "relative_humidity,value\n0.2,-5e-8\n0.4,-4.5e-8\n";
    refused(
        "name",
        ok,
        r#"{"angle": {"min": 0, "max": 89}}"#,
        &["studies[0].parameters.angle", "one of contact_angle_deg"],
    );
    refused(
        "outside",
        ok,
        r#"{"contact_angle_deg": {"initial": 10, "min": 20, "max": 60}}"#,
        &[
            "studies[0].parameters.contact_angle_deg.initial = 10",
            "strictly inside the bounds (20, 60)",
        ],
    );
    refused(
        "order",
        ok,
        r#"{"radius": {"min": 1e-7, "max": 1e-8}}"#,
        &["studies[0].parameters.radius.max", "a bound above min"],
    );
    refused(
        "angle",
        ok,
        r#"{"contact_angle_deg": {"min": 0, "max": 95}}"#,
        &["contact_angle_deg.max = 95", "0 <= θ < 90"],
    );
    refused(
        "unbounded",
        ok,
        r#"{"contact_angle_deg": {"initial": 30}}"#,
        &[
            "studies[0].parameters.contact_angle_deg.min = missing",
            "required",
        ],
    );
    refused(
        "none",
        ok,
        "{}",
        &["studies[0].parameters", "at least one parameter"],
    );
    refused(
        "film",
        ok,
        r#"{"film_thickness": {"min": 1e-10, "max": 1e-8}}"#,
        &["film_thickness", "molecular_film"],
    );
    refused(
        "own",
        ok,
        r#"{"contact_angle_deg": {"min": 0, "max": 89}, "relative_humidity": {"min": 0.1, "max": 0.9}}"#,
        &["parameters.relative_humidity", "one of contact_angle_deg"],
    );
}

#[test]
fn bad_observables_are_refused() {
    let ok = "relative_humidity,force\n0.2,-5e-8\n0.4,-4.5e-8\n";
    refused_measuring(
        "stiff",
        r#"{"stiffness": 0, "quantity": "jump_force"}"#,
        ok,
        THETA,
        &["studies[0].observable.stiffness = 0", "1e-12 <= k <= 1e12"],
    );
    // Far below the limit k̄ underflowed once and the fit read "jump at H, force 0".
    refused_measuring(
        "soft",
        r#"{"stiffness": 1e-160, "quantity": "jump_force"}"#,
        ok,
        THETA,
        &[
            "studies[0].observable.stiffness = 1e-160",
            "1e-12 <= k <= 1e12",
        ],
    );
    refused_measuring(
        "what",
        r#"{"stiffness": 1, "quantity": "adhesion"}"#,
        ok,
        THETA,
        &["studies[0]: observable = ", "adhesion", "snap_off_distance"],
    );
    refused_measuring(
        "named",
        r#""fixed_force""#,
        ok,
        THETA,
        &[
            "studies[0]: observable = \"fixed_force\"",
            "allowed \"fixed_load\"",
        ],
    );
    // A distance observable wants distances: a force column is not one.
    refused_measuring(
        "distance",
        r#""fixed_grips""#,
        ok,
        THETA,
        &["column 2 = \"force\"", "distance (or value)"],
    );
}

#[test]
fn a_data_file_s_contents_are_never_echoed_only_column_name_shaped_typos() {
    // A token as the header, an access key as a data cell: named by length, never printed.
    let token = "ghp_16C7e42F292c6912E7710c838347Ae178B4a";
    let key = "AKIAIOSFODNN7EXAMPLE";
    for (name, data, said, secret) in [
        (
            "token",
            format!("{token}\n0.2,-5e-8\n"),
            "column 1 = a cell of 40 characters that is no column name",
            token,
        ),
        (
            "key",
            format!("relative_humidity,force\n0.2,{key}\n"),
            "line 2 column force = a cell of 20 characters that is no number",
            key,
        ),
        (
            "twice",
            "relative_humidity,force,force\n0.2,-5e-8,-5e-8\n".to_string(),
            "column 3 named twice",
            key,
        ),
    ] {
        let dir = scratch(name);
        std::fs::write(dir.join("data.csv"), data).unwrap();
        let scene = format!(
            r#"{{"name": "{name}", "sphere": {{"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3}},
            "relative_humidity": 0.5, "model": {{"kind": "meniscus"}},
            "studies": [{{"kind": "fit", "observable": "fixed_load", "data": "data.csv",
            "parameters": {THETA}}}]}}"#
        );
        std::fs::write(dir.join("scene.json"), scene).unwrap();
        let o = pulloff(&["check", dir.join("scene.json").to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(said), "{name}: {said:?} not in {err}");
        assert!(
            !err.contains(secret),
            "{name}: the file's contents echoed: {err}"
        );
    }
}

#[test]
fn a_start_from_the_scene_strictly_inside_its_bounds_stays_where_the_scene_has_it() {
    // E = 1 GPa inside [1e6, 1e12] Pa: 1 % of that range (1e10) is no reason to move it; θ = 0
    // on its bound moves 1 % of [0, 89] inside, to 0.89°.
    let dir = scratch("inside");
    let data = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/data/fit_example.csv"),
    )
    .unwrap();
    std::fs::write(dir.join("data.csv"), data).unwrap();
    let scene = r#"{"name": "inside", "sphere": {"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
        "liquid": {"contact_angle_deg": 0}, "relative_humidity": 0.5, "model": {"kind": "meniscus"},
        "studies": [{"kind": "fit", "observable": "fixed_load", "data": "data.csv",
        "parameters": {"youngs_modulus": {"min": 1e6, "max": 1e12},
                       "contact_angle_deg": {"min": 0, "max": 89}}}]}"#;
    std::fs::write(dir.join("scene.json"), scene).unwrap();
    let out = dir.join("out");
    let o = pulloff(&[
        "run",
        dir.join("scene.json").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let p = &results["runs"][0]["fit"]["parameters"];
    assert_eq!(p["youngs_modulus"]["initial"].as_f64(), Some(1e9), "{p}");
    assert_eq!(
        p["contact_angle_deg"]["initial"].as_f64(),
        Some(0.89),
        "{p}"
    );
}
