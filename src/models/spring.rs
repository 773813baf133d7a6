//! Pull-off under a spring of finite stiffness (an AFM cantilever, an SFA spring):
//! docs/physics.md, "Loading through a spring", (60)–(72).
//!
//! With the base at Z the spring holds F = k(Z − δ), so Z = δ + F/k; the path is stable under the
//! spring while dZ/ds keeps the sign it had at the start (negative: the path runs towards
//! detachment), and the sphere jumps at the first fold of Z after the start, dF/dδ = −k. In
//! Maugis units Z̄ = Δ + P/k̄ with k̄ = k ℓ²/(πwR²). The jump is a fold of a linear combination
//! of two coordinates, watched by the engine on every chart and across chart switches (where
//! the rate changes sign at a corner, the jump is the corner itself: the meniscus model's D for
//! πRp* ≤ k ≤ 2πRp*). Where no fold of Z comes before the path's end, the jump is the end (the
//! bridge's rupture H) when the force vanishes there; a path that never separates (DMT, the
//! rigid Lennard-Jones sphere) has no jump.
//!
//! The landing is the stable state at the same Z: on a later part of the path stable under the
//! spring, or free (F = 0 at δ = Z) once Z is beyond the path's end. The energy the jump
//! dissipates is the area between the path and the spring line F = k(Z − δ) from the landing to
//! the jump, (69): W = ∫ [F(δ) − k(Z − δ)] dδ, integrated on each step's cubic Hermite
//! interpolant (exact for it; error O(h⁴) in the step).

use nalgebra::{SMatrix, SVector};

use crate::continuation::{
    combination_fold_condition, continuation, lens, split_parameter, with_parameter, Direction,
    Event, EventAction, EventKind, EventSource, EventStatus, FnLens, FoldCondition, FoldCurve,
    IndicatorId, Linear, LocatedEvent, NoIndicator, OneChart, Problem, Record, Settings, Shortcuts,
    Stats, Termination, Watch, WatchKind,
};

use super::locus::{
    along_parameter, bracket, fold_between, point_by_point, Locus, LocusEvent, LocusPoint,
    LocusPulloff,
};
use super::path::{
    path_run, recording, Landmark, PathModel, PathRequest, Pulloffs, Trace, TracePoint, APPROACH,
    FORCE, MAX_SPRINGS,
};
use super::{
    Conditions, Derived, InputError, MaugisUnits, Model, ModelError, SiState, State, Sweep,
};

/// The stiffnesses a spring may have (N/m): from the softest optical or magnetic trap
/// (1e-12 N/m) to a machine frame (1e12 N/m). The bounds keep k̄ = kℓ²/(πwR²) and 1/k̄ far
/// from underflow and overflow for every sphere within the input limits (k̄ stays between
/// about 1e-21 and 1e20), so the jump watch's weights (1, 1/k̄) are always finite; a softer
/// spring would read as k = 0 (fixed load) in one place and as no spring in another.
pub const STIFFNESS: (f64, f64) = (1e-12, 1e12);

/// What [`check_stiffness`] allows, as its messages say it.
pub(crate) const STIFFNESS_ALLOWED: &str = "a stiffness in N/m, 1e-12 <= k <= 1e12";

/// `k` if it is a stiffness within [`STIFFNESS`], else the error naming `field`.
pub(crate) fn check_stiffness(field: &str, k: f64) -> Result<f64, InputError> {
    if k >= STIFFNESS.0 && k <= STIFFNESS.1 {
        Ok(k)
    } else {
        Err(InputError::new(field, format!("{k:?}"), STIFFNESS_ALLOWED))
    }
}

/// A located fold of Z on the traced path (the engine's watch of spring `index`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WatchHit {
    /// Which spring (its index in the request).
    pub index: usize,
    /// Scaled arclength.
    pub arclength: f64,
    /// The state at the fold of Z (Maugis units).
    pub state: State,
    /// The chart's name.
    pub chart: &'static str,
    /// Located at a chart switch (a corner), not inside a chart.
    pub at_switch: bool,
    /// Refined by Newton to rounding level (else only bracketed).
    pub converged: bool,
}

/// Where a jump lands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Landing {
    /// Out of contact and out of reach of the meniscus: F = 0 at δ = Z.
    Free(State),
    /// On a later part of the path that is stable under the spring (Hermite-interpolated).
    Path(State),
}

impl Landing {
    /// The landing state.
    pub(crate) fn state(&self) -> State {
        match self {
            Landing::Free(s) | Landing::Path(s) => *s,
        }
    }
}

