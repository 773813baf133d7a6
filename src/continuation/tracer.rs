//! Pseudo-arclength continuation (PALC) as a value you can step: tangent predictor, bordered
//! Newton corrector, step control by Newton iterations and tangent angle, and location of folds
//! and events on each accepted step. [`continuation`] is the closed call on top of it.

use std::ops::ControlFlow;

use nalgebra::SVector;

use super::branch::{
    hermite_point, Branch, EventSource, EventStatus, LocatedEvent, PathPoint, Start, Termination,
};
use super::brent::brent_root;
use super::corrector::{correct, polish, refine, Corrected, ScaledChart, Stats};
use super::error::{ContinuationError, CorrectorFailure, Location, StepFailure};
use super::linalg::{fold_condition, null_vector, tangent};
use super::problem::{Chart, Direction, EventAction, EventKind, Heading, Linear, Problem};
use super::settings::{Record, Settings, WatchKind};

/// What a tracer visits, in arclength order: accepted points (located events are points too) and
/// located events (each followed by its point).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Visit<C, I, const N: usize> {
    /// A point of the branch.
    Point(PathPoint<C, N>),
    /// A located event.
    Event(LocatedEvent<C, I, N>),
}

/// Everything needed to resume a run where it was: [`Tracer::checkpoint`] and
/// [`Tracer::resume`]. Plain data (problem units), so it can be kept and inspected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checkpoint<C, const N: usize> {
    /// The current point.
    pub point: PathPoint<C, N>,
    /// The next step size (scaled arclength).
    pub ds: f64,
    /// The curvature dτ/ds of the last step, in scaled coordinates (the predictor's second
    /// order term), where known.
    pub curvature: Option<SVector<f64, N>>,
    /// Whether the point is the first of its chart (events it sits on are not reported again).
    pub at_chart_start: bool,
    /// Work counters so far.
    pub stats: Stats,
}

/// The current point of a run: scaled coordinates and unit tangent.
#[derive(Clone, Copy, Debug)]
struct Head<const N: usize> {
    y: SVector<f64, N>,
    tau: SVector<f64, N>,
    s: f64,
}

/// An event watched on the current chart: the problem's, a bound's or a watch's.
#[derive(Clone, Copy, Debug)]
struct Watched<C, I> {
    name: &'static str,
    kind: EventKind<I>,
    action: EventAction<C>,
    direction: Direction,
    source: EventSource<C, I>,
}

/// A located event of the current step: what, where, how well.
type Found<C, I, const N: usize> = (Watched<C, I>, Head<N>, EventStatus);

/// The visits of a [`Tracer`] of problem `P`.
pub type VisitOf<P, const M: usize, const N: usize> =
    Visit<<P as Problem<M, N>>::Chart, <P as Problem<M, N>>::Indicator, N>;

enum Outcome<C, const N: usize> {
    Continue,
    Switched(C, Head<N>),
    Finished(Termination),
}

/// A continuation run you can step (in the manner of BifurcationKit's `ContIterable` and
/// diffsol's `step`): each [`Tracer::step`] takes one accepted step and returns what it visited;
/// as an [`Iterator`] it yields the visits one at a time. [`continuation`] collects a whole
/// branch.
///
/// ```
/// use pulloff::continuation::{Heading, NoIndicator, OneChart, Problem, Settings, Start, Tracer, Visit};
/// use pulloff::nalgebra::{matrix, vector, SMatrix, SVector};
///
/// /// The parabola λ = x².
/// struct Parabola;
/// impl Problem<1, 2> for Parabola {
///     type Chart = OneChart;
///     type Indicator = NoIndicator;
///     fn coordinate_names(&self) -> [&'static str; 2] { ["x", "lambda"] }
///     fn residual(&self, _: OneChart, v: &SVector<f64, 2>) -> SVector<f64, 1> {
///         vector![v[1] - v[0] * v[0]]
///     }
///     fn jacobian(&self, _: OneChart, v: &SVector<f64, 2>) -> SMatrix<f64, 1, 2> {
///         matrix![-2.0 * v[0], 1.0]
///     }
/// }
///
/// let settings = Settings::default();
/// let start = Start { chart: OneChart, point: vector![-1.0, 1.0], fixed: 0, heading: Heading::increasing(0) };
/// let mut tracer = Tracer::new(&Parabola, &start, &settings).unwrap();
/// // Step until x passes 1, watching every point.
/// let mut last = tracer.current();
/// while last.x[0] < 1.0 {
///     tracer.step().unwrap();
///     last = tracer.current();
///     assert!((last.x[1] - last.x[0] * last.x[0]).abs() < 1e-12);
/// }
/// // Resume from a checkpoint: the same next step.
/// let saved = tracer.checkpoint();
/// tracer.step().unwrap();
/// let mut again = Tracer::resume(&Parabola, &saved, &settings).unwrap();
/// again.step().unwrap();
/// assert_eq!(again.current().x, tracer.current().x);
/// ```
pub struct Tracer<'a, P: Problem<M, N>, const M: usize, const N: usize> {
    problem: &'a P,
    settings: &'a Settings,
    scale: SVector<f64, N>,
    stats: Stats,
    chart: P::Chart,
    head: Head<N>,
    /// The head before the last accepted step on this chart (dense output, the root guard).
    previous: Option<Head<N>>,
    ds: f64,
    halvings: usize,
    at_chart_start: bool,
    curvature: Option<SVector<f64, N>>,
    /// The events watched on the current chart (built when it is entered).
    list: Vec<Watched<P::Chart, P::Indicator>>,
    /// Event values at the head and at the previous head (same order as `list`).
    values: Vec<f64>,
    previous_values: Vec<f64>,
    /// Visits of the last step, read from `read` on by the iterator.
    visits: Vec<Visit<P::Chart, P::Indicator, N>>,
    read: usize,
    /// Whether `visits` still holds the start point, not yet returned.
    start_pending: bool,
    /// The end of the old chart at the last switch (chart, head), for watches across it.
    switched_from: Option<(P::Chart, Head<N>)>,
    finished: Option<Termination>,
}

