//! Pseudo-arclength continuation (PALC): tangent predictor, bordered Newton corrector, step control
//! by Newton iterations and tangent angle, and location of folds and events on each accepted step.

use nalgebra::SVector;

use super::brent::brent_root;
use super::corrector::{correct, polish, refine, Corrected, ScaledChart, Stats};
use super::error::{ContinuationError, CorrectorFailure, Location};
use super::linalg::{fold_condition, null_vector, tangent};
use super::problem::{ChartId, Direction, Event, EventAction, EventKind, Heading, Problem};
use super::settings::Settings;

/// Where a branch starts: an approximate point, the coordinate held fixed while it is corrected
/// onto the curve, and which way to go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Start<const N: usize> {
    pub chart: ChartId,
    pub point: SVector<f64, N>,
    pub fixed: usize,
    pub heading: Heading,
}

/// An accepted point of a branch (problem units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint<const N: usize> {
    pub arclength: f64,
    pub chart: ChartId,
    pub x: SVector<f64, N>,
}

/// A located event or fold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocatedEvent<const N: usize> {
    pub name: &'static str,
    pub kind: EventKind,
    pub action: EventAction,
    pub chart: ChartId,
    pub arclength: f64,
    pub x: SVector<f64, N>,
    /// Unit tangent in scaled coordinates, in problem units direction (scale ∘ τ).
    pub tangent: SVector<f64, N>,
}

/// Why a branch ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Termination {
    /// A terminal event was located (its name).
    Event(&'static str),
    /// `max_steps` accepted steps were taken.
    MaxSteps,
    /// `max_arclength` was reached.
    MaxArclength,
    /// The run failed after the last stored point (see [`continuation_partial`]).
    Failed,
}

/// A traced branch.
#[derive(Clone, Debug, PartialEq)]
pub struct Branch<const N: usize> {
    /// The start point, corrected onto the curve (kept even when points are not).
    pub start: PathPoint<N>,
    /// Accepted points and located events in arclength order (empty unless `store_points`).
    pub points: Vec<PathPoint<N>>,
    pub events: Vec<LocatedEvent<N>>,
    pub termination: Termination,
    pub stats: Stats,
}

impl<const N: usize> Branch<N> {
    /// The located events called `name`, in order.
    pub fn events_named<'a>(
        &'a self,
        name: &'a str,
    ) -> impl Iterator<Item = &'a LocatedEvent<N>> + 'a {
        self.events.iter().filter(move |e| e.name == name)
    }
}

/// The current point of a run: scaled coordinates and unit tangent.
#[derive(Clone, Copy)]
struct Head<const N: usize> {
    y: SVector<f64, N>,
    tau: SVector<f64, N>,
    s: f64,
}

struct Tracer<'a, P, const M: usize, const N: usize> {
    problem: &'a P,
    settings: &'a Settings,
    scale: SVector<f64, N>,
    stats: Stats,
}

/// Traces the curve of `problem` from `start` until a terminal event, `max_steps` or
/// `max_arclength`.
pub fn continuation<P: Problem<M, N>, const M: usize, const N: usize>(
    problem: &P,
    start: &Start<N>,
    settings: &Settings,
) -> Result<Branch<N>, ContinuationError> {
    match continuation_partial(problem, start, settings) {
        (branch, None) => Ok(branch),
        (_, Some(error)) => Err(error),
    }
}

