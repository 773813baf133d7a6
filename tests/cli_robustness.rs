//! Issue 13, "Output you can trust at any size": each defect a hostile user found, at the CLI
//! where it is CLI behaviour. Every scene here is written on the fly into a scratch folder.

use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

const MANIFEST: &str = ".pulloff-manifest.json";

/// A scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("robustness-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `pulloff ARGS`, killed (and the test failed) if it takes longer than `limit`.
fn pulloff_within(args: &[&str], limit: Duration) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pulloff"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("pulloff {args:?} still running after {limit:?}: a hang");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn pulloff(args: &[&str]) -> Output {
    pulloff_within(args, Duration::from_secs(300))
}

/// The scene `fields` (JSON object members, without braces) around a small sphere.
fn scene_text(fields: &str) -> String {
    format!(
        r#"{{"name": "s", "sphere": {{"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3}},
  {fields}}}"#
    )
}

/// A scene file in `dir` holding `text`.
fn write_scene(dir: &Path, text: &str) -> PathBuf {
    let file = dir.join("scene.json");
    std::fs::write(&file, text).unwrap();
    file
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `run` and `check` both refuse `text` with exit 2 (within a few seconds: validation only),
/// naming every one of `expected`, and nothing is written.
fn refused(name: &str, text: &str, expected: &[&str]) {
    let dir = scratch(&format!("refused-{name}"));
    let file = write_scene(&dir, text);
    let out = dir.join("out");
    let args = [
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let o = pulloff_within(&args, Duration::from_secs(60));
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{name}: {e}");
    for x in expected {
        assert!(e.contains(x), "{name}: {e:?} should name {x:?}");
    }
    assert!(
        !out.exists(),
        "{name}: nothing is written for an invalid scene"
    );
    let o = pulloff_within(&["check", file.to_str().unwrap()], Duration::from_secs(60));
    assert_eq!(o.status.code(), Some(2), "{name} (check): {}", stderr(&o));
    // Never a 300-digit number in a message.
    assert!(
        !e.as_bytes()
            .windows(40)
            .any(|w| w.iter().all(u8::is_ascii_digit)),
        "{name}: {e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs `text` into a fresh folder; returns the folder, the output and results.json.
fn run_scene(name: &str, text: &str) -> (PathBuf, Output, Value) {
    let dir = scratch(name);
    let file = write_scene(&dir, text);
    let out = dir.join("out");
    let o = pulloff(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let results = std::fs::read_to_string(out.join("results.json"))
        .map(|t| serde_json::from_str(&t).unwrap())
        .unwrap_or(Value::Null);
    (out, o, results)
}

fn run_ok(name: &str, text: &str) -> (PathBuf, Value) {
    let (out, o, results) = run_scene(name, text);
    assert!(o.status.success(), "{name}: {}", stderr(&o));
    (out, results)
}

fn runs(results: &Value) -> &Vec<Value> {
    results["runs"].as_array().unwrap()
}

/// results.json names exactly the files that exist: every run's CSV exists and no two runs
/// share one, every table and plot exists, and the folder holds nothing else (besides
/// results.json and the manifest, which lists them all).
fn names_exactly_the_files(out: &Path, results: &Value) -> BTreeSet<String> {
    let mut named = BTreeSet::new();
    for r in runs(results) {
        if let Some(csv) = r["csv"].as_str() {
            assert!(named.insert(csv.to_string()), "{csv} named by two runs");
        }
    }
    for key in ["plots", "tables"] {
        for f in results[key].as_array().unwrap() {
            assert!(named.insert(f.as_str().unwrap().to_string()), "{f} twice");
        }
    }
    let on_disk: BTreeSet<String> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n != "results.json" && n != MANIFEST)
        .collect();
    assert_eq!(named, on_disk, "results.json names exactly the files");
    let manifest: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join(MANIFEST)).unwrap()).unwrap();
    let listed: BTreeSet<String> = manifest["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .filter(|n| n != "results.json")
        .collect();
    assert_eq!(listed, on_disk);
    named
}

/// The CSVs of runs of `study` (in order).
fn csvs_of<'a>(results: &'a Value, study: &str) -> Vec<&'a str> {
    runs(results)
        .iter()
        .filter(|r| r["study"] == study)
        .filter_map(|r| r["csv"].as_str())
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Panics and hangs

#[test]
fn a_one_point_range_running_backwards_is_refused_not_a_panic() {
    refused(
        "backwards",
        &scene_text(
            r#""relative_humidity": {"from": 0.9, "to": 0.1, "points": 1},
  "model": {"kind": "meniscus"}, "studies": [{"kind": "pulloff"}]"#,
        ),
        &["relative_humidity.to", "points = 1"],
    );
    // One point where from = to is one humidity.
    let (_, results) = run_ok(
        "one-point",
        &scene_text(
            r#""relative_humidity": {"from": 0.3, "to": 0.3, "points": 1},
  "model": {"kind": "jkr"}, "studies": [{"kind": "pulloff"}]"#,
        ),
    );
    assert_eq!(runs(&results).len(), 1);
}

#[test]
fn plot_ranges_that_overflow_once_scaled_are_refused_without_a_hang() {
    let path = |range: &str| {
        scene_text(&format!(
            r#""relative_humidity": 0.3, "model": {{"kind": "jkr"}}, "studies": [{{"kind": "path"}}],
  "plots": [{{"kind": "path", "x": "force", "y": "contact_radius", {range}}}]"#
        ))
    };
    refused(
        "x-range",
        &path(r#""x_range": [0, 1e300]"#),
        &["plots[0].x_range"],
    );
    refused(
        "y-range",
        &path(r#""y_range": [-1e300, 0]"#),
        &["plots[0].y_range"],
    );
    refused(
        "narrow",
        &path(r#""y_range": [1e-8, 1.0000000000000002e-8]"#),
        &["plots[0].y_range"],
    );
    refused(
        "profile-range",
        &scene_text(
            r#""relative_humidity": 0.3, "model": {"kind": "jkr"}, "studies": [{"kind": "profile"}],
  "plots": [{"kind": "profile", "y_range": [0, 1e300]}]"#,
        ),
        &["plots[0].y_range"],
    );
    // The widest and the narrowest accepted ranges are drawn, quickly.
    for (name, range) in [
        (
            "widest",
            r#""x_range": [-1e15, 1e15], "y_range": [-1e15, 1e15]"#,
        ),
        ("narrowest", r#""x_range": [1e-9, 1.000000002e-9]"#),
        (
            "tiny",
            r#""x_range": [0, 1e-300], "y_range": [-1e-300, 1e-300]"#,
        ),
    ] {
        let dir = scratch(&format!("range-{name}"));
        let file = write_scene(&dir, &path(range));
        let out = dir.join("out");
        let o = pulloff_within(
            &[
                "run",
                file.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
            Duration::from_secs(60),
        );
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let svg = std::fs::read_to_string(out.join("contact_radius_vs_force.svg")).unwrap();
        assert!(svg.trim_end().ends_with("</svg>"), "{name}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

// ---------------------------------------------------------------------------------------------
// Runs that overwrote each other's CSV

#[test]
fn two_path_studies_one_with_a_start_force_write_two_files_each() {
    let (out, results) = run_ok(
        "two-paths",
        &scene_text(
            r#""relative_humidity": [0.2, 0.4], "model": {"kind": "meniscus"},
  "studies": [{"kind": "path"}, {"kind": "path", "start_force": 1e-8}]"#,
        ),
    );
    let named = names_exactly_the_files(&out, &results);
    assert_eq!(csvs_of(&results, "path").len(), 4, "{named:?}");
    // The two studies' files differ, and each file holds its own study's path.
    let first_point = |csv: &str| {
        let text = std::fs::read_to_string(out.join(csv)).unwrap();
        let line = text.lines().nth(1).unwrap().to_string();
        line.split(',').nth(1).unwrap().parse::<f64>().unwrap()
    };
    for r in runs(&results) {
        let start = first_point(r["csv"].as_str().unwrap());
        // Landmark A sits at F = 0 up to rounding (~1e-23 N) or at the study's start force.
        let expected = if r["landmarks"][0]["force"].as_f64().unwrap() > 0.5e-8 {
            1e-8
        } else {
            0.0
        };
        assert!(
            (start - expected).abs() <= 1e-12 * 1e-8,
            "{start} vs {expected}"
        );
    }
}

#[test]
fn two_profile_studies_write_two_files_each() {
    let (out, results) = run_ok(
        "two-profiles",
        &scene_text(
            r#""relative_humidity": [0.2, 0.4], "model": {"kind": "meniscus"},
  "studies": [{"kind": "profile"}, {"kind": "profile", "force": 1e-8, "points": 50}]"#,
        ),
    );
    names_exactly_the_files(&out, &results);
    let csvs = csvs_of(&results, "profile");
    assert_eq!(csvs.len(), 4);
    for (r, csv) in runs(&results).iter().zip(&csvs) {
        let lines = std::fs::read_to_string(out.join(csv))
            .unwrap()
            .lines()
            .count();
        assert_eq!(lines, 1 + r["profile"]["points"].as_u64().unwrap() as usize);
    }
}

#[test]
fn two_locus_studies_over_one_parameter_write_two_files() {
    let (out, results) = run_ok(
        "two-loci",
        &scene_text(
            r#""relative_humidity": 0.3, "model": {"kind": "jkr"},
  "studies": [{"kind": "pulloff_locus", "parameter": "radius", "from": 1e-8, "to": 1e-7, "points": 3},
              {"kind": "pulloff_locus", "parameter": "radius", "from": 1e-7, "to": 1e-6, "points": 4}]"#,
        ),
    );
    names_exactly_the_files(&out, &results);
    let csvs = csvs_of(&results, "pulloff_locus");
    assert_eq!(csvs.len(), 2);
    assert_ne!(csvs[0], csvs[1]);
}

#[test]
fn compare_naming_a_kind_twice_writes_a_file_per_model() {
    let (out, results) = run_ok(
        "compare-twice",
        &scene_text(
            r#""relative_humidity": [0.2, 0.4], "model": {"kind": "jkr"},
  "compare": [{"kind": "jkr"}, {"kind": "dmt"}, {"kind": "dmt"}],
  "studies": [{"kind": "path"}]"#,
        ),
    );
    names_exactly_the_files(&out, &results);
    assert_eq!(csvs_of(&results, "path").len(), 8);
}

#[test]
fn a_film_option_beside_the_plain_meniscus_writes_its_own_files() {
    let (out, results) = run_ok(
        "film-beside-plain",
        &scene_text(
            r#""relative_humidity": [0.35, 0.6], "model": {"kind": "meniscus"},
  "compare": [{"kind": "meniscus", "molecular_film": {"thickness": 8.4e-10, "mode": "validity"}},
              {"kind": "meniscus", "molecular_film": {"thickness": 8.4e-10, "mode": "exclude"}},
              {"kind": "meniscus", "geometry": "sphere"}],
  "studies": [{"kind": "path"}, {"kind": "pulloff_locus"}]"#,
        ),
    );
    names_exactly_the_files(&out, &results);
    assert_eq!(csvs_of(&results, "path").len(), 8);
    assert_eq!(csvs_of(&results, "pulloff_locus").len(), 4);
}

// ---------------------------------------------------------------------------------------------
// Trailing content and duplicate keys

#[test]
fn trailing_content_and_concatenated_scenes_are_refused() {
    let good = scene_text(
        r#""relative_humidity": 0.3, "model": {"kind": "jkr"}, "studies": [{"kind": "pulloff"}]"#,
    );
    refused(
        "garbage",
        &format!("{good}}}] xyz"),
        &["trailing characters"],
    );
    refused(
        "two-scenes",
        &format!("{good}\n{good}"),
        &["trailing characters"],
    );
    refused("comma", &format!("{good},"), &["trailing characters"]);
}

#[test]
fn duplicate_keys_are_refused_wherever_they_are() {
    refused(
        "dup-humidity",
        &scene_text(
            r#""relative_humidity": {"from": 0.1, "to": 0.5, "points": 3, "from": 0.2},
  "model": {"kind": "jkr"}, "studies": [{"kind": "pulloff"}]"#,
        ),
        &["duplicate key \"from\" in relative_humidity"],
    );
    refused(
        "dup-model",
        &scene_text(
            r#""relative_humidity": 0.3, "model": {"kind": "jkr", "kind": "dmt"},
  "studies": [{"kind": "pulloff"}]"#,
        ),
        &["duplicate key \"kind\" in model"],
    );
    refused(
        "dup-top",
        &scene_text(
            r#""relative_humidity": 0.3, "relative_humidity": 0.4, "model": {"kind": "jkr"},
  "studies": [{"kind": "pulloff"}]"#,
        ),
        &["duplicate"],
    );
    refused(
        "dup-compare",
        &scene_text(
            r#""relative_humidity": 0.3, "model": {"kind": "meniscus"},
  "compare": [{"kind": "meniscus", "geometry": "sphere", "geometry": "paraboloid"}],
  "studies": [{"kind": "pulloff"}]"#,
        ),
        &["compare[0]"],
    );
}

// ---------------------------------------------------------------------------------------------
// What validation must catch before computing

#[test]
fn everything_known_before_computing_is_refused_before_it() {
    let base = |extra: &str| {
        format!(
            r#"{{"name": "s", "sphere": {{"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3}},
  "relative_humidity": 0.3, "model": {{"kind": "meniscus"}}, {extra}}}"#
        )
    };
    let long = format!("{}.svg", "a".repeat(300));
    refused(
        "long-file",
        &base(&format!(
            r#""studies": [{{"kind": "path"}}], "plots": [{{"kind": "path", "x": "force", "y": "approach", "file": "{long}"}}]"#
        )),
        &["plots[0].file", "1 to 100"],
    );
    refused(
        "r-max",
        &base(r#""studies": [{"kind": "profile", "r_max": 1e300}]"#),
        &["studies[0].r_max", "1e300"],
    );
    refused(
        "film-line",
        &base(
            r#""studies": [{"kind": "profile"}], "plots": [{"kind": "profile", "film_line": 1e300}]"#,
        ),
        &["plots[0].film_line"],
    );
    refused(
        "radius",
        &base(r#""studies": [{"kind": "pulloff"}]"#).replace("5e-8", "1e30"),
        &["sphere.radius = 1e30"],
    );
    refused(
        "modulus",
        &base(r#""studies": [{"kind": "pulloff"}]"#).replace("1e9", "1e-10"),
        &["sphere.youngs_modulus = 1e-10"],
    );
    refused(
        "title-control",
        &base(
            r#""studies": [{"kind": "path"}], "plots": [{"kind": "path", "x": "force", "y": "approach", "title": "a\u0007b"}]"#,
        ),
        &["plots[0].title", "control characters", "U+0007"],
    );
    refused(
        "locus-radius",
        &base(
            r#""studies": [{"kind": "pulloff_locus", "parameter": "radius", "from": 1e-9, "to": 1e30, "points": 3}]"#,
        ),
        &["studies[0].to"],
    );
    refused(
        "case-clash",
        &base(
            r#""studies": [{"kind": "path"}], "plots": [{"kind": "path", "x": "force", "y": "approach", "file": "A.svg"},
  {"kind": "path", "x": "force", "y": "approach", "file": "a.svg"}]"#,
        ),
        &["plots[1].file"],
    );
    // Springs below the documented limit (k̄ would underflow in the jump watch), on every route.
    for (name, study, at) in [
        (
            "k-pulloff",
            r#"{"kind": "pulloff", "stiffness": [1, 1e-160]}"#,
            "studies[0].stiffness[1] = 1e-160",
        ),
        (
            "k-path",
            r#"{"kind": "path", "stiffness": 1e-310}"#,
            "studies[0].stiffness = 1e-310",
        ),
        (
            "k-locus",
            r#"{"kind": "pulloff_locus", "parameter": "stiffness", "from": 1e-200, "to": 1, "points": 3}"#,
            "studies[0].from = 1e-200",
        ),
    ] {
        refused(
            name,
            &base(&format!(r#""studies": [{study}]"#)),
            &[at, "1e-12 <= k <= 1e12"],
        );
    }
    refused(
        "data-number",
        &base(
            r#""studies": [{"kind": "fit", "observable": "fixed_load", "data": 5, "parameters": {"contact_angle_deg": {"min": 0, "max": 89}}}]"#,
        ),
        &["data = 5: allowed a CSV file name (relative to the scene) or a list of rows"],
    );
    refused(
        "film-mode",
        &base(r#""studies": [{"kind": "pulloff"}]"#).replace(
            r#"{"kind": "meniscus"}"#,
            r#"{"kind": "meniscus", "molecular_film": {"thickness": 8e-10}}"#,
        ),
        &[
            r#"model.molecular_film = {"thickness":8e-10}: allowed an object with its field `mode` (missing)"#,
        ],
    );
    refused(
        "k-twice",
        &base(r#""studies": [{"kind": "pulloff", "stiffness": [1, 2, 1.0000000000001]}]"#),
        &[
            "studies[0].stiffness[2] = 1.0000000000001",
            "each stiffness listed once",
            "[0] = 1.0",
        ],
    );
    refused(
        "k-plot",
        &base(
            r#""studies": [{"kind": "force_curve", "stiffness": 1}], "plots": [{"kind": "force_curve", "stiffness": 1e-13}]"#,
        ),
        &["plots[0].stiffness = 1e-13", "1e-12 <= k <= 1e12"],
    );
    refused(
        "max-steps",
        &base(r#""studies": [{"kind": "path"}], "continuation": {"max_steps": 100000000}"#),
        &["continuation.max_steps"],
    );
    // A title with markup is escaped, and the SVG stays well-formed.
    let (out, _) = run_ok(
        "title-markup",
        &base(
            r#""studies": [{"kind": "path"}], "plots": [{"kind": "path", "x": "force", "y": "approach", "title": "<b>R & E</b> \"quoted\""}]"#,
        ),
    );
    let svg = std::fs::read_to_string(out.join("approach_vs_force.svg")).unwrap();
    assert!(svg.contains("&lt;b&gt;R &amp; E&lt;/b&gt;"), "escaped");
    assert!(!svg.contains("<b>"));
}

#[test]
fn lists_and_files_have_caps_checked_in_linear_time() {
    let dir = scratch("caps");
    // A million humidities, the documented maximum, validate in seconds (was minutes).
    let file = write_scene(
        &dir,
        &scene_text(
            r#""relative_humidity": {"from": 0.01, "to": 0.99, "points": 1000000},
  "model": {"kind": "jkr"}, "studies": [{"kind": "pulloff"}]"#,
        ),
    );
    let clock = Instant::now();
    let o = pulloff_within(&["check", file.to_str().unwrap()], Duration::from_secs(60));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        clock.elapsed() < Duration::from_secs(20),
        "{:?}",
        clock.elapsed()
    );
    // So does a listed million (each checked once, duplicates by hash).
    let list: Vec<String> = (1..=1_000_000)
        .map(|i| format!("{:?}", i as f64 / 1_000_001.0))
        .collect();
    let file = write_scene(
        &dir,
        &scene_text(&format!(
            r#""relative_humidity": [{}], "model": {{"kind": "jkr"}}, "studies": [{{"kind": "pulloff"}}]"#,
            list.join(",")
        )),
    );
    let clock = Instant::now();
    let o = pulloff_within(&["check", file.to_str().unwrap()], Duration::from_secs(60));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        clock.elapsed() < Duration::from_secs(20),
        "{:?}",
        clock.elapsed()
    );
    std::fs::remove_dir_all(&dir).unwrap();
    // One more is refused, and so is every other list beyond its cap.
    let list = format!("{}0.5", "0.25, ".repeat(1_000_000));
    refused(
        "list-cap",
        &scene_text(&format!(
            r#""relative_humidity": [{list}], "model": {{"kind": "jkr"}}, "studies": [{{"kind": "pulloff"}}]"#
        )),
        &["relative_humidity", "at most 1000000"],
    );
    refused(
        "range-cap",
        &scene_text(
            r#""relative_humidity": {"from": 0.01, "to": 0.99, "points": 1000001},
  "model": {"kind": "jkr"}, "studies": [{"kind": "pulloff"}]"#,
        ),
        &["relative_humidity.points"],
    );
    let studies = vec![r#"{"kind": "pulloff"}"#; 101].join(",");
    refused(
        "studies-cap",
        &scene_text(&format!(
            r#""relative_humidity": 0.3, "model": {{"kind": "jkr"}}, "studies": [{studies}]"#
        )),
        &["studies", "at most 100"],
    );
    let compare = vec![r#"{"kind": "jkr"}"#; 101].join(",");
    refused(
        "compare-cap",
        &scene_text(&format!(
            r#""relative_humidity": 0.3, "model": {{"kind": "jkr"}}, "compare": [{compare}], "studies": [{{"kind": "pulloff"}}]"#
        )),
        &["compare", "at most 100"],
    );
    refused(
        "repeated",
        &scene_text(
            r#""relative_humidity": {"from": 0.3, "to": 0.30000000000000004, "points": 5},
  "model": {"kind": "jkr"}, "studies": [{"kind": "pulloff"}]"#,
        ),
        &["relative_humidity.points", "repeat"],
    );
    // A scene file beyond 32 MiB is refused without being read whole (also an endless one).
    let dir = scratch("big-file");
    let file = dir.join("big.json");
    let padding = " ".repeat(33 << 20);
    std::fs::write(
        &file,
        scene_text(&format!(
            r#""relative_humidity": 0.3, "model": {{"kind": "jkr"}}, "studies": [{{"kind": "pulloff"}}]{padding}"#
        )),
    )
    .unwrap();
    let o = pulloff_within(&["check", file.to_str().unwrap()], Duration::from_secs(60));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("larger than"), "{}", stderr(&o));
    let o = pulloff_within(&["check", "/dev/zero"], Duration::from_secs(60));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

// ---------------------------------------------------------------------------------------------
// Numbers

#[test]
fn floats_are_read_exactly_and_written_back_bit_for_bit() {
    // The largest double below 1 is inside 0 < RH < 1.
    let (_, results) = run_ok(
        "below-one",
        &scene_text(
            r#""relative_humidity": 0.9999999999999999, "model": {"kind": "jkr"}, "studies": [{"kind": "pulloff"}]"#,
        ),
    );
    assert_eq!(
        runs(&results)[0]["relative_humidity"].as_f64().unwrap(),
        0.9999999999999999
    );
    // 17-digit humidities come back bit-identical (about 1 in 10 was an ulp off).
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    let inputs: Vec<String> = (0..200)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            format!("0.{:017}", x % 100_000_000_000_000_000)
        })
        .filter(|s| s != "0.00000000000000000")
        .collect();
    let (out, results) = run_ok(
        "seventeen-digits",
        &scene_text(&format!(
            r#""relative_humidity": [{}], "model": {{"kind": "jkr"}}, "studies": [{{"kind": "pulloff"}}]"#,
            inputs.join(", ")
        )),
    );
    for (text, run) in inputs.iter().zip(runs(&results)) {
        let given: f64 = text.parse().unwrap();
        let back = run["relative_humidity"].as_f64().unwrap();
        assert_eq!(given.to_bits(), back.to_bits(), "{text}: {back:?}");
    }
    // And the pull-off table agrees digit for digit.
    let table = std::fs::read_to_string(out.join("pulloff.csv")).unwrap();
    for (text, line) in inputs.iter().zip(table.lines().skip(1)) {
        let cell: f64 = line.split(',').nth(2).unwrap().parse().unwrap();
        assert_eq!(cell.to_bits(), text.parse::<f64>().unwrap().to_bits());
    }
}

#[test]
fn a_humidity_of_1e_300_runs_and_prints_as_1e_300() {
    let (out, results) = run_ok(
        "rh-1e-300",
        &scene_text(
            r#""relative_humidity": [1e-300, 5e-324], "model": {"kind": "meniscus"},
  "compare": [{"kind": "jkr"}], "studies": [{"kind": "pulloff"}, {"kind": "path"}]"#,
        ),
    );
    let text = std::fs::read_to_string(out.join("results.json")).unwrap();
    assert!(
        text.contains("\"relative_humidity\":1e-300"),
        "shortest form"
    );
    for r in runs(&results) {
        assert!(r.get("error").is_none(), "{r}");
        assert!(r["pulloff"]["fixed_load"]["force"].as_f64().unwrap() < 0.0);
        // A meniscus far below a molecule: said on every such run.
        let w = r["warnings"].to_string();
        assert!(w.contains("molecular diameter"), "{w}");
    }
    assert!(out.join("path_meniscus_rh1e-300.csv").exists());
    for name in std::fs::read_dir(&out).unwrap() {
        let bytes = std::fs::read(name.unwrap().path()).unwrap();
        assert!(
            !bytes.windows(40).any(|w| w.iter().all(u8::is_ascii_digit)),
            "no 300-digit decimals"
        );
    }
}

#[test]
fn a_start_force_below_the_pulloff_quotes_the_right_pulloff() {
    let scene = |study: &str| {
        scene_text(&format!(
            r#""relative_humidity": 0.5, "model": {{"kind": "meniscus"}}, "studies": [{study}]"#
        ))
    };
    let (_, reference) = run_ok("start-reference", &scene(r#"{"kind": "pulloff"}"#));
    let pulloff = runs(&reference)[0]["pulloff"]["fixed_load"]["force"]
        .as_f64()
        .unwrap();
    let w = 2.0 * 0.072;
    let unit = std::f64::consts::PI * w * 5e-8;
    // Far below the pull-off (within the documented tension limit): a failed run that quotes
    // the pull-off right (it quoted a positive one for -1e3 N).
    for force in [-1e-7, -4e-6] {
        let (_, o, results) = run_scene(
            "start-below",
            &scene(&format!(r#"{{"kind": "pulloff", "start_force": {force}}}"#)),
        );
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        let e = runs(&results)[0]["error"].as_str().unwrap().to_string();
        let quoted: f64 = e
            .split("fixed-load pull-off force P = ")
            .nth(1)
            .and_then(|t| t.split_whitespace().next())
            .and_then(|t| t.parse().ok())
            .unwrap_or_else(|| panic!("{e}"));
        assert!(
            (quoted * unit - pulloff).abs() < 1e-9 * pulloff.abs(),
            "{force}: {e} (the pull-off is {pulloff} N)"
        );
    }
    // Beyond the tension limit: refused before computing, saying what is allowed.
    refused(
        "start-far-below",
        &scene(r#"{"kind": "pulloff", "start_force": -1e3}"#),
        &["studies[0].start_force = -1000.0", "tension limit"],
    );
    // Exactly on JKR's fold (-3 pi R gamma): it starts there, no "-1.5 is below -1.500000".
    let on_fold = -3.0 * std::f64::consts::PI * 5e-8 * 0.072;
    let (_, o, results) = run_scene(
        "start-on-fold",
        &scene_text(&format!(
            r#""relative_humidity": 0.5, "model": {{"kind": "jkr"}},
  "studies": [{{"kind": "pulloff", "start_force": {on_fold:?}}}]"#
        )),
    );
    let e = stderr(&o);
    assert!(!e.contains("is below"), "{e}");
    assert!(o.status.success(), "{e}");
    let c = runs(&results)[0]["pulloff"]["fixed_load"]["force"]
        .as_f64()
        .unwrap();
    assert!((c - on_fold).abs() < 1e-9 * on_fold.abs(), "{c}");
}

// ---------------------------------------------------------------------------------------------
// Physically meaningless inputs

/// A stiffness of the wrong type names the field, the value and what is allowed (not a Rust
/// type), and a number beyond a double's range names its field and the literal.
#[test]
fn a_wrong_stiffness_or_an_overflowing_number_is_named() {
    let path = |stiffness: &str| {
        scene_text(&format!(
            r#""relative_humidity": 0.3, "model": {{"kind": "meniscus"}}, "studies": [{{"kind": "path", "stiffness": {stiffness}}}]"#
        ))
    };
    for (name, value, shown) in [
        ("text", r#""abc""#, r#"stiffness = "abc""#),
        ("list-with-text", r#"[1, "x"]"#, r#"stiffness = [1,"x"]"#),
        ("bool", "true", "stiffness = true"),
        ("object", r#"{"k": 1}"#, r#"stiffness = {"k":1}"#),
    ] {
        refused(
            &format!("stiffness-{name}"),
            &path(value),
            &[
                "studies[0]",
                shown,
                "allowed a stiffness in N/m (a number) or a non-empty list of them",
            ],
        );
        let e = stderr(&pulloff(&[
            "check",
            write_scene(&scratch(&format!("k-{name}")), &path(value))
                .to_str()
                .unwrap(),
        ]));
        assert!(
            !e.contains("untagged") && !e.contains("StiffnessFile"),
            "{e}"
        );
    }
    refused(
        "stiffness-1e400",
        &path("[1e-3, 1e400]"),
        &[
            "studies[0].stiffness[1]",
            "1e400 is beyond the range of a double",
            "allowed a finite number",
        ],
    );
    refused(
        "radius-1e400",
        r#"{"name": "s", "sphere": {"radius": -1e400, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
  "relative_humidity": 0.3, "model": {"kind": "meniscus"}, "studies": [{"kind": "pulloff"}]}"#,
        &[
            "sphere.radius",
            "-1e400 is beyond the range of a double",
            "line 1",
        ],
    );
    // A study's field of the wrong type is named with its value (serde reads a tagged study
    // whole, so its own error names only the study).
    refused(
        "trigger-force-text",
        &scene_text(
            r#""relative_humidity": 0.3, "model": {"kind": "meniscus"}, "studies": [{"kind": "path"}, {"kind": "force_curve", "stiffness": 1, "trigger_force": "1e"}]"#,
        ),
        &[r#"studies[1]: trigger_force = "1e": invalid type: string "1e", expected f64"#],
    );
    refused(
        "start-force-bool",
        &scene_text(
            r#""relative_humidity": 0.3, "model": {"kind": "meniscus"}, "studies": [{"kind": "pulloff", "start_force": true}]"#,
        ),
        &["studies[0]: start_force = true: invalid type: boolean `true`"],
    );
    refused(
        "plot-range-text",
        &scene_text(
            r#""relative_humidity": 0.3, "model": {"kind": "meniscus"}, "studies": [{"kind": "path"}], "plots": [{"kind": "path", "file": "a.svg", "x_range": "x"}]"#,
        ),
        &[r#"plots[0]: x_range = "x": invalid type: string "x""#],
    );
    // serde_json's column counts bytes: text in other scripts before the literal, and a
    // number-like run after it on the same line, still name the literal (and never panic).
    refused(
        "radius-1e400-unicode",
        r#"{"name": "シリカ球シリカ球シリカ球シリカ球シリカ球シリカ球", "sphere": {"radius": 1e400, "youngs_modulus": 1e9, "poisson_ratio": 0.3}, "notes": ["RH –30 %"], "relative_humidity": 0.3, "model": {"kind": "meniscus"}, "studies": [{"kind": "pulloff"}]}"#,
        &["sphere.radius", ": 1e400 is beyond the range of a double"],
    );
    // A literal of 400 digits is shown cut, and said to be.
    let long = format!("1{}", "0".repeat(400));
    refused(
        "radius-400-digits",
        &format!(
            r#"{{"name": "s", "sphere": {{"radius": {long}, "youngs_modulus": 1e9, "poisson_ratio": 0.3}}, "relative_humidity": 0.3, "model": {{"kind": "meniscus"}}, "studies": [{{"kind": "pulloff"}}]}}"#
        ),
        &[
            "sphere.radius",
            &format!("{}… is beyond the range of a double", &long[..24]),
        ],
    );
}

#[test]
fn meaningless_inputs_are_refused() {
    let base = |sphere: &str, rest: &str| {
        format!(r#"{{"name": "s", "sphere": {sphere}, "relative_humidity": 0.3, {rest}}}"#)
    };
    let sphere = r#"{"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3}"#;
    let pulloff = r#""model": {"kind": "meniscus"}, "studies": [{"kind": "pulloff"}]"#;
    refused(
        "huge-load",
        &base(
            sphere,
            r#""model": {"kind": "meniscus"}, "studies": [{"kind": "profile", "force": 1e30}]"#,
        ),
        &["studies[0].force", "exceed the sphere's radius"],
    );
    refused(
        "hot",
        &base(sphere, &format!(r#""temperature": 1e6, {pulloff}"#)),
        &["temperature = 1000000.0", "2e3"],
    );
    refused(
        "litre",
        &base(
            sphere,
            &format!(r#""liquid": {{"molecular_volume": 1e-3}}, {pulloff}"#),
        ),
        &["liquid.molecular_volume = 0.001"],
    );
    refused(
        "metre-film",
        &base(
            sphere,
            r#""model": {"kind": "meniscus", "molecular_film": {"thickness": 1, "mode": "validity"}}, "studies": [{"kind": "pulloff"}]"#,
        ),
        &["model.molecular_film.thickness"],
    );
    refused(
        "film-beyond-sphere",
        &base(
            r#"{"radius": 5e-10, "youngs_modulus": 1e9, "poisson_ratio": 0.3}"#,
            r#""model": {"kind": "meniscus"}, "compare": [{"kind": "meniscus", "molecular_film": {"thickness": 8.4e-10, "mode": "exclude"}}], "studies": [{"kind": "pulloff"}]"#,
        ),
        &[
            "compare[0].molecular_film.thickness",
            "thinner than the sphere",
        ],
    );
    refused(
        "r-max-beyond-sphere",
        &base(
            sphere,
            r#""model": {"kind": "meniscus"}, "studies": [{"kind": "profile", "r_max": 1e-6}]"#,
        ),
        &["studies[0].r_max", "no sphere"],
    );
}

#[test]
fn inputs_outside_a_models_validity_are_warned_on_every_run() {
    // RH = 1e-15 without a film: a 0.03 nm meniscus, its Laplace pressure above E*.
    let (_, results) = run_ok(
        "dry",
        &scene_text(
            r#""relative_humidity": [1e-15, 0.3], "model": {"kind": "meniscus"}, "compare": [{"kind": "dmt"}],
  "studies": [{"kind": "pulloff"}, {"kind": "profile"}]"#,
        ),
    );
    for r in runs(&results) {
        let w = r["warnings"].to_string();
        let dry = r["relative_humidity"].as_f64().unwrap() < 1e-10;
        assert_eq!(w.contains("molecular diameter"), dry, "{r}");
        assert_eq!(w.contains("exceeds the reduced modulus"), dry, "{r}");
    }
    // Water outside its liquid range: every run.
    let (_, results) = run_ok(
        "hot-water",
        &scene_text(
            r#""temperature": 500, "relative_humidity": [0.3, 0.5], "model": {"kind": "jkr"},
  "studies": [{"kind": "pulloff"}]"#,
        ),
    );
    for r in runs(&results) {
        assert!(r["warnings"].to_string().contains("not liquid"), "{r}");
    }
    // Another liquid at that temperature: no such warning.
    let (_, results) = run_ok(
        "hot-liquid",
        &scene_text(
            r#""temperature": 500, "liquid": {"surface_tension": 0.4, "molecular_volume": 1.5e-29},
  "relative_humidity": 0.3, "model": {"kind": "jkr"}, "studies": [{"kind": "pulloff"}]"#,
        ),
    );
    assert!(!runs(&results)[0]["warnings"]
        .to_string()
        .contains("not liquid"));
    // Profile runs get the validity warnings the others get: a large contact at a high load.
    let (_, results) = run_ok(
        "profile-validity",
        &scene_text(
            r#""relative_humidity": 0.3, "model": {"kind": "meniscus"}, "compare": [{"kind": "jkr"}],
  "studies": [{"kind": "profile", "force": 1e-6}]"#,
        ),
    );
    for r in runs(&results) {
        let w = r["warnings"].to_string();
        assert!(w.contains("Hertz needs a << R"), "{r}");
        assert!(w.contains("the profile's equilibrium"), "{r}");
    }
}

// ---------------------------------------------------------------------------------------------
// Scale: streaming, flat memory, one table

/// The peak resident memory (kB) of a child, by polling /proc while it runs.
fn run_measuring_memory(args: &[&str]) -> (Output, u64) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pulloff"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let status = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    while child.try_wait().unwrap().is_none() {
        let mut text = String::new();
        if let Ok(mut f) = std::fs::File::open(&status) {
            let _ = f.read_to_string(&mut text);
        }
        for line in text.lines() {
            if let Some(kb) = line.strip_prefix("VmHWM:") {
                let kb: u64 = kb.trim().trim_end_matches("kB").trim().parse().unwrap_or(0);
                peak = peak.max(kb);
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    (child.wait_with_output().unwrap(), peak)
}

#[test]
#[cfg(target_os = "linux")]
fn a_large_pulloff_sweep_streams_in_flat_memory_with_one_table() {
    let dir = scratch("sweep");
    let n = 40_000;
    let file = write_scene(
        &dir,
        &scene_text(&format!(
            r#""relative_humidity": {{"from": 0.05, "to": 0.95, "points": {n}}},
  "model": {{"kind": "meniscus"}}, "studies": [{{"kind": "pulloff"}}],
  "plots": [{{"kind": "pulloff", "panels": ["force", "rupture_distance"]}}]"#
        )),
    );
    let out = dir.join("out");
    let (o, peak_kb) = run_measuring_memory(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json_bytes = std::fs::metadata(out.join("results.json")).unwrap().len();
    // The whole results would be several times results.json in memory; the stream keeps a
    // few MB (the plotted values, thinned).
    assert!(json_bytes > 40_000_000, "{json_bytes}");
    assert!(
        peak_kb > 0 && peak_kb < 60_000,
        "peak RSS {peak_kb} kB for a {json_bytes}-byte results.json"
    );
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(runs(&results).len(), n);
    assert_eq!(results["tables"], serde_json::json!(["pulloff.csv"]));
    assert_eq!(results["failures"], 0);
    let table = std::fs::read_to_string(out.join("pulloff.csv")).unwrap();
    assert!(table.starts_with("model,status,relative_humidity,fixed_load_force_N,"));
    assert_eq!(table.lines().count(), n + 1);
    // One run a line, and the table's rows are the runs' values.
    let text = std::fs::read_to_string(out.join("results.json")).unwrap();
    let line = text.lines().find(|l| l.contains("\"study\"")).unwrap();
    let first: Value = serde_json::from_str(line.trim().trim_end_matches(',')).unwrap();
    let row: Vec<&str> = table.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(
        row[3].parse::<f64>().unwrap(),
        first["pulloff"]["fixed_load"]["force"].as_f64().unwrap()
    );
    let svg = std::fs::read_to_string(out.join("pulloff_vs_humidity.svg")).unwrap();
    assert!(
        svg.len() < 2_000_000,
        "a plot of thinned points: {}",
        svg.len()
    );
    names_exactly_the_files(&out, &results);
    std::fs::remove_dir_all(&dir).unwrap();
}

// ---------------------------------------------------------------------------------------------
// The summary line

#[test]
fn the_summary_line_says_runs_warnings_failures_and_where_with_grammar_for_one() {
    let (out, o, _) = run_scene(
        "summary-one",
        &scene_text(
            r#""relative_humidity": 0.05, "model": {"kind": "meniscus"}, "studies": [{"kind": "pulloff"}]"#,
        ),
    );
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    let dir = std::fs::canonicalize(&out).unwrap();
    assert!(
        stdout
            .starts_with("s: 1 run, 1 with a warning (the first: pulloff / meniscus / RH = 0.05: "),
        "{stdout}"
    );
    assert!(
        stdout
            .trim_end()
            .ends_with(&format!("no failures; 2 files in {}", dir.display())),
        "{stdout}"
    );
    // A stiff sphere: a small contact, no warning.
    let (_, o, _) = run_scene(
        "summary-many",
        &scene_text(
            r#""relative_humidity": [0.3, 0.5], "model": {"kind": "jkr"}, "studies": [{"kind": "pulloff"}]"#,
        )
        .replace("1e9", "1e12"),
    );
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        stdout.starts_with("s: 2 runs, no warnings, no failures; 2 files in "),
        "{stdout}"
    );
    // A failure is counted in the summary and said on stderr.
    let (_, o, _) = run_scene(
        "summary-failure",
        &scene_text(
            r#""relative_humidity": [0.3, 0.5], "model": {"kind": "jkr"},
  "studies": [{"kind": "pulloff", "start_force": -1e-6}]"#,
        ),
    );
    assert_eq!(o.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(stdout.contains(", 2 failures; "), "{stdout}");
    assert!(stderr(&o).contains("2 of 2 runs failed"), "{}", stderr(&o));
}

#[test]
fn far_below_the_pulloff_the_models_quote_it_right() {
    use pulloff::models::path::BranchError;
    use pulloff::models::{Conditions, ModelError, PathRequest};
    use pulloff::scene::family;
    let c = Conditions::paper_sphere(0.5);
    let unit = c.derive().unwrap().units.force;
    for kind in ["meniscus", "jkr", "maugis_dugdale"] {
        let options = serde_json::json!({ "kind": kind });
        let model = family(kind)
            .unwrap()
            .parse(options.as_object().unwrap(), "model")
            .unwrap();
        let pulloff = model
            .pulloff(&c, &PathRequest::default())
            .unwrap()
            .pulloffs
            .fixed_load
            .unwrap()
            .force;
        // -1e3 N and below quoted a positive "pull-off" (the residual lost every digit).
        for force in [-1e-6, -1e3, -1e10, -1e300] {
            let request = PathRequest {
                start_force: force,
                ..PathRequest::default()
            };
            match model.pulloff(&c, &request) {
                Err(ModelError::Branch {
                    source: BranchError::BelowPulloff { minimum, .. },
                    ..
                }) => assert!(
                    (minimum * unit - pulloff).abs() < 1e-9 * pulloff.abs(),
                    "{kind} at {force} N: quoted {} N, the pull-off is {pulloff} N",
                    minimum * unit
                ),
                other => panic!("{kind} at {force} N: {other:?}"),
            }
        }
    }
}

#[test]
fn an_output_folder_below_a_file_or_behind_a_dangling_link_is_refused_naming_it() {
    let dir = scratch("out-paths");
    let scene = write_scene(
        &dir,
        &scene_text(
            r#""relative_humidity": 0.3, "model": {"kind": "meniscus"}, "studies": [{"kind": "pulloff"}]"#,
        ),
    );
    let file = dir.join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let link = dir.join("dangling");
    std::os::unix::fs::symlink(dir.join("nowhere/at/all"), &link).unwrap();
    for (out, expected) in [
        (
            file.join("sub"),
            format!("{}: exists and is not a folder", file.display()),
        ),
        (
            link.clone(),
            format!(
                "{}: a symbolic link to {}",
                link.display(),
                dir.join("nowhere/at/all").display()
            ),
        ),
    ] {
        let o = pulloff(&[
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains(&expected), "{e:?} should say {expected:?}");
    }
    // Nothing was made at the link's far end, and no staging folder was left anywhere.
    assert!(!dir.join("nowhere").exists());
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}
