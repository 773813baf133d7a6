//! Tracing a model's detachment path with the engine and reading its landmarks off the events.

use nalgebra::SVector;

use crate::continuation::{
    brent_root, continuation_partial, Direction, EventSource, EventStatus, Linear, PathPoint,
    Problem, Record, Settings, Start, Stats, Termination, Watch, WatchKind,
};

use super::cycle::{self, ForceCurve};
use super::spring::{self, SpringPulloff, WatchHit};
use super::warning::{Format, Piece, Warning};
use super::{Derived, InputError, ModelError, SiState, State, Which};

/// The coordinate every path model keeps its force P in.
pub const FORCE: usize = 0;
/// The coordinate every path model keeps its approach Δ in.
pub const APPROACH: usize = 2;

/// Which pull-offs a landmark can be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Roles {
    /// Neither pull-off.
    None,
    /// The pull-off under fixed load.
    FixedLoad,
    /// The pull-off under fixed grips.
    FixedGrips,
    /// Both pull-offs.
    Both,
}

impl Roles {
    /// Whether the landmark can be the pull-off under `which` control.
    pub fn includes(self, which: Which) -> bool {
        matches!(
            (self, which),
            (Roles::Both, _)
                | (Roles::FixedLoad, Which::FixedLoad)
                | (Roles::FixedGrips, Which::FixedGrips)
        )
    }
}

/// A landmark of a model's path: the engine event that marks it, its label (as in the paper's
/// figures) and which pull-off it can be. Where several landmarks can be the same pull-off, the
/// first of them in the model's list that was located is it (the meniscus model with the film
/// excluded may have no fold C: its force then falls monotonically to D, which is the pull-off).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandmarkSpec {
    /// The engine event's name.
    pub event: &'static str,
    /// The label in results and plots.
    pub label: &'static str,
    /// Which pull-off it can be.
    pub roles: Roles,
    /// What it is.
    pub description: &'static str,
}

/// A physical model the engine can trace: a [`Problem`] in Maugis units whose coordinate
/// [`FORCE`] is P and coordinate [`APPROACH`] is Δ, plus where its detachment path starts, what
/// its points mean, and which of its events are the pull-offs.
pub trait PathModel<const M: usize, const N: usize>: Problem<M, N> {
    /// The start of the detachment path on the stable contact branch at force `force`.
    fn start(&self, force: f64) -> Result<Start<Self::Chart, N>, ModelError>;

    /// The physical state of a point of `chart`.
    fn state(&self, chart: Self::Chart, x: &SVector<f64, N>) -> State;

    /// The landmarks located along the path.
    fn landmarks(&self) -> &[LandmarkSpec];

    /// The fold `condition` on the chart the path starts on, solved without tracing the path
    /// (a start for a fold curve); `None` (the default) where the model has no such solve (the
    /// path is then traced to its landmark).
    fn fold_guess(
        &self,
        _condition: crate::continuation::FoldCondition<Self::Indicator>,
    ) -> Option<SVector<f64, N>> {
        None
    }

    /// The parameter t of the point `x` of `chart` where the model knows the chart as an
    /// explicit curve x(t) ([`PathModel::curve_point`]); `None` (the default) where it does not.
    /// The energy integrals of springs and force curves then take their quadrature nodes on
    /// the curve at once instead of correcting each onto it by Newton.
    fn curve_parameter(&self, _chart: Self::Chart, _x: &SVector<f64, N>) -> Option<f64> {
        None
    }

    /// The point x(t) of `chart`'s explicit curve and dx/dt there (see
    /// [`PathModel::curve_parameter`]); `None` where t is off the curve.
    fn curve_point(
        &self,
        _chart: Self::Chart,
        _t: f64,
    ) -> Option<(SVector<f64, N>, SVector<f64, N>)> {
        None
    }

    /// Why a pull-off is absent when its landmark was not met (said as a warning).
    fn missing_pulloff(&self, which: Which) -> Warning {
        Warning::fixed(match which {
            Which::FixedLoad => "no fixed-load pull-off was found on the traced path",
            Which::FixedGrips => "no fixed-grips pull-off was found on the traced path",
        })
    }
}

/// What a path or pull-off run is asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct PathRequest {
    /// Engine settings (their `record` is set by the run: points for a path, events only for
    /// pull-offs).
    pub settings: Settings,
    /// The load at the start of the path (N); 0 is the paper's point A.
    pub start_force: f64,
    /// Stiffnesses (N/m, within [`spring::STIFFNESS`]) of the springs the sphere is pulled through: each gets
    /// its jump, landing and dissipated energy (docs/physics.md, "Loading through a spring").
    pub springs: Vec<f64>,
    /// Whether each spring also gets its whole force-curve cycle, approach and retract, with
    /// `start_force` as the trigger force (docs/physics.md, "The whole force-curve cycle").
    pub cycle: bool,
}

impl Default for PathRequest {
    fn default() -> Self {
        Self {
            settings: Settings::default(),
            start_force: 0.0,
            springs: Vec::new(),
            cycle: false,
        }
    }
}

/// A point of a traced path (Maugis units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TracePoint {
    /// The chart's name.
    pub chart: &'static str,
    /// Scaled arclength from the start.
    pub arclength: f64,
    /// The sphere's state at this point (Maugis units).
    pub state: State,
    /// (dP/ds, dΔ/ds) along the path, oriented from the start towards detachment.
    pub rates: [f64; 2],
    /// The path's length from its start (scaled units): the chords between points, each
    /// lengthened by its tangents' turning as an arc's is. The engine's pseudo-arclength
    /// (`arclength`) differs from it by O(h³) a step.
    pub length: f64,
    /// The rate of the whole state along the path per unit of `length`: with `length` and
    /// `state`, what the engine's cubic interpolant between two points of a chart needs (figures
    /// draw paths with it).
    pub state_rate: State,
}