/// Why a step cannot be taken: retried with a shorter one, or the end of the run.
enum StepError {
    Retry(StepFailure),
    Fatal(ContinuationError),
}

impl From<StepFailure> for StepError {
    fn from(f: StepFailure) -> Self {
        StepError::Retry(f)
    }
}

impl<'a, P: Problem<M, N>, const M: usize, const N: usize> Tracer<'a, P, M, N> {
    /// Corrects `start` onto the curve and orients the first tangent. The first visit is the
    /// corrected start point.
    pub fn new(
        problem: &'a P,
        start: &Start<P::Chart, N>,
        settings: &'a Settings,
    ) -> Result<Self, ContinuationError> {
        let scale = check_inputs(problem, settings, &start.point, start.fixed)?;
        let mut tracer = Self::empty(problem, settings, scale, start.chart);
        let y0 = start.point.component_div(&scale);
        let sc = tracer.scaled(start.chart);
        let c = correct(
            &sc,
            settings,
            &mut tracer.stats,
            y0,
            &y0,
            &unit(start.fixed),
            0.0,
        )
        .map_err(|failure| ContinuationError::StartFailed {
            failure,
            location: tracer.location(start.chart, &y0, 0.0),
        })?;
        let tau =
            tracer.oriented_tangent(start.chart, &c, Some(start.heading), None, "start", 0.0)?;
        tracer.head = Head {
            y: c.y,
            tau,
            s: 0.0,
        };
        tracer.enter_values();
        let p = tracer.current();
        tracer.visits.push(Visit::Point(p));
        Ok(tracer)
    }

    /// Resumes a run from a [`Checkpoint`] of it (same problem and settings); the first visit
    /// is the checkpoint's point.
    pub fn resume(
        problem: &'a P,
        checkpoint: &Checkpoint<P::Chart, N>,
        settings: &'a Settings,
    ) -> Result<Self, ContinuationError> {
        let point = &checkpoint.point;
        let scale = check_inputs(problem, settings, &point.x, 0)?;
        let mut tracer = Self::empty(problem, settings, scale, point.chart);
        let tau = point.tangent.component_div(&scale);
        tracer.head = Head {
            y: point.x.component_div(&scale),
            tau: tau / tau.norm(),
            s: point.arclength,
        };
        tracer.ds = checkpoint.ds.clamp(settings.ds_min, settings.ds_max);
        tracer.curvature = checkpoint.curvature;
        tracer.at_chart_start = checkpoint.at_chart_start;
        tracer.stats = checkpoint.stats;
        tracer.enter_values();
        tracer.visits.push(Visit::Point(*point));
        Ok(tracer)
    }

    fn empty(
        problem: &'a P,
        settings: &'a Settings,
        scale: SVector<f64, N>,
        chart: P::Chart,
    ) -> Self {
        Self {
            problem,
            settings,
            scale,
            stats: Stats::default(),
            chart,
            head: Head {
                y: SVector::zeros(),
                tau: SVector::zeros(),
                s: 0.0,
            },
            previous: None,
            ds: settings.ds,
            halvings: 0,
            at_chart_start: true,
            curvature: None,
            list: Vec::with_capacity(8),
            values: Vec::with_capacity(8),
            previous_values: Vec::with_capacity(8),
            visits: Vec::with_capacity(8),
            read: 0,
            start_pending: true,
            switched_from: None,
            finished: None,
        }
    }

    /// The current point (the last accepted one, or the first point of a chart just entered).
    pub fn current(&self) -> PathPoint<P::Chart, N> {
        self.point(self.chart, &self.head)
    }

    /// Everything needed to resume from the current point.
    pub fn checkpoint(&self) -> Checkpoint<P::Chart, N> {
        Checkpoint {
            point: self.current(),
            ds: self.ds,
            curvature: self.curvature,
            at_chart_start: self.at_chart_start,
            stats: self.stats,
        }
    }

    /// Work counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Why the run ended, once it has.
    pub fn termination(&self) -> Option<Termination> {
        self.finished
    }

    /// Dense output: the branch at scaled arclength `s` within the last accepted step (cubic
    /// Hermite on its two ends, not corrected onto the curve). `None` outside it.
    pub fn interpolate(&self, s: f64) -> Option<PathPoint<P::Chart, N>> {
        let a = self.previous?;
        let (pa, pb) = (self.point(self.chart, &a), self.current());
        (s >= pa.arclength && s <= pb.arclength).then(|| hermite_point(&pa, &pb, s))
    }