/// The jump under one spring, in Maugis units.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Jump {
    /// The state just before the jump.
    pub state: State,
    /// Z̄ = Δ + P/k̄ there.
    pub piezo: f64,
    /// Where it lies: a landmark's label ("D", "H") or the segment ("C-D", "bridge").
    pub at: JumpAt,
    /// Where it lands.
    pub landing: Option<Landing>,
    /// The energy dissipated (units πwℓ²).
    pub energy: Option<f64>,
    /// Whether the jump point was refined to rounding level (or is a corner or the path's end).
    pub converged: bool,
    /// Scaled arclength of the jump on the path.
    pub arclength: f64,
    /// Scaled arclength of the landing where it is on the path.
    pub landing_arclength: Option<f64>,
}

/// The outcome of one spring (Maugis units).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SpringRun {
    /// k̄ = k ℓ²/(πwR²), the spring's stiffness in Maugis units.
    pub kbar: f64,
    /// The jump, if the sphere ever leaves.
    pub jump: Option<Jump>,
    /// The most tensile state on the part of the path stable under this spring.
    pub min_force: Option<State>,
    /// Why something is missing.
    pub warnings: Vec<String>,
}

/// The same in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct SpringPulloff {
    /// k (N/m).
    pub stiffness: f64,
    /// The state just before the jump.
    pub jump: Option<SiState>,
    /// Z = δ + F/k at the jump (m).
    pub piezo: Option<f64>,
    /// Where the jump lies.
    pub at: Option<JumpAt>,
    /// Where it lands.
    pub landing: Option<SiState>,
    /// "free" or "path".
    pub landing_on: Option<LandingOn>,
    /// F(landing) − F(jump) (N).
    pub force_drop: Option<f64>,
    /// δ(jump) − δ(landing) (m): how far the sphere jumps away.
    pub jump_distance: Option<f64>,
    /// The energy dissipated by the jump (J).
    pub energy_dissipated: Option<f64>,
    /// The most tensile force on the part of the path stable under this spring (N).
    pub min_force: Option<f64>,
    /// Whether the jump is located to rounding level.
    pub converged: bool,
}

impl SpringPulloff {
    /// Spring `stiffness` with nothing known of its jump (the run found none or failed).
    pub(crate) fn unknown(stiffness: f64) -> Self {
        Self {
            stiffness,
            jump: None,
            piezo: None,
            at: None,
            landing: None,
            landing_on: None,
            force_drop: None,
            jump_distance: None,
            energy_dissipated: None,
            min_force: None,
            converged: false,
        }
    }
}

/// k̄ = k ℓ²/(πwR²) for k in N/m (units' force πwR and approach ℓ²/R).
pub(crate) fn kbar(stiffness: f64, units: &MaugisUnits) -> f64 {
    stiffness * units.approach / units.force
}

/// The rate of Z̄ along the path (sign only matters): k̄·dΔ/ds + dP/ds; negative where the path
/// is stable under the spring (k̄ = 0: fixed load, ∞: fixed grips).
pub(crate) fn z_rate(kbar: f64, rates: [f64; 2]) -> f64 {
    if kbar.is_infinite() {
        rates[1]
    } else {
        kbar * rates[1] + rates[0]
    }
}

/// Whether a point with these rates is strictly stable under k̄ (a zero rate is marginal).
pub(crate) fn stable(kbar: f64, rates: [f64; 2]) -> bool {
    z_rate(kbar, rates) < 0.0
}

/// Cubic Hermite value and derivative of one coordinate on [a, b] at fraction t.
fn hermite(va: f64, da: f64, vb: f64, db: f64, h: f64, t: f64) -> (f64, f64) {
    let (t2, t3) = (t * t, t * t * t);
    let v = va * (2.0 * t3 - 3.0 * t2 + 1.0)
        + da * h * (t3 - 2.0 * t2 + t)
        + vb * (-2.0 * t3 + 3.0 * t2)
        + db * h * (t3 - t2);
    let d = (va - vb) * (6.0 * t2 - 6.0 * t) / h
        + da * (3.0 * t2 - 4.0 * t + 1.0)
        + db * (3.0 * t2 - 2.0 * t);
    (v, d)
}

/// The point of the path at arclength `s`, on the Hermite interpolant of the step around it.
pub(crate) fn point_at(points: &[TracePoint], s: f64) -> Option<State> {
    let k = points.partition_point(|p| p.arclength < s);
    let (a, b) = (points.get(k.checked_sub(1)?)?, points.get(k)?);
    let h = b.arclength - a.arclength;
    if !(h > 0.0) {
        return Some(b.state);
    }
    let t = (s - a.arclength) / h;
    let lerp = |x: f64, y: f64| x + t * (y - x);
    let (p, _) = hermite(a.state.force, a.rates[0], b.state.force, b.rates[0], h, t);
    let (d, _) = hermite(
        a.state.approach,
        a.rates[1],
        b.state.approach,
        b.rates[1],
        h,
        t,
    );
    Some(State {
        force: p,
        contact_radius: lerp(a.state.contact_radius, b.state.contact_radius),
        approach: d,
        meniscus_radius: match (a.state.meniscus_radius, b.state.meniscus_radius) {
            (Some(x), Some(y)) => Some(lerp(x, y)),
            _ => None,
        },
    })
}

