//! A model added by its own file and its scene family (src/models/lennard_jones.rs, its options
//! in src/scene/families.rs): the rigid Lennard-Jones sphere, reachable from scenes by its name,
//! against its closed forms.

use std::f64::consts::PI;

use pulloff::models::{Conditions, PathRequest};
use pulloff::scene::family;

fn model(options: serde_json::Value) -> pulloff::models::ModelRef {
    family("lennard_jones")
        .expect("registered")
        .parse(options.as_object().unwrap(), "model")
        .unwrap()
}

#[test]
fn the_registered_model_pulls_off_at_the_dmt_force_at_its_spacing() {
    let z0 = 3e-10;
    let m = model(serde_json::json!({"kind": "lennard_jones", "equilibrium_separation": z0}));
    for rh in [0.05, 0.5, 0.95] {
        let c = Conditions::paper_sphere(rh);
        let run = m.path(&c, &PathRequest::default()).unwrap();
        let d = run.derived;
        // Fold of F at h = z0 (δ = 0): F = −2πwR = −4πRγ cos θ.
        let pulloff = run.pulloffs.fixed_load.unwrap();
        let f = 2.0 * PI * d.work_of_adhesion * d.radius;
        assert!((pulloff.force + f).abs() < 1e-12 * f, "{}", pulloff.force);
        assert!(pulloff.approach.abs() < 1e-12 * z0, "{}", pulloff.approach);
        // Zero load: (z0/h)^6 = 4, δ0 = z0 (1 − 4^(−1/6)).
        let a = &run.landmarks[0].state;
        let delta0 = z0 * (1.0 - 4f64.powf(-1.0 / 6.0));
        assert!(
            (a.approach - delta0).abs() < 1e-12 * delta0,
            "{}",
            a.approach
        );
        // Every point on F(h) = 2πR W(h), W = −(4w/3)(z0/h)² + (w/3)(z0/h)⁸.
        for p in &run.points {
            let zeta = z0 / (z0 - p.state.approach);
            let w = d.work_of_adhesion;
            let exact =
                2.0 * PI * d.radius * (-(4.0 * w / 3.0) * zeta.powi(2) + (w / 3.0) * zeta.powi(8));
            assert!(
                (p.state.force - exact).abs() <= 1e-10 * f,
                "{} vs {exact}",
                p.state.force
            );
        }
        // No fixed-grips jump: the force returns to zero continuously; said as a warning.
        assert!(run.pulloffs.fixed_grips.is_none());
        assert!(run
            .warnings
            .iter()
            .any(|w| w.contains("no fixed-grips pull-off")));
    }
}

#[test]
fn its_options_are_checked_and_it_runs_in_a_scene() {
    let bad = family("lennard_jones")
        .unwrap()
        .parse(
            serde_json::json!({"kind": "lennard_jones", "equilibrium_separation": -1.0})
                .as_object()
                .unwrap(),
            "compare[0]",
        )
        .unwrap_err();
    assert_eq!(bad.field, "compare[0].equilibrium_separation");
    let scene = pulloff::scene::parse(
        r#"{"name": "lj", "sphere": {"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
            "relative_humidity": [0.05, 0.5], "model": {"kind": "meniscus"},
            "compare": [{"kind": "lennard_jones"}], "studies": [{"kind": "pulloff"}]}"#,
    )
    .unwrap();
    let records = pulloff::report::collect(&scene, &mut || {});
    assert_eq!(records.len(), 4);
    assert!(records.iter().all(|r| r.result.is_ok()));
    let schema =
        serde_json::to_string(&schemars::schema_for!(pulloff::scene::file::SceneFile)).unwrap();
    assert!(schema.contains("lennard_jones") && schema.contains("equilibrium_separation"));
}
