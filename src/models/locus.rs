//! Pull-off loci: a fold of a model's path continued in a parameter by the engine's fold curve,
//! then read off at requested values; or, for a model whose pull-off is not a fold, one pull-off
//! run per value. One λ-family serves every sweep whose inputs enter the model only through λ
//! (humidity, modulus, radius or contact angle for the paraboloid meniscus, Maugis–Dugdale and
//! JKR); the SI values then follow from each point's own units.

use nalgebra::SVector;

use crate::continuation::{
    continuation, continuation_partial, split_parameter, with_parameter, CoordinateBound, Event,
    FoldCondition, FoldCurve, Heading, Lens, NoIndicator, OneChart, Problem, Record, Settings,
    Solve, Start, Stats, Termination,
};

use super::path::{recording, PathModel, PathRequest, Pulloffs};
use super::{Conditions, Derived, InputError, Model, ModelError, SiState, State, Which};

/// A parameter a locus runs over, and how λ depends on it (all other inputs held).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sweep {
    /// λ ∝ ln(1/RH).
    RelativeHumidity,
    /// λ ∝ E^(−2/3).
    YoungsModulus,
    /// λ ∝ R^(1/3).
    Radius,
    /// λ ∝ (cos θ)^(−1/3).
    ContactAngle,
    /// The stiffness of the spring the sphere is pulled through (N/m): the conditions, and λ,
    /// stay as they are.
    Stiffness,
}

impl Sweep {
    /// Its name in scenes and outputs.
    pub fn name(self) -> &'static str {
        match self {
            Sweep::RelativeHumidity => "relative_humidity",
            Sweep::YoungsModulus => "youngs_modulus",
            Sweep::Radius => "radius",
            Sweep::ContactAngle => "contact_angle_deg",
            Sweep::Stiffness => "stiffness",
        }
    }

    /// `base` with this parameter set to `value`.
    pub fn conditions(self, base: &Conditions, value: f64) -> Conditions {
        let mut c = *base;
        match self {
            Sweep::RelativeHumidity => c.relative_humidity = value,
            Sweep::YoungsModulus => c.sphere.youngs_modulus = value,
            Sweep::Radius => c.sphere.radius = value,
            Sweep::ContactAngle => c.liquid.contact_angle_deg = value,
            Sweep::Stiffness => {}
        }
        c
    }

    /// The derived quantities at `value`.
    pub fn derive(self, base: &Conditions, value: f64) -> Result<Derived, InputError> {
        self.conditions(base, value).derive()
    }

    /// The parameter value at which λ equals `lambda`, from a reference pair (value, λ).
    pub(crate) fn value_at(self, (value, lambda_ref): (f64, f64), lambda: f64) -> f64 {
        let r = lambda / lambda_ref;
        match self {
            Sweep::RelativeHumidity => (value.ln() * r).exp(),
            Sweep::YoungsModulus => value * r.powf(-1.5),
            Sweep::Radius => value * r.powi(3),
            Sweep::ContactAngle => (value.to_radians().cos() * r.powi(-3))
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees(),
            // λ does not depend on it.
            Sweep::Stiffness => value,
        }
    }
}

/// One point of a locus in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct LocusPoint {
    /// The parameter's value.
    pub value: f64,
    /// The derived quantities there.
    pub derived: Derived,
    /// Both pull-offs (`None` where one does not exist).
    pub pulloffs: Pulloffs<SiState>,
    /// For a locus over the stiffness: the jump under the spring.
    pub spring: Option<super::SpringPulloff>,
}

/// The pull-off whose fold curve a locus event lies on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LocusPulloff {
    /// The fixed-load or the fixed-grips pull-off.
    Which(Which),
    /// The jump under the spring (a locus over the stiffness).
    Spring,
}