/// As [`continuation`], but a failure keeps what was traced before it: the branch up to the last
/// good point (its termination [`Termination::Failed`]) and the error.
pub fn continuation_partial<P: Problem<M, N>, const M: usize, const N: usize>(
    problem: &P,
    start: &Start<N>,
    settings: &Settings,
) -> (Branch<N>, Option<ContinuationError>) {
    let mut branch = Branch {
        start: PathPoint {
            arclength: 0.0,
            chart: start.chart,
            x: start.point,
        },
        points: Vec::new(),
        events: Vec::new(),
        termination: Termination::Failed,
        stats: Stats::default(),
    };
    if let Err(e) = settings.validate() {
        return (branch, Some(e));
    }
    for b in &settings.bounds {
        let inside = start
            .point
            .get(b.coordinate)
            .is_some_and(|v| *v >= b.min && *v <= b.max);
        if !inside {
            let e = ContinuationError::InvalidSetting {
                field: "bounds",
                value: format!("[{}, {}] on coordinate {}", b.min, b.max, b.coordinate),
                allowed: format!("a coordinate index below {N} whose bounds contain the start"),
            };
            return (branch, Some(e));
        }
    }
    let scale = problem.scales();
    if let Some((i, v)) = scale
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && **v > 0.0))
    {
        let e = ContinuationError::InvalidSetting {
            field: problem.coordinate_names()[i],
            value: format!("scale {v}"),
            allowed: "finite, > 0".into(),
        };
        return (branch, Some(e));
    }
    let mut tracer = Tracer {
        problem,
        settings,
        scale,
        stats: Stats::default(),
    };
    let outcome = tracer.run(start, &mut branch);
    branch.stats = tracer.stats;
    match outcome {
        Ok(termination) => {
            branch.termination = termination;
            (branch, None)
        }
        Err(e) => (branch, Some(e)),
    }
}

enum StepOutcome<const N: usize> {
    Continue,
    Switched(ChartId, Head<N>),
    Finished(Termination),
}