    /// Dense output corrected onto the curve: Newton from the interpolant at `s` with the
    /// arclength constraint of the last step held.
    pub fn point_at(&mut self, s: f64) -> Option<PathPoint<P::Chart, N>> {
        let a = self.previous?;
        let guess = self.interpolate(s)?.x.component_div(&self.scale);
        let sc = self.scaled(self.chart);
        let c = correct(
            &sc,
            self.settings,
            &mut self.stats,
            guess,
            &a.y,
            &a.tau,
            s - a.s,
        )
        .ok()?;
        let tau = tangent(&c.jac, &a.tau)?;
        Some(self.point(self.chart, &Head { y: c.y, tau, s }))
    }

    /// Takes one accepted step (rejected attempts are retried with shorter steps inside) and
    /// returns the visits it made: its located events, each followed by its point, and its end
    /// point (on a chart switch, the new chart's first point). The first call returns the start
    /// point first. `Ok(None)` once the run has ended.
    pub fn step(&mut self) -> Result<Option<&[VisitOf<P, M, N>]>, ContinuationError> {
        if !self.start_pending {
            self.visits.clear();
        }
        self.start_pending = false;
        self.read = 0;
        if self.finished.is_some() {
            return Ok(None);
        }
        self.advance()?;
        self.read = self.visits.len();
        Ok(Some(&self.visits))
    }