/// d(state)/ds at `x` (whose state is `m`) along the tangent `t` = dx/ds of chart `chart`, by a
/// forward difference of the model's state map: exact to rounding where, as on most charts, the
/// state is linear in x, else to ~1e-7 relative (ample for drawing).
fn state_rate<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    chart: Mo::Chart,
    x: &SVector<f64, N>,
    m: &State,
    t: &SVector<f64, N>,
) -> State {
    const E: f64 = 1e-7;
    let p = model.state(chart, &(x + t * E));
    let d = |a: f64, b: f64| (a - b) / E;
    State {
        force: d(p.force, m.force),
        contact_radius: d(p.contact_radius, m.contact_radius),
        approach: d(p.approach, m.approach),
        meniscus_radius: p
            .meniscus_radius
            .zip(m.meniscus_radius)
            .map(|(a, b)| d(a, b)),
    }
}

/// A located landmark.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Landmark {
    /// Its letter on the path ("A", "C", "H", "D", …).
    pub label: &'static str,
    /// What it is.
    pub description: &'static str,
    /// Which pull-off it is.
    pub roles: Roles,
    /// Scaled arclength from the start (0 where the path was not traced).
    pub arclength: f64,
    /// The sphere's state at the landmark (Maugis units).
    pub state: State,
}

/// How a run found its pull-offs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The whole path was traced and the landmarks located on it.
    Traced,
    /// The landmarks were solved for directly (no path: Newton on each one's own system).
    Direct,
}

impl Method {
    /// Its name in results.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Method::Traced => "traced",
            Method::Direct => "direct",
        }
    }
}

/// A traced path in Maugis units: its points (if kept), landmarks, pull-offs and warnings.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// The points (empty for a pull-off run).
    pub points: Vec<TracePoint>,
    /// The start (label "A") and the located landmarks, in path order.
    pub landmarks: Vec<Landmark>,
    /// The fixed-load and fixed-grips pull-offs.
    pub pulloffs: Pulloffs<State>,
    /// Warnings about the run.
    pub warnings: Vec<Warning>,
    /// Work counters.
    pub stats: Stats,
    /// Why the path ended.
    pub termination: Termination,
    /// How the landmarks were found.
    pub method: Method,
    /// The folds of Z = δ + F/k located for each spring of the request.
    pub hits: Vec<WatchHit>,
}

/// The two pull-offs of the paper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pulloffs<S> {
    /// Under fixed load (C for the meniscus model).
    pub fixed_load: Option<S>,
    /// Under fixed grips (H).
    pub fixed_grips: Option<S>,
}

impl<S> Default for Pulloffs<S> {
    fn default() -> Self {
        Self {
            fixed_load: None,
            fixed_grips: None,
        }
    }
}

impl Trace {
    /// The landmark labelled `label`.
    pub fn landmark(&self, label: &str) -> Option<&Landmark> {
        self.landmarks.iter().find(|l| l.label == label)
    }

    /// The pull-offs in SI, and the warnings [`Run::from_trace`] gives the trace (its own,
    /// then each landmark's validity warnings) appended to `warnings` as values: a pull-off
    /// without its run record, for arrays of many ([`super::Model::pulloffs`]).
    pub(crate) fn pulloffs_si(
        self,
        derived: &Derived,
        warnings: &mut Vec<Warning>,
    ) -> Pulloffs<SiState> {
        let u = &derived.units;
        warnings.extend(self.warnings);
        for l in &self.landmarks {
            let at = ("landmark ", l.label);
            geometry_warnings(derived.radius, at, &l.state.si(u), warnings);
        }
        Pulloffs {
            fixed_load: self.pulloffs.fixed_load.map(|s| s.si(u)),
            fixed_grips: self.pulloffs.fixed_grips.map(|s| s.si(u)),
        }
    }
}

/// Traces `model` from force `start_force` (Maugis units) to the end of its path, keeping points
/// or not as `settings.record` says. A failure after both pull-offs were located (in the unstable
/// tail beyond them) ends the path there with a warning; any other failure is an error.
pub fn trace<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    settings: &Settings,
    start_force: f64,
) -> Result<Trace, ModelError> {
    trace_points(
        model,
        settings,
        start_force,
        settings.record == Record::Points,
    )
}

/// [`trace`], with the points' interpolant data (`length`, `state_rate`) only if `kept`.
pub(crate) fn trace_points<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    settings: &Settings,
    start_force: f64,
    kept: bool,
) -> Result<Trace, ModelError> {
    trace_branch(model, settings, start_force, kept).map(|(t, _)| t)
}