/// Where on the path a jump lies; shown as the landmark's label ("D"), the segment ("C-D") or
/// the chart's name ("bridge").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JumpAt {
    /// At a landmark, by its label.
    Landmark(&'static str),
    /// Between two landmarks of the path's first chart, by their labels.
    Between(&'static str, &'static str),
    /// On a chart after the first (or past the first chart's last landmark), by its name.
    Chart(&'static str),
}

impl std::fmt::Display for JumpAt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            JumpAt::Landmark(l) | JumpAt::Chart(l) => f.write_str(l),
            JumpAt::Between(a, b) => write!(f, "{a}-{b}"),
        }
    }
}

impl PartialEq<&str> for JumpAt {
    fn eq(&self, other: &&str) -> bool {
        match self {
            JumpAt::Landmark(l) | JumpAt::Chart(l) => l == other,
            JumpAt::Between(a, b) => {
                other.strip_prefix(a).and_then(|r| r.strip_prefix('-')) == Some(b)
            }
        }
    }
}

/// What a jump lands on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LandingOn {
    /// Out of contact and out of reach: F = 0.
    Free,
    /// A later part of the traced path that is stable under the spring.
    Path,
    /// The contact branch (a force curve's snap-in).
    Contact,
    /// The bridge branch.
    Bridge,
}

impl LandingOn {
    /// Its name in results ("free", "path", "contact", "bridge").
    pub fn name(self) -> &'static str {
        match self {
            LandingOn::Free => "free",
            LandingOn::Path => "path",
            LandingOn::Contact => "contact",
            LandingOn::Bridge => "bridge",
        }
    }
}

impl PartialEq<&str> for LandingOn {
    fn eq(&self, other: &&str) -> bool {
        self.name() == *other
    }
}

/// Where arclength `s` lies: a landmark there, else the segment between the landmarks around
/// it on the first chart, else the chart.
pub(crate) fn place(trace: &Trace, s: f64, chart: &'static str) -> JumpAt {
    let first_chart = trace.points.first().map(|p| p.chart);
    let near = |l: &&Landmark| (l.arclength - s).abs() <= 1e-12 * (1.0 + s.abs());
    if let Some(l) = trace.landmarks.iter().skip(1).find(near) {
        return JumpAt::Landmark(l.label);
    }
    if Some(chart) != first_chart {
        return JumpAt::Chart(chart);
    }
    let before = trace
        .landmarks
        .iter()
        .rfind(|l| l.arclength < s)
        .map_or("A", |l| l.label);
    match trace.landmarks.iter().find(|l| l.arclength > s) {
        Some(after) => JumpAt::Between(before, after.label),
        None => JumpAt::Chart(chart),
    }
}

/// The area ∫ [P − k̄(Z̄ − Δ)] (−dΔ) over the step from stored point `w` to the next (or to
/// arclength `end` inside it), for k̄ and Z̄: what the dissipated energy sums; with the same
/// quadrature of the integrand's absolute value, the size its rounding and quadrature errors
/// scale with.
pub(crate) type StepArea<'a> = dyn Fn(usize, Option<f64>, f64, f64) -> [f64; 2] + 'a;

/// The energy −∫ g dΔ along the path between two states of the same Z̄ (forces `p1` at the
/// start of the integral, `p2` at its end), from the two ways of summing it: `whole`, g
/// integrated on the steps, and `force`, only P integrated there and the spring's part
/// (a total differential) in closed form, (p1² − p2²)/2k̄. Each is [value, gross]. The one with
/// the smaller gross integrand is taken: integrating g loses digits in proportion to k̄ where
/// a stiff spring's path is long in Δ (Maugis–Dugdale out of contact), integrating P alone
/// where P and k̄(Z̄ − Δ) nearly cancel along the path (a landing near the meniscus's H).
pub(crate) fn jump_energy(
    whole: [f64; 2],
    force: [f64; 2],
    (p1, p2): (f64, f64),
    kbar: f64,
) -> f64 {
    if force[1] < whole[1] {
        force[0] + (p1 - p2) * (p1 + p2) / (2.0 * kbar)
    } else {
        whole[0]
    }
}

/// The most tensile force on the traced path (Maugis units), if it has points or landmarks.
fn min_tension(trace: &Trace) -> Option<f64> {
    trace
        .points
        .iter()
        .map(|p| p.state.force)
        .chain(trace.landmarks.iter().map(|l| l.state.force))
        .reduce(f64::min)
}

/// The setting that cut the path short before its natural end, if one did.
pub(crate) fn cut_short(trace: &Trace) -> Option<&'static str> {
    match trace.termination {
        Termination::MaxSteps => Some("max_steps"),
        Termination::MaxArclength => Some("max_arclength"),
        _ => None,
    }
}