impl LocusPulloff {
    /// Its name in outputs: "fixed_load", "fixed_grips" or "spring".
    pub(crate) fn name(self) -> &'static str {
        match self {
            LocusPulloff::Which(Which::FixedLoad) => "fixed_load",
            LocusPulloff::Which(Which::FixedGrips) => "fixed_grips",
            LocusPulloff::Spring => "spring",
        }
    }
}

/// Prints its name in outputs: "fixed_load", "fixed_grips" or "spring".
impl std::fmt::Display for LocusPulloff {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An event on a fold curve: a cusp, or the fold leaving the model's domain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocusEvent {
    /// The event's name.
    pub name: &'static str,
    /// The pull-off whose fold curve it lies on.
    pub pulloff: LocusPulloff,
    /// The parameter's value there.
    pub value: f64,
    /// λ there.
    pub lambda: f64,
    /// The state (SI).
    pub state: SiState,
}

/// A model's pull-offs against one parameter: at the values you asked for, and, where the folds
/// were continued, at the points the continuation passed through between them.
#[derive(Clone, Debug, PartialEq)]
pub struct Locus {
    /// At the values you asked for, in your order (a value where a point-by-point run failed is
    /// left out, and a warning says so).
    pub requested: Vec<LocusPoint>,
    /// At the points where the fold continuation landed (none at a requested value), in
    /// increasing value; empty for a locus computed point by point.
    pub continuation: Vec<LocusPoint>,
    /// Events on the fold curves.
    pub events: Vec<LocusEvent>,
    /// Warnings: values computed point by point, values where a run failed, and so on.
    pub warnings: Vec<String>,
    /// Work counters.
    pub stats: Stats,
    /// Whether the folds were continued (else computed point by point).
    pub continued: bool,
}

impl Locus {
    /// Every point, each with whether it is a requested value, in the order results.json, the
    /// CSV tables and the plots list them: by increasing value, a requested value before a
    /// continuation point at the same value. A locus computed point by point keeps your order
    /// instead, unless it runs over the stiffness (its points carry a spring).
    pub fn points(&self) -> Vec<(&LocusPoint, bool)> {
        self.order()
            .into_iter()
            .map(|at| (self.at(at), at.0))
            .collect()
    }

    /// Where each of [`points`](Self::points) is: whether in `requested` (else in
    /// `continuation`), and its index there.
    pub(crate) fn order(&self) -> Vec<(bool, usize)> {
        let mut all: Vec<(bool, usize)> = (0..self.requested.len())
            .map(|i| (true, i))
            .chain((0..self.continuation.len()).map(|i| (false, i)))
            .collect();
        if self.continued || self.requested.iter().any(|p| p.spring.is_some()) {
            all.sort_by(|&a, &b| self.at(a).value.total_cmp(&self.at(b).value));
        }
        all
    }

    /// The point at `(requested, index)` of [`order`](Self::order).
    fn at(&self, (requested, i): (bool, usize)) -> &LocusPoint {
        if requested {
            &self.requested[i]
        } else {
            &self.continuation[i]
        }
    }
}