/// As [`trace`], with the engine's own points (problem units, with their tangents) beside the
/// trace's, one for one. `kept`: the points go out with the run, so each gets its `length` and
/// `state_rate` (the interpolant's data; zero where the points stay inside the run).
#[allow(clippy::type_complexity)]
fn trace_branch<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    settings: &Settings,
    start_force: f64,
    kept: bool,
) -> Result<(Trace, Vec<PathPoint<Mo::Chart, N>>), ModelError> {
    let start = model.start(start_force)?;
    let (branch, failure) = continuation_partial(model, &start, settings);
    let hits = branch
        .events
        .iter()
        .filter_map(|e| match e.source {
            EventSource::Watch { index, .. } => Some(WatchHit {
                index,
                arclength: e.arclength,
                state: model.state(e.chart, &e.x),
                chart: crate::continuation::Chart::name(e.chart),
                at_switch: e.status == EventStatus::AtSwitch,
                converged: e.status == EventStatus::Converged,
            }),
            _ => None,
        })
        .collect();
    let rates = |t: &SVector<f64, N>| [t[FORCE], t[APPROACH]];
    let scale = model.scales();
    let unit = |t: &SVector<f64, N>| {
        let y = t.component_div(&scale);
        y / y.norm()
    };
    let mut travelled = 0.0;
    let points = branch
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let state = model.state(p.chart, &p.x);
            let (length, state_rate) = if kept {
                let tau = unit(&p.tangent);
                if let Some(q) = i.checked_sub(1).map(|j| &branch.points[j]) {
                    // An arc between the two points: chord c, tangents turned by θ, length
                    // c (θ/2)/sin(θ/2).
                    let chord = (p.x - q.x).component_div(&scale).norm();
                    // asin(x)/x by its series to x⁶ (x = sin(θ/2): 0.075 at max_angle 0.15,
                    // where the terms left out are 3e-11; 5e-7 at 0.25, ample for drawing), the
                    // library's above 0.25.
                    let x = (0.5 * (tau - unit(&q.tangent)).norm()).min(1.0);
                    let y = x * x;
                    travelled += chord
                        * if x <= 0.25 {
                            1.0 + y * (1.0 / 6.0 + y * (3.0 / 40.0 + y * (15.0 / 336.0)))
                        } else {
                            x.asin() / x
                        };
                }
                let t = tau.component_mul(&scale);
                (travelled, state_rate(model, p.chart, &p.x, &state, &t))
            } else {
                (0.0, State::ZERO)
            };
            TracePoint {
                chart: crate::continuation::Chart::name(p.chart),
                arclength: p.arclength,
                state,
                rates: rates(&p.tangent),
                length,
                state_rate,
            }
        })
        .collect();
    let located = branch
        .events
        .iter()
        .map(|e| (e.name, e.arclength, model.state(e.chart, &e.x)));
    let start_state = model.state(branch.start.chart, &branch.start.x);
    let (landmarks, pulloffs) = landmarks_of(model, start_state, located);
    let mut warnings = Vec::new();
    match branch.termination {
        Termination::MaxSteps => warnings.push(Warning::from(format!(
            "the path ended after max_steps = {} steps, before its last landmark",
            settings.max_steps
        ))),
        Termination::MaxArclength => warnings.push(Warning::from(format!(
            "the path ended at max_arclength = {}, before its last landmark",
            settings.max_arclength
        ))),
        Termination::Event(_) | Termination::Stopped | Termination::Failed => {}
    }
    if let Some(error) = failure {
        if pulloffs.fixed_load.is_none() || pulloffs.fixed_grips.is_none() {
            return Err(error.into());
        }
        warnings.push(Warning::from(format!(
            "the path was followed past both pull-offs but not to its end: {error}"
        )));
    }
    missing_warnings(model, &pulloffs, &mut warnings);
    Ok((
        Trace {
            points,
            landmarks,
            pulloffs,
            warnings,
            stats: branch.stats,
            termination: branch.termination,
            method: Method::Traced,
            hits,
        },
        branch.points,
    ))
}

/// The quadrature nodes of a step on points corrected onto the curve: (weight × σ-length, P, Δ,
/// dΔ/dσ) at each node, six a step.
type StepNodes = [[f64; 4]; 6];

/// Whole steps' nodes, kept as the first spring's energy computes them: every later integral over
/// the same step (another spring's, a force curve's, the loop's) reuses them, no Newton again.
type NodeCache = std::cell::RefCell<Vec<Option<StepNodes>>>;

/// The area ∫ [P − k̄(Z̄ − Δ)] (−dΔ) over the step from stored point `w` (to arclength `end`, or
/// the next point), by three-point Gauss–Legendre in the step's pseudo-arclength σ on points
/// corrected onto the curve (dΔ/dσ = (dΔ/ds)/(τ_w·τ)): the dissipated energy to ~h⁶. A whole
/// step's nodes come from `cache` when an earlier integral computed them.
#[allow(clippy::too_many_arguments)]
fn corrected_area<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    settings: &Settings,
    points: &[PathPoint<Mo::Chart, N>],
    cache: &NodeCache,
    w: usize,
    end: Option<f64>,
    kbar: f64,
    z: f64,
) -> [f64; 2] {
    let cached = if end.is_none() {
        cache.borrow().get(w).copied().flatten()
    } else {
        None
    };
    let nodes = match cached {
        Some(n) => n,
        None => {
            let Some(n) = step_nodes(model, settings, points, w, end) else {
                return [0.0, 0.0];
            };
            if end.is_none() {
                if let Some(slot) = cache.borrow_mut().get_mut(w) {
                    *slot = Some(n);
                }
            }
            n
        }
    };
    nodes
        .iter()
        .fold([0.0, 0.0], |[sum, gross], &[wh, pf, delta, d_delta]| {
            let term = wh * (pf - kbar * (z - delta)) * (-d_delta);
            [sum + term, gross + term.abs()]
        })
}

/// The nodes of [`corrected_area`] on the step from stored point `w` (to arclength `end`, or the
/// next point); `None` for an empty step or one across charts.
fn step_nodes<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    settings: &Settings,
    points: &[PathPoint<Mo::Chart, N>],
    w: usize,
    end: Option<f64>,
) -> Option<StepNodes> {
    const GAUSS: [(f64, f64); 3] = [
        (0.112_701_665_379_258_3, 5.0 / 18.0),
        (0.5, 8.0 / 18.0),
        (0.887_298_334_620_741_7, 5.0 / 18.0),
    ];
    let (a, b) = (points.get(w)?, points.get(w + 1)?);
    let s_end = end.unwrap_or(b.arclength);
    let h = s_end - a.arclength;
    if !(h > 0.0) || a.chart != b.chart {
        return None;
    }
    if let Some(nodes) = curve_nodes(model, settings, (a, b), end) {
        return Some(nodes);
    }
    let scale = model.scales();
    let unit = |t: &SVector<f64, N>| {
        let y = t.component_div(&scale);
        y / y.norm()
    };
    let tau_a = unit(&a.tangent);
    // A whole step ends at b itself: at its pseudo-arclength along τ_a, which differs from the
    // stored arclength difference where a is a located event (b was stepped from the point
    // before it, on that point's hyperplane).
    let h = match end {
        None => tau_a.dot(&(b.x - a.x).component_div(&scale)),
        Some(_) => h,
    };
    // Two Gauss panels a step: an error of ~1e-8 relative on the 0.2-long steps of pull-off
    // runs, below 1e-12 on the 0.04-long ones of paths.
    let mut nodes = [[0.0; 4]; 6];
    let panels = [(0.0, 0.5), (0.5, 0.5)];
    let at = panels.iter().flat_map(|&(offset, width)| {
        GAUSS
            .iter()
            .map(move |&(t, w)| (offset + width * t, width * w))
    });
    for (node, (t, weight)) in nodes.iter_mut().zip(at) {
        let s = a.arclength + t * h;
        // Where Newton cannot land, the step's interpolant.
        let p = crate::continuation::point_between(model, settings, a, b, s)
            .unwrap_or_else(|_| crate::continuation::hermite_point(a, b, s));
        let cos = tau_a.dot(&unit(&p.tangent)).max(1e-12);
        *node = [
            weight * h,
            p.x[FORCE],
            p.x[APPROACH],
            p.tangent[APPROACH] / cos,
        ];
    }
    Some(nodes)
}

