//! User events, chart switches, and the engine's typed failures.

mod common;

use common::textbook::SCurve;
use nalgebra::{matrix, vector, SMatrix, SVector};
use pulloff::continuation::{
    continuation, Chart, ContinuationError, Event, EventAction, Heading, NoIndicator, OneChart,
    Problem, Settings, Start, Termination,
};

#[test]
fn crossings_are_located_and_can_end_the_branch() {
    let curve = SCurve {
        events: vec![
            Event::crossing("x = 0.2", 0, 0.2, EventAction::Report),
            Event::crossing("x = 1", 0, 1.0, EventAction::Terminate),
        ],
    };
    let start = Start {
        chart: OneChart,
        point: vector![-1.5, -1.875],
        fixed: 1,
        heading: Heading::increasing(0),
    };
    let b = continuation(&curve, &start, &Settings::default()).unwrap();
    assert_eq!(b.termination, Termination::Event("x = 1"));
    let e: Vec<_> = b.events.iter().collect();
    assert_eq!(e.len(), 2);
    assert!((e[0].x[0] - 0.2).abs() < 1e-12);
    assert!((e[0].x[1] - (0.008 - 0.2)).abs() < 1e-12);
    assert!((e[1].x[0] - 1.0).abs() < 1e-12 && e[1].x[1].abs() < 1e-12);
    assert_eq!(b.points.last().unwrap().x, e[1].x);
}

/// The two charts of [`LineThenCircle`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Piece {
    Line,
    Circle,
}

impl Chart for Piece {
    fn name(self) -> &'static str {
        match self {
            Piece::Line => "line",
            Piece::Circle => "circle",
        }
    }
}

/// Chart line: λ = x up to x = 1; chart circle: (x−1)² + (λ−2)² = 1 from its bottom, oriented
/// to go on the way the line went, up to its top (a fold of λ).
struct LineThenCircle {
    line: Vec<Event<Piece, NoIndicator>>,
    circle: Vec<Event<Piece, NoIndicator>>,
}

impl Problem<1, 2> for LineThenCircle {
    type Chart = Piece;
    type Indicator = NoIndicator;
    fn coordinate_names(&self) -> [&'static str; 2] {
        ["x", "lambda"]
    }
    fn residual(&self, chart: Piece, v: &SVector<f64, 2>) -> SVector<f64, 1> {
        match chart {
            Piece::Line => vector![v[1] - v[0]],
            Piece::Circle => vector![(v[0] - 1.0).powi(2) + (v[1] - 2.0).powi(2) - 1.0],
        }
    }
    fn jacobian(&self, chart: Piece, v: &SVector<f64, 2>) -> SMatrix<f64, 1, 2> {
        match chart {
            Piece::Line => matrix![-1.0, 1.0],
            Piece::Circle => matrix![2.0 * (v[0] - 1.0), 2.0 * (v[1] - 2.0)],
        }
    }
    fn events(&self, chart: Piece) -> &[Event<Piece, NoIndicator>] {
        match chart {
            Piece::Line => &self.line,
            Piece::Circle => &self.circle,
        }
    }
}

#[test]
fn a_chart_switch_continues_from_the_located_point() {
    let p = LineThenCircle {
        line: vec![Event::crossing(
            "corner",
            0,
            1.0,
            EventAction::SwitchChart(Piece::Circle),
        )],
        circle: vec![Event::fold("top", 1, EventAction::Terminate)],
    };
    let start = Start {
        chart: Piece::Line,
        point: vector![0.0, 0.0],
        fixed: 0,
        heading: Heading::increasing(0),
    };
    let b = continuation(&p, &start, &Settings::default()).unwrap();
    assert_eq!(b.termination, Termination::Event("top"));
    let corner = b.events_named("corner").next().unwrap();
    assert!((corner.x - vector![1.0, 1.0]).amax() < 1e-12);
    let top = b.events_named("top").next().unwrap();
    assert_eq!(top.chart, Piece::Circle);
    assert!((top.x - vector![1.0, 3.0]).amax() < 1e-12, "{}", top.x);
    // The circle was entered going to +x (the line's direction), so it passed x = 2 on its way.
    assert!(b
        .points
        .iter()
        .any(|p| p.chart == Piece::Circle && p.x[0] > 1.99));
}

/// λ = √x ends at x = 0 and is NaN beyond: the steps collapse there and the error says where.
struct SquareRoot;

