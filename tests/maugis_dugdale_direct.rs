//! Maugis–Dugdale's pull-offs solved directly (`MaugisDugdale::fold`, the route of
//! `Model::pulloff`) against the folds the engine locates on the traced path (`trace`, the route
//! of `Model::path`), against the six-digit table of docs/physics.md, and in their λ limits.

use pulloff::continuation::Settings;
use pulloff::models::maugis_dugdale::{MaugisDugdale, MaugisDugdaleModel, MdSlope};
use pulloff::models::path::{trace, Method, Trace};
use pulloff::models::{Conditions, Model, PathRequest, Run, SiState, State};

/// λ* of docs/physics.md (53)–(54): the fixed-grips fold reaches A = 0.
const LAMBDA_STAR: f64 = 0.937_947_457;

fn traced(lambda: f64) -> Trace {
    trace(
        &MaugisDugdale::new(lambda).unwrap(),
        &Settings::default(),
        0.0,
    )
    .unwrap()
}

/// |x − y| in units of the spacing of doubles at the larger of |x|, |y| and `floor` (the scale
/// below which a coordinate is rounding noise of its neighbours: Δ crosses zero on the branch).
fn ulps(x: f64, y: f64, floor: f64) -> f64 {
    let scale = x.abs().max(y.abs()).max(floor);
    (x - y).abs() / (scale * f64::EPSILON)
}