/// The nodes of [`step_nodes`] where the model knows the step's chart as an explicit curve x(t)
/// ([`PathModel::curve_point`]): six-point Gauss–Legendre in t from the step's start to its end
/// (b itself, or the point at arclength `end` corrected onto the curve), each node on the curve
/// at once, (weight × t-length, P, Δ, dΔ/dt); `None` where the model has no such curve there.
fn curve_nodes<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    settings: &Settings,
    (a, b): (&PathPoint<Mo::Chart, N>, &PathPoint<Mo::Chart, N>),
    end: Option<f64>,
) -> Option<StepNodes> {
    const GAUSS: [(f64, f64); 3] = [
        (0.238_619_186_083_196_9, 0.467_913_934_572_691_04),
        (0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
        (0.932_469_514_203_152, 0.171_324_492_379_170_36),
    ];
    let t_a = model.curve_parameter(a.chart, &a.x)?;
    let t_b = match end {
        None => model.curve_parameter(b.chart, &b.x)?,
        Some(s) => {
            let p = crate::continuation::point_between(model, settings, a, b, s).ok()?;
            model.curve_parameter(p.chart, &p.x)?
        }
    };
    let (mid, half) = (0.5 * (t_a + t_b), 0.5 * (t_b - t_a));
    let mut nodes = [[0.0; 4]; 6];
    let at = GAUSS
        .iter()
        .flat_map(|&(x, w)| [(mid - half * x, w), (mid + half * x, w)]);
    for (node, (t, weight)) in nodes.iter_mut().zip(at) {
        let (x, dx) = model.curve_point(a.chart, t)?;
        *node = [weight * half, x[FORCE], x[APPROACH], dx[APPROACH]];
    }
    Some(nodes)
}

/// The settings of a run that keeps points (`Record::Points`) or not.
pub fn recording(settings: &Settings, record: Record) -> Settings {
    Settings {
        record,
        ..settings.clone()
    }
}

fn missing_warnings<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    pulloffs: &Pulloffs<State>,
    warnings: &mut Vec<Warning>,
) {
    if pulloffs.fixed_load.is_none() {
        warnings.push(model.missing_pulloff(Which::FixedLoad));
    }
    if pulloffs.fixed_grips.is_none() {
        warnings.push(model.missing_pulloff(Which::FixedGrips));
    }
}

/// Assembles the trace of a run that found its landmarks without tracing the path: the start
/// point A, then the model's landmarks (`located`: event name and state) in its own order.
pub(crate) fn direct_trace<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    start: State,
    located: &[(&'static str, State)],
    stats: Stats,
) -> Trace {
    let (landmarks, pulloffs) =
        landmarks_of(model, start, located.iter().map(|(n, s)| (*n, 0.0, *s)));
    let mut warnings = Vec::new();
    missing_warnings(model, &pulloffs, &mut warnings);
    Trace {
        points: Vec::new(),
        landmarks,
        pulloffs,
        warnings,
        stats,
        termination: Termination::Event(located.last().map_or("", |l| l.0)),
        method: Method::Direct,
        hits: Vec::new(),
    }
}

/// [`direct_trace`]'s pull-offs in SI, and the warnings [`Trace::pulloffs_si`] would give of
/// its trace appended to `warnings` as values, without the trace (no landmark list, nothing
/// allocated): what an array of many pull-offs takes ([`super::Model::pulloffs`]).
pub(crate) fn direct_pulloffs<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    start: State,
    located: &[(&'static str, State)],
    derived: &Derived,
    warnings: &mut Vec<Warning>,
) -> Pulloffs<SiState> {
    let specs = model.landmarks();
    let landmarks = || {
        located
            .iter()
            .filter_map(|(event, state)| Some((specs.iter().find(|s| s.event == *event)?, *state)))
    };
    let labels = landmarks().map(|(spec, state)| (spec.label, state));
    let pulloffs = pick(specs, std::iter::once(("A", start)).chain(labels));
    missing_warnings(model, &pulloffs, warnings);
    let (u, r) = (&derived.units, derived.radius);
    geometry_warnings(r, ("landmark ", "A"), &start.si(u), warnings);
    for (spec, state) in landmarks() {
        geometry_warnings(r, ("landmark ", spec.label), &state.si(u), warnings);
    }
    Pulloffs {
        fixed_load: pulloffs.fixed_load.map(|s| s.si(u)),
        fixed_grips: pulloffs.fixed_grips.map(|s| s.si(u)),
    }
}

/// The landmarks of a run, the start point A first, then the located events the model names in
/// its landmark list; and its two pull-offs ([`pick`]).
fn landmarks_of<'a, Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    start: State,
    located: impl Iterator<Item = (&'a str, f64, State)>,
) -> (Vec<Landmark>, Pulloffs<State>) {
    let specs = model.landmarks();
    // One allocation: the start and at most one of each landmark as a rule.
    let mut landmarks = Vec::with_capacity(1 + specs.len());
    landmarks.push(Landmark {
        label: "A",
        description: "start of the detachment path",
        roles: Roles::None,
        arclength: 0.0,
        state: start,
    });
    for (event, arclength, state) in located {
        if let Some(spec) = specs.iter().find(|s| s.event == event) {
            landmarks.push(Landmark {
                label: spec.label,
                description: spec.description,
                roles: spec.roles,
                arclength,
                state,
            });
        }
    }
    let pulloffs = pick(specs, landmarks.iter().map(|l| (l.label, l.state)));
    (landmarks, pulloffs)
}

/// The two pull-offs of the `landmarks` (label and state, in path order): for each, the first
/// of the model's candidate specs (in the model's order, `specs`) whose label a landmark has,
/// that landmark's state (the first such landmark's).
fn pick<'a>(
    specs: &[LandmarkSpec],
    landmarks: impl Iterator<Item = (&'a str, State)>,
) -> Pulloffs<State> {
    // The rank of a landmark for a pull-off: the index of the first candidate spec of its
    // label; the lowest rank wins, the first landmark among equals.
    let rank = |label: &str, which: Which| {
        specs
            .iter()
            .position(|s| s.roles.includes(which) && s.label == label)
    };
    let mut best: [Option<(usize, State)>; 2] = [None, None];
    for (label, state) in landmarks {
        for (slot, which) in best.iter_mut().zip([Which::FixedLoad, Which::FixedGrips]) {
            if let Some(k) = rank(label, which) {
                if slot.is_none_or(|(j, _)| k < j) {
                    *slot = Some((k, state));
                }
            }
        }
    }
    Pulloffs {
        fixed_load: best[0].map(|(_, s)| s),
        fixed_grips: best[1].map(|(_, s)| s),
    }
}

/// A landmark in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct SiLandmark {
    /// Its letter on the path ("A", "C", "H", "D", …).
    pub label: &'static str,
    /// What it is.
    pub description: &'static str,
    /// Which pull-off it is.
    pub roles: Roles,
    /// The sphere's state at the landmark (SI).
    pub state: SiState,
}

/// A point of a path in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct SiPoint {
    /// The chart's name.
    pub chart: &'static str,
    /// The sphere's state at this point (SI).
    pub state: SiState,
    /// (dP/ds, dΔ/ds) in Maugis units, oriented towards detachment.
    pub rates: [f64; 2],
    /// The path's length from its start (scaled units; see [`TracePoint::length`]).
    pub length: f64,
    /// d(state)/ds in SI per unit of `length`: with the states of two neighbours on one chart,
    /// the engine's cubic interpolant between them.
    pub state_rate: SiState,
    /// dF/dδ (N/m), the contact stiffness along the path; `None` where δ turns (dδ = 0).
    pub slope: Option<f64>,
    /// Stability: bit 0 under fixed load, bit 1 under fixed grips, bit 2 + i under spring i of
    /// the request (see [`SiPoint::stable_under`]).
    pub stable: u64,
}

