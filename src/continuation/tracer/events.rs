//! Events on an accepted step: detection (with the double-root guard), location by Brent's method
//! on the pseudo-arclength then Newton on [G; condition], chart switches and the watches whose
//! rate changes sign across one.

use nalgebra::SVector;

use super::{unit, Found, Head, Outcome, StepError, Tracer, Visit, Watched};
use crate::continuation::branch::{EventSource, EventStatus, LocatedEvent, Termination};
use crate::continuation::brent::brent_root;
use crate::continuation::corrector::{
    correct, correct_on_hyperplane, polish, refine, Corrected, Stats,
};
use crate::continuation::error::{ContinuationError, CorrectorFailure, StepFailure};
use crate::continuation::fold::FoldCondition;
use crate::continuation::linalg::fold_condition;
use crate::continuation::problem::{EventAction, EventKind, Linear, Problem, Solve};
use crate::continuation::settings::WatchKind;

impl<'a, P: Problem<M, N>, const M: usize, const N: usize> Tracer<'a, P, M, N> {
    /// A corrected point inside the step from `a` to `b` where the value of `w` has the sign
    /// opposite to `g0` (and the event's direction admits the change), probing towards `b`.
    fn probe(
        &mut self,
        w: &Watched<P::Chart, P::Indicator>,
        a: &Head<N>,
        b: &Head<N>,
        g0: f64,
    ) -> Result<Option<(Head<N>, f64)>, StepFailure> {
        if !w.direction.admits(g0) {
            return Ok(None);
        }
        let chart = self.chart;
        let sc = self.scaled(chart);
        let step = b.s - a.s;
        for fraction in [0.5, 0.8, 0.95, 0.99, 0.999, 0.9999] {
            let t = fraction * step;
            let guess = hermite(a, b, fraction, step);
            self.stats.event_corrections += 1;
            let c = correct(&sc, self.settings, &mut self.stats, guess, &a.y, &a.tau, t).map_err(
                |failure| StepFailure::Event {
                    event: w.name,
                    failure,
                },
            )?;
            let Some(tau) = c.tangent(&a.tau) else {
                return Err(StepFailure::NoTangent);
            };
            let h = Head {
                y: c.y,
                tau,
                s: a.s + t,
            };
            let g = self.value(chart, &w.kind, &h);
            if g != 0.0 && (g > 0.0) != (g0 > 0.0) {
                return Ok(Some((h, g)));
            }
        }
        Ok(None)
    }