/// The largest difference (in ulps) of the coordinates of two states.
fn state_ulps(direct: &State, traced: &State) -> f64 {
    let m = |s: &State| s.meniscus_radius.unwrap_or(0.0);
    [
        ulps(direct.force, traced.force, 1e-3),
        ulps(direct.contact_radius, traced.contact_radius, 1e-300),
        ulps(direct.approach, traced.approach, 1e-3),
        ulps(m(direct), m(traced), 1e-300),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

fn direct_state(m: &MaugisDugdale, id: MdSlope) -> Option<State> {
    m.fold(id).map(|x| State {
        force: x[0],
        contact_radius: x[1],
        approach: x[2],
        meniscus_radius: Some(x[1].hypot(x[3])),
    })
}

/// 200 log-spaced λ in [1e-6, 1e4] and a few on either side of λ*: C and G of the two routes
/// agree to a few ulps (the traced fold is Newton on [G; slope] from the step's cubic; the direct
/// one a root of the slope on the explicit branch in φ), and G exists in both or in neither.
/// Near λ* the fold G runs into A = 0, where d²Δ/dA² vanishes: its A is fixed only to about
/// eps/A by either route (both are that far from a 50-digit solve at λ = 1.0001 λ*), while its
/// P, Δ and c, which hardly move with A there, still agree to a few ulps.
#[test]
fn direct_folds_agree_with_the_traced_ones() {
    let mut lambdas: Vec<f64> = (0..200)
        .map(|i| 10f64.powf(-6.0 + 10.0 * i as f64 / 199.0))
        .collect();
    lambdas.extend([0.95, 0.99, 0.9999, 1.0001, 1.001, 1.01, 1.2].map(|f| f * LAMBDA_STAR));
    // Largest differences: C in ulps, G's P/Δ/c in ulps, G's A in ulps times A.
    let (mut c_worst, mut g_worst, mut g_radius) = (0.0f64, 0.0f64, 0.0f64);
    for &lambda in &lambdas {
        let t = traced(lambda);
        let m = MaugisDugdale::new(lambda).unwrap();
        let c = direct_state(&m, MdSlope::Load).unwrap();
        c_worst = c_worst.max(state_ulps(&c, &t.pulloffs.fixed_load.unwrap()));
        let g = direct_state(&m, MdSlope::Approach);
        assert_eq!(
            g.is_some(),
            t.pulloffs.fixed_grips.is_some(),
            "lambda {lambda}: G direct {g:?}, traced {:?}",
            t.pulloffs.fixed_grips
        );
        if let (Some(g), Some(tg)) = (g, t.pulloffs.fixed_grips) {
            let radius = State {
                contact_radius: tg.contact_radius,
                ..g
            };
            g_worst = g_worst.max(state_ulps(&radius, &tg));
            let a = g.contact_radius.min(1.0);
            g_radius = g_radius.max(ulps(g.contact_radius, tg.contact_radius, 0.0) * a);
        }
    }
    println!("largest differences: C {c_worst} ulps; G {g_worst} ulps, its A {g_radius} ulps x A");
    assert!(c_worst <= 16.0, "C: {c_worst} ulps");
    assert!(g_worst <= 8.0, "G: {g_worst} ulps");
    assert!(g_radius <= 4.0, "G's A: {g_radius} ulps x A");
}

/// The six-digit row of docs/physics.md's P_c table (λ = ∞ taken at λ = 1e5, where P_c + 3/2
/// is −1.6e-11): every entry to its last digit.
#[test]
fn direct_fold_reproduces_the_six_digit_table() {
    let table = [
        (0.01, -1.998288),
        (0.1, -1.950595),
        (0.2, -1.880474),
        (0.3, -1.815556),
        (0.5, -1.718245),
        (0.7, -1.656060),
        (1.0, -1.600735),
        (1.5, -1.555620),
        (2.0, -1.534603),
        (3.0, -1.516764),
        (5.0, -1.506350),
        (10.0, -1.501625),
        (1e5, -1.5),
    ];
    for (lambda, entry) in table {
        let p = MaugisDugdale::new(lambda)
            .unwrap()
            .fold(MdSlope::Load)
            .unwrap()[0];
        assert!(
            (p - entry).abs() <= 5.000_001e-7,
            "lambda {lambda}: {p} vs {entry}"
        );
    }
}

/// The limits over the hard-case range λ ∈ [1e-8, 1e5]: P_c rises from DMT's −2 to JKR's −3/2
/// (monotonically, staying below it); as λ → 0, P_c + 2 → 1.7183 λ^(3/2) (the exponent to 1e-4 between λ = 1e-8,
/// 1e-7 and 1e-6) with A_c → (2π/3) λ; as λ → ∞, −(P_c + 3/2) ≈ 0.16/λ² and the fixed-grips fold's distance
/// from JKR's −5/6 and Δ = −3·6^(−2/3) fall as 1/λ², A_c → (3/2)^(1/3).
#[test]
fn direct_folds_reach_the_dmt_and_jkr_limits() {
    let fold = |lambda: f64, id| MaugisDugdale::new(lambda).unwrap().fold(id).unwrap();
    let mut last = f64::NEG_INFINITY;
    for i in 0..=52 {
        let lambda = 10f64.powf(-8.0 + 0.25 * i as f64);
        let c = fold(lambda, MdSlope::Load);
        assert!(
            c[0] > -2.0 && c[0] < -1.5 && c[0] > last,
            "lambda {lambda}: {c}"
        );
        last = c[0];
    }
    let small: Vec<f64> = [1e-8, 1e-7, 1e-6]
        .iter()
        .map(|&l| {
            let c = fold(l, MdSlope::Load);
            let a_ratio = c[1] / l / (2.0 * std::f64::consts::PI / 3.0);
            assert!(
                (a_ratio - 1.0).abs() < 1e-6,
                "lambda {l}: A_c/(2 pi lambda/3) = {a_ratio}"
            );
            (c[0] + 2.0) / l.powf(1.5)
        })
        .collect();
    println!("(P_c + 2)/lambda^1.5 at 1e-8, 1e-7, 1e-6: {small:?}");
    assert!(
        small.iter().all(|k| (k / small[2] - 1.0).abs() < 1e-3),
        "{small:?}"
    );
    for lambda in [1e3, 1e4, 1e5] {
        let c = fold(lambda, MdSlope::Load);
        let g = fold(lambda, MdSlope::Approach);
        let l2 = lambda * lambda;
        assert!(
            c[0] + 1.5 < 0.0 && -(c[0] + 1.5) * l2 < 0.2,
            "lambda {lambda}: {c}"
        );
        assert!(
            (c[1] / 1.5f64.cbrt() - 1.0).abs() * l2 < 1.0,
            "lambda {lambda}: {c}"
        );
        assert!((g[0] + 5.0 / 6.0).abs() * l2 < 0.1, "lambda {lambda}: {g}");
        assert!(
            (g[2] + 3.0 * 6f64.powf(-2.0 / 3.0)).abs() * l2 < 0.5,
            "lambda {lambda}: {g}"
        );
    }
}

/// Below λ* the fixed-grips fold is absent from both routes (the branch reaches A = 0 still
/// stable under fixed grips: docs/physics.md (54) positive there), just above it present.
#[test]
fn no_fixed_grips_fold_below_lambda_star() {
    for lambda in [
        1e-8,
        1e-4,
        0.1,
        0.5,
        0.9,
        0.99 * LAMBDA_STAR,
        0.9999 * LAMBDA_STAR,
    ] {
        let m = MaugisDugdale::new(lambda).unwrap();
        assert!(m.fold(MdSlope::Approach).is_none(), "lambda {lambda}");
        assert!(m.end_curvature() > 0.0, "lambda {lambda}");
    }
    for lambda in [1.0001 * LAMBDA_STAR, 1.01 * LAMBDA_STAR, 2.0, 1e5] {
        let m = MaugisDugdale::new(lambda).unwrap();
        let g = m.fold(MdSlope::Approach).unwrap();
        assert!(
            g[1] > 0.0 && m.end_curvature() < 0.0,
            "lambda {lambda}: {g}"
        );
    }
}

fn si_ulps(a: &SiState, b: &SiState, run: &Run) -> f64 {
    let (f, l, d) = (
        run.derived.units.force,
        run.derived.units.length,
        run.derived.units.approach,
    );
    let m = |s: &SiState| s.meniscus_radius.unwrap_or(0.0);
    // Floors: a force or approach that crosses zero is compared on the scale of its unit.
    [
        ulps(a.force, b.force, 1e-3 * f),
        ulps(a.contact_radius, b.contact_radius, 1e-3 * l),
        ulps(a.approach, b.approach, 1e-3 * d),
        ulps(m(a), m(b), 1e-3 * l),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

/// `Model::pulloff` (direct) against `Model::path` (traced) at humidities from dry (λ ≈ 6) to
/// humid (λ ≈ 0.3), from zero load and from loads on either side of it: the same landmarks in
/// the same order to a few ulps (the start A by a Newton solve on the rays instead of the
/// traced route's bracketing in A), the same pull-offs, derived values and warnings word for
/// word; only the method differs. With springs, and below the pull-off force, the traced route
/// answers as before.
#[test]
fn pulloff_runs_match_the_traced_runs() {
    let model = MaugisDugdaleModel;
    let mut worst = 0.0f64;
    for rh in [0.001, 0.01, 0.05, 0.3, 0.6, 0.9, 0.99] {
        let c = Conditions::paper_sphere(rh);
        let unit = c.derive().unwrap().units.force;
        for start in [0.0, -0.5 * unit, 0.2 * unit, 3.0 * unit] {
            let request = PathRequest {
                start_force: start,
                ..PathRequest::default()
            };
            let direct = model.pulloff(&c, &request).unwrap();
            let path = model.path(&c, &request).unwrap();
            assert_eq!(direct.method, Method::Direct);
            assert_eq!(path.method, Method::Traced);
            assert_eq!(direct.derived, path.derived);
            assert_eq!(direct.warnings, path.warnings, "rh {rh}, start {start}");
            let labels = |r: &Run| r.landmarks.iter().map(|l| l.label).collect::<Vec<_>>();
            assert_eq!(labels(&direct), labels(&path), "rh {rh}, start {start}");
            for (a, b) in direct.landmarks.iter().zip(&path.landmarks) {
                assert_eq!((a.description, a.roles), (b.description, b.roles));
                // The start's P = A³ − λq is a difference of terms of size A³ (in Maugis
                // units), the start's own root solve leaves its rounding: on that scale.
                let d = if a.label == "A" {
                    let terms = (b.state.contact_radius / path.derived.units.length).powi(3);
                    let f = |s: &SiState| SiState { force: 0.0, ..*s };
                    let force = ulps(a.state.force, b.state.force, terms.max(1.0) * unit);
                    si_ulps(&f(&a.state), &f(&b.state), &path).max(force)
                } else {
                    si_ulps(&a.state, &b.state, &path)
                };
                // G's contact radius is ill-conditioned near λ* (see above); none here is.
                worst = worst.max(d);
                assert!(
                    d <= 32.0,
                    "rh {rh}, start {start}, {}: {d} ulps\n{:?}\n{:?}",
                    a.label,
                    a.state,
                    b.state
                );
            }
            let pair = |r: &Run| {
                (
                    r.pulloffs.fixed_load.is_some(),
                    r.pulloffs.fixed_grips.is_some(),
                )
            };
            assert_eq!(pair(&direct), pair(&path));
        }
        let springs = PathRequest {
            springs: vec![1.0, 10.0],
            ..PathRequest::default()
        };
        let with_springs = model.pulloff(&c, &springs).unwrap();
        assert_eq!(with_springs.method, Method::Traced);
        assert_eq!(with_springs.springs.len(), 2);
        let below = PathRequest {
            start_force: -10.0 * unit,
            ..PathRequest::default()
        };
        let (e1, e2) = (
            model.pulloff(&c, &below).unwrap_err(),
            model.path(&c, &below).unwrap_err(),
        );
        assert_eq!(e1.to_string(), e2.to_string());
    }
    println!("largest landmark difference: {worst} ulps");
}