/// Under which control a point's stability is asked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    /// Fixed load (k = 0).
    FixedLoad,
    /// Fixed grips (k = ∞).
    FixedGrips,
    /// Spring `i` of the request.
    Spring(usize),
}

impl SiPoint {
    /// The state at fraction `t` ∈ [0, 1] of the way from `self` to `next` by the engine's
    /// cubic (Hermite) interpolant in arclength, from both points' states and rates: the path
    /// between two accepted points to O(h⁴) without a step more. `None` across a chart switch
    /// (the corner D is a corner) or where the points are not in order.
    pub(crate) fn between(&self, next: &SiPoint, t: f64) -> Option<SiState> {
        let h = next.length - self.length;
        if self.chart != next.chart || !(h > 0.0) {
            return None;
        }
        let (t2, t3) = (t * t, t * t * t);
        let (h00, h10, h01, h11) = (
            2.0 * t3 - 3.0 * t2 + 1.0,
            h * (t3 - 2.0 * t2 + t),
            3.0 * t2 - 2.0 * t3,
            h * (t3 - t2),
        );
        let f = |a: f64, da: f64, b: f64, db: f64| h00 * a + h10 * da + h01 * b + h11 * db;
        let (a, b, da, db) = (&self.state, &next.state, &self.state_rate, &next.state_rate);
        let state = SiState {
            force: f(a.force, da.force, b.force, db.force),
            contact_radius: f(
                a.contact_radius,
                da.contact_radius,
                b.contact_radius,
                db.contact_radius,
            ),
            approach: f(a.approach, da.approach, b.approach, db.approach),
            meniscus_radius: match (
                a.meniscus_radius,
                da.meniscus_radius,
                b.meniscus_radius,
                db.meniscus_radius,
            ) {
                (Some(a), Some(da), Some(b), Some(db)) => Some(f(a, da, b, db)),
                _ => None,
            },
        };
        [state.force, state.contact_radius, state.approach]
            .iter()
            .chain(state.meniscus_radius.iter())
            .all(|v| v.is_finite())
            .then_some(state)
    }

    /// Whether the point is stable under `control`: dZ/ds keeps the sign it had at the start
    /// (docs/physics.md (62)); the fold where stability is lost counts as stable.
    pub fn stable_under(&self, control: Control) -> bool {
        let bit = match control {
            Control::FixedLoad => 0,
            Control::FixedGrips => 1,
            Control::Spring(i) => 2 + i,
        };
        bit < 64 && self.stable & (1 << bit) != 0
    }
}

/// The most springs a request may hold (one stability bit each beside fixed load and grips).
pub const MAX_SPRINGS: usize = 62;

/// The springs of a request, each within [`spring::STIFFNESS`] and at most [`MAX_SPRINGS`] of
/// them (a stability column each: more would be dropped silently).
pub(crate) fn check_springs(springs: &[f64]) -> Result<(), InputError> {
    if springs.len() > MAX_SPRINGS {
        return Err(InputError::new(
            "springs",
            format!("{} stiffnesses", springs.len()),
            format!("at most {MAX_SPRINGS} stiffnesses"),
        ));
    }
    for (i, &k) in springs.iter().enumerate() {
        spring::check_stiffness(&format!("springs[{i}]"), k)?;
    }
    Ok(())
}

