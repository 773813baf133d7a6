//! The engine on curves whose folds are known in closed form.

use std::f64::consts::PI;

mod common;

use common::textbook::{Circle, CoupledFolds, SCurve};
use nalgebra::{vector, SVector};
use pulloff::continuation::{
    continuation, Branch, Heading, NoIndicator, OneChart, Problem, Settings, Start, Termination,
};

type CurveBranch<const N: usize> = Branch<OneChart, NoIndicator, N>;

fn folds<const N: usize>(branch: &CurveBranch<N>, name: &str) -> Vec<SVector<f64, N>> {
    branch.events_named(name).map(|e| e.x).collect()
}

fn circle_round(ds_max: f64) -> CurveBranch<2> {
    let start = Start {
        chart: OneChart,
        point: vector![1.0, 0.0],
        fixed: 1,
        heading: Heading::increasing(1),
    };
    let settings = Settings {
        ds: ds_max.min(0.05),
        ds_max,
        max_arclength: 2.0 * PI + 0.1,
        max_steps: 100_000,
        ..Settings::default()
    };
    continuation(&Circle::default(), &start, &settings).unwrap()
}

#[test]
fn unit_circle_is_traced_all_the_way_round() {
    let b = circle_round(0.2);
    assert_eq!(b.termination, Termination::MaxArclength);
    let lam = folds(&b, "fold of lambda");
    assert_eq!(lam.len(), 2, "{lam:?}");
    // Counter-clockwise from (1, 0): first the top (0, 1), then the bottom (0, −1).
    assert!(
        lam[0][0].abs() < 1e-12 && (lam[0][1] - 1.0).abs() < 1e-12,
        "{}",
        lam[0]
    );
    assert!(
        lam[1][0].abs() < 1e-12 && (lam[1][1] + 1.0).abs() < 1e-12,
        "{}",
        lam[1]
    );
    let xf = folds(&b, "fold of x");
    assert_eq!(xf.len(), 2, "{xf:?}");
    assert!((xf[0][0] + 1.0).abs() < 1e-12 && xf[0][1].abs() < 1e-12);
    // Back at the start, (1, 0), after a full turn.
    assert!((xf[1][0] - 1.0).abs() < 1e-12 && xf[1][1].abs() < 1e-12);
    // The pseudo-arclength of each fold is close to its polar angle (each step counts the
    // tangent projection of its chord, a little less than the arc).
    let arcs: Vec<f64> = b.events.iter().map(|e| e.arclength).collect();
    for (a, exact) in arcs.iter().zip([PI / 2.0, PI, 1.5 * PI, 2.0 * PI]) {
        assert!(*a <= exact && *a > 0.99 * exact, "{arcs:?}");
    }
}

#[test]
fn s_curve_folds_are_located_to_1e_12() {
    let start = Start {
        chart: OneChart,
        point: vector![-1.5, -1.875],
        fixed: 1,
        heading: Heading::increasing(0),
    };
    let settings = Settings {
        max_arclength: 8.0,
        ..Settings::default()
    };
    let b = continuation(&SCurve::default(), &start, &settings).unwrap();
    let f = folds(&b, "fold of lambda");
    assert_eq!(f.len(), 2);
    let xc = 1.0 / 3f64.sqrt();
    let lc = 2.0 / (3.0 * 3f64.sqrt());
    assert!(
        (f[0][0] + xc).abs() < 1e-12 && (f[0][1] - lc).abs() < 1e-12,
        "{}",
        f[0]
    );
    assert!(
        (f[1][0] - xc).abs() < 1e-12 && (f[1][1] + lc).abs() < 1e-12,
        "{}",
        f[1]
    );
}

#[test]
fn coupled_system_folds_match_the_closed_form() {
    let problem = CoupledFolds::default();
    let x0 = -1.6f64;
    let y0 = x0.powi(3) - x0;
    let start = Start {
        chart: OneChart,
        point: vector![x0, y0, (x0 + 1.0) * y0],
        fixed: 0,
        heading: Heading::increasing(0),
    };
    let settings = Settings {
        max_arclength: 12.0,
        ..Settings::default()
    };
    let b = continuation(&problem, &start, &settings).unwrap();
    let f = folds(&b, "fold of lambda");
    let exact = CoupledFolds::exact_folds();
    assert_eq!(f.len(), 3, "{f:?}");
    for (got, want) in f.iter().zip(exact) {
        for k in 0..3 {
            assert!((got[k] - want[k]).abs() < 1e-12, "{got} vs {want:?}");
        }
        assert!(problem.residual(OneChart, got).amax() <= 1e-12);
    }
}

/// Same folds, each exactly once, for step limits from 1e-3 to 0.5; the tangent never flips:
/// x grows monotonically along the S-curve, the polar angle along the circle.
#[test]
fn folds_do_not_depend_on_ds_max_and_orientation_is_kept() {
    let xc = 1.0 / 3f64.sqrt();
    for ds_max in [1e-3f64, 1e-2, 0.05, 0.1, 0.2, 0.3, 0.5] {
        let start = Start {
            chart: OneChart,
            point: vector![-1.5, -1.875],
            fixed: 1,
            heading: Heading::increasing(0),
        };
        let settings = Settings {
            ds: ds_max.min(0.05),
            ds_max,
            max_arclength: 8.0,
            max_steps: 100_000,
            max_angle: 0.5,
            ..Settings::default()
        };
        let b = continuation(&SCurve::default(), &start, &settings).unwrap();
        let f = folds(&b, "fold of lambda");
        assert_eq!(f.len(), 2, "ds_max {ds_max}: {f:?}");
        assert!(
            (f[0][0] + xc).abs() < 1e-12 && (f[1][0] - xc).abs() < 1e-12,
            "ds_max {ds_max}: {:e} {:e}",
            f[0][0] + xc,
            f[1][0] - xc
        );
        for w in b.points.windows(2) {
            assert!(w[1].x[0] >= w[0].x[0], "x went back at ds_max {ds_max}");
        }
        for e in &b.events {
            assert!(e.tangent[0] > 0.0, "tangent flipped at a fold");
        }

        let c = circle_round(ds_max);
        assert_eq!(
            folds(&c, "fold of lambda").len(),
            2,
            "circle, ds_max {ds_max}"
        );
        assert_eq!(folds(&c, "fold of x").len(), 2, "circle, ds_max {ds_max}");
        // The polar angle, unwrapped, grows along the points: the circle is never reversed.
        let mut previous = 0.0;
        for p in &c.points {
            let mut angle = p.x[1].atan2(p.x[0]);
            while angle < previous - PI {
                angle += 2.0 * PI;
            }
            assert!(
                angle >= previous - 1e-12,
                "circle went back at ds_max {ds_max}"
            );
            previous = angle;
        }
        assert!(previous > 2.0 * PI, "a full turn at ds_max {ds_max}");
    }
}

#[test]
fn statistics_count_the_work() {
    let b = circle_round(0.2);
    let s = b.stats;
    assert!(s.accepted_steps >= 32, "{s:?}");
    assert!(s.residual_evaluations > s.accepted_steps);
    assert!(s.newton_iterations >= s.accepted_steps);
    assert_eq!(b.points.len(), s.accepted_steps + 1 + b.events.len());
    assert!(s.event_corrections > 0);
}