/// The locus of `model` by one pull-off run per value (for a model whose pull-off is not a fold
/// that can be continued).
pub(crate) fn point_by_point<Mo: Model + ?Sized>(
    model: &Mo,
    base: &Conditions,
    sweep: Sweep,
    values: &[f64],
    settings: &Settings,
) -> Result<Locus, ModelError> {
    let request = PathRequest {
        settings: recording(settings, Record::EventsOnly),
        ..PathRequest::default()
    };
    let mut locus = Locus {
        requested: Vec::with_capacity(values.len()),
        continuation: Vec::new(),
        events: Vec::new(),
        warnings: vec![format!(
            "{}: computed point by point (its pull-off is not a fold that can be continued)",
            model.kind()
        )],
        stats: Stats::default(),
        continued: false,
    };
    if sweep == Sweep::Stiffness {
        let d = base.derive()?;
        for batch in values.chunks(super::path::MAX_SPRINGS) {
            super::interrupt::poll()?;
            let springs = PathRequest {
                springs: batch.to_vec(),
                ..request.clone()
            };
            let r = model.pulloff(base, &springs)?;
            locus.stats += r.stats;
            for (i, &k) in batch.iter().enumerate() {
                let spring = r
                    .springs
                    .get(i)
                    .cloned()
                    .unwrap_or_else(|| super::SpringPulloff::unknown(k));
                locus.requested.push(LocusPoint {
                    value: k,
                    derived: d,
                    pulloffs: Pulloffs::default(),
                    spring: Some(spring),
                });
            }
        }
        return Ok(locus);
    }
    for &v in values {
        super::interrupt::poll()?;
        let conditions = sweep.conditions(base, v);
        match model.pulloff(&conditions, &request) {
            Ok(r) => {
                locus.stats += r.stats;
                locus.requested.push(LocusPoint {
                    value: v,
                    derived: r.derived,
                    pulloffs: r.pulloffs,
                    spring: None,
                });
            }
            Err(e) => locus
                .warnings
                .push(format!("at {} = {v:?}: {e}", sweep.name())),
        }
    }
    Ok(locus)
}

/// A point of a fold's locus (Maugis units at its own parameter).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FoldPoint {
    /// The lens parameter.
    pub parameter: f64,
    /// The state on the fold (Maugis units at that parameter).
    pub state: State,
}

/// A fold continued in a parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct FoldLocus {
    /// Where the continuation landed, in increasing parameter.
    pub accepted: Vec<FoldPoint>,
    /// At the requested parameter values, in their order (`None` where the fold does not exist).
    pub sampled: Vec<Option<FoldPoint>>,
    /// Events on the fold curve: a cusp, or the fold leaving the domain.
    pub events: Vec<(&'static str, FoldPoint)>,
    /// Work counters.
    pub stats: Stats,
}

/// How to find and continue one fold of a model.
#[derive(Clone, Debug)]
pub struct FoldSpec<I> {
    /// The event of the model's own path that marks the fold (e.g. "C").
    pub landmark: &'static str,
    /// What makes a point of the path this fold: a vanishing rate or the model's indicator.
    pub condition: FoldCondition<I>,
    /// Events on the fold curve that end it (e.g. the fold reaching A = 0).
    pub ends: Vec<Event<OneChart, NoIndicator>>,
}

/// Continues the fold `spec` of `model` in the parameter of `lens` over [lo, hi] (the model's
/// own value inside), and reads it at `requested` parameter values.
pub fn fold_locus<Mo, L, const M: usize, const N: usize, const M1: usize, const N1: usize>(
    model: &Mo,
    lens: L,
    spec: &FoldSpec<Mo::Indicator>,
    (lo, hi): (f64, f64),
    requested: &[f64],
    settings: &Settings,
) -> Result<FoldLocus, ModelError>
where
    Mo: PathModel<M, N>,
    L: Lens<Mo>,
    for<'c> FoldCurve<'c, Mo, L, M, N>: Problem<M1, N1, Chart = OneChart, Indicator = NoIndicator>,
{
    let (chart, fold_x, mut stats) = fold_start(model, spec, settings)?;
    let p0 = lens.get(model);
    let curve = FoldCurve::new(model, lens, chart, spec.condition, 1.0, spec.ends.clone());
    let (lo, hi) = (lo.min(p0), hi.max(p0));
    let start_point: SVector<f64, N1> = with_parameter(&fold_x, p0);
    let (mut accepted, events) =
        both_ways(&curve, start_point, p0, (lo, hi), settings, &mut stats)?;
    if accepted.is_empty() {
        accepted.push(start_point);
    }
    let point = |y: &SVector<f64, N1>| {
        let (x, p) = split_parameter::<N, N1>(y);
        FoldPoint {
            parameter: p,
            state: model.state(chart, &x),
        }
    };
    let sampled = sampled(&curve, &accepted, requested, settings, &mut stats)?;
    Ok(FoldLocus {
        accepted: accepted.iter().map(point).collect(),
        sampled: sampled.iter().map(|y| y.as_ref().map(point)).collect(),
        events: events.iter().map(|(n, y)| (*n, point(y))).collect(),
        stats,
    })
}