/// The spring `index` of stiffness k̄ on a traced path with its points; `area` integrates the
/// dissipated energy over a step.
pub(crate) fn analyse(trace: &Trace, kbar: f64, index: usize, area: &StepArea<'_>) -> SpringRun {
    let points = &trace.points;
    let mut warnings = Vec::new();
    let hit = trace.hits.iter().find(|h| h.index == index);
    let end = points.last();
    // The jump: the first fold of Z, else the path's end where the force vanishes.
    let jump = match (hit, end) {
        (Some(h), _) => Some(Jump {
            state: h.state,
            piezo: h.state.approach + h.state.force / kbar,
            at: place(trace, h.arclength, h.chart),
            landing: None,
            energy: None,
            converged: h.converged || h.at_switch,
            arclength: h.arclength,
            landing_arclength: None,
        }),
        (None, Some(e)) if e.state.force.abs() <= 1e-9 => Some(Jump {
            state: e.state,
            piezo: e.state.approach + e.state.force / kbar,
            at: place(trace, e.arclength, e.chart),
            landing: None,
            energy: None,
            converged: true,
            arclength: e.arclength,
            landing_arclength: None,
        }),
        _ => {
            warnings.push(match cut_short(trace) {
                Some(setting) => format!(
                    "no jump under this spring before the path was cut short by {setting}: its \
                     jump, landing and most tensile force are unknown (raise {setting})"
                ),
                None => match (end, min_tension(trace)) {
                    // The force has decayed to nothing along the path (a surface force of
                    // finite range): the sphere leaves, but continuously.
                    (Some(e), Some(m)) if e.state.force.abs() <= 1e-2 * m.abs() => {
                        "no jump under this spring: the path is stable under it to its end, where \
                         the force has fallen below 1 % of its most tensile (the sphere \
                         separates continuously, without a jump)"
                            .to_string()
                    }
                    _ => "no jump under this spring: the path is stable under it to its end (the \
                          sphere never separates in this model)"
                        .to_string(),
                },
            });
            None
        }
    };
    // A path cut short before the jump does not show what the cantilever would read.
    let min_force = (jump.is_some() || cut_short(trace).is_none())
        .then(|| {
            let limit = jump.as_ref().map_or(f64::INFINITY, |j| j.arclength);
            points
                .iter()
                .filter(|p| p.arclength <= limit)
                .map(|p| p.state)
                .chain(
                    trace
                        .landmarks
                        .iter()
                        .filter(|l| l.arclength <= limit)
                        .map(|l| l.state),
                )
                .min_by(|a, b| a.force.total_cmp(&b.force))
        })
        .flatten();
    let jump = jump.map(|mut j| {
        let (landing, energy, landing_arclength) = land(points, kbar, &j, area);
        if landing.is_none() {
            warnings.push(match cut_short(trace) {
                Some(setting) => format!(
                    "the jump has no stable landing within the traced path, which was cut short \
                     by {setting} (raise {setting})"
                ),
                None => "the jump has no stable landing within the traced path (Z is not beyond \
                         its end)"
                    .to_string(),
            });
        }
        j.landing = landing;
        j.energy = energy;
        j.landing_arclength = landing_arclength;
        j
    });
    SpringRun {
        kbar,
        jump,
        min_force,
        warnings,
    }
}

/// Where Z̄ = Δ + P/k̄ equals `z` inside the step from stored point `w` to the next (which
/// brackets it): bisection on the step's interpolant; the arclength and the state there.
pub(crate) fn crossing(points: &[TracePoint], w: usize, kbar: f64, z: f64) -> (f64, State) {
    let (a, b) = (&points[w], &points[w + 1]);
    let za = a.state.approach + a.state.force / kbar;
    let (mut lo, mut hi) = (a.arclength, b.arclength);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        let s = point_at(points, mid).map_or(za, |s| s.approach + s.force / kbar);
        if (s - z) * (za - z) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (hi, point_at(points, hi).unwrap_or(b.state))
}