/// The outcome of one model at one set of conditions, in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// The quantities derived from the conditions (λ, units, …).
    pub derived: Derived,
    /// Points of the path (empty for pull-off runs).
    pub points: Vec<SiPoint>,
    /// The start and the located landmarks.
    pub landmarks: Vec<SiLandmark>,
    /// The two pull-offs.
    pub pulloffs: Pulloffs<SiState>,
    /// Warnings (validity, missing pull-offs, …).
    pub warnings: Vec<String>,
    /// Work counters.
    pub stats: Stats,
    /// How the landmarks were found.
    pub method: Method,
    /// Each spring of the request: its jump, landing and dissipated energy.
    pub springs: Vec<SpringPulloff>,
    /// Each spring's force-curve cycle, where the request asks for them.
    pub force_curves: Vec<ForceCurve>,
}

impl Run {
    /// A run without a path: only the warnings (a model that does not apply here).
    pub(crate) fn empty(derived: &Derived, warnings: Vec<String>) -> Self {
        Self {
            derived: *derived,
            points: Vec::new(),
            landmarks: Vec::new(),
            pulloffs: Pulloffs::default(),
            warnings,
            stats: Stats::default(),
            method: Method::Direct,
            springs: Vec::new(),
            force_curves: Vec::new(),
        }
    }

    /// `trace` in SI, with the validity warnings of docs/physics.md ("Validity") for each
    /// landmark and the model's own `warnings` first.
    pub(crate) fn from_trace(derived: &Derived, trace: Trace, mut warnings: Vec<String>) -> Self {
        let u = &derived.units;
        let r = derived.radius;
        warnings.extend(trace.warnings.iter().map(ToString::to_string));
        let landmarks: Vec<SiLandmark> = trace
            .landmarks
            .iter()
            .map(|l| SiLandmark {
                label: l.label,
                description: l.description,
                roles: l.roles,
                state: l.state.si(u),
            })
            .collect();
        for l in &landmarks {
            geometry_warnings(r, ("landmark ", l.label), &l.state, &mut warnings);
        }
        let slope_unit = u.force / u.approach;
        Run {
            derived: *derived,
            points: trace
                .points
                .iter()
                .map(|p| SiPoint {
                    chart: p.chart,
                    state: p.state.si(u),
                    rates: p.rates,
                    length: p.length,
                    state_rate: p.state_rate.si(u),
                    slope: (p.rates[1] != 0.0).then(|| p.rates[0] / p.rates[1] * slope_unit),
                    stable: 0,
                })
                .collect(),
            landmarks,
            pulloffs: Pulloffs {
                fixed_load: trace.pulloffs.fixed_load.map(|s| s.si(u)),
                fixed_grips: trace.pulloffs.fixed_grips.map(|s| s.si(u)),
            },
            warnings,
            stats: trace.stats,
            method: trace.method,
            springs: Vec::new(),
            force_curves: Vec::new(),
        }
    }
}

/// Where warnings go: a run's texts, or the values a batch of runs groups.
pub(crate) trait Warn {
    /// Takes `w`.
    fn warn(&mut self, w: Warning);
}

impl Warn for Vec<String> {
    fn warn(&mut self, w: Warning) {
        let mut s = String::with_capacity(96);
        w.write_into(&mut s);
        self.push(s);
    }
}

impl Warn for Vec<Warning> {
    fn warn(&mut self, w: Warning) {
        self.push(w);
    }
}

/// "the contact radius exceeds the sphere's: a/R = … at …, the result has no physical meaning".
static EXCEEDS: [Piece; 5] = [
    Piece::Text("the contact radius exceeds the sphere's: a/R = "),
    Piece::Value(0, Format::Sci3),
    Piece::Text(" at "),
    Piece::At,
    Piece::Text(", the result has no physical meaning"),
];
/// "Hertz needs a << R: a/R = … at … (above 0.1)".
static HERTZ: [Piece; 5] = [
    Piece::Text("Hertz needs a << R: a/R = "),
    Piece::Value(0, Format::Fixed3),
    Piece::Text(" at "),
    Piece::At,
    Piece::Text(" (above 0.1)"),
];
/// "the meniscus needs a1 << R: a1/R = … at … (above 0.5)".
static MENISCUS: [Piece; 5] = [
    Piece::Text("the meniscus needs a1 << R: a1/R = "),
    Piece::Value(0, Format::Fixed3),
    Piece::Text(" at "),
    Piece::At,
    Piece::Text(" (above 0.5)"),
];

/// The validity warnings of docs/physics.md ("Validity") for a state (SI) on a sphere of radius
/// `radius`, said to be at `at.0` `at.1` ("landmark " "C", "the profile's " "equilibrium"):
/// Hertz needs a << R (a/R above 0.1), the meniscus a₁ << R (above 0.5), and a contact beyond
/// the sphere's radius is said as such.
pub(crate) fn geometry_warnings(
    radius: f64,
    at: (&'static str, &'static str),
    state: &SiState,
    warnings: &mut impl Warn,
) {
    let a = state.contact_radius / radius;
    if a > 1.0 {
        warnings.warn(Warning::of(&EXCEEDS, at, [a, 0.0]));
    } else if a > 0.1 {
        warnings.warn(Warning::of(&HERTZ, at, [a, 0.0]));
    }
    if let Some(a1) = state.meniscus_radius.map(|m| m / radius) {
        if a1 > 0.5 {
            warnings.warn(Warning::of(&MENISCUS, at, [a1, 0.0]));
        }
    }
}