/// The fold `spec` of `model` at the model's own parameter, its chart and the work it took: its
/// own solution where it has one on the chart the path starts on (a fold point, or the model's
/// direct solve), else the landmark of a traced path.
fn fold_start<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    spec: &FoldSpec<Mo::Indicator>,
    settings: &Settings,
) -> Result<(Mo::Chart, SVector<f64, N>, Stats), ModelError> {
    let start = model.start(0.0)?;
    let own = model
        .fold_point(start.chart, spec.condition, &start.point)
        .or_else(|| model.fold_guess(spec.condition))
        .filter(|x| x.iter().all(|v| v.is_finite()));
    Ok(match own {
        Some(x) => (
            start.chart,
            x,
            Stats {
                residual_evaluations: 1,
                ..Stats::default()
            },
        ),
        None => {
            let quiet = recording(settings, Record::EventsOnly);
            let path = continuation(model, &start, &quiet)?;
            let fold = path.events_named(spec.landmark).next().ok_or_else(|| {
                ModelError::Unsupported(model.missing_pulloff(Which::FixedLoad).to_string())
            })?;
            (fold.chart, fold.x, path.stats)
        }
    })
}

/// The fold curve `curve` continued from `start_point` (parameter `p0`) down to `lo` and up to
/// `hi`: the points where it landed in increasing parameter, and its events but the bounds.
fn both_ways<C, const M1: usize, const N1: usize>(
    curve: &C,
    start_point: SVector<f64, N1>,
    p0: f64,
    (lo, hi): (f64, f64),
    settings: &Settings,
    stats: &mut Stats,
) -> Result<FoldRuns<N1>, ModelError>
where
    C: Problem<M1, N1, Chart = OneChart, Indicator = NoIndicator>,
{
    let mut accepted: Vec<SVector<f64, N1>> = Vec::new();
    let mut events = Vec::new();
    for increasing in [false, true] {
        let limit = if increasing { hi } else { lo };
        if (limit - p0).abs() < 1e-14 {
            continue;
        }
        let (run, start) = along_parameter(settings, start_point, (lo, hi), increasing);
        let (branch, failure) = continuation_partial(curve, &start, &run);
        *stats += branch.stats;
        if let Some(e) = failure {
            return Err(e.into());
        }
        if matches!(
            branch.termination,
            Termination::MaxSteps | Termination::MaxArclength
        ) {
            return Err(ModelError::Unsupported(format!(
                "the fold curve did not reach its parameter's end {limit} within max_steps"
            )));
        }
        let mut pts: Vec<_> = branch.points.iter().map(|p| p.x).collect();
        if !increasing {
            pts.reverse();
        }
        if accepted.is_empty() {
            accepted = pts;
        } else {
            accepted.extend(pts.into_iter().skip(1));
        }
        for e in &branch.events {
            if e.name != "lower bound" && e.name != "upper bound" {
                events.push((e.name, e.x));
            }
        }
    }
    Ok((accepted, events))
}

