//! Pseudo-arclength continuation (PALC) as a value you can step: tangent predictor, bordered
//! Newton corrector, step control by Newton iterations and tangent angle, and location of folds
//! and events on each accepted step. [`continuation`] is the closed call on top of it.

use std::ops::ControlFlow;

use nalgebra::{SMatrix, SVector};

use super::branch::{
    hermite_point, Branch, EventSource, EventStatus, LocatedEvent, PathPoint, Start, Termination,
};
use super::corrector::{correct, newton, Corrected, ScaledChart, Stats};
use super::error::{ContinuationError, CorrectorFailure, Location, StepFailure};
use super::linalg::null_vector;
use super::problem::{Chart, Direction, EventAction, EventKind, Heading, Problem, Solve};
use super::settings::{Record, Settings, WatchKind};

mod events;
use events::event_value;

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
pub(crate) type VisitOf<P, const M: usize, const N: usize> =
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
    /// sin(max_angle / 2): the half chord between unit tangents at the largest angle.
    half_chord_limit: f64,
    halvings: usize,
    at_chart_start: bool,
    curvature: Option<SVector<f64, N>>,
    /// The events watched on the current chart (built when it is entered).
    list: Vec<Watched<P::Chart, P::Indicator>>,
    /// Event values at the head and at the previous head (same order as `list`).
    values: Vec<f64>,
    previous_values: Vec<f64>,
    /// The values at the step's end (a buffer reused from step to step).
    next_values: Vec<f64>,
    /// Visits of the last step, read from `read` on by the iterator.
    visits: Vec<Visit<P::Chart, P::Indicator, N>>,
    read: usize,
    /// Whether `visits` still holds the start point, not yet returned.
    start_pending: bool,
    /// The end of the old chart at the last switch (chart, its end, the last accepted point
    /// before it), for watches across it.
    switched_from: Option<(P::Chart, Head<N>, Head<N>)>,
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
        // A unit tangent is kept as it is: dividing by a norm one ulp off 1 would move the
        // resumed steps by rounding.
        let norm = tau.norm();
        let tau = if (norm - 1.0).abs() <= 4.0 * f64::EPSILON {
            tau
        } else {
            tau / norm
        };
        tracer.head = Head {
            y: point.x.component_div(&scale),
            tau,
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
            half_chord_limit: (0.5 * settings.max_angle).sin(),
            halvings: 0,
            at_chart_start: true,
            curvature: None,
            list: Vec::with_capacity(8),
            values: Vec::with_capacity(8),
            previous_values: Vec::with_capacity(8),
            next_values: Vec::with_capacity(8),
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
        let tau = c.tangent(&a.tau)?;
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
        // The problem's own direction where it gave one (checked against J), else the
        // Jacobian's null vector.
        let tau = match c.direction {
            Some(d) => d,
            None => null_vector(&c.jac, self.settings.tuning.rank_tolerance).ok_or_else(|| {
                ContinuationError::NoTangent {
                    location: self.location(chart, &c.y, s),
                }
            })?,
        };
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
                if d.abs() < self.settings.tuning.orientation_tolerance {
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

    /// As [`Tracer::value`], an indicator read off the Jacobian `jac` (scaled) at the head
    /// where the problem can ([`Problem::indicator_from_jacobian`]).
    fn value_with(
        &self,
        chart: P::Chart,
        kind: &EventKind<P::Indicator>,
        h: &Head<N>,
        jac: &SMatrix<f64, M, N>,
    ) -> f64 {
        if let EventKind::Indicator(id) = kind {
            let x = h.y.component_mul(&self.scale);
            let mut j = *jac;
            for c in 0..N {
                let s = self.scale[c];
                for i in 0..M {
                    j[(i, c)] /= s;
                }
            }
            if let Some(v) = self.problem.indicator_from_jacobian(chart, *id, &x, &j) {
                return v;
            }
        }
        self.value(chart, kind, h)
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
            let (next, iterations, jac) = match self.try_step(&head, step) {
                Ok(ok) => ok,
                Err(failure) => {
                    self.reject(failure)?;
                    continue;
                }
            };
            // The angle between the unit tangents from their chord, 2 asin(|Δτ|/2) (no acos,
            // and no loss of digits for small angles).
            let half_chord = 0.5 * (next.tau - head.tau).norm();
            if half_chord > self.half_chord_limit && step > settings.ds_min {
                let angle = 2.0 * half_chord.min(1.0).asin();
                self.reject(StepFailure::Angle { angle })?;
                continue;
            }
            let mut next_values = std::mem::take(&mut self.next_values);
            next_values.clear();
            for w in &self.list {
                next_values.push(self.value_with(self.chart, &w.kind, &next, &jac));
            }
            if let Some(event) = self.two_roots(&next, &next_values, step) {
                self.next_values = next_values;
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
                    self.next_values = next_values;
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
                    self.next_values = next_values;
                    self.finish(t);
                }
                Outcome::Switched(to, h) => {
                    self.next_values = next_values;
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
                    // The head's values become the previous ones, the old previous buffer the
                    // next step's.
                    let previous = std::mem::replace(&mut self.values, next_values);
                    self.next_values = std::mem::replace(&mut self.previous_values, previous);
                    let p = self.current();
                    self.visits.push(Visit::Point(p));
                    self.ds = self.adapt(step, iterations, small_asin(half_chord));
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
    #[allow(clippy::type_complexity)]
    fn try_step(
        &mut self,
        head: &Head<N>,
        step: f64,
    ) -> Result<(Head<N>, usize, SMatrix<f64, M, N>), StepFailure> {
        let sc = self.scaled(self.chart);
        let mut predictor = head.y + head.tau * step;
        if let Some(k) = &self.curvature {
            predictor += k * (0.5 * step * step);
        }
        let own = sc.hyperplane_point(
            self.settings,
            &mut self.stats,
            &predictor,
            &head.y,
            &head.tau,
            step,
        );
        let mut c = match own {
            Some(c) => c,
            // A step not yet shortened from this head, on a chart the problem solves itself.
            None if self.halvings == 0 && self.problem.hyperplane_complete(self.chart) => {
                return Err(StepFailure::NoPoint)
            }
            None => newton(
                &sc,
                self.settings,
                &mut self.stats,
                predictor,
                &head.y,
                &head.tau,
                step,
            )?,
        };
        // A corrector that lands far from its predictor has jumped to another part of the
        // curve that crosses the same hyperplane: a shorter step stays on this one.
        let mut moved = (c.y - predictor).norm();
        if moved > self.settings.tuning.max_corrector_drift * step && c.own {
            // The problem's own point is another crossing of the hyperplane: Newton from the
            // predictor stays on this one.
            c = newton(
                &sc,
                self.settings,
                &mut self.stats,
                predictor,
                &head.y,
                &head.tau,
                step,
            )?;
            moved = (c.y - predictor).norm();
        }
        if moved > self.settings.tuning.max_corrector_drift * step {
            return Err(StepFailure::Drift { moved, step });
        }
        let tau = c.tangent(&head.tau).ok_or(StepFailure::NoTangent)?;
        Ok((
            Head {
                y: c.y,
                tau,
                s: head.s + step,
            },
            c.iterations,
            c.jac,
        ))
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

/// Dense output of a stored branch corrected onto the curve: the point at scaled arclength `s`
/// between two consecutive stored points `a` and `b` of one chart, by Newton from their cubic
/// Hermite interpolant with the pseudo-arclength constraint of `a` held.
pub(crate) fn point_between<P: Problem<M, N>, const M: usize, const N: usize>(
    problem: &P,
    settings: &Settings,
    a: &PathPoint<P::Chart, N>,
    b: &PathPoint<P::Chart, N>,
    s: f64,
) -> Result<PathPoint<P::Chart, N>, CorrectorFailure> {
    let scale = problem.scales();
    let sc = ScaledChart {
        problem,
        chart: a.chart,
        scale,
    };
    let guess = crate::continuation::branch::hermite_point(a, b, s).x;
    let tau_a = a.tangent.component_div(&scale);
    let tau_a = tau_a / tau_a.norm();
    let ya = a.x.component_div(&scale);
    let mut stats = Stats::default();
    let c = correct(
        &sc,
        settings,
        &mut stats,
        guess.component_div(&scale),
        &ya,
        &tau_a,
        s - a.arclength,
    )?;
    let tau = c
        .tangent(&tau_a)
        .ok_or(CorrectorFailure::SingularSystem { iteration: 0 })?;
    Ok(PathPoint {
        arclength: s,
        chart: a.chart,
        x: c.y.component_mul(&scale),
        tangent: tau.component_mul(&scale),
    })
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

/// 2 asin(x), the angle between two unit vectors whose chord is 2x: its series below 1/4 (the
/// term left out is below 1e-9 of the sum there), the library's above.
fn small_asin(x: f64) -> f64 {
    if x <= 0.25 {
        let y = x * x;
        2.0 * x
            * (1.0
                + y * (1.0 / 6.0
                    + y * (3.0 / 40.0
                        + y * (15.0 / 336.0 + y * (105.0 / 3456.0 + y * 945.0 / 42240.0)))))
    } else {
        2.0 * x.min(1.0).asin()
    }
}

fn unit<const N: usize>(k: usize) -> SVector<f64, N> {
    let mut e = SVector::zeros();
    e[k] = 1.0;
    e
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
pub(crate) fn continuation_partial<P: Problem<M, N>, const M: usize, const N: usize>(
    problem: &P,
    start: &Start<P::Chart, N>,
    settings: &Settings,
) -> (Branch<P::Chart, P::Indicator, N>, Option<ContinuationError>) {
    continuation_with(problem, start, settings, |_| ControlFlow::Continue(()))
}

/// As `continuation_partial`, with an observer that sees every visit as it happens and may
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
        // A path keeps a few dozen points as a rule: one allocation for them.
        points: Vec::with_capacity(if settings.record == Record::Points {
            32
        } else {
            0
        }),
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
    // The visits step by step, read in place (no copy of each through the iterator's
    // `Result`); the start point first, as the iterator gives it before the first step.
    let mut keep = |v: &Visit<P::Chart, P::Indicator, N>, branch: &mut Branch<_, _, N>| {
        match v {
            Visit::Point(p) if keep_points => branch.points.push(*p),
            Visit::Point(_) => {}
            Visit::Event(e) => branch.events.push(*e),
        }
        observer(v).is_break()
    };
    let start = Visit::Point(branch.start);
    let mut stopped = keep(&start, &mut branch);
    tracer.visits.clear();
    tracer.start_pending = false;
    while !stopped {
        match tracer.step() {
            Ok(Some(visits)) => {
                for v in visits {
                    if keep(v, &mut branch) {
                        stopped = true;
                        break;
                    }
                }
            }
            Ok(None) => break,
            Err(e) => {
                error = Some(e);
                break;
            }
        }
    }
    if stopped {
        branch.termination = Termination::Stopped;
        branch.stats = tracer.stats();
        return (branch, None);
    }
    branch.stats = tracer.stats();
    branch.termination = tracer.termination().unwrap_or(Termination::Failed);
    (branch, error)
}