    fn scaled(&self, chart: P::Chart) -> ScaledChart<'a, P, M, N> {
        ScaledChart {
            problem: self.problem,
            chart,
            scale: self.scale,
        }
    }

    fn point(&self, chart: P::Chart, h: &Head<N>) -> PathPoint<P::Chart, N> {
        PathPoint {
            arclength: h.s,
            chart,
            x: h.y.component_mul(&self.scale),
            tangent: h.tau.component_mul(&self.scale),
        }
    }

    fn location(&self, chart: P::Chart, y: &SVector<f64, N>, s: f64) -> Location {
        let names = self.problem.coordinate_names();
        let x = y.component_mul(&self.scale);
        Location {
            chart: chart.name(),
            arclength: s,
            point: names.iter().copied().zip(x.iter().copied()).collect(),
        }
    }

    /// Null vector of the chart's Jacobian at `c.y`, oriented by `heading` or, failing that, by
    /// a positive dot product with `previous`.
    fn oriented_tangent(
        &self,
        chart: P::Chart,
        c: &Corrected<M, N>,
        heading: Option<Heading>,
        previous: Option<&SVector<f64, N>>,
        event: &'static str,
        s: f64,
    ) -> Result<SVector<f64, N>, ContinuationError> {
        let tau = null_vector(&c.jac, self.settings.rank_tolerance).ok_or_else(|| {
            ContinuationError::NoTangent {
                location: self.location(chart, &c.y, s),
            }
        })?;
        let ambiguous = || ContinuationError::AmbiguousSwitch {
            event,
            location: self.location(chart, &c.y, s),
        };
        let sign = match (heading, previous) {
            (Some(h), _) => {
                let comp = tau[h.coordinate];
                if comp == 0.0 {
                    return Err(ambiguous());
                }
                if (comp > 0.0) == h.increasing {
                    1.0
                } else {
                    -1.0
                }
            }
            (None, Some(p)) => {
                let d = tau.dot(p);
                if d.abs() < self.settings.orientation_tolerance {
                    return Err(ambiguous());
                }
                d.signum()
            }
            (None, None) => 1.0,
        };
        Ok(tau * sign)
    }

    /// The events watched on `chart`: the problem's, then the bounds, then the watches.
    fn watched(
        &self,
        chart: P::Chart,
    ) -> impl Iterator<Item = Watched<P::Chart, P::Indicator>> + 'a {
        let problem_events = self.problem.events(chart).iter().map(|e| Watched {
            name: e.name,
            kind: e.kind,
            action: e.action,
            direction: e.direction,
            source: EventSource::Problem {
                kind: e.kind,
                action: e.action,
            },
        });
        let settings = self.settings;
        let bounds = settings.bounds.iter().enumerate().flat_map(|(index, b)| {
            [("lower bound", b.min), ("upper bound", b.max)].map(|(name, value)| Watched {
                name,
                kind: EventKind::Crossing {
                    coordinate: b.coordinate,
                    value,
                },
                action: EventAction::Terminate,
                direction: Direction::Either,
                source: EventSource::Bound { index },
            })
        });
        let watches = settings
            .watches
            .iter()
            .enumerate()
            .map(|(index, w)| Watched {
                name: w.name,
                kind: match w.kind {
                    WatchKind::Fold(l) => EventKind::Fold(l),
                    WatchKind::Crossing { coordinate, value } => {
                        EventKind::Crossing { coordinate, value }
                    }
                },
                action: if w.terminate {
                    EventAction::Terminate
                } else {
                    EventAction::Report
                },
                direction: w.direction,
                source: EventSource::Watch {
                    index,
                    kind: w.kind,
                },
            });
        problem_events.chain(bounds).chain(watches)
    }

    /// Value whose sign change marks `kind` at `h` (folds normalised, crossings scaled).
    fn value(&self, chart: P::Chart, kind: &EventKind<P::Indicator>, h: &Head<N>) -> f64 {
        event_value(self.problem, chart, &self.scale, kind, h)
    }

    /// Builds the current chart's event list and its values at the head (a new chart, a
    /// resumed run).
    fn enter_values(&mut self) {
        let mut list = std::mem::take(&mut self.list);
        list.clear();
        list.extend(self.watched(self.chart));
        self.list = list;
        let mut values = std::mem::take(&mut self.values);
        values.clear();
        for w in &self.list {
            values.push(self.value(self.chart, &w.kind, &self.head));
        }
        self.values = values;
        self.previous_values.clear();
        self.previous = None;
    }

    fn finish(&mut self, t: Termination) {
        self.finished = Some(t);
    }

    fn advance(&mut self) -> Result<(), ContinuationError> {
        let settings = self.settings;
        loop {
            if self.stats.accepted_steps >= settings.max_steps {
                self.finish(Termination::MaxSteps);
                return Ok(());
            }
            let remaining = settings.max_arclength - self.head.s;
            if remaining <= 0.0 {
                self.finish(Termination::MaxArclength);
                return Ok(());
            }
            let step = self.ds.min(remaining);
            let head = self.head;
            let (next, iterations) = match self.try_step(&head, step) {
                Ok(ok) => ok,
                Err(failure) => {
                    self.reject(failure)?;
                    continue;
                }
            };
            let angle = head.tau.dot(&next.tau).clamp(-1.0, 1.0).acos();
            if angle > settings.max_angle && step > settings.ds_min {
                self.reject(StepFailure::Angle { angle })?;
                continue;
            }
            let mut next_values = std::mem::take(&mut self.previous_values);
            next_values.clear();
            for w in &self.list {
                next_values.push(self.value(self.chart, &w.kind, &next));
            }
            if let Some(event) = self.two_roots(&next, &next_values, step) {
                self.previous_values = next_values;
                self.reject(StepFailure::TwoRoots { event })?;
                continue;
            }
            let mark = self.visits.len();
            let outcome = match self.events_on_step(&head, &next, &next_values) {
                Ok(outcome) => outcome,
                // An event the step cannot resolve (a correction inside it failed): a
                // shorter step will bracket it more tightly.
                Err(StepError::Retry(failure)) => {
                    self.visits.truncate(mark);
                    self.previous_values = next_values;
                    self.reject(failure)?;
                    continue;
                }
                Err(StepError::Fatal(e)) => {
                    self.finish(Termination::Failed);
                    return Err(e);
                }
            };
            self.halvings = 0;
            self.stats.accepted_steps += 1;
            self.at_chart_start = false;
            match outcome {
                Outcome::Finished(t) => {
                    self.previous_values = next_values;
                    self.finish(t);
                }
                Outcome::Switched(to, h) => {
                    self.previous_values = next_values;
                    self.chart = to;
                    self.head = h;
                    self.at_chart_start = true;
                    self.curvature = None;
                    self.enter_values();
                    let p = self.current();
                    self.visits.push(Visit::Point(p));
                    self.switch_watches()?;
                }
                Outcome::Continue => {
                    self.curvature = Some((next.tau - head.tau) / step);
                    self.previous = Some(head);
                    self.head = next;
                    // The head's values become the previous ones.
                    self.previous_values = std::mem::replace(&mut self.values, next_values);
                    let p = self.current();
                    self.visits.push(Visit::Point(p));
                    self.ds = self.adapt(step, iterations, angle);
                }
            }
            return Ok(());
        }
    }

    fn reject(&mut self, failure: StepFailure) -> Result<(), ContinuationError> {
        self.stats.rejected_steps += 1;
        self.halvings += 1;
        self.ds *= 0.5;
        if self.ds < self.settings.ds_min {
            self.finish(Termination::Failed);
            return Err(ContinuationError::StepCollapsed {
                ds_min: self.settings.ds_min,
                halvings: self.halvings,
                failure,
                location: self.location(self.chart, &self.head.y, self.head.s),
            });
        }
        Ok(())
    }

    /// Next step size from how hard Newton worked and how far the tangent turned.
    fn adapt(&self, step: f64, iterations: usize, angle: f64) -> f64 {
        let by_newton: f64 = match iterations {
            0..=2 => 2.0,
            3 => 1.5,
            4 => 1.0,
            _ => 0.6,
        };
        let by_angle = if angle > 0.0 {
            0.5 * self.settings.max_angle / angle
        } else {
            f64::INFINITY
        };
        (step * by_newton.min(by_angle).clamp(0.5, 2.0))
            .clamp(self.settings.ds_min, self.settings.ds_max)
    }

    /// Predictor–corrector step of scaled length `step` from `head`: the tangent predictor, with
    /// the second-order term ½ step² κ where the curvature κ of the last step is known.
    fn try_step(&mut self, head: &Head<N>, step: f64) -> Result<(Head<N>, usize), StepFailure> {
        let sc = self.scaled(self.chart);
        let mut predictor = head.y + head.tau * step;
        if let Some(k) = &self.curvature {
            predictor += k * (0.5 * step * step);
        }
        let c = correct(
            &sc,
            self.settings,
            &mut self.stats,
            predictor,
            &head.y,
            &head.tau,
            step,
        )?;
        // A corrector that lands far from its predictor has jumped to another part of the
        // curve that crosses the same hyperplane: a shorter step stays on this one.
        let moved = (c.y - predictor).norm();
        if moved > self.settings.max_corrector_drift * step {
            return Err(StepFailure::Drift { moved, step });
        }
        let tau = tangent(&c.jac, &head.tau).ok_or(StepFailure::NoTangent)?;
        Ok((
            Head {
                y: c.y,
                tau,
                s: head.s + step,
            },
            c.iterations,
        ))
    }

    /// The name of an event whose value keeps its sign over the step although a parabola through
    /// its last three values dips through zero inside it (two roots that would cancel).
    fn two_roots(&self, next: &Head<N>, next_values: &[f64], step: f64) -> Option<&'static str> {
        if !self.settings.double_root_guard || step <= 1e3 * self.settings.ds_min {
            return None;
        }
        let prev = self.previous?;
        let (s0, s1, s2) = (prev.s, self.head.s, next.s);
        for (i, w) in self.list.iter().enumerate() {
            let (Some(&g0), Some(&g1), Some(&g2)) = (
                self.previous_values.get(i),
                self.values.get(i),
                next_values.get(i),
            ) else {
                continue;
            };
            if !(g1 * g2 > 0.0 && g0 * g1 > 0.0) {
                continue;
            }
            // Newton's divided differences: g(s) = g1 + d1 (s − s1) + d2 (s − s1)(s − s0).
            let d1 = (g1 - g0) / (s1 - s0);
            let d12 = (g2 - g1) / (s2 - s1);
            let d2 = (d12 - d1) / (s2 - s0);
            if d2 == 0.0 {
                continue;
            }
            // Vertex of the parabola.
            let sv = 0.5 * (s1 + s0) - 0.5 * d1 / d2;
            if !(sv > s1 && sv < s2) {
                continue;
            }
            let gv = g1 + d1 * (sv - s1) + d2 * (sv - s1) * (sv - s0);
            if gv * g1 < 0.0 {
                return Some(w.name);
            }
        }
        None
    }

    /// Detects the events of the chart between `a` (the head) and `b`, locates them, records
    /// them in order and carries out the first terminal or switching one.
    // Indexed loops: `locate` needs `&mut self` while the event list is read.
    #[allow(clippy::needless_range_loop)]
    fn events_on_step(
        &mut self,
        a: &Head<N>,
        b: &Head<N>,
        b_values: &[f64],
    ) -> Result<Outcome<P::Chart, N>, StepError> {
        let chart = self.chart;
        let settings = self.settings;
        let on_event = if self.at_chart_start {
            settings.chart_start_margin * settings.event_tolerance
        } else {
            0.0
        };
        let changes = |w: &Watched<P::Chart, P::Indicator>, g0: f64, g1: f64| {
            let crossed = !(g0.abs() <= on_event || (g1 != 0.0 && (g0 > 0.0) == (g1 > 0.0)));
            crossed && w.direction.admits(g0)
        };
        // First where the chart ends in this step (its earliest terminal or switching event):
        // events beyond it are not on this chart.
        let mut end: Option<Found<P::Chart, P::Indicator, N>> = None;
        for i in 0..self.list.len() {
            let w = self.list[i];
            if matches!(w.action, EventAction::Report) {
                continue;
            }
            let g0 = self.values[i];
            let (limit, g1) = match &end {
                None => (*b, b_values[i]),
                Some((_, h, _)) => (*h, self.value(chart, &w.kind, h)),
            };
            if changes(&w, g0, g1) {
                let (at, status) = self.locate(&w, a, &limit, g0, g1)?;
                end = Some((w, at, status));
            }
        }
        let limit = end.as_ref().map_or(*b, |(_, h, _)| *h);
        // Allocates only on a step that holds a reported event.
        let mut found: Vec<Found<P::Chart, P::Indicator, N>> = Vec::new();
        for i in 0..self.list.len() {
            let w = self.list[i];
            if !matches!(w.action, EventAction::Report) {
                continue;
            }
            let g0 = self.values[i];
            let g1 = if end.is_some() {
                self.value(chart, &w.kind, &limit)
            } else {
                b_values[i]
            };
            if changes(&w, g0, g1) {
                let (at, status) = self.locate(&w, a, &limit, g0, g1)?;
                // A value that vanishes exactly where the chart ends (the film model's dP/dΔ
                // at the point contact) only touches zero there: that is the end, not an event.
                let at_end = end
                    .as_ref()
                    .is_some_and(|(_, h, _)| (at.y - h.y).amax() <= settings.event_merge_distance);
                if !at_end {
                    found.push((w, at, status));
                }
            }
        }
        found.sort_by(|p, q| p.1.s.total_cmp(&q.1.s));
        for (w, at, status) in found.into_iter().chain(end) {
            let e = LocatedEvent {
                name: w.name,
                source: w.source,
                chart,
                arclength: at.s,
                x: at.y.component_mul(&self.scale),
                tangent: at.tau.component_mul(&self.scale),
                status,
            };
            self.visits.push(Visit::Event(e));
            self.visits.push(Visit::Point(e.point()));
            match w.action {
                EventAction::Report => {}
                EventAction::Terminate => {
                    return Ok(Outcome::Finished(Termination::Event(w.name)));
                }
                EventAction::SwitchChart(to) => {
                    let head = self
                        .enter(chart, to, &at, w.name)
                        .map_err(StepError::Fatal)?;
                    self.switched_from = Some((chart, at));
                    return Ok(Outcome::Switched(to, head));
                }
            }
        }
        Ok(Outcome::Continue)
    }
}