impl<'a, P: Problem<M, N>, const M: usize, const N: usize> Tracer<'a, P, M, N> {
    fn chart(&self, chart: ChartId) -> ScaledChart<'a, P, M, N> {
        ScaledChart {
            problem: self.problem,
            chart,
            scale: self.scale,
        }
    }

    fn location(&self, chart: ChartId, y: &SVector<f64, N>, s: f64) -> Location {
        let names = self.problem.coordinate_names();
        let x = y.component_mul(&self.scale);
        Location {
            chart: self
                .problem
                .chart_names()
                .get(chart)
                .copied()
                .unwrap_or("?"),
            arclength: s,
            point: names.iter().copied().zip(x.iter().copied()).collect(),
        }
    }

    fn unit(k: usize) -> SVector<f64, N> {
        let mut e = SVector::zeros();
        e[k] = 1.0;
        e
    }

    /// Null vector of the chart's Jacobian at `c.y`, oriented by `heading` or, failing that, by
    /// a positive dot product with `previous`.
    fn oriented_start_tangent(
        &self,
        chart: ChartId,
        c: &Corrected<M, N>,
        heading: Option<Heading>,
        previous: Option<&SVector<f64, N>>,
        event: &'static str,
        s: f64,
    ) -> Result<SVector<f64, N>, ContinuationError> {
        let tau = null_vector(&c.jac).ok_or_else(|| ContinuationError::NoTangent {
            location: self.location(chart, &c.y, s),
        })?;
        let sign = match (heading, previous) {
            (Some(h), _) => {
                let comp = tau[h.coordinate];
                if comp == 0.0 {
                    return Err(ContinuationError::AmbiguousSwitch {
                        event,
                        location: self.location(chart, &c.y, s),
                    });
                }
                if (comp > 0.0) == h.increasing {
                    1.0
                } else {
                    -1.0
                }
            }
            (None, Some(p)) => {
                let d = tau.dot(p);
                if d.abs() < 1e-8 {
                    return Err(ContinuationError::AmbiguousSwitch {
                        event,
                        location: self.location(chart, &c.y, s),
                    });
                }
                d.signum()
            }
            (None, None) => 1.0,
        };
        Ok(tau * sign)
    }

    fn run(
        &mut self,
        start: &Start<N>,
        branch: &mut Branch<N>,
    ) -> Result<Termination, ContinuationError> {
        let mut chart = start.chart;
        let y0 = start.point.component_div(&self.scale);
        let c = correct(
            &self.chart(chart),
            self.settings,
            &mut self.stats,
            y0,
            &y0,
            &Self::unit(start.fixed),
            0.0,
        )
        .map_err(|failure| ContinuationError::StartFailed {
            failure,
            location: self.location(chart, &y0, 0.0),
        })?;
        let tau =
            self.oriented_start_tangent(chart, &c, Some(start.heading), None, "start", 0.0)?;
        let mut head = Head {
            y: c.y,
            tau,
            s: 0.0,
        };
        branch.start = PathPoint {
            arclength: 0.0,
            chart,
            x: head.y.component_mul(&self.scale),
        };
        self.store(branch, chart, &head);
        let mut ds = self.settings.ds;
        let mut halvings = 0usize;
        // The first step of a chart may start exactly on one of its events (a chart entered at
        // a turning point); that one is not reported again.
        let mut at_chart_start = true;
        // dτ/ds over the last accepted step of this chart, for the predictor.
        let mut curvature: Option<SVector<f64, N>> = None;
        let termination = loop {
            if self.stats.accepted_steps >= self.settings.max_steps {
                break Termination::MaxSteps;
            }
            let remaining = self.settings.max_arclength - head.s;
            if remaining <= 0.0 {
                break Termination::MaxArclength;
            }
            let step = ds.min(remaining);
            let attempt = self.step(chart, &head, curvature.as_ref(), step);
            let (next, iterations) = match attempt {
                Ok(ok) => ok,
                Err(failure) => {
                    self.reject(&mut ds, &mut halvings, chart, &head, failure)?;
                    continue;
                }
            };
            let angle = head.tau.dot(&next.tau).clamp(-1.0, 1.0).acos();
            if angle > self.settings.max_angle && step > self.settings.ds_min {
                let failure = format!(
                    "tangent turned {angle:.3} rad > max_angle = {}",
                    self.settings.max_angle
                );
                self.reject(&mut ds, &mut halvings, chart, &head, failure)?;
                continue;
            }
            let outcome = match self.events_on_step(chart, &head, &next, at_chart_start, branch) {
                Ok(outcome) => outcome,
                // An event the step cannot resolve (a correction inside it failed): a
                // shorter step will bracket it more tightly.
                Err(ContinuationError::EventLocation { event, failure, .. }) => {
                    let why = format!("locating event '{event}' failed: {failure}");
                    self.reject(&mut ds, &mut halvings, chart, &head, why)?;
                    continue;
                }
                Err(e) => return Err(e),
            };
            halvings = 0;
            self.stats.accepted_steps += 1;
            at_chart_start = false;
            match outcome {
                StepOutcome::Finished(t) => break t,
                StepOutcome::Switched(to, h) => {
                    chart = to;
                    head = h;
                    at_chart_start = true;
                    curvature = None;
                    self.store(branch, chart, &head);
                    continue;
                }
                StepOutcome::Continue => {}
            }
            curvature = Some((next.tau - head.tau) / step);
            head = next;
            self.store(branch, chart, &head);
            ds = self.adapt(step, iterations, angle);
        };
        Ok(termination)
    }

    fn store(&self, branch: &mut Branch<N>, chart: ChartId, head: &Head<N>) {
        if self.settings.store_points {
            branch.points.push(PathPoint {
                arclength: head.s,
                chart,
                x: head.y.component_mul(&self.scale),
            });
        }
    }

    fn reject(
        &mut self,
        ds: &mut f64,
        halvings: &mut usize,
        chart: ChartId,
        head: &Head<N>,
        failure: impl ToString,
    ) -> Result<(), ContinuationError> {
        self.stats.rejected_steps += 1;
        *halvings += 1;
        *ds *= 0.5;
        if *ds < self.settings.ds_min {
            return Err(ContinuationError::StepCollapsed {
                ds_min: self.settings.ds_min,
                halvings: *halvings,
                failure: failure.to_string(),
                location: self.location(chart, &head.y, head.s),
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
    fn step(
        &mut self,
        chart: ChartId,
        head: &Head<N>,
        curvature: Option<&SVector<f64, N>>,
        step: f64,
    ) -> Result<(Head<N>, usize), String> {
        let sc = self.chart(chart);
        let mut predictor = head.y + head.tau * step;
        if let Some(k) = curvature {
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
        )
        .map_err(|f| f.to_string())?;
        // A corrector that lands far from its predictor has jumped to another part of the
        // curve that crosses the same hyperplane (seen near the point contact of dry, soft
        // spheres, where the stable branch comes back): a shorter step stays on this one.
        let moved = (c.y - predictor).norm();
        if moved > 0.6 * step {
            return Err(format!(
                "the corrector moved {moved:.3e} from the predictor, more than 0.6 x the step \
                 {step:.3e} (a jump to another part of the curve)"
            ));
        }
        let tau = tangent(&c.jac, &head.tau)
            .ok_or_else(|| "singular bordered system for the tangent".to_string())?;
        Ok((
            Head {
                y: c.y,
                tau,
                s: head.s + step,
            },
            c.iterations,
        ))
    }

    /// Value whose sign change marks `event`.
    fn indicator(&self, chart: ChartId, event: &Event, h: &Head<N>) -> f64 {
        indicator(self.problem, chart, &self.scale, event, h)
    }

    /// Detects the events of `chart` between `a` and `b`, locates them, records them in order and
    /// carries out the first terminal or switching one.
    fn events_on_step(
        &mut self,
        chart: ChartId,
        a: &Head<N>,
        b: &Head<N>,
        at_chart_start: bool,
        branch: &mut Branch<N>,
    ) -> Result<StepOutcome<N>, ContinuationError> {
        let problem = self.problem;
        let bounds = self.settings.bounds.iter().flat_map(|b| {
            [
                Event::crossing("lower bound", b.coordinate, b.min, EventAction::Terminate),
                Event::crossing("upper bound", b.coordinate, b.max, EventAction::Terminate),
            ]
        });
        let events = || problem.events(chart).iter().copied().chain(bounds.clone());
        let on_event = if at_chart_start {
            1e3 * self.settings.event_tolerance
        } else {
            0.0
        };
        let changes = |event: &Event, g0: f64, g1: f64| {
            let crossed = !(g0.abs() <= on_event || (g1 != 0.0 && (g0 > 0.0) == (g1 > 0.0)));
            crossed
                && match event.direction {
                    Direction::Either => true,
                    Direction::Falling => g0 > 0.0,
                    Direction::Rising => g0 < 0.0,
                }
        };
        // First where the chart ends in this step (its earliest terminal or switching event):
        // events beyond it are not on this chart.
        let mut end: Option<(Event, Head<N>)> = None;
        for event in events().filter(|e| e.action != EventAction::Report) {
            let limit = end.map_or(*b, |(_, h)| h);
            let g0 = self.indicator(chart, &event, a);
            let g1 = self.indicator(chart, &event, &limit);
            if changes(&event, g0, g1) {
                let at = self.locate(chart, &event, a, &limit, limit.s - a.s, g0, g1)?;
                end = Some((event, at));
            }
        }
        let limit = end.map_or(*b, |(_, h)| h);
        let mut found: Vec<(Event, Head<N>)> = Vec::new();
        for event in events().filter(|e| e.action == EventAction::Report) {
            let g0 = self.indicator(chart, &event, a);
            let g1 = self.indicator(chart, &event, &limit);
            if changes(&event, g0, g1) {
                let at = self.locate(chart, &event, a, &limit, limit.s - a.s, g0, g1)?;
                // A value that vanishes exactly where the chart ends (the film model's dP/dΔ
                // at the point contact) only touches zero there: that is the end, not an event.
                let at_end = end.is_some_and(|(_, h)| (at.y - h.y).amax() <= 1e-12);
                if !at_end {
                    found.push((event, at));
                }
            }
        }
        found.sort_by(|p, q| p.1.s.total_cmp(&q.1.s));
        found.extend(end);
        for (event, at) in found {
            branch.events.push(LocatedEvent {
                name: event.name,
                kind: event.kind,
                action: event.action,
                chart,
                arclength: at.s,
                x: at.y.component_mul(&self.scale),
                tangent: at.tau.component_mul(&self.scale),
            });
            self.store(branch, chart, &at);
            match event.action {
                EventAction::Report => {}
                EventAction::Terminate => {
                    return Ok(StepOutcome::Finished(Termination::Event(event.name)));
                }
                EventAction::SwitchChart(to) => {
                    let head = self.enter(chart, to, &at, event.name)?;
                    return Ok(StepOutcome::Switched(to, head));
                }
            }
        }
        Ok(StepOutcome::Continue)
    }

    /// The point on the step from `a` where the indicator of `event` vanishes, by Brent's method
    /// on the pseudo-arclength t ∈ [0, step] (each value a corrected point, not an interpolant).
    #[allow(clippy::too_many_arguments)]
    fn locate(
        &mut self,
        chart: ChartId,
        event: &Event,
        a: &Head<N>,
        b: &Head<N>,
        step: f64,
        g0: f64,
        g1: f64,
    ) -> Result<Head<N>, ContinuationError> {
        let sc = self.chart(chart);
        let problem = self.problem;
        let settings = self.settings;
        let scale = self.scale;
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
        // Brent to a loose tolerance first: the Newton refinement below takes the point from
        // there to rounding level in a couple of iterations. If that fails, Brent to the full
        // `event_tolerance` and the refinement again; failing that, Brent's point polished.
        let loose = settings.event_tolerance.max(1e-3 * step);
        let mut result = Err(CorrectorFailure::SingularSystem { iteration: 0 });
        for (xtol, last_try) in [(loose, false), (settings.event_tolerance, true)] {
            let root = brent_root(
                |t| {
                    let h = evaluate(t, &mut stats)?;
                    last = Some((t, h));
                    Ok(indicator(problem, chart, &scale, event, &h))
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
            let refined = match event.kind {
                EventKind::Crossing { coordinate, value } => {
                    let v = value / scale[coordinate];
                    refine(
                        &sc,
                        &mut stats,
                        h.y,
                        &|y, _| y[coordinate] - v,
                        Some(coordinate),
                        false,
                    )
                }
                EventKind::Fold { coordinate } => refine(
                    &sc,
                    &mut stats,
                    h.y,
                    &|_, j| fold_condition(j, coordinate),
                    None,
                    true,
                ),
                EventKind::Indicator { id } => refine(
                    &sc,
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
                let slack = 1e-6 * step + settings.event_tolerance;
                t >= -slack && t <= step + slack && *residual <= settings.newton_tolerance
            };
            if let Some((c, _)) = refined.filter(within) {
                if let Some(tau) = tangent(&c.jac, &a.tau) {
                    result = Ok(Head {
                        y: c.y,
                        tau,
                        s: a.s + a.tau.dot(&(c.y - a.y)),
                    });
                    break;
                }
            }
            if last_try {
                let c = polish(&sc, &mut stats, h.y, &a.y, &a.tau, h.s - a.s);
                result = Ok(match tangent(&c.jac, &a.tau) {
                    Some(tau) => Head {
                        y: c.y,
                        tau,
                        s: h.s,
                    },
                    None => h,
                });
            }
        }
        self.stats = stats;
        result.map_err(|failure| ContinuationError::EventLocation {
            event: event.name,
            failure,
            location: self.location(chart, &a.y, a.s),
        })
    }

    /// Starts chart `to` at the point where a switching event on `from` was located.
    fn enter(
        &mut self,
        from: ChartId,
        to: ChartId,
        at: &Head<N>,
        event: &'static str,
    ) -> Result<Head<N>, ContinuationError> {
        let entry = self
            .problem
            .enter_chart(from, to, &at.y.component_mul(&self.scale));
        let y0 = entry.point.component_div(&self.scale);
        let border = match entry.heading {
            Some(h) => Self::unit(h.coordinate),
            None => at.tau,
        };
        let c = correct(
            &self.chart(to),
            self.settings,
            &mut self.stats,
            y0,
            &y0,
            &border,
            0.0,
        )
        .map_err(|failure| ContinuationError::StartFailed {
            failure,
            location: self.location(to, &y0, at.s),
        })?;
        let tau = self.oriented_start_tangent(to, &c, entry.heading, Some(&at.tau), event, at.s)?;
        Ok(Head {
            y: c.y,
            tau,
            s: at.s,
        })
    }
}

/// Value whose sign change marks `event` at `h` (folds and crossings in scaled units).
fn indicator<P: Problem<M, N>, const M: usize, const N: usize>(
    problem: &P,
    chart: ChartId,
    scale: &SVector<f64, N>,
    event: &Event,
    h: &Head<N>,
) -> f64 {
    match event.kind {
        EventKind::Fold { coordinate } => h.tau[coordinate],
        EventKind::Crossing { coordinate, value } => h.y[coordinate] - value / scale[coordinate],
        EventKind::Indicator { id } => problem.indicator(chart, id, &h.y.component_mul(scale)),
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