/// A fold curve's points where its continuation landed, and its events by name.
type FoldRuns<const N1: usize> = (Vec<SVector<f64, N1>>, Vec<(&'static str, SVector<f64, N1>)>);

/// The fold of `curve` at each `requested` parameter value within the range the samples
/// `accepted` cover (`None` outside it).
fn sampled<P, L, const M: usize, const N: usize, const N1: usize>(
    curve: &FoldCurve<'_, P, L, M, N>,
    accepted: &[SVector<f64, N1>],
    requested: &[f64],
    settings: &Settings,
    stats: &mut Stats,
) -> Result<Vec<Option<SVector<f64, N1>>>, ModelError>
where
    P: Problem<M, N>,
    L: Lens<P>,
{
    // The curve covers [first, last] of the accepted parameters (an end event may cut it).
    let covered = (accepted[0][N], accepted[accepted.len() - 1][N]);
    // The bracket of the last requested value, then its neighbours (requests come in order as a
    // rule, either way), before a binary search.
    let brackets = |k: usize, p: f64| {
        k >= 1 && k < accepted.len() && accepted[k - 1][N] < p && accepted[k][N] >= p
    };
    let mut hint = 1;
    requested
        .iter()
        .map(|&p| {
            super::interrupt::poll()?;
            if p < covered.0 - 1e-12 || p > covered.1 + 1e-12 {
                return Ok(None);
            }
            let k = if brackets(hint, p) {
                hint
            } else if brackets(hint + 1, p) {
                hint + 1
            } else if brackets(hint - 1, p) {
                hint - 1
            } else {
                bracket(accepted, p)
            };
            hint = k;
            let x = fold_between(curve, accepted, k, p, settings, stats)?;
            Ok(Some(with_parameter(&x, p)))
        })
        .collect()
}

/// The settings and start of a run along a fold curve from `point`, its parameter (the last
/// coordinate) kept within [min, max] and rising if `increasing`, else falling.
pub(super) fn along_parameter<const N1: usize>(
    settings: &Settings,
    point: SVector<f64, N1>,
    (min, max): (f64, f64),
    increasing: bool,
) -> (Settings, Start<OneChart, N1>) {
    let run = Settings {
        record: Record::Points,
        bounds: vec![CoordinateBound {
            coordinate: N1 - 1,
            min,
            max,
        }],
        ..settings.clone()
    };
    let start = Start {
        chart: OneChart,
        point,
        fixed: N1 - 1,
        heading: Heading {
            coordinate: N1 - 1,
            increasing,
        },
    };
    (run, start)
}

/// The k for which the fold-curve samples `accepted[k − 1]` and `accepted[k]`, ordered by their
/// parameter (the last coordinate), bracket `p` (the first or last pair beyond them).
pub(super) fn bracket<const N1: usize>(accepted: &[SVector<f64, N1>], p: f64) -> usize {
    accepted
        .partition_point(|y| y[N1 - 1] < p)
        .clamp(1, accepted.len().max(2) - 1)
}

/// The fold of `curve` at parameter `p` by Newton on the fold system at this parameter (the
/// curve's own tangent direction is not needed once it is fixed), from between the samples
/// `accepted[k − 1]` and `accepted[k]`.
pub(super) fn fold_between<P, L, const M: usize, const N: usize, const N1: usize>(
    curve: &FoldCurve<'_, P, L, M, N>,
    accepted: &[SVector<f64, N1>],
    k: usize,
    p: f64,
    settings: &Settings,
    stats: &mut Stats,
) -> Result<SVector<f64, N>, ModelError>
where
    P: Problem<M, N>,
    L: Lens<P>,
{
    let guess = between_samples(accepted, k, p);
    let (x0, _) = split_parameter::<N, N1>(&guess);
    Ok(curve.fold_at(&x0, p, settings, stats)?)
}

/// Both folds of a λ-family model continued in ln λ and converted to SI: the fixed-load fold at
/// the requested values and wherever its continuation landed, the fixed-grips fold (if the
/// model has one) at all of those. The model supplies the two continuations as [`FoldRun`]s
/// (its own closures, or [`fold_run`]) to [`LambdaFamily::locus`]; each starts from the model
/// it was built on.
pub(crate) struct LambdaFamily<'a> {
    /// The conditions the sweep starts from.
    pub base: &'a Conditions,
    /// The parameter swept.
    pub sweep: Sweep,
    /// Its requested values.
    pub values: &'a [f64],
}

/// The fold locus of one pull-off, in ln λ, as found by [`fold_locus`] (a closure the model
/// writes with its own fold specs, or [`fold_run`]).
pub(crate) type FoldRun<'f> = dyn Fn(&[f64], (f64, f64)) -> Result<FoldLocus, ModelError> + 'f;

/// The [`FoldRun`] of the fold `spec` of `model`, continued along `lens` (a lens that does not
/// depend on the range).
pub(crate) fn fold_run<
    'f,
    Mo,
    L,
    const M: usize,
    const N: usize,
    const M1: usize,
    const N1: usize,
>(
    model: &'f Mo,
    lens: L,
    spec: FoldSpec<Mo::Indicator>,
    settings: &'f Settings,
) -> impl Fn(&[f64], (f64, f64)) -> Result<FoldLocus, ModelError> + 'f
where
    Mo: PathModel<M, N>,
    L: Lens<Mo> + Copy + 'f,
    for<'c> FoldCurve<'c, Mo, L, M, N>: Problem<M1, N1, Chart = OneChart, Indicator = NoIndicator>,
{
    move |ln, range| fold_locus(model, lens, &spec, range, ln, settings)
}

impl LambdaFamily<'_> {
    /// The locus from the model's two fold runs (fixed grips optional), each taking requested
    /// ln λ values and the ln λ range.
    pub(crate) fn locus(
        &self,
        fixed_load: &FoldRun<'_>,
        fixed_grips: Option<&FoldRun<'_>>,
    ) -> Result<Locus, ModelError> {
        let derived: Vec<Derived> = self
            .values
            .iter()
            .map(|&v| self.sweep.derive(self.base, v))
            .collect::<Result<_, _>>()?;
        let ln: Vec<f64> = derived.iter().map(|d| d.lambda.ln()).collect();
        let lo = ln.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = ln.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let load = fixed_load(&ln, (lo, hi))?;
        let mut stats = load.stats;
        let mut events: Vec<(&'static str, LocusPulloff, FoldPoint)> = load
            .events
            .iter()
            .map(|(n, p)| (*n, LocusPulloff::Which(Which::FixedLoad), *p))
            .collect();
        // Every requested λ, then the landing points not already requested.
        let mut wanted: Vec<(f64, Option<State>, Option<usize>)> = ln
            .iter()
            .zip(&load.sampled)
            .enumerate()
            .map(|(i, (&p, s))| (p, s.map(|s| s.state), Some(i)))
            .collect();
        for a in &load.accepted {
            super::interrupt::poll()?;
            if !ln
                .iter()
                .any(|&r| (r - a.parameter).abs() <= 1e-14 * r.abs().max(1.0))
            {
                wanted.push((a.parameter, Some(a.state), None));
            }
        }
        let mut warnings = Vec::new();
        let grips: Vec<Option<State>> = match fixed_grips {
            None => vec![None; wanted.len()],
            Some(run) => {
                let at: Vec<f64> = wanted.iter().map(|w| w.0).collect();
                match run(&at, (lo, hi)) {
                    Ok(g) => {
                        stats += g.stats;
                        let grips = LocusPulloff::Which(Which::FixedGrips);
                        events.extend(g.events.iter().map(|(n, p)| (*n, grips, *p)));
                        g.sampled.iter().map(|p| p.map(|p| p.state)).collect()
                    }
                    Err(ModelError::Unsupported(why)) => {
                        warnings.push(format!("no fixed-grips locus: {why}"));
                        vec![None; wanted.len()]
                    }
                    Err(e) => return Err(e),
                }
            }
        };
        let reference = (self.values[0], derived[0].lambda);
        let (mut requested_points, mut continuation) = (Vec::with_capacity(ln.len()), Vec::new());
        for ((p, load_state, requested), grips_state) in wanted.into_iter().zip(grips) {
            super::interrupt::poll()?;
            let (value, d) = match requested {
                Some(i) => (self.values[i], derived[i]),
                None => {
                    let v = self.sweep.value_at(reference, p.exp());
                    match self.sweep.derive(self.base, v) {
                        Ok(d) => (v, d),
                        Err(_) => continue,
                    }
                }
            };
            let point = LocusPoint {
                value,
                derived: d,
                pulloffs: Pulloffs {
                    fixed_load: load_state.map(|s| s.si(&d.units)),
                    fixed_grips: grips_state.map(|s| s.si(&d.units)),
                },
                spring: None,
            };
            if requested.is_some() {
                requested_points.push(point);
            } else {
                continuation.push(point);
            }
        }
        continuation.sort_by(|a, b| a.value.total_cmp(&b.value));
        let events = events
            .into_iter()
            .filter_map(|(name, pulloff, p)| {
                let lambda = p.parameter.exp();
                let value = self.sweep.value_at(reference, lambda);
                let d = self.sweep.derive(self.base, value).ok()?;
                Some(LocusEvent {
                    name,
                    pulloff,
                    value,
                    lambda,
                    state: p.state.si(&d.units),
                })
            })
            .collect();
        Ok(Locus {
            requested: requested_points,
            continuation,
            events,
            warnings,
            stats,
            continued: true,
        })
    }
}

/// The start for Newton at parameter `p` (the last coordinate) from the fold-curve samples
/// `accepted`, ordered by it: linear between `accepted[k − 1]` and `accepted[k]`, or the one
/// sample there is.
pub(super) fn between_samples<const N1: usize>(
    accepted: &[SVector<f64, N1>],
    k: usize,
    p: f64,
) -> SVector<f64, N1> {
    if accepted.len() == 1 {
        return accepted[0];
    }
    let (a, b) = (&accepted[k - 1], &accepted[k]);
    let last = N1 - 1;
    let f = if b[last] != a[last] {
        (p - a[last]) / (b[last] - a[last])
    } else {
        0.0
    };
    a + (b - a) * f
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(value: f64, spring: bool) -> LocusPoint {
        LocusPoint {
            value,
            derived: Conditions::paper_sphere(0.3).derive().unwrap(),
            pulloffs: Pulloffs::default(),
            spring: spring.then(|| super::super::SpringPulloff::unknown(value)),
        }
    }

    /// The values and requested flags [`Locus::points`] lists for a locus of these points.
    fn listed(
        requested: &[f64],
        continuation: &[f64],
        continued: bool,
        spring: bool,
    ) -> Vec<(f64, bool)> {
        let locus = Locus {
            requested: requested.iter().map(|&v| point(v, spring)).collect(),
            continuation: continuation.iter().map(|&v| point(v, spring)).collect(),
            events: Vec::new(),
            warnings: Vec::new(),
            stats: Stats::default(),
            continued,
        };
        locus
            .points()
            .into_iter()
            .map(|(p, r)| (p.value, r))
            .collect()
    }

    #[test]
    fn points_merge_by_value_a_requested_one_first_at_a_tie() {
        assert_eq!(
            listed(&[3.0, 1.0, 2.0], &[1.0, 2.5], true, false),
            [
                (1.0, true),
                (1.0, false),
                (2.0, true),
                (2.5, false),
                (3.0, true)
            ]
        );
    }

    #[test]
    fn point_by_point_keeps_the_requested_order_but_over_the_stiffness() {
        assert_eq!(
            listed(&[3.0, 1.0], &[], false, false),
            [(3.0, true), (1.0, true)]
        );
        assert_eq!(
            listed(&[3.0, 1.0], &[], false, true),
            [(1.0, true), (3.0, true)]
        );
    }

    #[test]
    fn a_locus_pulloff_prints_its_output_name() {
        let names = [
            LocusPulloff::Which(Which::FixedLoad),
            LocusPulloff::Which(Which::FixedGrips),
            LocusPulloff::Spring,
        ]
        .map(|p| p.to_string());
        assert_eq!(names, ["fixed_load", "fixed_grips", "spring"]);
    }
}
