//! A fit's data file is read only when it is a regular file of at most the documented size:
//! /dev/zero, /dev/urandom and a FIFO (which would block for ever) are refused with exit 2,
//! promptly, naming the field and the kind of file; the memory stays bounded.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("data-files-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `pulloff ARGS`, killed (and the test failed) if still running after `limit`: a hang.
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

/// `pulloff check` and `pulloff run` of a fit scene whose data is `data` both exit 2 naming each
/// of `expected`, and nothing is written.
fn refused(name: &str, data: &Path, expected: &[&str]) {
    let dir = scratch(name);
    let scene = format!(
        r#"{{"name": "{name}", "sphere": {{"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3}},
        "relative_humidity": 0.5, "model": {{"kind": "meniscus"}},
        "studies": [{{"kind": "fit", "observable": "fixed_load", "data": {:?},
        "parameters": {{"contact_angle_deg": {{"min": 0, "max": 89}}}}}}]}}"#,
        data.to_str().unwrap()
    );
    let file = dir.join("scene.json");
    std::fs::write(&file, scene).unwrap();
    let out = dir.join("out");
    for args in [
        vec!["check", file.to_str().unwrap()],
        vec![
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    ] {
        // Generous against a loaded machine: a hang or a read of /dev/zero until memory runs
        // out takes far longer (or for ever).
        let o = pulloff_within(&args, Duration::from_secs(120));
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name} {args:?}: {e}");
        for x in expected {
            assert!(e.contains(x), "{name}: {e:?} should name {x:?}");
        }
        assert!(!out.exists(), "{name}: nothing written");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn endless_devices_are_refused_without_being_read() {
    for (name, dev) in [("zero", "/dev/zero"), ("urandom", "/dev/urandom")] {
        refused(
            name,
            Path::new(dev),
            &["studies[0].data", "a regular CSV file", "character device"],
        );
    }
}

#[test]
fn a_fifo_is_refused_instead_of_blocking_for_a_writer() {
    let dir = scratch("fifo-home");
    let fifo = dir.join("data.csv");
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    refused(
        "fifo",
        &fifo,
        &["studies[0].data", "a regular CSV file", "FIFO"],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_directory_and_a_file_over_the_cap_are_refused() {
    let dir = scratch("big-home");
    refused("dir", &dir, &["studies[0].data", "directory"]);
    // One byte over 64 MiB, sparse (no disk used): refused by its size alone.
    let big = dir.join("big.csv");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len((64 << 20) + 1).unwrap();
    refused("big", &big, &["studies[0].data", "at most 67108864 bytes"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A fit scene in `dir` reading `data.csv` there.
fn scene_reading_csv(dir: &Path, bom: bool) -> PathBuf {
    let scene = format!(
        r#"{}{{"name": "csv", "sphere": {{"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3}},
        "relative_humidity": 0.5, "model": {{"kind": "meniscus"}},
        "studies": [{{"kind": "fit", "observable": "fixed_load", "data": "data.csv",
        "parameters": {{"contact_angle_deg": {{"min": 0, "max": 89}}}}}}]}}"#,
        if bom { "\u{feff}" } else { "" }
    );
    let file = dir.join("scene.json");
    std::fs::write(&file, scene).unwrap();
    file
}

#[test]
fn byte_order_marks_and_quoted_numbers_are_read_and_foreign_files_never_echoed() {
    let dir = scratch("csv-forms");
    // A spreadsheet's export: BOM, quoted header and quoted numbers; the scene with a BOM too.
    std::fs::write(
        dir.join("data.csv"),
        "\u{feff}\"relative_humidity\",\"force\"\n\"0.2\",\"-5.1e-8\"\n0.4,\"-4.7e-8\"\n",
    )
    .unwrap();
    let scene = scene_reading_csv(&dir, true);
    let o = pulloff_within(
        &["check", scene.to_str().unwrap()],
        Duration::from_secs(120),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A file that is no CSV (a password file): refused, its contents never quoted.
    std::fs::write(
        dir.join("data.csv"),
        "root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1:daemon:/usr/sbin:/usr/sbin/nologin\n",
    )
    .unwrap();
    let scene = scene_reading_csv(&dir, false);
    let o = pulloff_within(
        &["check", scene.to_str().unwrap()],
        Duration::from_secs(120),
    );
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("line 1 (the header) column 1"), "{e}");
    assert!(!e.contains("root") && !e.contains("/bin"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
