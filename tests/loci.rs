//! Pull-off loci by fold continuation against independent per-point solves and closed forms.

use std::f64::consts::PI;

#[path = "../src/cli/reference.rs"]
mod reference;

use pulloff::continuation::{lens, Event, EventAction, FoldCondition, Settings};
use pulloff::models::jkr::Jkr;
use pulloff::models::maugis_dugdale::{MaugisDugdale, MdSlope};
use pulloff::models::meniscus::{Meniscus, Slope};
use pulloff::models::path::trace;
use pulloff::models::Conditions;
use pulloff::models::{fold_locus, FoldSpec, Sweep};

/// The natural logarithms of `lambdas` (the fold curves run in ln λ).
fn ln(lambdas: &[f64]) -> Vec<f64> {
    lambdas.iter().map(|l| l.ln()).collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn base() -> Conditions {
    Conditions::paper_sphere(0.5)
}

#[test]
fn meniscus_locus_matches_per_humidity_fold_solves() {
    let c = base();
    let rhs: Vec<f64> = (0..20).map(|i| 0.01 + 0.98 * i as f64 / 19.0).collect();
    let lambdas: Vec<f64> = rhs
        .iter()
        .map(|&rh| Sweep::RelativeHumidity.derive(&c, rh).unwrap().lambda)
        .collect();
    let (lo, hi) = (lambdas[19], lambdas[0]);
    let model = Meniscus::with_lambda(hi).unwrap();
    let spec = FoldSpec {
        landmark: "C",
        condition: FoldCondition::Indicator(Slope::Load),
        ends: vec![],
    };
    let locus = fold_locus::<_, _, 3, 4, 4, 5>(
        &model,
        Meniscus::ln_lambda(),
        &spec,
        (lo.ln(), hi.ln()),
        &ln(&lambdas),
        &Settings::default(),
    )
    .unwrap();
    assert!(locus.accepted.len() >= 5);
    let mut worst: f64 = 0.0;
    for (lambda, point) in lambdas.iter().zip(&locus.sampled) {
        let p = point.unwrap();
        assert!(rel(p.parameter.exp(), *lambda) < 1e-14);
        let m = Meniscus::with_lambda(*lambda).unwrap();
        let a0 = trace(&m, &Settings::default(), 0.0).unwrap().landmarks[0]
            .state
            .contact_radius;
        let (a_ref, p_ref) = reference::meniscus_fold(&m, a0).unwrap();
        worst = worst
            .max(rel(p.state.contact_radius, a_ref))
            .max(rel(p.state.force, p_ref))
            .max(rel(p.state.approach, a_ref * a_ref));
    }
    eprintln!(
        "meniscus locus against per-humidity Brent folds at 20 RH: worst relative error {worst:e}"
    );
    assert!(worst <= 1e-9, "worst relative error {worst:e}");
    // And every accepted point is a fold too (spot checks).
    for p in locus.accepted.iter().step_by(3) {
        let lambda = p.parameter.exp();
        let m = Meniscus::with_lambda(lambda).unwrap();
        let a0 = trace(&m, &Settings::default(), 0.0).unwrap().landmarks[0]
            .state
            .contact_radius;
        let (a_ref, _) = reference::meniscus_fold(&m, a0).unwrap();
        assert!(rel(p.state.contact_radius, a_ref) < 1e-9, "lambda {lambda}");
    }
}

#[test]
fn jkr_locus_against_modulus_is_the_closed_form() {
    let c = base();
    let moduli: Vec<f64> = (0..12).map(|i| 1e6 * 10f64.powf(i as f64 * 0.5)).collect();
    let lambdas: Vec<f64> = moduli
        .iter()
        .map(|&e| Sweep::YoungsModulus.derive(&c, e).unwrap().lambda)
        .collect();
    let (lo, hi) = (lambdas[11], lambdas[0]);
    for (landmark, coordinate, force, cube) in [
        ("fixed load", 0, -1.5, 9.0 / 8.0),
        ("fixed grips", 2, -5.0 / 6.0, 1.0 / 8.0),
    ] {
        let spec = FoldSpec {
            landmark,
            condition: FoldCondition::coordinate(coordinate),
            ends: vec![],
        };
        // JKR in Maugis units has no parameter: a lens that reads the model as built at λ = hi
        // and changes nothing.
        let unchanged = lens("ln_lambda", move |_: &Jkr| hi.ln(), |j: &Jkr, _| *j);
        let locus = fold_locus::<_, _, 2, 3, 3, 4>(
            &Jkr,
            unchanged,
            &spec,
            (lo.ln(), hi.ln()),
            &ln(&lambdas),
            &Settings::default(),
        )
        .unwrap();
        for ((e, lambda), p) in moduli.iter().zip(&lambdas).zip(&locus.sampled) {
            let p = p.unwrap();
            let d = Sweep::YoungsModulus.derive(&c, *e).unwrap();
            assert!(rel(p.parameter.exp(), *lambda) < 1e-12);
            let s = p.state.si(&d.units);
            let w = d.work_of_adhesion;
            let (r, e_star) = (c.sphere.radius, d.reduced_modulus);
            assert!(
                rel(s.force, force * PI * w * r) < 1e-10,
                "{landmark} at E = {e}"
            );
            let a = (cube * PI * w * r * r / e_star).cbrt();
            assert!(rel(s.contact_radius, a) < 1e-10, "{landmark} a at E = {e}");
        }
    }
}

#[test]
fn maugis_dugdale_fixed_load_locus_reproduces_the_table() {
    let table = [
        (0.01, -1.998),
        (0.1, -1.951),
        (0.3, -1.816),
        (0.5, -1.718),
        (0.7, -1.656),
        (1.0, -1.601),
        (1.5, -1.556),
        (2.0, -1.535),
        (3.0, -1.517),
        (5.0, -1.506),
        (10.0, -1.502),
    ];
    let lambdas: Vec<f64> = table.iter().map(|t| t.0).collect();
    let model = MaugisDugdale::new(10.0).unwrap();
    let spec = FoldSpec {
        landmark: "C",
        condition: FoldCondition::Indicator(MdSlope::Load),
        ends: vec![],
    };
    let locus = fold_locus::<_, _, 3, 4, 4, 5>(
        &model,
        MaugisDugdale::ln_lambda(),
        &spec,
        (0.01f64.ln(), 10f64.ln()),
        &ln(&lambdas),
        &Settings::default(),
    )
    .unwrap();
    for ((lambda, p_table), p) in table.iter().zip(&locus.sampled) {
        let p = p.unwrap();
        assert!(
            (p.state.force - p_table).abs() <= 0.0005,
            "lambda {lambda}: {}",
            p.state.force
        );
        // The same as a one-parameter run at that λ.
        let direct = trace(
            &MaugisDugdale::new(*lambda).unwrap(),
            &Settings::default(),
            0.0,
        )
        .unwrap()
        .pulloffs
        .fixed_load
        .unwrap();
        assert!(
            rel(p.state.force, direct.force) < 1e-9
                && rel(p.state.contact_radius, direct.contact_radius) < 1e-8
        );
    }
}

#[test]
fn maugis_dugdale_fixed_grips_fold_disappears_at_a_located_lambda() {
    let model = MaugisDugdale::new(10.0).unwrap();
    let spec = FoldSpec {
        landmark: "G",
        condition: FoldCondition::Indicator(MdSlope::Approach),
        // The fold curve ends where the fold reaches a = 0 (the contact radius, coordinate 1).
        ends: vec![Event::crossing(
            "fold reaches a = 0",
            1,
            0.0,
            EventAction::Terminate,
        )],
    };
    let locus = fold_locus::<_, _, 3, 4, 4, 5>(
        &model,
        MaugisDugdale::ln_lambda(),
        &spec,
        (0.1f64.ln(), 10f64.ln()),
        &ln(&[2.0, 1.0, 0.5]),
        &Settings::default(),
    )
    .unwrap();
    let end: Vec<_> = locus
        .events
        .iter()
        .filter(|e| e.0 == "fold reaches a = 0")
        .collect();
    assert_eq!(end.len(), 1, "{:?}", locus.events);
    let lambda_end = end[0].1.parameter.exp();
    eprintln!("Maugis-Dugdale fixed-grips fold disappears at lambda = {lambda_end:.12}, P = {:.9}, delta = {:.9}", end[0].1.state.force, end[0].1.state.approach);
    assert!(lambda_end > 0.7 && lambda_end < 1.0, "{lambda_end}");
    assert!(end[0].1.state.contact_radius.abs() < 1e-12);
    // Just above it a one-parameter run finds the fold; just below it does not.
    let above = trace(
        &MaugisDugdale::new(lambda_end * 1.001).unwrap(),
        &Settings::default(),
        0.0,
    )
    .unwrap();
    let below = trace(
        &MaugisDugdale::new(lambda_end * 0.999).unwrap(),
        &Settings::default(),
        0.0,
    )
    .unwrap();
    assert!(above.pulloffs.fixed_grips.is_some() && below.pulloffs.fixed_grips.is_none());
    // Requested points: λ = 2 and 1 exist (the table's values), 0.5 does not.
    let s = &locus.sampled;
    assert!((s[0].unwrap().state.force + 0.8402).abs() < 1e-4);
    assert!((s[1].unwrap().state.force + 0.8917).abs() < 1e-4);
    assert!(s[2].is_none());
}