/// Where the jump `j` lands, the energy it dissipates, and the landing's arclength where it is
/// on the path.
///
/// The energy is −∫ g dΔ along the equilibrium path from the jump to the landing, with
/// g = P − k̄(Z̄ − Δ) at the jump's Z̄, summed both ways [`jump_energy`] weighs.
fn land(
    points: &[TracePoint],
    kbar: f64,
    j: &Jump,
    step_area: &StepArea<'_>,
) -> (Option<Landing>, Option<f64>, Option<f64>) {
    let z = j.piezo;
    let p_jump = j.state.force;
    let start = points.partition_point(|p| p.arclength < j.arclength);
    // [value, gross] of g, and of P alone.
    let (mut whole, mut force) = ([0.0, 0.0], [0.0, 0.0]);
    let mut add = |w: usize, end: Option<f64>| {
        let (g, p) = (step_area(w, end, kbar, z), step_area(w, end, 0.0, z));
        for i in 0..2 {
            whole[i] += g[i];
            force[i] += p[i];
        }
    };
    // The path's own points before the first one past the jump: the jump point itself is a
    // stored point (events are), so the integral starts there.
    for w in start..points.len().saturating_sub(1) {
        let (a, b) = (&points[w], &points[w + 1]);
        let (za, zb) = (
            a.state.approach + a.state.force / kbar,
            b.state.approach + b.state.force / kbar,
        );
        let crosses = (za - z) * (zb - z) < 0.0 || (zb == z && b.arclength > j.arclength);
        if crosses && w > start && stable(kbar, a.rates) && stable(kbar, b.rates) {
            let (hi, state) = crossing(points, w, kbar, z);
            add(w, Some(hi));
            let energy = jump_energy(whole, force, (p_jump, state.force), kbar);
            return (Some(Landing::Path(state)), Some(energy), Some(hi));
        }
        add(w, None);
    }
    // Free: past the path's end (F = 0 there), out to δ = Z along F = 0, where g = k̄(δ − Z)
    // adds k̄ (δ_end − Z)²/2 and P dΔ nothing.
    match points.last() {
        Some(e) if e.state.force.abs() <= 1e-9 && z <= e.state.approach + 1e-12 => {
            let free = 0.5 * kbar * (e.state.approach - z).powi(2);
            whole = [whole[0] + free, whole[1] + free];
            let energy = jump_energy(whole, force, (p_jump, 0.0), kbar);
            let state = State {
                force: 0.0,
                contact_radius: 0.0,
                approach: z,
                meniscus_radius: None,
            };
            (Some(Landing::Free(state)), Some(energy), None)
        }
        _ => (None, None, None),
    }
}

impl SpringRun {
    /// In SI, for the spring of stiffness `stiffness` (N/m).
    pub(crate) fn si(&self, stiffness: f64, units: &MaugisUnits) -> SpringPulloff {
        let jump = self.jump.as_ref();
        let state = jump.map(|j| j.state.si(units));
        let landing = jump.and_then(|j| j.landing);
        let landing_si = landing.map(|l| l.state().si(units));
        let energy_unit = units.force * units.approach;
        SpringPulloff {
            stiffness,
            jump: state,
            piezo: jump.map(|j| units.approach_si(j.piezo)),
            at: jump.map(|j| j.at),
            landing: landing_si,
            landing_on: landing.map(|l| match l {
                Landing::Free(_) => LandingOn::Free,
                Landing::Path(_) => LandingOn::Path,
            }),
            force_drop: match (state, landing_si) {
                (Some(j), Some(l)) => Some(l.force - j.force),
                _ => None,
            },
            jump_distance: match (state, landing_si) {
                (Some(j), Some(l)) => Some(j.approach - l.approach),
                _ => None,
            },
            energy_dissipated: jump.and_then(|j| j.energy).map(|e| e * energy_unit),
            min_force: self.min_force.map(|s| units.force_si(s.force)),
            converged: jump.is_some_and(|j| j.converged),
        }
    }
}

/// A path model pulled through a spring of stiffness k̄: the same curve, with the fold condition
/// of Z̄ = Δ + P/k̄ as its indicator, so that the jump can be continued in ln k̄ by a fold curve
/// like any other fold (the parameter enters only the condition).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sprung<Mo> {
    /// The path model pulled through the spring.
    pub model: Mo,
    /// k̄ = k ℓ²/(πwR²).
    pub kbar: f64,
}

/// The indicator of a [`Sprung`] model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum JumpCondition {
    /// The fold condition of Z̄ (zero at the jump).
    Jump,
}

impl IndicatorId for JumpCondition {}

impl<Mo: PathModel<M, N>, const M: usize, const N: usize> Problem<M, N> for Sprung<Mo> {
    type Chart = Mo::Chart;
    type Indicator = JumpCondition;
    fn coordinate_names(&self) -> [&'static str; N] {
        self.model.coordinate_names()
    }
    fn residual(&self, chart: Mo::Chart, x: &SVector<f64, N>) -> SVector<f64, M> {
        self.model.residual(chart, x)
    }
    fn jacobian(&self, chart: Mo::Chart, x: &SVector<f64, N>) -> SMatrix<f64, M, N> {
        self.model.jacobian(chart, x)
    }
    fn scales(&self) -> SVector<f64, N> {
        self.model.scales()
    }
    fn indicator(&self, chart: Mo::Chart, _: JumpCondition, x: &SVector<f64, N>) -> f64 {
        combination_fold_condition(
            &self.model.jacobian(chart, x),
            &self.model.scales(),
            &z_combination(self.kbar),
        )
    }
    fn shortcuts(&self) -> Option<&dyn Shortcuts<M, N, Mo::Chart, JumpCondition>> {
        Some(self)
    }
}