impl Problem<1, 2> for SquareRoot {
    type Chart = OneChart;
    type Indicator = NoIndicator;
    fn coordinate_names(&self) -> [&'static str; 2] {
        ["x", "lambda"]
    }
    fn residual(&self, _: OneChart, v: &SVector<f64, 2>) -> SVector<f64, 1> {
        vector![v[1] - v[0].sqrt()]
    }
    fn jacobian(&self, _: OneChart, v: &SVector<f64, 2>) -> SMatrix<f64, 1, 2> {
        matrix![-0.5 / v[0].sqrt(), 1.0]
    }
}

#[test]
fn step_collapse_reports_where_and_why() {
    let start = Start {
        chart: OneChart,
        point: vector![1.0, 1.0],
        fixed: 0,
        heading: Heading::decreasing(0),
    };
    let err = match continuation(&SquareRoot, &start, &Settings::default()) {
        Ok(b) => panic!(
            "expected a failure, got {:?} after {:?}, last {:?}",
            b.termination,
            b.stats,
            b.points.last()
        ),
        Err(e) => e,
    };
    match &err {
        ContinuationError::StepCollapsed {
            halvings, location, ..
        } => {
            assert!(*halvings >= 1, "{err}");
            assert!(location.point[0].1.abs() < 1e-3, "{err}");
            assert!(location.arclength > 1.0, "{err}");
        }
        other => panic!("expected a step collapse, got {other}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("ds_min") && msg.contains("x = ") && msg.contains("lambda = "),
        "{msg}"
    );
}

struct NoSolution;

impl Problem<1, 2> for NoSolution {
    type Chart = OneChart;
    type Indicator = NoIndicator;
    fn coordinate_names(&self) -> [&'static str; 2] {
        ["x", "lambda"]
    }
    fn residual(&self, _: OneChart, v: &SVector<f64, 2>) -> SVector<f64, 1> {
        vector![v[0] * v[0] + v[1] * v[1] + 1.0]
    }
}

#[test]
fn a_start_off_every_curve_fails_cleanly() {
    let start = Start {
        chart: OneChart,
        point: vector![0.5, 0.5],
        fixed: 1,
        heading: Heading::increasing(0),
    };
    let err = continuation(&NoSolution, &start, &Settings::default()).unwrap_err();
    assert!(
        matches!(err, ContinuationError::StartFailed { .. }),
        "{err}"
    );
}

struct Cross;

impl Problem<1, 2> for Cross {
    type Chart = OneChart;
    type Indicator = NoIndicator;
    fn coordinate_names(&self) -> [&'static str; 2] {
        ["x", "lambda"]
    }
    fn residual(&self, _: OneChart, v: &SVector<f64, 2>) -> SVector<f64, 1> {
        vector![v[0] * v[1]]
    }
}

#[test]
fn a_branch_point_has_no_tangent() {
    let start = Start {
        chart: OneChart,
        point: vector![0.0, 0.0],
        fixed: 1,
        heading: Heading::increasing(0),
    };
    let err = continuation(&Cross, &start, &Settings::default()).unwrap_err();
    assert!(matches!(err, ContinuationError::NoTangent { .. }), "{err}");
}

#[test]
fn invalid_settings_are_refused() {
    let start = Start {
        chart: OneChart,
        point: vector![0.0, 0.0],
        fixed: 1,
        heading: Heading::increasing(0),
    };
    let settings = Settings {
        ds: 1.0,
        ds_max: 0.5,
        ..Settings::default()
    };
    let err = continuation(&SCurve::default(), &start, &settings).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("ds = 1") && msg.contains("ds_max"), "{msg}");
}

#[test]
fn a_coordinate_bound_ends_the_branch_where_it_is_crossed() {
    use pulloff::continuation::CoordinateBound;
    let start = Start {
        chart: OneChart,
        point: vector![0.0, 0.0],
        fixed: 0,
        heading: Heading::increasing(0),
    };
    let settings = Settings {
        bounds: vec![CoordinateBound {
            coordinate: 1,
            min: -0.3,
            max: 0.3,
        }],
        ..Settings::default()
    };
    let b = continuation(&SCurve::default(), &start, &settings).unwrap();
    assert_eq!(b.termination, Termination::Event("lower bound"));
    let end = b.points.last().unwrap().x;
    assert!((end[1] + 0.3).abs() < 1e-12, "{end}");
    assert!((end[0].powi(3) - end[0] - end[1]).abs() < 1e-12);
    // A start outside the bounds is refused.
    let outside = Start {
        point: vector![1.5, 1.875],
        ..start
    };
    let err = continuation(&SCurve::default(), &outside, &settings).unwrap_err();
    assert!(err.to_string().contains("bounds"), "{err}");
}
