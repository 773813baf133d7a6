//! A model defined outside the library (examples/own_model.rs, the rigid Morse sphere) through
//! every route a built-in model has: its path, pull-offs, springs, a locus and a fit, against
//! the closed forms of its own file.

use std::f64::consts::{LN_2, PI};

use pulloff::continuation::Settings;
use pulloff::models::fit::{fit, Bounds, DataPoint, FitParameter, FitSpec, Observable};
use pulloff::models::{Conditions, Model, ModelRef, PathRequest, Sweep};
use pulloff_downstream::MorseModel;

const RANGE: f64 = 2e-10;

fn model() -> MorseModel {
    MorseModel { range: RANGE }
}

/// −2πwR, the fixed-load pull-off.
fn pulloff_force(c: &Conditions) -> f64 {
    let d = c.derive().unwrap();
    -2.0 * PI * d.work_of_adhesion * d.radius
}

#[test]
fn its_path_has_the_closed_form_landmarks() {
    let c = Conditions::paper_sphere(0.3);
    let run = model().path(&c, &PathRequest::default()).unwrap();
    let f = pulloff_force(&c);
    let load = run.pulloffs.fixed_load.unwrap();
    assert!((load.force - f).abs() < 1e-13 * f.abs(), "{} vs {f}", load.force);
    assert!(load.approach.abs() < 1e-12 * RANGE, "{}", load.approach);
    // The start, at zero load: x = 2, δ = ρ ln 2.
    let a = run.landmarks[0].state;
    assert!((a.approach - RANGE * LN_2).abs() < 1e-14 * RANGE, "{}", a.approach);
    // Every point on P = 2x² − 4x with x = exp(δ/ρ).
    let worst = run
        .points
        .iter()
        .map(|p| {
            let x = (p.state.approach / RANGE).exp();
            (p.state.force + f / 2.0 * (2.0 * x * x - 4.0 * x)).abs() / f.abs()
        })
        .fold(0.0, f64::max);
    // Points are corrected to the Newton tolerance (1.0e-12 relative seen), not to rounding.
    assert!(worst < 3e-12, "{worst:e}");
    assert!(run.pulloffs.fixed_grips.is_none());
}

#[test]
fn its_pulloff_run_and_its_springs_agree_with_the_closed_forms() {
    let c = Conditions::paper_sphere(0.5);
    let f = pulloff_force(&c);
    let pi_w_r = -f / 2.0;
    // Soft enough to jump: kρ/(πwR) = 0.5; too stiff: 2 (the sphere follows the force down).
    let soft = 0.5 * pi_w_r / RANGE;
    let stiff = 2.0 * pi_w_r / RANGE;
    let request = PathRequest {
        springs: vec![soft, stiff],
        ..PathRequest::default()
    };
    let run = model().pulloff(&c, &request).unwrap();
    assert!((run.pulloffs.fixed_load.unwrap().force - f).abs() < 1e-13 * f.abs());
    let x = (1.0 + (1.0f64 - 0.5).sqrt()) / 2.0;
    let jump = run.springs[0].jump.expect("the soft spring jumps");
    let exact = pi_w_r * (2.0 * x * x - 4.0 * x);
    assert!((jump.force - exact).abs() < 1e-10 * f.abs(), "{} vs {exact}", jump.force);
    assert!((jump.approach - RANGE * x.ln()).abs() < 1e-10 * RANGE);
    assert!(run.springs[1].jump.is_none(), "{:?}", run.springs[1]);
}

#[test]
fn its_locus_and_its_fit_run_through_the_library() {
    let m: ModelRef = std::sync::Arc::new(model());
    let base = Conditions::paper_sphere(0.3);
    // The pull-off against the radius, −2πwR: linear in R.
    let radii = [2e-8, 5e-8, 1e-7];
    let locus = m
        .locus(&base, Sweep::Radius, &radii, &Settings::default())
        .unwrap();
    assert_eq!(locus.requested.len(), radii.len());
    for (e, r) in locus.requested.iter().zip(radii) {
        let mut c = base.clone();
        c.sphere.radius = r;
        let f = pulloff_force(&c);
        let got = e.pulloffs.fixed_load.unwrap().force;
        assert!((got - f).abs() < 1e-13 * f.abs(), "R = {r}: {got} vs {f}");
    }
    // Fit R to pull-offs made at R = 42 nm by the closed form.
    let mut truth = base.clone();
    truth.sphere.radius = 4.2e-8;
    let data = [0.2, 0.5, 0.8]
        .into_iter()
        .map(|rh| {
            let mut c = truth.clone();
            c.relative_humidity = rh;
            DataPoint {
                sweep: Sweep::RelativeHumidity,
                at: rh,
                value: pulloff_force(&c),
                sigma: None,
            }
        })
        .collect();
    let spec = FitSpec {
        observable: Observable::FixedLoad,
        data,
        parameters: vec![(
            FitParameter::Radius,
            Bounds {
                initial: 2e-8,
                min: 1e-9,
                max: 1e-6,
            },
        )],
    };
    let result = fit(&m, &base, &spec, &Settings::default()).unwrap();
    let r = result.parameters[0].value;
    assert!((r - 4.2e-8).abs() < 1e-12 * 4.2e-8, "{r}");
}
