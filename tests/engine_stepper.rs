//! The engine as a library: stepping, checkpoints, dense output, observers, watches of linear
//! combinations (on a chart and across a chart switch), the double-root guard and the status of
//! a located event. Each against a closed form.

mod common;

use std::ops::ControlFlow;

use common::textbook::{Circle, SCurve};
use nalgebra::{matrix, vector, SMatrix, SVector};
use pulloff::continuation::{
    continuation, continuation_with, Chart, ChartEntry, Direction, Event, EventAction, EventSource,
    EventStatus, Heading, IndicatorId, Linear, OneChart, Problem, Settings, Start, Termination,
    Tracer, Visit, Watch, WatchKind,
};

fn s_curve_start() -> Start<OneChart, 2> {
    Start {
        chart: OneChart,
        point: vector![-1.5, -1.875],
        fixed: 1,
        heading: Heading::increasing(0),
    }
}

#[test]
fn a_resumed_run_continues_exactly_where_the_checkpoint_was() {
    let curve = SCurve::default();
    let settings = Settings {
        max_arclength: 6.0,
        ..Settings::default()
    };
    let whole = continuation(&curve, &s_curve_start(), &settings).unwrap();
    // Step half way, keep a checkpoint, and finish from it in a new tracer.
    let mut tracer = Tracer::new(&curve, &s_curve_start(), &settings).unwrap();
    let mut points = Vec::new();
    while points.len() < whole.points.len() / 2 {
        for v in tracer.step().unwrap().unwrap() {
            if let Visit::Point(p) = v {
                points.push(*p);
            }
        }
    }
    let saved = tracer.checkpoint();
    drop(tracer);
    let resumed = Tracer::resume(&curve, &saved, &settings).unwrap();
    for v in resumed.skip(1) {
        if let Visit::Point(p) = v.unwrap() {
            points.push(p);
        }
    }
    assert_eq!(points.len(), whole.points.len());
    for (a, b) in points.iter().zip(&whole.points) {
        assert_eq!(a.x, b.x);
        assert_eq!(a.arclength, b.arclength);
    }
}

#[test]
fn dense_output_lies_on_the_curve() {
    let curve = Circle::default();
    let settings = Settings::default();
    let start = Start {
        chart: OneChart,
        point: vector![1.0, 0.0],
        fixed: 0,
        heading: Heading::increasing(1),
    };
    let mut tracer = Tracer::new(&curve, &start, &settings).unwrap();
    for _ in 0..4 {
        tracer.step().unwrap();
    }
    let before = tracer.current();
    tracer.step().unwrap();
    let (a, b) = (before.arclength, tracer.current().arclength);
    let mid = 0.5 * (a + b);
    let h = tracer.interpolate(mid).unwrap();
    // Cubic Hermite on a step of ≤ 0.2: within (0.2)⁴ of the circle.
    assert!((h.x.norm() - 1.0).abs() < 2e-3, "{}", h.x.norm());
    let c = tracer.point_at(mid).unwrap();
    assert!((c.x.norm() - 1.0).abs() < 1e-12, "{}", c.x.norm());
    // On the step's pseudo-arclength hyperplane: τ₀·(x − x₀) = s − s₀ from the step's start.
    let along = before.tangent.dot(&(c.x - before.x)) / before.tangent.norm();
    assert!((along - (mid - a)).abs() < 1e-12, "{along}");
    assert!(tracer.interpolate(b + 1.0).is_none());
}