impl<'a, P: Problem<M, N>, const M: usize, const N: usize> Tracer<'a, P, M, N> {
    /// The point on the step from `a` where the value of `w` vanishes: Brent's method on the
    /// pseudo-arclength t ∈ [0, step] (each value a corrected point, not an interpolant) to a
    /// loose bracket, then Newton on [G; condition] to rounding level. If that fails, Brent to
    /// the full `event_tolerance` and the refinement again; failing that, Brent's point polished
    /// (status [`EventStatus::Bracketed`]).
    fn locate(
        &mut self,
        w: &Watched<P::Chart, P::Indicator>,
        a: &Head<N>,
        b: &Head<N>,
        g0: f64,
        g1: f64,
    ) -> Result<(Head<N>, EventStatus), StepFailure> {
        let chart = self.chart;
        let sc = self.scaled(chart);
        let problem = self.problem;
        let settings = self.settings;
        let scale = self.scale;
        let step = b.s - a.s;
        let mut stats = self.stats;
        let mut last: Option<(f64, Head<N>)> = None;
        let evaluate = |t: f64, stats: &mut Stats| -> Result<Head<N>, CorrectorFailure> {
            let guess = hermite(a, b, t / step, step);
            stats.event_corrections += 1;
            let c = correct(&sc, settings, stats, guess, &a.y, &a.tau, t)?;
            let tau =
                tangent(&c.jac, &a.tau).ok_or(CorrectorFailure::SingularSystem { iteration: 0 })?;
            Ok(Head {
                y: c.y,
                tau,
                s: a.s + t,
            })
        };
        let kind = w.kind;
        let loose = settings
            .event_tolerance
            .max(settings.event_bracket_fraction * step);
        let mut result = Err(CorrectorFailure::SingularSystem { iteration: 0 });
        for (xtol, last_try) in [(loose, false), (settings.event_tolerance, true)] {
            let root = brent_root(
                |t| {
                    let h = evaluate(t, &mut stats)?;
                    last = Some((t, h));
                    Ok(event_value(problem, chart, &scale, &kind, &h))
                },
                0.0,
                step,
                g0,
                g1,
                xtol,
                100,
            );
            let bracketed = match root {
                Ok((t, _)) if t == step => Ok(*b),
                Ok((t, _)) => match last {
                    Some((tl, h)) if tl == t => Ok(h),
                    _ => evaluate(t, &mut stats),
                },
                Err(f) => Err(f),
            };
            let h = match bracketed {
                Ok(h) => h,
                Err(f) => {
                    result = Err(f);
                    break;
                }
            };
            // Newton on [G; φ] sets the event to rounding level in every coordinate (Brent's
            // tolerance is absolute in scaled arclength: a fold at A ≈ 1e-6 would keep only
            // seven digits).
            let iterations = settings.refine_iterations;
            let refined = match kind {
                EventKind::Crossing { coordinate, value } => {
                    let v = value / scale[coordinate];
                    refine(
                        &sc,
                        iterations,
                        &mut stats,
                        h.y,
                        &|y, _| y[coordinate] - v,
                        Some(coordinate),
                        false,
                    )
                }
                EventKind::Fold(l) => {
                    let c = scaled_combination(&l, &scale);
                    refine(
                        &sc,
                        iterations,
                        &mut stats,
                        h.y,
                        &|_, j| fold_condition(j, &c),
                        None,
                        true,
                    )
                }
                EventKind::Indicator(id) => refine(
                    &sc,
                    iterations,
                    &mut stats,
                    h.y,
                    &|y, _| problem.indicator(chart, id, &y.component_mul(&scale)),
                    None,
                    false,
                ),
            };
            // Accepted if it stays on the step and on the curve to the Newton tolerance.
            let within = |(c, residual): &(Corrected<M, N>, f64)| {
                let t = a.tau.dot(&(c.y - a.y));
                let slack = settings.event_slack * step + settings.event_tolerance;
                t >= -slack && t <= step + slack && *residual <= settings.newton_tolerance
            };
            if let Some((c, _)) = refined.filter(within) {
                if let Some(tau) = tangent(&c.jac, &a.tau) {
                    result = Ok((
                        Head {
                            y: c.y,
                            tau,
                            s: a.s + a.tau.dot(&(c.y - a.y)),
                        },
                        EventStatus::Converged,
                    ));
                    break;
                }
            }
            if last_try {
                let c = polish(&sc, &mut stats, h.y, &a.y, &a.tau, h.s - a.s);
                let status = EventStatus::Bracketed {
                    from: h.s - xtol,
                    to: h.s + xtol,
                };
                result = Ok(match tangent(&c.jac, &a.tau) {
                    Some(tau) => (
                        Head {
                            y: c.y,
                            tau,
                            s: h.s,
                        },
                        status,
                    ),
                    None => (h, status),
                });
            }
        }
        self.stats = stats;
        result.map_err(|failure| StepFailure::Event {
            event: w.name,
            failure,
        })
    }