/// The path of a path model in SI (points kept when `record` says so), with each spring of the
/// request analysed on it; `warnings` are the model's own, said first. A run with springs
/// traces the path even when no point is kept: the jump, its landing and energy need it.
pub fn path_run<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    derived: &Derived,
    request: &PathRequest,
    record: Record,
    warnings: Vec<String>,
) -> Result<Run, ModelError> {
    check_springs(&request.springs)?;
    let p0 = request.start_force / derived.units.force;
    let keep = record == Record::Points;
    if request.springs.is_empty() && !keep {
        let settings = recording(&request.settings, record);
        let t = trace(model, &settings, p0)?;
        return Ok(Run::from_trace(derived, t, warnings));
    }
    let kbars: Vec<f64> = request
        .springs
        .iter()
        .map(|&k| spring::kbar(k, &derived.units))
        .collect();
    let mut settings = recording(&request.settings, Record::Points);
    settings.watches.extend(kbars.iter().map(|&kb| Watch {
        name: "spring",
        // Z̄ = Δ + P/k̄: its rate turns from negative (stable) to positive at the jump.
        kind: WatchKind::Fold(Linear::plus(APPROACH, FORCE, 1.0 / kb)),
        terminate: false,
        direction: Direction::Rising,
    }));
    if request.cycle {
        // The snap-ins: Z̄'s rate turning back from positive to negative (index n + i).
        settings.watches.extend(kbars.iter().map(|&kb| Watch {
            name: "snap-in",
            kind: WatchKind::Fold(Linear::plus(APPROACH, FORCE, 1.0 / kb)),
            terminate: false,
            direction: Direction::Falling,
        }));
    }
    let (t, engine_points) = trace_branch(model, &settings, p0, keep)?;
    let cache: NodeCache = std::cell::RefCell::new(vec![None; engine_points.len()]);
    let area = |w: usize, end: Option<f64>, kb: f64, z: f64| {
        corrected_area(model, &settings, &engine_points, &cache, w, end, kb, z)
    };
    let runs: Vec<spring::SpringRun> = kbars
        .iter()
        .enumerate()
        .map(|(i, &kb)| spring::analyse(&t, kb, i, &area))
        .collect();
    let locate = |w: usize, s: f64| {
        let (a, b) = (engine_points.get(w)?, engine_points.get(w + 1)?);
        let p = crate::continuation::point_between(model, &settings, a, b, s).ok()?;
        Some(model.state(p.chart, &p.x))
    };
    let mut cycles = Vec::new();
    if request.cycle {
        let n = kbars.len();
        for (i, r) in runs.iter().enumerate() {
            let falling: Vec<WatchHit> = t
                .hits
                .iter()
                .filter(|h| h.index == n + i)
                .copied()
                .collect();
            cycles.push(cycle::cycle(&t, r, &falling, (&area, &locate))?);
        }
    }
    let mut warnings = warnings;
    for (r, &k) in runs.iter().zip(&request.springs) {
        warnings.extend(
            r.warnings
                .iter()
                .map(|w| format!("spring k = {} N/m: {w}", super::fit::number(k))),
        );
    }
    let masks = if keep {
        stability(&t, &runs)
    } else {
        Vec::new()
    };
    let curves: Vec<ForceCurve> = cycles
        .iter()
        .zip(&request.springs)
        .map(|(c, &k)| c.si(k, &derived.units, &t.points))
        .collect();
    let mut run = Run::from_trace(derived, t, warnings);
    run.springs = runs
        .iter()
        .zip(&request.springs)
        .map(|(r, &k)| r.si(k, &derived.units))
        .collect();
    for (c, &k) in cycles.iter().zip(&request.springs) {
        run.warnings.extend(
            c.warnings
                .iter()
                .map(|w| format!("force curve, spring k = {} N/m: {w}", super::fit::number(k))),
        );
    }
    run.force_curves = curves;
    if keep {
        for (p, m) in run.points.iter_mut().zip(masks) {
            p.stable = m;
        }
    } else {
        run.points.clear();
    }
    Ok(run)
}

/// Stability of each point of a traced path under fixed load, fixed grips and each spring
/// (docs/physics.md (62)): the rate of Z along the path negative, the fold where it is lost
/// counting as stable.
fn stability(t: &Trace, springs: &[spring::SpringRun]) -> Vec<u64> {
    let fold_at = |which: Which| {
        t.landmarks
            .iter()
            .find(|l| l.roles.includes(which))
            .map(|l| l.arclength)
    };
    let (load_fold, grips_fold) = (fold_at(Which::FixedLoad), fold_at(Which::FixedGrips));
    // A point where both rates vanish is a turn of the parametrisation, not of the state (the
    // meniscus's point contact on its contact chart, where P and Δ are even in A): it takes the
    // stability of the next point, the same state on the next chart.
    let size = t
        .points
        .iter()
        .map(|p| p.rates[0].abs().max(p.rates[1].abs()))
        .fold(0.0, f64::max);
    let still = |p: &TracePoint| p.rates[0].abs().max(p.rates[1].abs()) <= 1e-9 * size;
    let mut masks: Vec<u64> = t
        .points
        .iter()
        .map(|p| {
            let mut m = 0u64;
            if spring::stable(0.0, p.rates) {
                m |= 1;
            }
            if spring::stable(f64::INFINITY, p.rates) {
                m |= 2;
            }
            for (i, r) in springs.iter().enumerate().take(MAX_SPRINGS) {
                if spring::stable(r.kbar, p.rates) {
                    m |= 1 << (2 + i);
                }
            }
            m
        })
        .collect();
    for i in (0..masks.len().saturating_sub(1)).rev() {
        if still(&t.points[i]) {
            masks[i] = masks[i + 1];
        }
    }
    // The point where stability is lost counts as stable: the first stored at its arclength
    // (at a corner the next one, on the new chart, is already past it).
    let mut mark = |s: Option<f64>, bit: u64| {
        if let Some(k) = s.and_then(|s| t.points.iter().position(|p| p.arclength == s)) {
            masks[k] |= bit;
        }
    };
    mark(load_fold, 1);
    mark(grips_fold, 2);
    for (i, r) in springs.iter().enumerate().take(MAX_SPRINGS) {
        mark(r.jump.as_ref().map(|j| j.arclength), 1 << (2 + i));
    }
    masks
}