#[test]
fn an_observer_stops_the_run() {
    let curve = SCurve::default();
    let mut seen = 0;
    let (branch, error) = continuation_with(&curve, &s_curve_start(), &Settings::default(), |v| {
        if let Visit::Event(_) = v {
            seen += 1;
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    });
    assert!(error.is_none());
    assert_eq!(seen, 1);
    assert_eq!(branch.termination, Termination::Stopped);
    assert_eq!(branch.events.len(), 1);
    assert!((branch.events[0].x[0] + 1.0 / 3f64.sqrt()).abs() < 1e-12);
}

#[test]
fn a_watched_linear_combination_folds_where_its_closed_form_says() {
    // On the unit circle (cos t, sin t), x + wλ turns where tan t = w.
    let w = 0.75;
    let curve = Circle { events: vec![] };
    let settings = Settings {
        max_arclength: 6.0,
        watches: vec![Watch {
            name: "x + w lambda",
            kind: WatchKind::Fold(Linear::plus(0, 1, w)),
            terminate: false,
            direction: Direction::Either,
        }],
        ..Settings::default()
    };
    let start = Start {
        chart: OneChart,
        point: vector![1.0, 0.0],
        fixed: 0,
        heading: Heading::increasing(1),
    };
    let b = continuation(&curve, &start, &settings).unwrap();
    let folds: Vec<_> = b.events_named("x + w lambda").collect();
    assert_eq!(folds.len(), 2, "{folds:?}");
    let r = (1.0 + w * w).sqrt();
    for (e, sign) in folds.iter().zip([1.0, -1.0]) {
        assert!((e.x[0] - sign / r).abs() < 1e-12 && (e.x[1] - sign * w / r).abs() < 1e-12);
        assert_eq!(e.status, EventStatus::Converged);
        assert!(matches!(e.source, EventSource::Watch { index: 0, .. }));
    }
}

/// The line λ = x up to x = 1, then the circle (x−1)² + (λ−2)² = 1 from its bottom.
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

struct Corner;

const LINE: [Event<Piece, pulloff::continuation::NoIndicator>; 1] = [Event::crossing(
    "corner",
    0,
    1.0,
    EventAction::SwitchChart(Piece::Circle),
)];
const ARC: [Event<Piece, pulloff::continuation::NoIndicator>; 1] =
    [Event::fold("top", 1, EventAction::Terminate)];

impl Problem<1, 2> for Corner {
    type Chart = Piece;
    type Indicator = pulloff::continuation::NoIndicator;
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
    fn events(&self, chart: Piece) -> &[Event<Piece, pulloff::continuation::NoIndicator>] {
        match chart {
            Piece::Line => &LINE,
            Piece::Circle => &ARC,
        }
    }
    fn enter_chart(&self, _: Piece, _: Piece, x: &SVector<f64, 2>) -> ChartEntry<2> {
        ChartEntry {
            point: *x,
            heading: Some(Heading::increasing(0)),
        }
    }
}

#[test]
fn a_fold_across_a_chart_switch_is_the_switch_point() {
    // x − 1.5λ: rate −0.5/√2 along the line, +1 at the bottom of the circle: it turns at the
    // corner (1, 1), which no point on either side can show.
    let settings = Settings {
        watches: vec![Watch {
            name: "turn",
            kind: WatchKind::Fold(Linear::plus(0, 1, -1.5)),
            terminate: false,
            direction: Direction::Either,
        }],
        ..Settings::default()
    };
    let start = Start {
        chart: Piece::Line,
        point: vector![0.0, 0.0],
        fixed: 0,
        heading: Heading::increasing(0),
    };
    let b = continuation(&Corner, &start, &settings).unwrap();
    let turns: Vec<_> = b.events_named("turn").collect();
    // At the corner, then once more on the circle where x − 1.5λ turns again (tan t = −1/1.5
    // from the circle's centre, beyond the bottom).
    assert!(!turns.is_empty());
    assert_eq!(turns[0].status, EventStatus::AtSwitch);
    assert!(
        (turns[0].x - vector![1.0, 1.0]).amax() < 1e-12,
        "{}",
        turns[0].x
    );
    assert_eq!(turns[0].chart, Piece::Line);
    let corner = b.events_named("corner").next().unwrap();
    assert_eq!(corner.arclength, turns[0].arclength);
    // A terminating watch ends the branch there.
    let ending = Settings {
        watches: vec![Watch {
            terminate: true,
            ..settings.watches[0]
        }],
        ..Settings::default()
    };
    let b = continuation(&Corner, &start, &ending).unwrap();
    assert_eq!(b.termination, Termination::Event("turn"));
    assert!((b.points.last().unwrap().x - vector![1.0, 1.0]).amax() < 1e-12);
}

/// The line λ = 0 in (x, λ), with indicators of x whose zeros are known.
struct Line;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Probe {
    /// (x − 0.5)² − 0.01²: two zeros 0.02 apart, at 0.49 and 0.51.
    Dip,
    /// sign(x − 0.3): a jump, no zero for Newton to find.
    Jump,
}

impl IndicatorId for Probe {}

struct Probed {
    events: Vec<Event<OneChart, Probe>>,
}

impl Problem<1, 2> for Probed {
    type Chart = OneChart;
    type Indicator = Probe;
    fn coordinate_names(&self) -> [&'static str; 2] {
        ["x", "lambda"]
    }
    fn residual(&self, _: OneChart, v: &SVector<f64, 2>) -> SVector<f64, 1> {
        let _ = Line;
        vector![v[1]]
    }
    fn jacobian(&self, _: OneChart, _: &SVector<f64, 2>) -> SMatrix<f64, 1, 2> {
        matrix![0.0, 1.0]
    }
    fn events(&self, _: OneChart) -> &[Event<OneChart, Probe>] {
        &self.events
    }
    fn indicator(&self, _: OneChart, id: Probe, v: &SVector<f64, 2>) -> f64 {
        match id {
            Probe::Dip => (v[0] - 0.5).powi(2) - 1e-4,
            Probe::Jump => (v[0] - 0.3).signum(),
        }
    }
}

fn line_start() -> Start<OneChart, 2> {
    Start {
        chart: OneChart,
        point: vector![-0.5, 0.0],
        fixed: 0,
        heading: Heading::increasing(0),
    }
}

#[test]
fn two_roots_in_one_step_are_both_found_with_the_guard_and_lost_without_it() {
    let problem = Probed {
        events: vec![Event::indicator("dip", Probe::Dip, EventAction::Report)],
    };
    let settings = Settings {
        ds: 0.1,
        ds_max: 0.4,
        max_arclength: 2.0,
        ..Settings::default()
    };
    let b = continuation(&problem, &line_start(), &settings).unwrap();
    let xs: Vec<f64> = b.events_named("dip").map(|e| e.x[0]).collect();
    assert_eq!(xs.len(), 2, "{xs:?}");
    assert!(
        (xs[0] - 0.49).abs() < 1e-13 && (xs[1] - 0.51).abs() < 1e-13,
        "{xs:?}"
    );
    assert!(b.stats.rejected_steps > 0);
    let mut unguarded = settings;
    unguarded.tuning.double_root_guard = false;
    let b = continuation(&problem, &line_start(), &unguarded).unwrap();
    assert_eq!(b.events_named("dip").count(), 0);
}

#[test]
fn an_event_newton_cannot_refine_says_it_is_only_bracketed() {
    let problem = Probed {
        events: vec![Event::indicator("jump", Probe::Jump, EventAction::Report)],
    };
    let settings = Settings {
        max_arclength: 1.5,
        ..Settings::default()
    };
    let b = continuation(&problem, &line_start(), &settings).unwrap();
    let e = b.events_named("jump").next().unwrap();
    match e.status {
        EventStatus::Bracketed { from, to } => {
            // Arclength from x = −0.5: the jump at x = 0.3 is at s = 0.8.
            assert!(from <= 0.8 && 0.8 <= to && to - from < 1e-9, "{from} {to}");
            assert!((e.x[0] - 0.3).abs() < 1e-9);
        }
        other => panic!("expected a bracket, got {other:?}"),
    }
}