    /// Starts chart `to` at the point where a switching event on `from` was located.
    fn enter(
        &mut self,
        from: P::Chart,
        to: P::Chart,
        at: &Head<N>,
        event: &'static str,
    ) -> Result<Head<N>, ContinuationError> {
        let entry = self
            .problem
            .enter_chart(from, to, &at.y.component_mul(&self.scale));
        let y0 = entry.point.component_div(&self.scale);
        let border = match entry.heading {
            Some(h) => unit(h.coordinate),
            None => at.tau,
        };
        let sc = self.scaled(to);
        let c = correct(&sc, self.settings, &mut self.stats, y0, &y0, &border, 0.0).map_err(
            |failure| ContinuationError::StartFailed {
                failure,
                location: self.location(to, &y0, at.s),
            },
        )?;
        let tau = self.oriented_tangent(to, &c, entry.heading, Some(&at.tau), event, at.s)?;
        Ok(Head {
            y: c.y,
            tau,
            s: at.s,
        })
    }

    /// After a chart switch: a watched fold whose rate changed sign across the corner (from the
    /// old chart's end to the new chart's start) is located at the switch point itself.
    fn switch_watches(&mut self) -> Result<(), ContinuationError> {
        let Some((from, end)) = self.switched_from.take() else {
            return Ok(());
        };
        let settings = self.settings;
        for (index, w) in settings.watches.iter().enumerate() {
            let WatchKind::Fold(l) = w.kind else {
                continue;
            };
            let kind = EventKind::Fold(l);
            let before = self.value(from, &kind, &end);
            let after = self.value(self.chart, &kind, &self.head);
            let crossed = before != 0.0 && (after == 0.0 || (before > 0.0) != (after > 0.0));
            if !(crossed && w.direction.admits(before)) {
                continue;
            }
            let e = LocatedEvent {
                name: w.name,
                source: EventSource::Watch {
                    index,
                    kind: w.kind,
                },
                chart: from,
                arclength: end.s,
                x: end.y.component_mul(&self.scale),
                tangent: end.tau.component_mul(&self.scale),
                status: EventStatus::AtSwitch,
            };
            // Before the new chart's first point.
            let at = self.visits.len().saturating_sub(1);
            self.visits.insert(at, Visit::Event(e));
            if w.terminate {
                self.finish(Termination::Event(w.name));
                self.visits.truncate(at + 1);
                self.visits.push(Visit::Point(e.point()));
                return Ok(());
            }
        }
        Ok(())
    }
}