/// The model's own G and dG/dx (its other shortcuts concern its own indicators, not the jump's).
impl<Mo: PathModel<M, N>, const M: usize, const N: usize> Shortcuts<M, N, Mo::Chart, JumpCondition>
    for Sprung<Mo>
{
    fn evaluate(
        &self,
        chart: Mo::Chart,
        x: &SVector<f64, N>,
    ) -> Option<(SVector<f64, M>, SMatrix<f64, M, N>)> {
        self.model.shortcuts()?.evaluate(chart, x)
    }
}

/// Z̄ = Δ + P/k̄ as a combination of the path coordinates.
pub(crate) fn z_combination(kbar: f64) -> Linear {
    Linear::plus(APPROACH, FORCE, 1.0 / kbar)
}

fn ln_kbar<Mo>(s: &Sprung<Mo>) -> f64 {
    s.kbar.ln()
}

fn at_ln_kbar<Mo: Clone>(s: &Sprung<Mo>, v: f64) -> Sprung<Mo> {
    Sprung {
        model: s.model.clone(),
        kbar: v.exp(),
    }
}

/// The lens of ln k̄ on a [`Sprung`] model.
pub(crate) type LnKbar<Mo> = FnLens<fn(&Sprung<Mo>) -> f64, fn(&Sprung<Mo>, f64) -> Sprung<Mo>>;

/// The lens of ln k̄.
pub(crate) fn ln_kbar_lens<Mo: Clone>() -> LnKbar<Mo> {
    lens(
        "ln_kbar",
        ln_kbar::<Mo> as fn(&Sprung<Mo>) -> f64,
        at_ln_kbar::<Mo> as fn(&Sprung<Mo>, f64) -> Sprung<Mo>,
    )
}

/// The locus of `model` against `sweep` at `values` (the other inputs from `base`), for a model
/// traced as one path problem, `problem` at the derived conditions: a sweep of the spring's
/// stiffness by the jump's own fold curve ([`locus`]), any other sweep point by point.
pub(crate) fn locus_or_point_by_point<
    Mo,
    P,
    const M: usize,
    const N: usize,
    const M1: usize,
    const N1: usize,
>(
    model: &Mo,
    base: &Conditions,
    sweep: Sweep,
    values: &[f64],
    settings: &Settings,
    problem: impl FnOnce(&Derived) -> Result<P, ModelError>,
) -> Result<Locus, ModelError>
where
    Mo: Model + ?Sized,
    P: PathModel<M, N> + Clone,
    for<'c> FoldCurve<'c, Sprung<P>, LnKbar<P>, M, N>:
        Problem<M1, N1, Chart = OneChart, Indicator = NoIndicator>,
{
    if sweep != Sweep::Stiffness {
        return point_by_point(model, base, sweep, values, settings);
    }
    let d = base.derive()?;
    locus(&problem(&d)?, &d, values, settings)
}

/// The jump against the spring's stiffness, `stiffness` (N/m, any order): the jump continued as
/// a fold curve in ln k̄ from the softest spring while it lies inside a chart, up to where it
/// reaches the chart's end (the meniscus model's point contact D: reported as a locus event);
/// the stiffnesses beyond, where the jump sits at a corner or at the path's end, by traced runs.
pub(crate) fn locus<Mo, const M: usize, const N: usize, const M1: usize, const N1: usize>(
    model: &Mo,
    derived: &Derived,
    stiffness: &[f64],
    settings: &Settings,
) -> Result<Locus, ModelError>
where
    Mo: PathModel<M, N> + Clone,
    for<'c> FoldCurve<'c, Sprung<Mo>, LnKbar<Mo>, M, N>:
        Problem<M1, N1, Chart = OneChart, Indicator = NoIndicator>,
{
    let units = &derived.units;
    let empty = Locus {
        requested: Vec::new(),
        continuation: Vec::new(),
        events: Vec::new(),
        warnings: Vec::new(),
        stats: Stats::default(),
        continued: true,
    };
    for (i, &k) in stiffness.iter().enumerate() {
        check_stiffness(&format!("stiffness[{i}]"), k)?;
    }
    let Some(&k_min) = stiffness.iter().min_by(|a, b| a.total_cmp(b)) else {
        return Ok(empty);
    };
    let k_max = stiffness.iter().copied().fold(k_min, f64::max);
    let (kb_min, kb_max) = (kbar(k_min, units), kbar(k_max, units));
    // The softest spring's jump on the path, with its full coordinates.
    let watched = Settings {
        record: Record::EventsOnly,
        watches: vec![Watch {
            name: "spring",
            kind: WatchKind::Fold(z_combination(kb_min)),
            terminate: true,
            direction: Direction::Rising,
        }],
        ..settings.clone()
    };
    let branch = continuation(model, &model.start(0.0)?, &watched)?;
    let mut locus = Locus {
        stats: branch.stats,
        ..empty
    };
    let first = branch
        .events
        .iter()
        .find(|e| matches!(e.source, EventSource::Watch { .. }));
    // The fold curve of the jump, where the softest one lies inside a chart.
    let inside = first.filter(|e| e.status == EventStatus::Converged);
    let covered = match inside {
        Some(e) => Some(jump_curve(
            model,
            derived,
            stiffness,
            settings,
            e,
            (kb_min, kb_max),
            &mut locus,
        )?),
        None => None,
    };
    // The requested stiffnesses on the jump's curve are in, in their order; those off it follow
    // by traced runs, and both go back into the order they were asked in.
    let traced = locus.requested.len();
    traced_points(model, derived, stiffness, covered, settings, &mut locus)?;
    let traced = locus.requested.split_off(traced);
    locus.requested = in_their_order(stiffness, units, covered, locus.requested, traced);
    if inside.is_none() && first.is_some_and(|e| e.status != EventStatus::Converged) {
        locus.warnings.push(
            "the softest spring's jump is not inside a chart (a corner or the path's end): \
             every stiffness by a traced run"
                .into(),
        );
    }
    with_plain_pulloffs(model, derived, settings, &mut locus)?;
    locus
        .continuation
        .sort_by(|a, b| a.value.total_cmp(&b.value));
    Ok(locus)
}

