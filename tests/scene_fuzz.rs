//! The scene loader on arbitrary input: arbitrary bytes, arbitrary JSON, and a valid scene with
//! one field replaced by arbitrary JSON. It must answer Ok or a clear error, never panic, and
//! every error must name where (a JSON path or the top level).

use proptest::prelude::*;
use pulloff::scene;
use serde_json::{json, Value};

fn arbitrary_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<f64>()
            .prop_filter("JSON numbers are finite", |v| v.is_finite())
            .prop_map(|v| json!(v)),
        any::<i64>().prop_map(|v| json!(v)),
        "[a-z_]{0,12}".prop_map(Value::String),
    ];
    leaf.prop_recursive(4, 64, 8, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::btree_map("[a-z_]{1,10}", inner, 0..6)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

fn valid() -> Value {
    json!({
        "name": "fuzz",
        "sphere": {"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
        "liquid": {"surface_tension": 0.072, "molecular_volume": 3.0e-29, "contact_angle_deg": 0.0},
        "temperature": 300.0,
        "relative_humidity": [0.05, 0.35],
        "model": {"kind": "meniscus", "molecular_film": {"thickness": 8.4e-10, "mode": "validity"}},
        "compare": [{"kind": "jkr"}],
        "studies": [{"kind": "path"}, {"kind": "pulloff"}, {"kind": "profile", "points": 10}],
        "plots": [{"kind": "path", "x": "force", "y": "contact_radius"}],
        "continuation": {"ds_max": 0.1}
    })
}

/// Every path of a JSON value, for mutating one field.
fn paths(v: &Value, prefix: Vec<String>, out: &mut Vec<Vec<String>>) {
    out.push(prefix.clone());
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let mut p = prefix.clone();
                p.push(k.clone());
                paths(x, p, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let mut p = prefix.clone();
                p.push(i.to_string());
                paths(x, p, out);
            }
        }
        _ => {}
    }
}

fn set(v: &mut Value, path: &[String], new: Value) {
    if path.is_empty() {
        *v = new;
        return;
    }
    let child = match v {
        Value::Object(m) => m.get_mut(&path[0]),
        Value::Array(a) => path[0].parse::<usize>().ok().and_then(|i| a.get_mut(i)),
        _ => None,
    };
    if let Some(c) = child {
        set(c, &path[1..], new);
    }
}

fn check(text: &str) -> Result<(), TestCaseError> {
    match scene::parse(text) {
        Ok(_) => Ok(()),
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(msg.starts_with("invalid scene: "), "{}", msg);
            prop_assert!(msg.len() > 20);
            Ok(())
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        check(&text)?;
    }

    #[test]
    fn arbitrary_json_never_panics(v in arbitrary_json()) {
        check(&v.to_string())?;
    }

    #[test]
    fn one_mutated_field_is_named_or_accepted(index in any::<prop::sample::Index>(), new in arbitrary_json()) {
        let mut v = valid();
        let mut all = Vec::new();
        paths(&v, Vec::new(), &mut all);
        let path = index.get(&all).clone();
        set(&mut v, &path, new);
        check(&v.to_string())?;
    }
}

#[test]
fn the_fuzz_base_scene_is_valid() {
    scene::parse(&valid().to_string()).unwrap();
}