impl<P: Problem<M, N>, const M: usize, const N: usize> Iterator for Tracer<'_, P, M, N> {
    type Item = Result<Visit<P::Chart, P::Indicator, N>, ContinuationError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if self.read < self.visits.len() {
                self.read += 1;
                self.start_pending = false;
                return Some(Ok(self.visits[self.read - 1]));
            }
            if self.finished.is_some() {
                return None;
            }
            self.visits.clear();
            self.read = 0;
            self.start_pending = false;
            if let Err(e) = self.advance() {
                return Some(Err(e));
            }
        }
    }
}

/// The problem's scales, checked, and the settings and bounds against the start.
fn check_inputs<P: Problem<M, N>, const M: usize, const N: usize>(
    problem: &P,
    settings: &Settings,
    start: &SVector<f64, N>,
    fixed: usize,
) -> Result<SVector<f64, N>, ContinuationError> {
    settings.validate()?;
    if fixed >= N {
        return Err(ContinuationError::InvalidSetting {
            field: "start.fixed",
            value: fixed.to_string(),
            allowed: format!("a coordinate index below {N}"),
        });
    }
    for b in &settings.bounds {
        let inside = start
            .get(b.coordinate)
            .is_some_and(|v| *v >= b.min && *v <= b.max);
        if !inside {
            return Err(ContinuationError::InvalidSetting {
                field: "bounds",
                value: format!("[{}, {}] on coordinate {}", b.min, b.max, b.coordinate),
                allowed: format!("a coordinate index below {N} whose bounds contain the start"),
            });
        }
    }
    for w in &settings.watches {
        let fits = match w.kind {
            WatchKind::Fold(l) => l.fits(N),
            WatchKind::Crossing { coordinate, .. } => coordinate < N,
        };
        if !fits {
            return Err(ContinuationError::InvalidSetting {
                field: "watches",
                value: format!("{:?}", w.kind),
                allowed: format!("coordinate indices below {N}"),
            });
        }
    }
    let scale = problem.scales();
    if let Some((i, v)) = scale
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && **v > 0.0))
    {
        return Err(ContinuationError::InvalidSetting {
            field: problem.coordinate_names()[i],
            value: format!("scale {v}"),
            allowed: "finite, > 0".into(),
        });
    }
    Ok(scale)
}

fn unit<const N: usize>(k: usize) -> SVector<f64, N> {
    let mut e = SVector::zeros();
    e[k] = 1.0;
    e
}

/// The combination's weights on scaled coordinates: cᵀx = Σ c_j s_j y_j.
fn scaled_combination<const N: usize>(l: &Linear, scale: &SVector<f64, N>) -> SVector<f64, N> {
    let mut c = SVector::<f64, N>::zeros();
    for (&k, &w) in l.coordinates.iter().zip(&l.weights) {
        c[k] += w * scale[k];
    }
    c
}

/// Value whose sign change marks `kind` at `h`: a fold's rate along the unit tangent (of the
/// scaled combination, normalised), a crossing's scaled distance, an indicator's value.
fn event_value<P: Problem<M, N>, const M: usize, const N: usize>(
    problem: &P,
    chart: P::Chart,
    scale: &SVector<f64, N>,
    kind: &EventKind<P::Indicator>,
    h: &Head<N>,
) -> f64 {
    match kind {
        EventKind::Fold(l) => {
            let [a, b] = l.coordinates;
            if l.weights[1] == 0.0 || a == b {
                // A single coordinate: its tangent component (sign of the weight kept).
                (l.weights[0] + if a == b { l.weights[1] } else { 0.0 }).signum() * h.tau[a]
            } else {
                let c = scaled_combination(l, scale);
                c.dot(&h.tau) / c.norm()
            }
        }
        EventKind::Crossing { coordinate, value } => h.y[*coordinate] - value / scale[*coordinate],
        EventKind::Indicator(id) => problem.indicator(chart, *id, &h.y.component_mul(scale)),
    }
}