/// Whether ln k̄ = `p` lies on the jump's fold curve, which covers `covered` (its range of ln k̄,
/// if there is one).
fn on_curve(p: f64, covered: Option<(f64, f64)>) -> bool {
    covered.is_some_and(|(lo, hi)| !(p < lo - 1e-12 || p > hi + 1e-12))
}

/// The points of the requested `stiffness` in its order, from those on the jump's curve
/// (`on`, in that order) and those by traced runs (`traced`, likewise).
fn in_their_order(
    stiffness: &[f64],
    units: &MaugisUnits,
    covered: Option<(f64, f64)>,
    on: Vec<LocusPoint>,
    traced: Vec<LocusPoint>,
) -> Vec<LocusPoint> {
    let (mut on, mut traced) = (on.into_iter(), traced.into_iter());
    stiffness
        .iter()
        .filter_map(|&k| {
            if on_curve(kbar(k, units).ln(), covered) {
                on.next()
            } else {
                traced.next()
            }
        })
        .collect()
}

/// The jump's fold curve in ln k̄ from the softest spring's jump `e` (k̄ from `kb_min` to
/// `kb_max`), its events and a point at every requested stiffness on it (in their order) and
/// wherever its continuation landed, added to `locus`; returns the range of ln k̄ it covers.
fn jump_curve<Mo, const M: usize, const N: usize, const M1: usize, const N1: usize>(
    model: &Mo,
    derived: &Derived,
    stiffness: &[f64],
    settings: &Settings,
    e: &LocatedEvent<Mo::Chart, Mo::Indicator, N>,
    (kb_min, kb_max): (f64, f64),
    locus: &mut Locus,
) -> Result<(f64, f64), ModelError>
where
    Mo: PathModel<M, N> + Clone,
    for<'c> FoldCurve<'c, Sprung<Mo>, LnKbar<Mo>, M, N>:
        Problem<M1, N1, Chart = OneChart, Indicator = NoIndicator>,
{
    let units = &derived.units;
    let sprung = Sprung {
        model: model.clone(),
        kbar: kb_min,
    };
    let curve = FoldCurve::new(
        &sprung,
        ln_kbar_lens(),
        e.chart,
        FoldCondition::Indicator(JumpCondition::Jump),
        1.0,
        chart_ends(model, e),
    );
    let (p0, p1) = (kb_min.ln(), kb_max.ln());
    let mut accepted: Vec<SVector<f64, N1>> = vec![with_parameter(&e.x, p0)];
    if p1 > p0 {
        let (run, start) =
            along_parameter(settings, with_parameter(&e.x, p0), (p0 - 1e-12, p1), true);
        let b = continuation(&curve, &start, &run)?;
        locus.stats += b.stats;
        accepted = b.points.iter().map(|p| p.x).collect();
        for ev in b.events.iter().filter(|ev| ev.name.starts_with("jump")) {
            let (x, p) = split_parameter::<N, N1>(&ev.x);
            let kb = p.exp();
            locus.events.push(LocusEvent {
                name: ev.name,
                pulloff: LocusPulloff::Spring,
                value: kb * units.force / units.approach,
                lambda: derived.lambda,
                state: model.state(e.chart, &x).si(units),
            });
        }
    }
    let (lo, hi) = (p0, accepted.last().map_or(p0, |y| y[N]));
    let trace_place = path_trace_place(model, settings, Some((e.arclength, e.chart)))?;
    // Every requested stiffness on the curve, by Newton at its k̄.
    for &k in stiffness {
        let p = kbar(k, units).ln();
        if !on_curve(p, Some((lo, hi))) {
            continue;
        }
        let kk = bracket(&accepted, p);
        let x = fold_between(&curve, &accepted, kk, p, settings, &mut locus.stats)?;
        let state = model.state(e.chart, &x);
        locus
            .requested
            .push(continued_point(derived, k, state, trace_place));
    }
    // And where the continuation landed (but at a requested value).
    let requested: Vec<f64> = stiffness.iter().map(|&k| kbar(k, units).ln()).collect();
    for y in &accepted {
        let (x, p) = split_parameter::<N, N1>(y);
        if requested
            .iter()
            .any(|&r| (r - p).abs() <= 1e-12 * r.abs().max(1.0))
        {
            continue;
        }
        let k = p.exp() * units.force / units.approach;
        let state = model.state(e.chart, &x);
        locus
            .continuation
            .push(continued_point(derived, k, state, trace_place));
    }
    Ok((lo, hi))
}

