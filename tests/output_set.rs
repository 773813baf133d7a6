//! Output folders are replaced whole: re-runs leave no stale files, folders pulloff did not write
//! are refused, and a run killed at any moment or two runs at once leave one whole set.

#![cfg(unix)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Output, Stdio};
use std::time::Instant;

use serde_json::Value;

const MANIFEST: &str = ".pulloff-manifest.json";

fn pulloff(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pulloff"))
        .args(args)
        .output()
        .unwrap()
}

fn run(scene: &Path, out: &Path) -> Output {
    pulloff(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

fn run_ok(scene: &Path, out: &Path) {
    let o = run(scene, out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A scratch folder on the build's disk (where fsync costs what it costs).
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("output-set-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A meniscus scene with paths (one CSV each), pull-offs and a path plot.
fn scene(dir: &Path, name: &str, humidities: &str, extra: &str) -> PathBuf {
    let text = format!(
        r#"{{
  "name": "{name}",
  "sphere": {{"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3}},
  "relative_humidity": {humidities},
  "model": {{"kind": "meniscus"}},
  "studies": [{{"kind": "path"}}, {{"kind": "pulloff"}}],
  "plots": [{{"kind": "path", "x": "force", "y": "contact_radius"}}]{extra}
}}"#
    );
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Every name in a folder, hidden ones too, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    names
}

/// Staging or aside folders beside `out`.
fn leftovers(out: &Path) -> Vec<String> {
    let prefix = format!(".{}.pulloff-", out.file_name().unwrap().to_str().unwrap());
    listing(out.parent().unwrap())
        .into_iter()
        .filter(|n| n.starts_with(&prefix))
        .collect()
}

/// The contents of a whole set, checked: its manifest lists exactly the other files, each
/// exists, results.json parses.
#[derive(Debug, PartialEq)]
struct Set {
    scene: String,
    runs: usize,
    /// Every file but results.json (which holds timings), with its bytes.
    files: BTreeMap<String, Vec<u8>>,
}

fn whole_set(out: &Path) -> Set {
    let manifest: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join(MANIFEST)).unwrap()).unwrap();
    assert_eq!(manifest["format"], "pulloff-output-set");
    let mut listed: Vec<String> = manifest["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    listed.push(MANIFEST.into());
    listed.sort();
    assert_eq!(listing(out), listed, "the manifest's files and no others");
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let runs = results["runs"].as_array().unwrap();
    for r in runs {
        if let Some(csv) = r["csv"].as_str() {
            assert!(out.join(csv).exists(), "{csv}");
        }
    }
    let files = listed
        .iter()
        .filter(|n| *n != "results.json" && *n != MANIFEST)
        .map(|n| (n.clone(), std::fs::read(out.join(n)).unwrap()))
        .collect();
    Set {
        scene: results["scene"].as_str().unwrap().to_string(),
        runs: runs.len(),
        files,
    }
}

#[test]
fn a_rerun_with_fewer_humidities_leaves_only_the_new_files() {
    let root = scratch("fewer");
    let out = root.join("out");
    let three = scene(&root, "shrink", "[0.05, 0.35, 0.65]", "");
    run_ok(&three, &out);
    let before = whole_set(&out);
    let csvs = |s: &Set| s.files.keys().filter(|n| n.starts_with("path_")).count();
    assert_eq!(csvs(&before), 3);
    let one = scene(&root, "shrink", "[0.35]", "");
    let o = run(&one, &out);
    assert!(o.status.success());
    let stdout = String::from_utf8_lossy(&o.stdout);
    let dir = std::fs::canonicalize(&out).unwrap();
    assert!(
        stdout.contains(&format!("in {}", dir.display())),
        "the summary says where: {stdout}"
    );
    let after = whole_set(&out);
    assert_eq!(after.runs, 2);
    assert_eq!(
        after.files.keys().collect::<Vec<_>>(),
        [
            "contact_radius_vs_force.svg",
            "path_meniscus_rh0.35.csv",
            "pulloff.csv"
        ],
        "no stale CSV"
    );
    assert_eq!(leftovers(&out), Vec::<String>::new());
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn folders_pulloff_did_not_write_are_refused_and_untouched() {
    let root = scratch("foreign");
    let s = scene(&root, "small", "[0.3]", "");
    let snapshot = |dir: &Path| -> Vec<(String, Vec<u8>)> {
        listing(dir)
            .into_iter()
            .map(|n| {
                let p = dir.join(&n);
                let bytes = if p.is_file() {
                    std::fs::read(p).unwrap()
                } else {
                    listing(&p).join("/").into_bytes()
                };
                (n, bytes)
            })
            .collect()
    };
    // A user's folder.
    let mine = root.join("mine");
    std::fs::create_dir_all(mine.join("figures")).unwrap();
    std::fs::write(mine.join("thesis.tex"), "\\documentclass{book}").unwrap();
    std::fs::write(mine.join("figures").join("a.svg"), "<svg/>").unwrap();
    let before = snapshot(&mine);
    let o = run(&s, &mine);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("mine"), "names the folder: {stderr}");
    assert!(stderr.contains("not a pulloff output folder"), "{stderr}");
    assert_eq!(snapshot(&mine), before, "untouched");
    assert_eq!(leftovers(&mine), Vec::<String>::new());
    // A pulloff set into which the user dropped a file.
    let out = root.join("out");
    run_ok(&s, &out);
    std::fs::write(out.join("notes.txt"), "keep me").unwrap();
    let before = snapshot(&out);
    let o = run(&s, &out);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("notes.txt"), "names the file: {stderr}");
    assert_eq!(snapshot(&out), before, "untouched");
    assert_eq!(leftovers(&out), Vec::<String>::new());
    // Once the file is moved out, the set is replaced again.
    std::fs::remove_file(out.join("notes.txt")).unwrap();
    run_ok(&s, &out);
    whole_set(&out);
    std::fs::remove_dir_all(&root).unwrap();
}

/// Where the run `pid` into `out` is, from its staging folder: none yet (or no longer),
/// no manifest (computing, each run written as it comes), or the manifest (committing:
/// syncing, swapping).
fn phase(out: &Path, pid: u32) -> &'static str {
    let prefix = format!(
        ".{}.pulloff-staging-{pid}-",
        out.file_name().unwrap().to_str().unwrap()
    );
    let parent = out.parent().unwrap();
    let Some(dir) = listing(parent).into_iter().find(|n| n.starts_with(&prefix)) else {
        return "without staging folder";
    };
    match std::fs::read_dir(parent.join(dir)) {
        Err(_) => "without staging folder",
        Ok(entries) => {
            let names: Vec<String> = entries
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect();
            if names.iter().any(|n| n == MANIFEST) {
                "committing"
            } else {
                "computing"
            }
        }
    }
}

/// What a run ended as.
fn describe(status: ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exit {c}"),
        (_, Some(s)) => format!("killed by signal {s}"),
        _ => "?".into(),
    }
}

/// (runs computed, runs of the scene) from an interrupted run's message.
fn runs_done(stderr: &[u8]) -> (usize, usize) {
    let text = String::from_utf8_lossy(stderr);
    let tail = text
        .split_once(" after ")
        .map(|(_, t)| t)
        .unwrap_or_else(|| panic!("no run count in {text:?}"));
    let mut words = tail.split(' ');
    let done = words.next().and_then(|w| w.parse().ok());
    let total = words.nth(1).and_then(|w| w.parse().ok());
    match (done, total) {
        (Some(d), Some(t)) => (d, t),
        _ => panic!("no run count in {text:?}"),
    }
}

#[test]
fn killed_at_any_moment_the_folder_holds_one_whole_set() {
    use std::os::unix::process::ExitStatusExt;
    let root = scratch("kill");
    let old = scene(&root, "old", "[0.2, 0.4, 0.6]", "");
    // 0.6-0.8 s on an idle machine: 300 paths of three models with short steps (900 CSVs,
    // ~35 MB), 900 pull-offs and a 7 MB plot; about half computing, half writing and syncing.
    let long = scene(
        &root,
        "long",
        r#"{"from": 0.05, "to": 0.95, "points": 300}"#,
        r#",
  "compare": [{"kind": "jkr"}, {"kind": "maugis_dugdale"}],
  "continuation": {"ds": 0.005, "ds_max": 0.01}"#,
    );
    let reference = |s: &Path, name: &str| {
        let dir = root.join(name);
        run_ok(s, &dir);
        whole_set(&dir)
    };
    let old_set = reference(&old, "ref-old");
    let new_set = reference(&long, "ref-new");
    let out = root.join("out");
    let delays = 20;
    let mut latencies = Vec::new();
    let mut stopped_early = Vec::new();
    let mut tally = BTreeMap::new();
    let mut durations = Vec::new();
    for (signal, label) in [
        (libc::SIGKILL, "SIGKILL"),
        (libc::SIGINT, "SIGINT"),
        (libc::SIGTERM, "SIGTERM"),
    ] {
        // Timed now, replacing the old set as the trials do (the machine's load changes).
        run_ok(&old, &out);
        let clock = Instant::now();
        run_ok(&long, &out);
        let duration = clock.elapsed();
        durations.push(duration);
        assert!(
            whole_set(&out) == new_set,
            "the long scene's files are reproducible"
        );
        run_ok(&old, &out);
        for i in 0..delays {
            let delay = duration.mul_f64(1.15 * (i as f64 + 0.5) / delays as f64);
            let mut child = Command::new(env!("CARGO_BIN_EXE_pulloff"))
                .args([
                    "run",
                    long.to_str().unwrap(),
                    "--out",
                    out.to_str().unwrap(),
                ])
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            std::thread::sleep(delay);
            let mut sent = None;
            let mut at = "after its end";
            if child.try_wait().unwrap().is_none() {
                at = phase(&out, child.id());
                // Not reaped yet, so the pid is still this child's.
                let pid = i32::try_from(child.id()).unwrap();
                assert_eq!(unsafe { libc::kill(pid, signal) }, 0);
                sent = Some(Instant::now());
            }
            let output = child.wait_with_output().unwrap();
            let status = output.status;
            let what = format!("{label} after {delay:?}: {}", describe(status));
            let found = whole_set(&out);
            let is_old = found == old_set;
            let is_new = found == new_set;
            assert!(
                is_old || is_new,
                "{what}: a mix ({} with {} files)",
                found.scene,
                found.files.len()
            );
            match status.code() {
                Some(0) => assert!(is_new, "{what}: a finished run leaves its set"),
                Some(c) if c == 128 + signal => {
                    assert!(is_old, "{what}: an interrupted run leaves the old set");
                    assert_eq!(leftovers(&out), Vec::<String>::new(), "{what}: cleaned up");
                    if let Some(t) = sent {
                        latencies.push((at, t.elapsed()));
                    }
                    if at == "computing" {
                        stopped_early.push(runs_done(&output.stderr));
                    }
                }
                // Killed (SIGKILL, or a signal before the handlers were installed).
                None if status.signal().is_some() => {}
                _ => panic!("{what}: unexpected"),
            }
            let left = if leftovers(&out).is_empty() {
                ""
            } else {
                ", staging left"
            };
            *tally
                .entry((
                    label,
                    at,
                    describe(status),
                    if is_new { "new" } else { "old" },
                    left,
                ))
                .or_insert(0) += 1;
            // A following normal run clears what a killed run left and restores the old set.
            run_ok(&old, &out);
            assert_eq!(
                leftovers(&out),
                Vec::<String>::new(),
                "{what}: then cleared"
            );
            assert!(whole_set(&out) == old_set, "{what}: then the old set again");
        }
    }
    durations.sort();
    let mut all: Vec<_> = latencies.iter().map(|l| l.1).collect();
    all.sort();
    // While computing (each run written as it comes): the latency is the wait for the next
    // check, between two runs, and the exit. Reported, never asserted (it depends on the load).
    let computing = latencies
        .iter()
        .filter(|l| l.0 == "computing")
        .map(|l| l.1)
        .max();
    eprintln!(
        "runs of {durations:?}; outcomes {tally:?}; SIGINT/SIGTERM to exit: worst while \
         computing {computing:?}; with the staging folder's removal: median {:?}, worst {:?}",
        all.get(all.len() / 2),
        all.last()
    );
    // Each kind of signal caught runs before their commit.
    for label in ["SIGKILL", "SIGINT", "SIGTERM"] {
        assert!(
            tally.keys().any(|k| k.0 == label && k.3 == "old"),
            "{label} never caught a run: {tally:?}"
        );
    }
    // A signal stops the run at the next check, not at its end: caught while computing, a run
    // says it stopped before its last run (behaviour, not latency: a loaded machine may take
    // seconds to deliver a signal, but the run still stops at the check that follows).
    assert!(
        stopped_early.iter().any(|&(done, total)| done < total),
        "no interrupted run stopped before its last run: {stopped_early:?}"
    );
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn concurrent_runs_end_with_one_whole_set() {
    let root = scratch("concurrent");
    let extra = r#",
  "continuation": {"ds": 0.005, "ds_max": 0.01}"#;
    let alpha = scene(
        &root,
        "alpha",
        r#"{"from": 0.05, "to": 0.95, "points": 85}"#,
        extra,
    );
    let beta = scene(
        &root,
        "beta",
        r#"{"from": 0.06, "to": 0.94, "points": 85}"#,
        extra,
    );
    let ref_alpha = root.join("ref-alpha");
    let ref_beta = root.join("ref-beta");
    run_ok(&alpha, &ref_alpha);
    run_ok(&beta, &ref_beta);
    let (ref_alpha, ref_beta) = (whole_set(&ref_alpha), whole_set(&ref_beta));
    let out = root.join("out");
    let mut winners = Vec::new();
    for round in 0..10 {
        let spawn = |s: &Path| {
            Command::new(env!("CARGO_BIN_EXE_pulloff"))
                .args(["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()])
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (a, b) = if round % 2 == 0 {
            (spawn(&alpha), spawn(&beta))
        } else {
            let b = spawn(&beta);
            (spawn(&alpha), b)
        };
        for child in [a, b] {
            let o = child.wait_with_output().unwrap();
            assert!(
                o.status.success(),
                "round {round}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
        let found = whole_set(&out);
        assert!(
            found == ref_alpha || found == ref_beta,
            "round {round}: a mix ({} with {} files)",
            found.scene,
            found.files.len()
        );
        assert_eq!(leftovers(&out), Vec::<String>::new(), "round {round}");
        winners.push(found.scene);
    }
    eprintln!("last set standing per round: {winners:?}");
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_read_only_old_set_is_replaced_and_no_hidden_folder_is_left() {
    use std::os::unix::fs::PermissionsExt;
    // Permissions bind only a user who is not root: as root the runs go through `runuser` as
    // nobody (CI runs as root), else as the user running the tests.
    let root_user = unsafe { libc::geteuid() } == 0;
    let dir = scratch("read-only");
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o777)).unwrap();
    let scene = scene(&dir, "ro", "[0.2, 0.4]", "");
    std::fs::set_permissions(&scene, std::fs::Permissions::from_mode(0o644)).unwrap();
    let out = dir.join("set");
    let pulloff = |args: &[&str]| {
        let mut c = if root_user {
            let mut c = Command::new("runuser");
            c.args(["-u", "nobody", "--", env!("CARGO_BIN_EXE_pulloff")]);
            c
        } else {
            Command::new(env!("CARGO_BIN_EXE_pulloff"))
        };
        c.args(args).output().unwrap()
    };
    let (s, o) = (scene.to_str().unwrap(), out.to_str().unwrap());
    let first = pulloff(&["run", s, "--out", o]);
    if root_user && !first.status.success() && !out.exists() {
        // No user `nobody` able to reach the target folder here: nothing to check.
        eprintln!("skipped: {}", String::from_utf8_lossy(&first.stderr));
        return;
    }
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    // The set made read-only by its owner, as `chmod a-w` would.
    let mode = std::fs::metadata(&out).unwrap().permissions().mode();
    let chmod = if root_user {
        Command::new("runuser")
            .args(["-u", "nobody", "--", "chmod", "a-w", o])
            .status()
            .unwrap()
    } else {
        std::fs::set_permissions(&out, std::fs::Permissions::from_mode(mode & !0o222)).unwrap();
        std::process::ExitStatus::default()
    };
    assert!(chmod.success());
    let second = pulloff(&["run", s, "--out", o]);
    assert!(
        second.status.success(),
        "{}",
        String::from_utf8_lossy(&second.stderr)
    );
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "hidden folders left: {left:?}");
    assert!(out.join(".pulloff-manifest.json").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