/// Cubic Hermite interpolant between two accepted points at fraction θ of the step: the initial
/// guess of a correction inside the step.
fn hermite<const N: usize>(a: &Head<N>, b: &Head<N>, theta: f64, step: f64) -> SVector<f64, N> {
    let t2 = theta * theta;
    let t3 = t2 * theta;
    let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
    let h10 = t3 - 2.0 * t2 + theta;
    let h01 = -2.0 * t3 + 3.0 * t2;
    let h11 = t3 - t2;
    a.y * h00 + a.tau * (h10 * step) + b.y * h01 + b.tau * (h11 * step)
}

/// Traces the curve of `problem` from `start` until a terminal event, `max_steps` or
/// `max_arclength`, keeping what `settings.record` says.
///
/// ```
/// use pulloff::continuation::{continuation, Event, EventAction, Heading, NoIndicator, OneChart, Problem, Settings, Start, Termination};
/// use pulloff::nalgebra::{matrix, vector, SMatrix, SVector};
///
/// /// The S-curve x³ − x − λ = 0: folds of λ at x = ±1/√3.
/// struct SCurve([Event<OneChart, NoIndicator>; 1]);
/// impl Problem<1, 2> for SCurve {
///     type Chart = OneChart;
///     type Indicator = NoIndicator;
///     fn coordinate_names(&self) -> [&'static str; 2] { ["x", "lambda"] }
///     fn residual(&self, _: OneChart, v: &SVector<f64, 2>) -> SVector<f64, 1> {
///         vector![v[0].powi(3) - v[0] - v[1]]
///     }
///     fn jacobian(&self, _: OneChart, v: &SVector<f64, 2>) -> SMatrix<f64, 1, 2> {
///         matrix![3.0 * v[0] * v[0] - 1.0, -1.0]
///     }
///     fn events(&self, _: OneChart) -> &[Event<OneChart, NoIndicator>] { &self.0 }
/// }
///
/// let curve = SCurve([Event::fold("fold", 1, EventAction::Report)]);
/// let start = Start { chart: OneChart, point: vector![-1.5, -1.875], fixed: 1, heading: Heading::increasing(0) };
/// let settings = Settings { max_arclength: 6.0, ..Settings::default() };
/// let branch = continuation(&curve, &start, &settings).unwrap();
/// assert_eq!(branch.termination, Termination::MaxArclength);
/// let folds: Vec<f64> = branch.events_named("fold").map(|e| e.x[0]).collect();
/// assert!((folds[0] + 1.0 / 3f64.sqrt()).abs() < 1e-12 && (folds[1] - 1.0 / 3f64.sqrt()).abs() < 1e-12);
/// ```
pub fn continuation<P: Problem<M, N>, const M: usize, const N: usize>(
    problem: &P,
    start: &Start<P::Chart, N>,
    settings: &Settings,
) -> Result<Branch<P::Chart, P::Indicator, N>, ContinuationError> {
    match continuation_partial(problem, start, settings) {
        (branch, None) => Ok(branch),
        (_, Some(error)) => Err(error),
    }
}

/// As [`continuation`], but a failure keeps what was traced before it: the branch up to the last
/// good point (its termination [`Termination::Failed`]) and the error.
pub fn continuation_partial<P: Problem<M, N>, const M: usize, const N: usize>(
    problem: &P,
    start: &Start<P::Chart, N>,
    settings: &Settings,
) -> (Branch<P::Chart, P::Indicator, N>, Option<ContinuationError>) {
    continuation_with(problem, start, settings, |_| ControlFlow::Continue(()))
}

/// As [`continuation_partial`], with an observer that sees every visit as it happens and may
/// stop the run ([`Termination::Stopped`]).
pub fn continuation_with<P: Problem<M, N>, const M: usize, const N: usize>(
    problem: &P,
    start: &Start<P::Chart, N>,
    settings: &Settings,
    mut observer: impl FnMut(&Visit<P::Chart, P::Indicator, N>) -> ControlFlow<()>,
) -> (Branch<P::Chart, P::Indicator, N>, Option<ContinuationError>) {
    let mut branch = Branch {
        start: PathPoint {
            arclength: 0.0,
            chart: start.chart,
            x: start.point,
            tangent: SVector::zeros(),
        },
        points: Vec::new(),
        events: Vec::new(),
        termination: Termination::Failed,
        stats: Stats::default(),
    };
    let mut tracer = match Tracer::new(problem, start, settings) {
        Ok(t) => t,
        Err(e) => return (branch, Some(e)),
    };
    branch.start = tracer.current();
    let keep_points = settings.record == Record::Points;
    let mut error = None;
    for visit in tracer.by_ref() {
        match visit {
            Ok(v) => {
                match &v {
                    Visit::Point(p) if keep_points => branch.points.push(*p),
                    Visit::Point(_) => {}
                    Visit::Event(e) => branch.events.push(*e),
                }
                if observer(&v).is_break() {
                    branch.termination = Termination::Stopped;
                    branch.stats = tracer.stats();
                    return (branch, None);
                }
            }
            Err(e) => {
                error = Some(e);
                break;
            }
        }
    }
    branch.stats = tracer.stats();
    branch.termination = tracer.termination().unwrap_or(Termination::Failed);
    (branch, error)
}