/// The events that end the jump's curve on the chart of the jump `e`: the chart's own ends, a
/// hair before them. At the meniscus's point contact every fold condition holds whatever k, so
/// the jump's curve meets the line x = D there and would run on along it without crossing A = 0.
fn chart_ends<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    e: &LocatedEvent<Mo::Chart, Mo::Indicator, N>,
) -> Vec<Event<OneChart, NoIndicator>> {
    let scales = model.scales();
    model
        .events(e.chart)
        .iter()
        .filter_map(|ev| match (ev.kind, ev.action) {
            (EventKind::Crossing { coordinate, value }, action)
                if action != EventAction::Report =>
            {
                let side = (e.x[coordinate] - value).signum();
                Some(Event::crossing(
                    "jump reaches the end of its chart",
                    coordinate,
                    value + side * 1e-10 * scales[coordinate],
                    EventAction::Terminate,
                ))
            }
            _ => None,
        })
        .collect()
}

/// The locus points of the springs outside the jump's fold curve (`covered`: its range of
/// ln k̄), by traced runs of a batch of springs each, with the runs' warnings.
fn traced_points<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    derived: &Derived,
    stiffness: &[f64],
    covered: Option<(f64, f64)>,
    settings: &Settings,
    locus: &mut Locus,
) -> Result<(), ModelError> {
    let units = &derived.units;
    let rest: Vec<f64> = stiffness
        .iter()
        .copied()
        .filter(|&k| !on_curve(kbar(k, units).ln(), covered))
        .collect();
    for batch in rest.chunks(MAX_SPRINGS) {
        let request = PathRequest {
            settings: settings.clone(),
            start_force: 0.0,
            springs: batch.to_vec(),
            cycle: false,
        };
        let run = path_run(model, derived, &request, Record::EventsOnly, Vec::new())?;
        locus.stats += run.stats;
        // Why a spring has no jump or no landing, said once per spring.
        locus.warnings.extend(run.warnings);
        for s in run.springs {
            locus.requested.push(LocusPoint {
                value: s.stiffness,
                derived: *derived,
                pulloffs: Pulloffs::default(),
                spring: Some(s),
            });
        }
    }
    Ok(())
}

/// Both pull-offs in every point of a stiffness locus: they do not depend on the spring, so one
/// pull-off run gives them all.
fn with_plain_pulloffs<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    derived: &Derived,
    settings: &Settings,
    locus: &mut Locus,
) -> Result<(), ModelError> {
    let plain = path_run(
        model,
        derived,
        &PathRequest {
            settings: settings.clone(),
            ..PathRequest::default()
        },
        Record::EventsOnly,
        Vec::new(),
    )?;
    locus.stats += plain.stats;
    for e in locus.requested.iter_mut().chain(&mut locus.continuation) {
        e.pulloffs = plain.pulloffs;
    }
    Ok(())
}

/// Where the softest spring's jump lies on the path ("C-D"), from a traced run.
fn path_trace_place<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    settings: &Settings,
    at: Option<(f64, Mo::Chart)>,
) -> Result<JumpAt, ModelError> {
    // Points to place the jump among, none kept: no interpolant data.
    let t = super::path::trace_points(model, &recording(settings, Record::Points), 0.0, false)?;
    Ok(match at {
        Some((s, chart)) => place(&t, s, crate::continuation::Chart::name(chart)),
        None => JumpAt::Landmark("A"),
    })
}

/// A locus point of the jump at stiffness `k` from the fold curve (landing and energy are not
/// computed there: one-parameter runs give them).
fn continued_point(derived: &Derived, k: f64, state: State, at: JumpAt) -> LocusPoint {
    let units = &derived.units;
    let si = state.si(units);
    LocusPoint {
        value: k,
        derived: *derived,
        pulloffs: Pulloffs::default(),
        spring: Some(SpringPulloff {
            jump: Some(si),
            piezo: Some(si.approach + si.force / k),
            at: Some(at),
            converged: true,
            ..SpringPulloff::unknown(k)
        }),
    }
}
