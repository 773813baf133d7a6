//! `report::in_memory` (what the explorer runs in the browser) against `pulloff run` on disk, and
//! the humidity locus over a range of its own (what the explorer's locus plot asks for).

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use pulloff::{report, scene};

/// results.json with every run's wall time set to 0 (the one thing two runs do not share).
fn without_seconds(text: &[u8]) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_slice(text).unwrap();
    for run in v["runs"].as_array_mut().unwrap() {
        if let Some(stats) = run.get_mut("stats").and_then(|s| s.as_object_mut()) {
            stats.insert("seconds".into(), 0.into());
        }
    }
    v
}

#[test]
fn the_set_in_memory_is_the_set_pulloff_run_writes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!("pulloff-in-memory-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    for name in ["default", "afm"] {
        let config = root.join(format!("configs/{name}.json"));
        let status = Command::new(env!("CARGO_BIN_EXE_pulloff"))
            .args([
                "run",
                config.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(status.status.success(), "{status:?}");
        let on_disk: BTreeMap<String, Vec<u8>> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| !p.file_name().unwrap().to_str().unwrap().starts_with('.'))
            .map(|p| {
                let name = p.file_name().unwrap().to_str().unwrap().to_string();
                (name, std::fs::read(&p).unwrap())
            })
            .collect();
        let s = scene::load(&config).unwrap();
        let files = report::in_memory(&s).unwrap();
        let in_memory: BTreeMap<String, Vec<u8>> = files.iter().cloned().collect();
        assert_eq!(files.len(), in_memory.len(), "{name}: a file twice");
        assert_eq!(
            in_memory.keys().collect::<Vec<_>>(),
            on_disk.keys().collect::<Vec<_>>(),
            "{name}"
        );
        for (file, bytes) in &in_memory {
            if file == "results.json" {
                assert_eq!(
                    without_seconds(bytes),
                    without_seconds(&on_disk[file]),
                    "{name}"
                );
            } else {
                assert!(bytes == &on_disk[file], "{name}: {file} differs");
            }
        }
        std::fs::remove_dir_all(&out).unwrap();
    }
}

fn locus_csv(studies: &str, humidity: &str) -> String {
    let s = scene::parse(&format!(
        r#"{{"name": "l", "sphere": {{"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3}},
            "relative_humidity": {humidity}, "model": {{"kind": "meniscus"}},
            "compare": [{{"kind": "maugis_dugdale"}}], "studies": {studies}}}"#
    ))
    .unwrap();
    let files = report::in_memory(&s).unwrap();
    let mut csvs: Vec<_> = files
        .into_iter()
        .filter(|(n, _)| n.starts_with("locus_"))
        .map(|(n, b)| format!("{n}\n{}", String::from_utf8(b).unwrap()))
        .collect();
    csvs.sort();
    csvs.join("\n")
}

#[test]
fn a_humidity_locus_over_its_own_range_is_the_locus_over_those_humidities() {
    let own = locus_csv(
        r#"[{"kind": "pulloff_locus", "from": 0.05, "to": 0.95, "points": 7}]"#,
        "0.5",
    );
    let scenes = locus_csv(
        r#"[{"kind": "pulloff_locus"}]"#,
        r#"{"from": 0.05, "to": 0.95, "points": 7}"#,
    );
    assert!(own.lines().count() > 2 * 8, "{own}");
    assert_eq!(own, scenes);
    let err = scene::parse(
        r#"{"name": "l", "sphere": {"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
            "relative_humidity": [0.1, 0.2], "model": {"kind": "meniscus"},
            "studies": [{"kind": "pulloff_locus", "from": 0.05, "to": 1.5, "points": 7}]}"#,
    )
    .unwrap_err()
    .to_string();
    assert_eq!(
        err,
        "invalid scene: studies[0].to = 1.5: allowed 0 < relative_humidity < 1"
    );
    let err = scene::parse(
        r#"{"name": "l", "sphere": {"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
            "relative_humidity": [0.1, 0.2], "model": {"kind": "meniscus"},
            "studies": [{"kind": "pulloff_locus", "points": 7}]}"#,
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.starts_with("invalid scene: studies[0].points = 7: allowed absent"),
        "{err}"
    );
}