/// Why no start point was found on a contact branch.
#[derive(Clone, Debug, thiserror::Error, PartialEq)]
pub enum BranchError {
    /// The branch has no state at this contact radius.
    #[error("no contact state at A = {radius:.6e}")]
    NoState {
        /// A (Maugis units).
        radius: f64,
    },
    /// The force never rises above the target.
    #[error("the force never exceeds P = {force:?}")]
    NeverExceeds {
        /// P (Maugis units).
        force: f64,
    },
    /// No contact radius carries this force.
    #[error("no contact radius with P = {force:?}")]
    NoRadius {
        /// P (Maugis units).
        force: f64,
    },
    /// The force is below the branch's minimum: beyond the fixed-load pull-off.
    #[error(
        "the start force P = {force:?} is below the fixed-load pull-off force P = {minimum:?} \
         (the least force of the stable branch): no state holds it"
    )]
    BelowPulloff {
        /// P (Maugis units).
        force: f64,
        /// The branch's minimum.
        minimum: f64,
    },
}

/// The contact radius A on the stable branch (dP/dA > 0) where the graph P(A) equals `force`.
/// `force_at` is P(A) on the contact branch (`None` where it has no solution); `guess` a typical
/// contact radius. Errors when `force` is below the branch's minimum (beyond pull-off).
pub(crate) fn stable_root(
    force: f64,
    force_at: impl Fn(f64) -> Option<f64>,
    guess: f64,
) -> Result<f64, BranchError> {
    let p = |a: f64| force_at(a).ok_or(BranchError::NoState { radius: a });
    let rising = |a: f64| -> Result<bool, BranchError> { Ok(p(a * (1.0 + 1e-7))? > p(a)?) };
    // Up until the force exceeds the target on a rising part of the branch; where the branch
    // has no state (beyond the sphere's equator, say) grow more cautiously.
    let mut hi = guess.max(f64::MIN_POSITIVE);
    let mut growth = 2.0;
    let mut up = 0;
    loop {
        up += 1;
        if up > 400 || growth < 1.0 + 1e-9 {
            return Err(BranchError::NeverExceeds { force });
        }
        match (force_at(hi), force_at(hi * (1.0 + 1e-7))) {
            (Some(p_hi), Some(p_next)) if p_hi > force && p_next > p_hi => break,
            (Some(_), Some(_)) => hi *= growth,
            _ => {
                hi /= growth;
                growth = 1.0 + 0.5 * (growth - 1.0);
                hi *= growth;
            }
        }
    }
    // Down until the force falls to the target, or the branch turns (its minimum lies between).
    let mut down = 0;
    let lo = loop {
        let next = hi * 0.7;
        down += 1;
        if down > 3000 || next < 1e-300 {
            return Err(BranchError::NoRadius { force });
        }
        if p(next)? <= force {
            break next;
        }
        if !rising(next)? {
            // The minimum is in (next, lo): find it, and whether it reaches the target.
            let a_min = golden_minimum(&p, next, hi)?;
            let p_min = p(a_min)?;
            // A start on the fold itself (force = the minimum to rounding) starts there.
            if p_min > force && p_min - force > 8.0 * f64::EPSILON * force.abs().max(1.0) {
                return Err(BranchError::BelowPulloff {
                    force,
                    minimum: p_min,
                });
            }
            if p_min >= force {
                return Ok(a_min);
            }
            break a_min;
        }
        hi = next;
    };
    let f_lo = p(lo)? - force;
    let f_hi = p(hi)? - force;
    let (a, _) = brent_root(|a| p(a).map(|v| v - force), lo, hi, f_lo, f_hi, 0.0, 200)?;
    Ok(a)
}

fn golden_minimum(
    p: &impl Fn(f64) -> Result<f64, BranchError>,
    mut a: f64,
    mut b: f64,
) -> Result<f64, BranchError> {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (p(c)?, p(d)?);
    for _ in 0..200 {
        if (b - a).abs() <= 1e-14 * b.abs() {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = p(c)?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = p(d)?;
        }
    }
    Ok(0.5 * (a + b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::warning::push_fixed3;

    #[test]
    fn stable_root_finds_the_stable_side() {
        // JKR: P = A³ − √6 A^1.5, minimum −1.5 at A = 1.5^(1/3).
        let jkr = |a: f64| Some(a.powi(3) - 6f64.sqrt() * a.powf(1.5));
        let a0 = stable_root(0.0, jkr, 1.0).unwrap();
        assert!((a0 - 6f64.cbrt()).abs() < 1e-13);
        let a = stable_root(-1.4, jkr, 1.0).unwrap();
        assert!(a > 1.5f64.cbrt() && (jkr(a).unwrap() + 1.4).abs() < 1e-13);
        let e = stable_root(-1.6, jkr, 1.0).unwrap_err();
        assert!(
            matches!(e, BranchError::BelowPulloff { minimum, .. } if (minimum + 1.5).abs() < 1e-12),
            "{e}"
        );
        for v in [
            0.0,
            0.1005,
            0.284,
            0.9999,
            0.5,
            123.4567,
            0.012,
            0.0004,
            2.0,
            1.0005,
            0.0625,
            0.1235,
            2.0625,
            999_999.999_5,
        ] {
            let mut s = String::new();
            push_fixed3(&mut s, v);
            assert_eq!(s, format!("{v:.3}"), "{v}");
        }
        // Every tie of the thousandths from 0 to 100 and the values beside it.
        for i in 0..200_000 {
            let tie = f64::from(i) * 0.0005;
            for v in [tie, tie.next_up(), tie.next_down().max(0.0), tie + 1e-7] {
                let mut s = String::new();
                push_fixed3(&mut s, v);
                assert_eq!(s, format!("{v:.3}"), "{v}");
            }
        }
        // Exactly on the fold: the start is the fold itself, not an error that quotes
        // "-1.5 is below -1.500000".
        let a = stable_root(-1.5, jkr, 1.0).unwrap();
        assert!((a - 1.5f64.cbrt()).abs() < 1e-6, "{a}");
        // Far below it: the minimum quoted is the fold's, to full precision.
        for force in [-1e3, -1e10, -1e300] {
            match stable_root(force, jkr, 1.0) {
                Err(BranchError::BelowPulloff { minimum, .. }) => {
                    assert!((minimum + 1.5).abs() < 1e-12, "{force}: {minimum}")
                }
                other => panic!("{force}: {other:?}"),
            }
        }
    }
}