    /// The point on the step from `a` where the value of `w` vanishes. First the problem's own
    /// solution where it has one ([`Problem::fold_point`] for a fold or an indicator), then
    /// Newton on [G; condition] from the step's cubic at the root of the values' secant; only if
    /// neither lands on the step, Brent's method on the pseudo-arclength t ∈ [0, step] (each
    /// value a corrected point, not an interpolant) to a loose bracket, then the same Newton to
    /// rounding level. If that fails, Brent to the full `event_tolerance` and the refinement
    /// again; failing that, Brent's point polished (status [`EventStatus::Bracketed`]).
    fn locate(
        &mut self,
        w: &Watched<P::Chart, P::Indicator>,
        a: &Head<N>,
        b: &Head<N>,
        g0: f64,
        g1: f64,
    ) -> Result<(Head<N>, EventStatus), StepFailure> {
        let step = b.s - a.s;
        let fraction = if g0 != g1 {
            (g0 / (g0 - g1)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let guess = hermite(a, b, fraction, step);
        if let Some(h) = self.locate_direct(&w.kind, a, b, &guess) {
            return Ok((h, EventStatus::Converged));
        }
        self.stats.event_corrections += 1;
        let mut stats = self.stats;
        let refined = self.refine_on_step(&w.kind, a, b, guess, true, &mut stats);
        self.stats = stats;
        if let Some(h) = refined {
            return Ok((h, EventStatus::Converged));
        }
        self.locate_bracketed(w, a, b, g0, g1)
    }

    /// The event of `kind` on the step from `a` to `b` by the problem's own solution, where it
    /// has one: [`Problem::fold_point`] for a fold or an indicator. Accepted on the curve to the
    /// Newton tolerance, within the step and near its cubic.
    fn locate_direct(
        &mut self,
        kind: &EventKind<P::Indicator>,
        a: &Head<N>,
        b: &Head<N>,
        guess: &SVector<f64, N>,
    ) -> Option<Head<N>> {
        let condition = match *kind {
            EventKind::Fold(l) => FoldCondition::Tangent(l),
            EventKind::Indicator(id) => FoldCondition::Indicator(id),
            EventKind::Crossing { coordinate, value } => {
                // The hyperplane x_k = value, if the problem solves for it itself.
                let sc = self.scaled(self.chart);
                let c = correct_on_hyperplane(
                    &sc,
                    self.settings,
                    &mut self.stats,
                    guess,
                    coordinate,
                    value,
                )?;
                return self.on_step(a, b, &c);
            }
        };
        let x =
            self.problem
                .fold_point(self.chart, condition, &guess.component_mul(&self.scale))?;
        let y = x.component_div(&self.scale);
        let sc = self.scaled(self.chart);
        if !y.iter().all(|v| v.is_finite()) {
            return None;
        }
        let (g, jac) = sc.evaluate(&y, &mut self.stats);
        if !(g.amax() <= self.settings.newton_tolerance) {
            return None;
        }
        let c = Corrected {
            y,
            jac,
            iterations: 0,
            direction: None,
            own: false,
        };
        self.on_step(a, b, &c)
    }

    /// The head at a located point `y` of the curve (dG/dy there `jac`) if it lies within the
    /// step from `a` to `b` (up to `tuning.event_slack`) and near the step's cubic.
    fn on_step(&self, a: &Head<N>, b: &Head<N>, c: &Corrected<M, N>) -> Option<Head<N>> {
        let y = &c.y;
        let settings = self.settings;
        let step = b.s - a.s;
        let t = a.tau.dot(&(y - a.y));
        let slack = settings.tuning.event_slack * step + settings.event_tolerance;
        if !(t >= -slack && t <= step + slack) {
            return None;
        }
        // On this piece of the curve, not on another that crosses the step's slab.
        let cubic = hermite(a, b, (t / step).clamp(0.0, 1.0), step);
        if !((y - cubic).amax() <= settings.tuning.max_corrector_drift * step) {
            return None;
        }
        let tau = c.tangent(&a.tau)?;
        Some(Head {
            y: *y,
            tau,
            s: a.s + t,
        })
    }

    /// Newton on [G; condition] from `y0` for the event of `kind`: the head there if it
    /// converges to the Newton tolerance on the step from `a` to `b` (and, if `settled`, before
    /// its iterations ran out: a start far from the root gets Brent's bracket instead).
    fn refine_on_step(
        &self,
        kind: &EventKind<P::Indicator>,
        a: &Head<N>,
        b: &Head<N>,
        y0: SVector<f64, N>,
        settled: bool,
        stats: &mut Stats,
    ) -> Option<Head<N>> {
        let chart = self.chart;
        let sc = self.scaled(chart);
        let problem = self.problem;
        let scale = self.scale;
        let iterations = self.settings.tuning.refine_iterations;
        let refined = match *kind {
            EventKind::Crossing { coordinate, value } => {
                let v = value / scale[coordinate];
                refine(
                    &sc,
                    iterations,
                    stats,
                    y0,
                    &|y, _| y[coordinate] - v,
                    &|_| None,
                    Some(coordinate),
                    false,
                )
            }
            EventKind::Fold(l) => {
                let c = scaled_combination(&l, &scale);
                refine(
                    &sc,
                    iterations,
                    stats,
                    y0,
                    &|_, j| fold_condition(j, &c),
                    &|_| None,
                    None,
                    true,
                )
            }
            EventKind::Indicator(id) => refine(
                &sc,
                iterations,
                stats,
                y0,
                &|y, _| problem.indicator(chart, id, &y.component_mul(&scale)),
                // ∂φ/∂y = ∂φ/∂x · scale.
                &|y| {
                    problem
                        .indicator_gradient(chart, id, &y.component_mul(&scale))
                        .map(|g| g.component_mul(&scale))
                },
                None,
                false,
            ),
        };
        let (c, residual, done) = refined?;
        if !(residual <= self.settings.newton_tolerance && (done || !settled)) {
            return None;
        }
        self.on_step(a, b, &c)
    }

    /// Brent's method on the pseudo-arclength of the step, then Newton on [G; condition]: the
    /// fallback of [`Tracer::locate`].
    fn locate_bracketed(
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
            let tau = c
                .tangent(&a.tau)
                .ok_or(CorrectorFailure::SingularSystem { iteration: 0 })?;
            Ok(Head {
                y: c.y,
                tau,
                s: a.s + t,
            })
        };
        let kind = w.kind;
        let loose = settings
            .event_tolerance
            .max(settings.tuning.event_bracket_fraction * step);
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
            if let Some(head) = self.refine_on_step(&kind, a, b, h.y, false, &mut stats) {
                result = Ok((head, EventStatus::Converged));
                break;
            }
            if last_try {
                let c = polish(&sc, &mut stats, h.y, &a.y, &a.tau, h.s - a.s);
                let status = EventStatus::Bracketed {
                    from: h.s - xtol,
                    to: h.s + xtol,
                };
                result = Ok(match c.tangent(&a.tau) {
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
    pub(super) fn switch_watches(&mut self) -> Result<(), ContinuationError> {
        let Some((from, end, last)) = self.switched_from.take() else {
            return Ok(());
        };
        // A rate that vanishes at the chart's end itself (a coordinate that turns there: the
        // meniscus's P and Δ are even in A at the point contact) gives no sign at the corner:
        // the sign the old chart approached it with is that of its last accepted point.
        let zero = settings_zero(self.settings);
        let settings = self.settings;
        for (index, w) in settings.watches.iter().enumerate() {
            let WatchKind::Fold(l) = w.kind else {
                continue;
            };
            let kind = EventKind::Fold(l);
            let mut before = self.value(from, &kind, &end);
            if before.abs() <= zero {
                before = self.value(from, &kind, &last);
            }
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

    /// The name of an event whose value keeps its sign over the step although a parabola through
    /// its last three values dips through zero inside it (two roots that would cancel).
    pub(super) fn two_roots(
        &self,
        next: &Head<N>,
        next_values: &[f64],
        step: f64,
    ) -> Option<&'static str> {
        if !self.settings.tuning.double_root_guard || step <= 1e3 * self.settings.ds_min {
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
    pub(super) fn events_on_step(
        &mut self,
        a: &Head<N>,
        b: &Head<N>,
        b_values: &[f64],
    ) -> Result<Outcome<P::Chart, N>, StepError> {
        let chart = self.chart;
        let settings = self.settings;
        let on_event = if self.at_chart_start {
            settings.tuning.chart_start_margin * settings.event_tolerance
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
            let w = &self.list[i];
            if matches!(w.action, EventAction::Report) {
                continue;
            }
            let g0 = self.values[i];
            let (limit, g1) = match &end {
                None => (*b, b_values[i]),
                Some((_, h, _)) => (*h, self.value(chart, &w.kind, h)),
            };
            if changes(w, g0, g1) {
                let w = *w;
                let (at, status) = self.locate(&w, a, &limit, g0, g1)?;
                end = Some((w, at, status));
            }
        }
        let limit = end.as_ref().map_or(*b, |(_, h, _)| *h);
        // Allocates only on a step that holds a reported event.
        let mut found: Vec<Found<P::Chart, P::Indicator, N>> = Vec::new();
        for i in 0..self.list.len() {
            if !matches!(self.list[i].action, EventAction::Report) {
                continue;
            }
            let w = self.list[i];
            let g0 = self.values[i];
            let g1 = if end.is_some() {
                self.value(chart, &w.kind, &limit)
            } else {
                b_values[i]
            };
            // A value that vanishes where the chart ends (a rate whose coordinate turns there,
            // such as the meniscus's Δ = A² at the point contact, where every fold condition
            // holds) hides a sign change just before the end: probe for it inside the step.
            let zero = settings_zero(settings);
            if end.is_some() && g1.abs() <= zero && g0.abs() > zero {
                if let Some((inside, gi)) = self.probe(&w, a, &limit, g0)? {
                    let (at, status) = self.locate(&w, a, &inside, g0, gi)?;
                    found.push((w, at, status));
                }
                continue;
            }
            if changes(&w, g0, g1) {
                let (at, status) = self.locate(&w, a, &limit, g0, g1)?;
                // A value that vanishes exactly where the chart ends (the film model's dP/dΔ
                // at the point contact) only touches zero there: that is the end, not an event.
                let at_end = end.as_ref().is_some_and(|(_, h, _)| {
                    (at.y - h.y).amax() <= settings.tuning.event_merge_distance
                });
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
                    self.switched_from = Some((chart, at, *a));
                    return Ok(Outcome::Switched(to, head));
                }
            }
        }
        Ok(Outcome::Continue)
    }
}

/// What counts as a zero event value: `tuning.chart_start_margin` event tolerances.
fn settings_zero(settings: &crate::continuation::Settings) -> f64 {
    settings.tuning.chart_start_margin * settings.event_tolerance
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
pub(super) fn event_value<P: Problem<M, N>, const M: usize, const N: usize>(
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
pub(super) fn hermite<const N: usize>(
    a: &Head<N>,
    b: &Head<N>,
    theta: f64,
    step: f64,
) -> SVector<f64, N> {
    let t2 = theta * theta;
    let t3 = t2 * theta;
    let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
    let h10 = t3 - 2.0 * t2 + theta;
    let h01 = -2.0 * t3 + 3.0 * t2;
    let h11 = t3 - t2;
    a.y * h00 + a.tau * (h10 * step) + b.y * h01 + b.tau * (h11 * step)
}
