//! Fitting whole measured force curves (docs/physics.md, "Fitting whole force curves"): the
//! physical parameters shared by every curve, and per curve its contact point (`z_offset`), its
//! baseline (`force_offset`) and the baseline's tilt (`baseline_slope`).
//!
//! Each measured point (Z, F) is moved into the model's frame, Z' = Z − z_offset and
//! F' = F − force_offset − baseline_slope·Z', and its residual is its signed distance to the
//! model's cycle on the same side (approach or retract) in the plane (k·Z, F), the jumps drawn
//! as vertical segments, divided by the point's σ: the orthogonal-distance residual of data
//! with noise σ in the force and σ/k in the piezo position, which stays continuous as a jump
//! moves past a point (a vertical residual would jump by the whole snap-off force there). The
//! model's curve between its traced points is the cubic Hermite interpolant in arclength of
//! the path's own points and tangents. The sign is that of F' − F(Z') on the side's staircase.
//! Derivatives with respect to the offsets come from the distance's gradient (the unit normal
//! at the foot point); with respect to the physical parameters, from central differences of
//! the residuals with the curves recomputed.

use std::cell::{Cell, RefCell};

use nalgebra::{DMatrix, DVector};

use crate::continuation::Settings;

use super::cycle::{Piece, Shape};
use super::fit::{self, Bounds, FitError, FitParameter, Fitted};
use super::{Conditions, ModelRef};

/// A parameter of one curve alone, not of the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Nuisance {
    /// The contact point: model Z = data Z − z_offset (m).
    ZOffset,
    /// The baseline: model F = data F − force_offset − baseline_slope·(model Z) (N).
    ForceOffset,
    /// The baseline's tilt (N/m).
    BaselineSlope,
}

impl Nuisance {
    /// Every one, in a fixed order.
    pub(crate) const ALL: [Nuisance; 3] = [
        Nuisance::ZOffset,
        Nuisance::ForceOffset,
        Nuisance::BaselineSlope,
    ];

    /// Its name in scenes and results.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Nuisance::ZOffset => "z_offset",
            Nuisance::ForceOffset => "force_offset",
            Nuisance::BaselineSlope => "baseline_slope",
        }
    }

    /// The one called `name`.
    pub(crate) fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|n| n.name() == name)
    }
}

/// A measured point of a force curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Measured {
    /// Z (m), increasing towards the surface.
    pub piezo: f64,
    /// F (N), compressive positive.
    pub force: f64,
    /// Whether it is on the retract (else the approach).
    pub retract: bool,
    /// Its σ in force (N), if known.
    pub sigma: Option<f64>,
}

/// One measured force curve, at one humidity.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct MeasuredCurve {
    /// RH of this curve.
    pub relative_humidity: f64,
    /// Its points in their recorded order.
    pub points: Vec<Measured>,
}

/// What to fit.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CurveFitSpec {
    /// The cantilever's stiffness k (N/m).
    pub stiffness: f64,
    /// The curves, fitted jointly.
    pub curves: Vec<MeasuredCurve>,
    /// The shared physical parameters, with their starts and bounds.
    pub parameters: Vec<(FitParameter, Bounds)>,
    /// The per-curve parameters freed, each with bounds for every curve where the scene gives
    /// them (else estimated from each curve).
    pub nuisance: Vec<(Nuisance, Option<Bounds>)>,
    /// The physical parameter whose start is estimated from the curves' adhesion (the scene
    /// gave it none): the contact angle or the surface tension, which scale w.
    pub adhesion_start: Option<FitParameter>,
}

/// The fitted values of one curve.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CurveOutcome {
    /// RH of the curve.
    pub relative_humidity: f64,
    /// Each freed per-curve parameter: its value, standard error (NaN where undetermined) and
    /// bounds.
    pub nuisance: Vec<(Nuisance, f64, f64, Bounds)>,
    /// The values of every per-curve parameter used (freed or not): z_offset, force_offset,
    /// baseline_slope.
    pub offsets: [f64; 3],
    /// The fitted model's most tensile retract force, from its free baseline (N).
    pub adhesion_force: f64,
    /// The Maugis parameter λ of the fitted values at this humidity.
    pub lambda: f64,
    /// The fitted model's cycle (for plots).
    pub curve: super::ForceCurve,
    /// The residuals of this curve's points, in their order.
    pub residuals: Vec<f64>,
    /// The trigger force the model's cycle was computed to (N).
    pub trigger_force: f64,
}

/// The result of a curve fit.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CurveFitResult {
    /// The shared physical parameters.
    pub parameters: Vec<Fitted>,
    /// Where each started (the scene's value, or estimated from the adhesion).
    pub initial: Vec<f64>,
    /// The correlation matrix of every freed parameter, physical first, then each curve's.
    pub correlation: Vec<Vec<f64>>,
    /// The names of the correlation matrix's rows.
    pub order: Vec<String>,
    /// χ².
    pub chi_square: f64,
    /// χ²/dof.
    pub reduced_chi_square: f64,
    /// n − p.
    pub degrees_of_freedom: usize,
    /// Akaike's criterion.
    pub aic: f64,
    /// Bayes' criterion.
    pub bic: f64,
    /// Whether the solver converged.
    pub converged: bool,
    /// Trust-region iterations.
    pub iterations: u64,
    /// Force-curve cycles computed.
    pub evaluations: usize,
    /// Whether the data carried σ.
    pub weighted: bool,
    /// Each curve.
    pub curves: Vec<CurveOutcome>,
    /// What the data cannot determine, bounds reached, and so on.
    pub warnings: Vec<String>,
}

impl CurveFitResult {
    /// What any fit reports: the shared parameters, the goodness of fit, every residual.
    pub(crate) fn summary(&self) -> fit::FitResult {
        fit::FitResult {
            parameters: self.parameters.clone(),
            correlation: self.correlation.clone(),
            chi_square: self.chi_square,
            reduced_chi_square: self.reduced_chi_square,
            degrees_of_freedom: self.degrees_of_freedom,
            aic: self.aic,
            bic: self.bic,
            converged: self.converged,
            iterations: self.iterations,
            evaluations: self.evaluations,
            residuals: self
                .curves
                .iter()
                .flat_map(|c| c.residuals.iter().copied())
                .collect(),
            predicted: Vec::new(),
            weighted: self.weighted,
            warnings: self.warnings.clone(),
        }
    }
}

/// The regime the Maugis parameter λ implies.
pub(crate) fn regime(lambda: f64) -> &'static str {
    if lambda > 5.0 {
        "JKR"
    } else if lambda < 0.1 {
        "DMT"
    } else {
        "Maugis-Dugdale"
    }
}

// ---------------------------------------------------------------------------------------------
// The distance from a point to a side of a cycle.

/// (Z, F, dZ/ds, dF/ds) on the Hermite interpolant of the traced path at arclength `s`.
fn at(nodes: &[[f64; 5]], s: f64) -> [f64; 4] {
    let n = nodes.len();
    if n == 1 {
        let a = nodes[0];
        return [a[1], a[2], a[3], a[4]];
    }
    let k = nodes.partition_point(|p| p[0] < s).clamp(1, n - 1);
    between(&nodes[k - 1], &nodes[k], s)
}

/// (Z, F, dZ/ds, dF/ds) at arclength `s` on the cubic Hermite interpolant between traced
/// points `a` and `b`.
fn between(a: &[f64; 5], b: &[f64; 5], s: f64) -> [f64; 4] {
    let h = b[0] - a[0];
    if !(h > 0.0) {
        return [b[1], b[2], b[3], b[4]];
    }
    let t = (s - a[0]) / h;
    let (t2, t3) = (t * t, t * t * t);
    let (h00, h10, h01, h11) = (
        2.0 * t3 - 3.0 * t2 + 1.0,
        t3 - 2.0 * t2 + t,
        -2.0 * t3 + 3.0 * t2,
        t3 - t2,
    );
    let (d00, d10, d11) = (
        (6.0 * t2 - 6.0 * t) / h,
        3.0 * t2 - 4.0 * t + 1.0,
        3.0 * t2 - 2.0 * t,
    );
    let v = |i: usize, d: usize| {
        (
            a[i] * h00 + a[d] * h * h10 + b[i] * h01 + b[d] * h * h11,
            (a[i] - b[i]) * d00 + a[d] * d10 + b[d] * d11,
        )
    };
    let (z, dz) = v(1, 3);
    let (f, df) = v(2, 4);
    [z, f, dz, df]
}

/// The staircase's force at a Z, the index of the piece that covers it, and on a path the
/// arclength and (Z, F, dZ/ds, dF/ds) there.
type Covering = (f64, usize, Option<(f64, [f64; 4])>);

/// A side of a cycle ready for distances: each piece with its range of Z.
struct Side<'a> {
    nodes: &'a [[f64; 5]],
    pieces: Vec<(Piece, f64, f64)>,
    /// Z at the start and the end of each path piece (NaN for the others).
    ends: Vec<(f64, f64)>,
}

impl<'a> Side<'a> {
    fn new(shape: &'a Shape, side: usize) -> Self {
        let nodes = &shape.nodes[..];
        let pieces = shape.sides[side]
            .iter()
            .map(|p| match *p {
                Piece::Path { from, to } => {
                    let (za, zb) = (at(nodes, from)[0], at(nodes, to)[0]);
                    (*p, za.min(zb), za.max(zb))
                }
                Piece::Ray { to, .. } => (*p, f64::NEG_INFINITY, to),
                Piece::Jump { piezo, .. } => (*p, piezo, piezo),
            })
            .collect();
        let ends = shape.sides[side]
            .iter()
            .map(|p| match *p {
                Piece::Path { from, to } => (at(nodes, from)[0], at(nodes, to)[0]),
                _ => (f64::NAN, f64::NAN),
            })
            .collect();
        Self {
            nodes,
            pieces,
            ends,
        }
    }

    /// The force of the side's staircase at `z` where a piece that is not a jump covers it,
    /// with the piece's index and, on a path, the arclength there.
    fn force_at(&self, z: f64) -> Option<Covering> {
        self.pieces
            .iter()
            .enumerate()
            .find_map(|(i, &(p, lo, hi))| {
                if !(lo <= z && z <= hi) {
                    return None;
                }
                match p {
                    Piece::Path { from, to } => {
                        let (s, v) = self.path_at_z(i, (from, to), z);
                        Some((v[1], i, Some((s, v))))
                    }
                    Piece::Ray { force, .. } => Some((force, i, None)),
                    Piece::Jump { .. } => None,
                }
            })
    }

    /// The arclength in path piece `i` ([from, to]) where its Z is `z` (Z is monotone on
    /// it), and (Z, F, dZ/ds, dF/ds) there.
    fn path_at_z(&self, i: usize, (from, to): (f64, f64), z: f64) -> (f64, [f64; 4]) {
        let nodes = self.nodes;
        let (z_from, z_to) = self.ends[i];
        // The traced points inside the piece, to bracket z between two of them.
        let i0 = nodes.partition_point(|p| p[0] <= from);
        let i1 = nodes.partition_point(|p| p[0] < to).max(i0);
        let rising = z_to >= z_from;
        let inner = &nodes[i0..i1];
        let j = inner.partition_point(|p| if rising { p[1] <= z } else { p[1] >= z });
        let (mut a, mut za) = (from, z_from - z);
        let (mut b, mut zb) = (to, z_to - z);
        if j > 0 {
            (a, za) = (inner[j - 1][0], inner[j - 1][1] - z);
        }
        if j < inner.len() {
            (b, zb) = (inner[j][0], inner[j][1] - z);
        }
        // One step of the path holds [a, b]: its two traced points.
        let n = nodes.len();
        let k = (i0 + j).clamp(1, n.max(2) - 1).min(n - 1);
        let (na, nb) = if n == 1 {
            (&nodes[0], &nodes[0])
        } else {
            (&nodes[k - 1], &nodes[k])
        };
        let eval = |s: f64| between(na, nb, s);
        // Newton from the secant, safeguarded by bisection.
        let mut s = if zb != za {
            (a + (b - a) * (za / (za - zb))).clamp(a.min(b), a.max(b))
        } else {
            0.5 * (a + b)
        };
        let width = (b - a).abs();
        let mut v = eval(s);
        for _ in 0..40 {
            let g = v[0] - z;
            if g == 0.0 {
                break;
            }
            if (g > 0.0) == (za > 0.0) {
                (a, za) = (s, g);
            } else {
                (b, zb) = (s, g);
            }
            let newton = s - g / v[2];
            let next = if newton > a.min(b) && newton < a.max(b) {
                newton
            } else {
                0.5 * (a + b)
            };
            let done = (next - s).abs() <= 1e-13 * width;
            s = next;
            v = eval(s);
            if done {
                break;
            }
        }
        let _ = zb;
        (s, v)
    }

    /// The nearest point of path piece [from, to] to (z, f) in the plane (k·Z, F): its
    /// distance and the unit direction from it to the point (or the curve's upward normal
    /// where the point is on it), in (k·Z, F).
    fn path_foot(
        &self,
        (i, from, to): (usize, f64, f64),
        (lo, hi): (f64, f64),
        start: Option<(f64, [f64; 4])>,
        (k, z, f): (f64, f64, f64),
    ) -> (f64, [f64; 2]) {
        let nodes = self.nodes;
        let (mut s, mut v) = if let Some(start) = start {
            start
        } else if z <= lo || z >= hi {
            let (zf, zt) = self.ends[i];
            let s = if (z - zf).abs() <= (z - zt).abs() {
                from
            } else {
                to
            };
            (s, at(nodes, s))
        } else {
            self.path_at_z(i, (from, to), z)
        };
        for _ in 0..8 {
            let (dx, dy) = (k * (v[0] - z), v[1] - f);
            let (tx, ty) = (k * v[2], v[3]);
            let den = tx * tx + ty * ty;
            if !(den > 0.0) {
                break;
            }
            let next = (s - (dx * tx + dy * ty) / den).clamp(from, to);
            let done = (next - s).abs() <= 1e-12 * (to - from).abs().max(f64::MIN_POSITIVE);
            s = next;
            v = at(nodes, s);
            if done {
                break;
            }
        }
        let (dx, dy) = (k * (z - v[0]), f - v[1]);
        let d = (dx * dx + dy * dy).sqrt();
        let (tx, ty) = (k * v[2], v[3]);
        let t = (tx * tx + ty * ty).sqrt();
        let interior = s > from && s < to;
        // On the curve, or its foot inside the piece: the normal, pointing to larger F.
        let normal = if t > 0.0 {
            let sign = if tx >= 0.0 { 1.0 } else { -1.0 };
            [-ty / t * sign, tx / t * sign]
        } else {
            [0.0, 1.0]
        };
        if interior || !(d > 0.0) {
            let side = if dx * normal[0] + dy * normal[1] >= 0.0 {
                1.0
            } else {
                -1.0
            };
            // The direction from the foot is ± the normal there.
            (d, [normal[0] * side, normal[1] * side])
        } else {
            (d, [dx / d, dy / d])
        }
    }

    /// The signed distance of (z, f) to this side in (k·Z, F) (N), and its gradient with
    /// respect to (Z, F) of the point.
    fn distance(&self, k: f64, z: f64, f: f64) -> (f64, [f64; 2]) {
        let mut best = (f64::INFINITY, [0.0, 1.0]);
        // The vertical residual bounds the distance from above.
        let graph = self.force_at(z);
        for (i, &(p, lo, hi)) in self.pieces.iter().enumerate() {
            let gap = if z < lo {
                lo - z
            } else if z > hi {
                z - hi
            } else {
                0.0
            };
            if k * gap >= best.0 {
                continue;
            }
            let candidate = match p {
                Piece::Path { from, to } => {
                    let start = graph.and_then(|(_, j, s)| if j == i { s } else { None });
                    self.path_foot((i, from, to), (lo, hi), start, (k, z, f))
                }
                Piece::Ray { to, force } => {
                    let dx = if z > to { k * (z - to) } else { 0.0 };
                    let dy = f - force;
                    let d = (dx * dx + dy * dy).sqrt();
                    if dx > 0.0 {
                        (d, [dx / d, dy / d])
                    } else {
                        (d, [0.0, if dy >= 0.0 { 1.0 } else { -1.0 }])
                    }
                }
                Piece::Jump { piezo, from, to } => {
                    let (a, b) = (from.min(to), from.max(to));
                    let dy = if f < a {
                        f - a
                    } else if f > b {
                        f - b
                    } else {
                        0.0
                    };
                    let dx = k * (z - piezo);
                    let d = (dx * dx + dy * dy).sqrt();
                    if d > 0.0 {
                        (d, [dx / d, dy / d])
                    } else {
                        (0.0, [1.0, 0.0])
                    }
                }
            };
            if candidate.0 < best.0 {
                best = candidate;
            }
        }
        let (d, dir) = best;
        // The sign: above or below the side's staircase at z (beyond its ends, the direction
        // from the nearest point decides).
        let sign = match graph {
            Some((g, _, _)) if f != g => (f - g).signum(),
            _ => {
                if dir[1] >= 0.0 {
                    1.0
                } else {
                    -1.0
                }
            }
        };
        // d(sign·d)/d(point) = sign·dir, in (k·Z, F); in (Z, F): ×k for Z.
        (sign * d, [sign * dir[0] * k, sign * dir[1]])
    }
}

/// The force of the model's cycle `shape` at model-frame piezo position `z` on the approach
/// (`retract` false) or the retract, where the side's staircase covers `z` (not at a jump).
pub(crate) fn model_force(shape: &Shape, retract: bool, z: f64) -> Option<f64> {
    Side::new(shape, usize::from(retract))
        .force_at(z)
        .map(|t| t.0)
}

// ---------------------------------------------------------------------------------------------
// The least-squares problem.

/// Each curve's model cycle at the physical parameters.
struct Model<'a> {
    model: &'a ModelRef,
    base: &'a Conditions,
    settings: &'a Settings,
    spec: &'a CurveFitSpec,
    triggers: Vec<f64>,
    evaluations: Cell<usize>,
}

impl Model<'_> {
    /// The cycle of curve `c` at physical parameters `values`.
    fn cycle(
        &self,
        c: usize,
        values: &[(FitParameter, f64)],
    ) -> Result<super::ForceCurve, FitError> {
        let rh = self.spec.curves[c].relative_humidity;
        let mut conditions = *self.base;
        conditions.relative_humidity = rh;
        let mut model = self.model.clone();
        for &(p, v) in values {
            p.apply(&mut conditions, &mut model, v)?;
        }
        super::interrupt::poll().map_err(|e| FitError::Solver(e.to_string()))?;
        self.evaluations.set(self.evaluations.get() + 1);
        let fail = |source: super::ModelError| FitError::Model {
            sweep: "relative_humidity",
            at: rh,
            parameters: fit::describe(values),
            source: Box::new(source),
        };
        let mut run = model
            .force_curve(
                &conditions,
                &[self.spec.stiffness],
                Some(self.triggers[c]),
                self.settings,
            )
            .map_err(fail)?;
        let curve = run.force_curves.pop().ok_or_else(|| {
            fail(super::ModelError::Unsupported(
                "no force curve at these conditions".into(),
            ))
        })?;
        if curve.shape.nodes.is_empty() {
            return Err(fail(super::ModelError::Unsupported(
                "the force curve has no traced path".into(),
            )));
        }
        Ok(curve)
    }
}

/// The continuation's largest step for the cycles of a curve fit: with it the Hermite
/// interpolant of the traced path lies within about 1e-9 of the force scale of the curve
/// (against JKR's closed form), where the default step's lies within 5e-6.
const CURVE_DS_MAX: f64 = 0.02;

/// `settings` with the step no longer than [`CURVE_DS_MAX`].
pub(crate) fn curve_settings(settings: &Settings) -> Settings {
    let ds_max = settings.ds_max.min(CURVE_DS_MAX);
    Settings {
        ds_max,
        ds: settings.ds.min(ds_max),
        ds_min: settings.ds_min.min(ds_max),
        ..settings.clone()
    }
}

/// The layout of the parameter vector: the physical ones, then each curve's freed offsets.
struct Layout {
    physical: usize,
    freed: Vec<Nuisance>,
    /// Each curve's values of every offset (z_offset, force_offset, baseline_slope) when not
    /// freed.
    fixed: Vec<[f64; 3]>,
    bounds: Vec<Bounds>,
}

impl Layout {
    fn offsets(&self, c: usize, beta: &[f64]) -> [f64; 3] {
        let mut o = self.fixed[c];
        for (j, n) in self.freed.iter().enumerate() {
            o[*n as usize] = beta[self.physical + c * self.freed.len() + j];
        }
        o
    }
}

/// The residuals of curve `c` (offsets `o`) to its model `shape`, each divided by `sigma ·
/// scale`, and their gradients with respect to the point's (Z', F') in the model's frame, with
/// Z' for each point.
fn curve_residuals(
    spec: &CurveFitSpec,
    c: usize,
    shape: &Shape,
    o: [f64; 3],
    scale: f64,
) -> Result<Vec<(f64, [f64; 2], f64)>, FitError> {
    let sides = [Side::new(shape, 0), Side::new(shape, 1)];
    let k = spec.stiffness;
    let points = &spec.curves[c].points;
    let mut out = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        // A stop asked by the caller ends the fit within a few thousand points.
        if i % 4096 == 4095 {
            super::interrupt::poll().map_err(|e| FitError::Solver(e.to_string()))?;
        }
        let z = p.piezo - o[0];
        let f = p.force - o[1] - o[2] * z;
        let (d, g) = sides[usize::from(p.retract)].distance(k, z, f);
        let w = 1.0 / (p.sigma.unwrap_or(1.0) * scale);
        out.push((d * w, [g[0] * w, g[1] * w], z));
    }
    Ok(out)
}

/// The cycles and each curve's residuals (with their gradients and Z') at β, scale.
struct Memo {
    beta: Vec<f64>,
    scale: f64,
    shapes: Vec<super::ForceCurve>,
    residuals: Vec<Vec<(f64, [f64; 2], f64)>>,
}

struct Problem<'a> {
    model: Model<'a>,
    layout: Layout,
    scale: f64,
    n: usize,
    /// The last β whose cycles and residuals were computed (at the residual scale `scale`), and
    /// those: the trust region asks the cost and then the Jacobian at the same point.
    memo: RefCell<Option<Memo>>,
}

impl Problem<'_> {
    fn beta(&self, q: &[f64]) -> Vec<f64> {
        self.layout
            .bounds
            .iter()
            .zip(q)
            .map(|(b, &qi)| b.at(qi))
            .collect()
    }

    fn physical(&self, beta: &[f64]) -> Vec<(FitParameter, f64)> {
        self.model
            .spec
            .parameters
            .iter()
            .zip(beta)
            .map(|(&(p, _), &v)| (p, v))
            .collect()
    }

    fn shapes(&self, beta: &[f64]) -> Result<Vec<super::ForceCurve>, FitError> {
        let values = self.physical(beta);
        (0..self.model.spec.curves.len())
            .map(|c| self.model.cycle(c, &values))
            .collect()
    }

    /// The cycles at β, from the memo when β was the last point asked.
    fn memo_shapes(&self, beta: &[f64]) -> Result<Vec<super::ForceCurve>, FitError> {
        Ok(self.memo_at(beta)?.shapes.clone())
    }

    /// The memo at β (cycles and residuals), filled unless it holds β already.
    fn memo_at(&self, beta: &[f64]) -> Result<std::cell::Ref<'_, Memo>, FitError> {
        let held = |m: &Option<Memo>| {
            m.as_ref()
                .is_some_and(|m| m.beta == beta && m.scale == self.scale)
        };
        if !held(&self.memo.borrow()) {
            self.fill_memo(beta)?;
        }
        std::cell::Ref::filter_map(self.memo.borrow(), Option::as_ref)
            .map_err(|_| FitError::Solver("the cycles at the point were not kept".into()))
    }

    /// The memo filled at β: each curve's cycle and residuals.
    fn fill_memo(&self, beta: &[f64]) -> Result<(), FitError> {
        let shapes = self.shapes(beta)?;
        let residuals = shapes
            .iter()
            .enumerate()
            .map(|(c, curve)| {
                let o = self.layout.offsets(c, beta);
                curve_residuals(self.model.spec, c, &curve.shape, o, self.scale)
            })
            .collect::<Result<_, _>>()?;
        *self.memo.borrow_mut() = Some(Memo {
            beta: beta.to_vec(),
            scale: self.scale,
            shapes,
            residuals,
        });
        Ok(())
    }

    /// Residuals at β and, if `jacobian`, ∂r/∂β.
    fn at_beta(
        &self,
        beta: &[f64],
        jacobian: bool,
    ) -> Result<(DVector<f64>, Option<DMatrix<f64>>), FitError> {
        let spec = self.model.spec;
        let lay = &self.layout;
        let memo = self.memo_at(beta)?;
        let all = &memo.residuals;
        let mut r = DVector::zeros(self.n);
        let mut jac = jacobian.then(|| DMatrix::zeros(self.n, beta.len()));
        let mut row = 0;
        for (c, res) in all.iter().enumerate() {
            let o = lay.offsets(c, beta);
            for (i, (ri, g, z)) in res.iter().enumerate() {
                r[row + i] = *ri;
                if let Some(j) = jac.as_mut() {
                    for (m, n) in lay.freed.iter().enumerate() {
                        // Z' = Z − z_off, F' = F − f_off − slope·Z'.
                        let col = lay.physical + c * lay.freed.len() + m;
                        j[(row + i, col)] = match n {
                            Nuisance::ZOffset => -g[0] + o[2] * g[1],
                            Nuisance::ForceOffset => -g[1],
                            Nuisance::BaselineSlope => -z * g[1],
                        };
                    }
                }
            }
            row += res.len();
        }
        if let Some(j) = jac.as_mut() {
            // The physical parameters: forward differences from the residuals at β, the curves
            // recomputed (one cycle per curve and parameter; the step, 1e-5 of the value, keeps
            // the truncation error near 1e-5 of the derivative, which the Gauss–Newton model
            // and the standard errors both bear).
            for p in 0..lay.physical {
                let b = beta[p];
                let h = 1e-5 * b.abs().max(1e-300);
                let mut shifted = beta.to_vec();
                shifted[p] = b + h;
                let width = shifted[p] - b;
                let shapes = self.shapes(&shifted)?;
                let mut i = 0;
                for (c, curve) in shapes.iter().enumerate() {
                    let o = lay.offsets(c, &shifted);
                    for t in curve_residuals(spec, c, &curve.shape, o, self.scale)? {
                        j[(i, p)] = (t.0 - r[i]) / width;
                        i += 1;
                    }
                }
            }
        }
        Ok((r, jac))
    }
}

impl fit::Objective for Problem<'_> {
    fn evaluate(
        &self,
        q: &[f64],
        jacobian: bool,
    ) -> Result<(DVector<f64>, Option<DMatrix<f64>>), FitError> {
        let beta = self.beta(q);
        let (r, jac) = self.at_beta(&beta, jacobian)?;
        let jac = jac.map(|mut j| {
            for (c, (b, &qc)) in self.layout.bounds.iter().zip(q).enumerate() {
                let d = b.slope(qc);
                for i in 0..j.nrows() {
                    j[(i, c)] *= d;
                }
            }
            j
        });
        Ok((r, jac))
    }
}

// ---------------------------------------------------------------------------------------------
// Starting values from the curve itself.

/// What a curve shows without a model: its baseline (intercept and slope in data Z, from the
/// far part of the approach), the scatter about it, and its most compressive point.
pub(crate) struct Looks {
    /// Intercept and slope of the baseline in data Z.
    pub baseline: (f64, f64),
    /// The RMS scatter about it.
    pub noise: f64,
    /// Z and the force above the baseline of the most compressive point.
    pub top: (f64, f64),
}

pub(crate) fn looks(curve: &MeasuredCurve, tilt: bool) -> Looks {
    let approach: Vec<&Measured> = curve.points.iter().filter(|p| !p.retract).collect();
    let (zmin, zmax) = approach
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.piezo), b.max(p.piezo))
        });
    let cut = zmin + 0.3 * (zmax - zmin);
    let far: Vec<(f64, f64)> = approach
        .iter()
        .filter(|p| p.piezo <= cut)
        .map(|p| (p.piezo, p.force))
        .collect();
    let n = far.len().max(1) as f64;
    let (mz, mf) = far
        .iter()
        .fold((0.0, 0.0), |(a, b), (z, f)| (a + z / n, b + f / n));
    let (szz, szf) = far.iter().fold((0.0, 0.0), |(a, b), (z, f)| {
        (a + (z - mz) * (z - mz), b + (z - mz) * (f - mf))
    });
    let slope = if tilt && szz > 0.0 { szf / szz } else { 0.0 };
    let intercept = mf - slope * mz;
    let noise = (far
        .iter()
        .map(|(z, f)| (f - intercept - slope * z).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let top = curve
        .points
        .iter()
        .map(|p| (p.piezo, p.force - intercept - slope * p.piezo))
        .fold(
            (f64::NAN, f64::NEG_INFINITY),
            |a, b| if b.1 > a.1 { b } else { a },
        );
    Looks {
        baseline: (intercept, slope),
        noise,
        top,
    }
}

/// The arclength on the approach's last path piece (the contact, up to the trigger) where the
/// force is `f`, and Z there; `None` where no such piece holds it.
fn approach_z_at_force(shape: &Shape, f: f64) -> Option<f64> {
    let (from, to) = shape.sides[0].iter().rev().find_map(|p| match *p {
        Piece::Path { from, to } if to > from => Some((from, to)),
        _ => None,
    })?;
    let nodes = &shape.nodes[..];
    let g = |s: f64| at(nodes, s)[1] - f;
    let (ga, gb) = (g(from), g(to));
    if ga * gb > 0.0 {
        return None;
    }
    let (s, _) =
        crate::continuation::brent_root(|s| Ok::<f64, ()>(g(s)), from, to, ga, gb, 0.0, 100)
            .ok()?;
    Some(at(nodes, s)[0])
}

/// Bounds for an offset not bounded by the scene: around the data, wide enough for any
/// sensible value.
fn default_bounds(n: Nuisance, curve: &MeasuredCurve, initial: f64) -> Bounds {
    let (zlo, zhi, flo, fhi) = curve.points.iter().fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |(a, b, c, d), p| {
            (
                a.min(p.piezo),
                b.max(p.piezo),
                c.min(p.force),
                d.max(p.force),
            )
        },
    );
    let (zs, fs) = (
        (zhi - zlo).max(f64::MIN_POSITIVE),
        (fhi - flo).max(f64::MIN_POSITIVE),
    );
    let (min, max) = match n {
        Nuisance::ZOffset => (zlo - zs, zhi + zs),
        Nuisance::ForceOffset => (flo - fs, fhi + fs),
        Nuisance::BaselineSlope => (-10.0 * fs / zs, 10.0 * fs / zs),
    };
    let min = min.min(initial - 0.1 * (max - min));
    let max = max.max(initial + 0.1 * (max - min));
    Bounds { initial, min, max }
}

/// Each curve's trigger force: a quarter of its force span above its most compressive point
/// (from its baseline), so that the model's cycle covers the data.
fn triggers(spec: &CurveFitSpec, tilt: bool) -> Vec<f64> {
    spec.curves
        .iter()
        .map(|curve| {
            let l = looks(curve, tilt);
            let bottom = curve
                .points
                .iter()
                .map(|p| p.force - l.baseline.0 - l.baseline.1 * p.piezo)
                .fold(f64::INFINITY, f64::min);
            l.top.1 + 0.25 * (l.top.1 - bottom).max(0.0)
        })
        .collect()
}

/// Each curve's offsets' starts (z_offset, force_offset, baseline_slope) and the largest
/// scatter of a far approach about its baseline: the baseline from the far approach, the
/// contact point where the model's approach at the starting parameters `values0` reaches the
/// curve's most compressive force.
fn starts(
    probe: &Model<'_>,
    freed: &[Nuisance],
    tilt: bool,
    values0: &[(FitParameter, f64)],
) -> Result<(Vec<[f64; 3]>, f64), FitError> {
    let mut starts = Vec::new();
    let mut noise = 0.0f64;
    for (c, curve) in probe.spec.curves.iter().enumerate() {
        let l = looks(curve, tilt);
        // The scatter about the far approach's own straight line, tilted or not.
        noise = noise.max(looks(curve, true).noise);
        let mut z_off = 0.0;
        if freed.contains(&Nuisance::ZOffset) {
            let shape = probe.cycle(c, values0)?.shape;
            if let Some(zm) = approach_z_at_force(&shape, l.top.1) {
                z_off = l.top.0 - zm;
            }
        }
        // The baseline in the model's frame: F = b0 + b1·Z = f_off + slope·(Z − z_off).
        starts.push([z_off, l.baseline.0 + l.baseline.1 * z_off, l.baseline.1]);
    }
    Ok((starts, noise))
}

/// `values0` with the parameter of `adhesion_start` moved so that the model's adhesion at the
/// starting values matches the curves' (the median over curves of the retract's most tensile
/// force from the far approach's baseline): the adhesion scales with w = 2γ cos θ, so γ (or
/// cos θ) is scaled by the ratio, twice (the models are not exactly linear in w), within the
/// parameter's bounds.
fn adhesion_start(
    probe: &Model<'_>,
    mut values0: Vec<(FitParameter, f64)>,
    tilt: bool,
) -> Result<Vec<(FitParameter, f64)>, FitError> {
    let spec = probe.spec;
    let Some(which) = spec.adhesion_start else {
        return Ok(values0);
    };
    let Some(j) = values0.iter().position(|(p, _)| *p == which) else {
        return Ok(values0);
    };
    let b = spec.parameters[j].1;
    let mut measured: Vec<f64> = spec
        .curves
        .iter()
        .map(|c| {
            let l = looks(c, tilt);
            c.points
                .iter()
                .filter(|p| p.retract)
                .map(|p| p.force - l.baseline.0 - l.baseline.1 * p.piezo)
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    measured.sort_by(f64::total_cmp);
    let target = measured[measured.len() / 2];
    if !(target < 0.0) {
        return Ok(values0);
    }
    let c = spec.curves.len() / 2;
    let inset = 1e-3 * (b.max - b.min);
    for _ in 0..2 {
        let model = probe.cycle(c, &values0)?.adhesion_force;
        if !(model < 0.0) {
            break;
        }
        let ratio = target / model;
        let v = values0[j].1;
        let next = match which {
            FitParameter::ContactAngle => {
                let cos = (v.to_radians().cos() * ratio).clamp(-1.0, 1.0);
                cos.acos().to_degrees()
            }
            _ => v * ratio,
        };
        values0[j].1 = next.clamp(b.min + inset, b.max - inset);
    }
    Ok(values0)
}

/// The bounds of every parameter: the physical ones', then each curve's freed offsets', a
/// start `starts` moved inside bounds the scene gives, or bounds set around the curve.
fn all_bounds(
    spec: &CurveFitSpec,
    values0: &[(FitParameter, f64)],
    starts: &[[f64; 3]],
) -> Vec<Bounds> {
    let mut bounds: Vec<Bounds> = spec
        .parameters
        .iter()
        .zip(values0)
        .map(|((_, b), (_, v))| Bounds { initial: *v, ..*b })
        .collect();
    for (c, curve) in spec.curves.iter().enumerate() {
        for (n, given) in &spec.nuisance {
            let start = starts[c][*n as usize];
            bounds.push(match given {
                Some(b) => {
                    let inset = 1e-3 * (b.max - b.min);
                    Bounds {
                        initial: if b.min < b.initial && b.initial < b.max {
                            b.initial
                        } else {
                            start.clamp(b.min + inset, b.max - inset)
                        },
                        ..*b
                    }
                }
                None => default_bounds(*n, curve, start),
            });
        }
    }
    bounds
}

/// Each curve's outcome at the optimum β: its offsets with their standard errors `errors` and
/// bounds, its residuals `r` (in units of σ, or N), the fitted cycle, its adhesion and λ.
fn outcomes(
    unscaled: &Problem<'_>,
    beta: &[f64],
    (r, errors, bounds): (&DVector<f64>, &[f64], &[Bounds]),
    values: &[(FitParameter, f64)],
) -> Result<Vec<CurveOutcome>, FitError> {
    let spec = unscaled.model.spec;
    let (model, base) = (unscaled.model.model, unscaled.model.base);
    let shapes = unscaled.memo_shapes(beta)?;
    let mut curves = Vec::new();
    let mut row = 0;
    let lay = &unscaled.layout;
    for (c, (curve, fc)) in spec.curves.iter().zip(shapes).enumerate() {
        let offsets = lay.offsets(c, beta);
        let residuals: Vec<f64> = r
            .iter()
            .skip(row)
            .take(curve.points.len())
            .copied()
            .collect();
        row += curve.points.len();
        let nuisance = lay
            .freed
            .iter()
            .enumerate()
            .map(|(m, nu)| {
                let i = lay.physical + c * lay.freed.len() + m;
                (*nu, beta[i], errors[i], bounds[i])
            })
            .collect();
        let mut conditions = *base;
        conditions.relative_humidity = curve.relative_humidity;
        let mut m = model.clone();
        for &(p, v) in values {
            p.apply(&mut conditions, &mut m, v)?;
        }
        let lambda = conditions.derive().map_or(f64::NAN, |d| d.lambda);
        curves.push(CurveOutcome {
            relative_humidity: curve.relative_humidity,
            nuisance,
            offsets,
            adhesion_force: fc.adhesion_force,
            lambda,
            trigger_force: unscaled.model.triggers[c],
            curve: fc,
            residuals,
        });
    }
    Ok(curves)
}

/// Each curve's offsets as the residuals use them: the starts of those freed (the solver's
/// values replace them), zero for the others.
fn held(starts: &[[f64; 3]], freed: &[Nuisance]) -> Vec<[f64; 3]> {
    starts
        .iter()
        .map(|s| {
            let mut o = [0.0; 3];
            for n in freed {
                o[*n as usize] = s[*n as usize];
            }
            o
        })
        .collect()
}

/// What unweighted residuals are divided by, so that the solver's tolerances are relative: the
/// far approaches' scatter `noise`, at least 1e-6 of the largest force.
fn residual_scale(spec: &CurveFitSpec, noise: f64) -> f64 {
    let largest = spec
        .curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.force.abs()))
        .fold(0.0, f64::max);
    noise.max(largest * 1e-6).max(f64::MIN_POSITIVE)
}

/// How many of the points with the most weight in a parameter's information are counted.
const FEW_POINTS: usize = 10;

/// A warning for each parameter with a standard error whose information (Σᵢ Jᵢⱼ²) comes more
/// than half from [`FEW_POINTS`] points: the points at a jump's tip, where the model's curve
/// turns sharply (the snap-off under a soft cantilever). There the estimate is not the regular
/// least-squares one its standard error assumes.
fn concentrated(names: &[String], errors: &[f64], jac: &DMatrix<f64>, warnings: &mut Vec<String>) {
    for (j, name) in names.iter().enumerate() {
        if !errors[j].is_finite() {
            continue;
        }
        let mut info: Vec<f64> = jac.column(j).iter().map(|v| v * v).collect();
        let total: f64 = info.iter().sum();
        info.sort_by(|a, b| b.total_cmp(a));
        let few: f64 = info.iter().take(FEW_POINTS).sum();
        if total > 0.0 && few > 0.5 * total {
            warnings.push(format!(
                "{name}: {:.0} % of what the data say about it comes from {FEW_POINTS} points \
                 (at a jump's tip, where the model's curve turns sharply), so its standard error \
                 is a local estimate that may understate the uncertainty: more points near the \
                 jump, or a stiffer cantilever, make it regular",
                100.0 * few / total
            ));
        }
    }
}

/// A warning where an unweighted fit's RMS distance `rms` (N) is more than 3 times the far
/// approaches' scatter about their baselines `noise` (N): the model misses the curve, and the
/// standard errors, scaled by the residuals, describe the misfit rather than the noise.
fn misfit(spec: &CurveFitSpec, rms: f64, noise: f64, warnings: &mut Vec<String>) {
    // Noise-free data have no scatter: a thousandth of a percent of the force span stands in
    // for it.
    let span = spec
        .curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.force))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), f| {
            (a.min(f), b.max(f))
        });
    let noise = noise.max(1e-5 * (span.1 - span.0));
    if noise > 0.0 && rms > 3.0 * noise {
        warnings.push(format!(
            "the model misses the curve: its RMS distance from the points, {} N, is {} times the \
             scatter of the far approach about its baseline ({} N); the standard errors, scaled \
             by the residuals, then describe the misfit, not the noise (a tilted baseline: free \
             baseline_slope; or another model)",
            fit::three_digits(rms),
            fit::number(
                format!("{:.2e}", rms / noise)
                    .parse()
                    .unwrap_or(rms / noise)
            ),
            fit::three_digits(noise),
        ));
    }
}

/// A warning where E or R is fitted and the fitted contact, at the top of a curve, is more than
/// 100 times stiffer than the cantilever: the curve's slope there is the cantilever's own.
fn stiff_contact(spec: &CurveFitSpec, curves: &[CurveOutcome], warnings: &mut Vec<String>) {
    let elastic = spec
        .parameters
        .iter()
        .any(|(p, _)| matches!(p, FitParameter::YoungsModulus | FitParameter::Radius));
    if !elastic {
        return;
    }
    let k = spec.stiffness;
    // At the trigger (the path's first point): dF/dδ with dδ/ds = dZ/ds − (dF/ds)/k; a dδ/ds
    // lost in the rounding of dZ/ds is a contact stiffer than a millionfold the cantilever.
    let stiffest = curves
        .iter()
        .filter_map(|c| {
            let v = c.curve.shape.nodes.first()?;
            let d_delta = v[3] - v[4] / k;
            if d_delta.abs() <= 1e-6 * v[3].abs() {
                Some(f64::INFINITY)
            } else {
                Some(v[4] / d_delta).filter(|kc| *kc > 0.0)
            }
        })
        .fold(0.0, f64::max);
    if stiffest > 100.0 * k {
        warnings.push(format!(
            "the fitted contact is {} times stiffer than the cantilever at the top of the curve \
             ({} N/m against k = {} N/m): the curve's slope there is the cantilever's, so \
             youngs_modulus and radius are told only by the adhesion and the jumps, if at all",
            if stiffest.is_finite() {
                fit::number(
                    format!("{:.2e}", stiffest / k)
                        .parse()
                        .unwrap_or(stiffest / k),
                )
            } else {
                "more than 1e6".to_string()
            },
            if stiffest.is_finite() {
                fit::three_digits(stiffest)
            } else {
                "above 1e6 k".to_string()
            },
            fit::number(k)
        ));
    }
}

/// The names of every fitted parameter: the physical ones, then each curve's offsets (with
/// the curve's humidity when there are several).
fn parameter_names(spec: &CurveFitSpec, freed: &[Nuisance]) -> Vec<String> {
    let physical = spec.parameters.iter().map(|(p, _)| p.name().to_string());
    let offsets = spec.curves.iter().flat_map(|c| {
        freed.iter().map(move |nu| {
            if spec.curves.len() == 1 {
                nu.name().to_string()
            } else {
                format!("{} (RH = {})", nu.name(), fit::number(c.relative_humidity))
            }
        })
    });
    physical.chain(offsets).collect()
}

/// The size of the data in residual units, ‖F/σ‖ (what the computing precision is relative
/// to).
fn data_size(spec: &CurveFitSpec) -> f64 {
    spec.curves
        .iter()
        .flat_map(|c| {
            c.points
                .iter()
                .map(|p| (p.force / p.sigma.unwrap_or(1.0)).powi(2))
        })
        .sum::<f64>()
        .sqrt()
}

/// The points n and the fitted parameters p (the physical ones and `freed` offsets per curve);
/// an error unless 0 < p ≤ n.
fn counts(spec: &CurveFitSpec, freed: usize) -> Result<(usize, usize), FitError> {
    let n: usize = spec.curves.iter().map(|c| c.points.len()).sum();
    let p = spec.parameters.len() + freed * spec.curves.len();
    if n < p || p == 0 {
        return Err(FitError::TooFewPoints {
            points: n,
            parameters: p,
        });
    }
    Ok((n, p))
}

/// Fits `model` (the other inputs from `base`) to the measured curves of `spec`.
pub(crate) fn fit_curves(
    model: &ModelRef,
    base: &Conditions,
    spec: &CurveFitSpec,
    settings: &Settings,
) -> Result<CurveFitResult, FitError> {
    let settings = &curve_settings(settings);
    let freed: Vec<Nuisance> = spec.nuisance.iter().map(|(n, _)| *n).collect();
    let tilt = freed.contains(&Nuisance::BaselineSlope);
    let values0: Vec<_> = spec
        .parameters
        .iter()
        .map(|(p, b)| (*p, b.initial))
        .collect();
    let (n, p_total) = counts(spec, freed.len())?;
    let weighted = spec
        .curves
        .iter()
        .flat_map(|c| &c.points)
        .all(|p| p.sigma.is_some());
    let triggers = triggers(spec, tilt);
    let evaluations = Cell::new(0);
    let probe = Model {
        model,
        base,
        settings,
        spec,
        triggers,
        evaluations,
    };
    let values0 = adhesion_start(&probe, values0, tilt)?;
    let (starts, noise) = starts(&probe, &freed, tilt, &values0)?;
    let fixed = held(&starts, &freed);
    let bounds = all_bounds(spec, &values0, &starts);
    let scale = if weighted {
        1.0
    } else {
        residual_scale(spec, noise)
    };
    let problem = Problem {
        model: probe,
        layout: Layout {
            physical: spec.parameters.len(),
            freed,
            fixed,
            bounds: bounds.clone(),
        },
        scale,
        n,
        memo: RefCell::new(None),
    };
    let (q, iterations, converged) = fit::solve(&problem, &bounds, n)?;
    let beta = problem.beta(&q);
    // At the optimum: residuals in units of σ (or N), the Jacobian in β.
    let unscaled = Problem {
        scale: 1.0,
        ..problem
    };
    let (r, jac) = unscaled.at_beta(&beta, true)?;
    let jac = jac.unwrap_or_else(|| DMatrix::zeros(n, beta.len()));
    let chi_square = r.norm_squared();
    let dof = n - p_total;
    let reduced = if dof > 0 {
        chi_square / dof as f64
    } else {
        f64::NAN
    };
    let mut warnings = Vec::new();
    let names = parameter_names(spec, &unscaled.layout.freed);
    let noise_level = if weighted { 1.0 } else { reduced.sqrt() };
    let typical = data_size(spec);
    let (errors, correlation) = fit::standard_errors(
        &names,
        &bounds,
        &beta,
        &jac,
        (noise_level, typical),
        if weighted { 1.0 } else { reduced },
        &mut warnings,
    );
    fit::verdicts(
        "curves",
        (weighted, dof, reduced),
        (converged, iterations),
        &mut warnings,
    );
    concentrated(&names, &errors, &jac, &mut warnings);
    let (aic, bic) = fit::information_criteria(chi_square, n, p_total, weighted);
    let values = unscaled.physical(&beta);
    let curves = outcomes(&unscaled, &beta, (&r, &errors, &bounds), &values)?;
    if !weighted {
        misfit(spec, (chi_square / n as f64).sqrt(), noise, &mut warnings);
    }
    stiff_contact(spec, &curves, &mut warnings);
    Ok(CurveFitResult {
        parameters: values
            .iter()
            .zip(&errors)
            .map(|(&(parameter, value), &standard_error)| Fitted {
                parameter,
                value,
                standard_error,
            })
            .collect(),
        initial: values0.iter().map(|(_, v)| *v).collect(),
        correlation,
        order: names,
        chi_square,
        reduced_chi_square: reduced,
        degrees_of_freedom: dof,
        aic,
        bic,
        converged,
        iterations,
        evaluations: unscaled.model.evaluations.get(),
        weighted,
        curves,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::models::jkr::JkrModel;
    use crate::models::{Liquid, Sphere};

    fn conditions() -> Conditions {
        Conditions {
            sphere: Sphere {
                radius: 5e-8,
                youngs_modulus: 1e9,
                poisson_ratio: 0.3,
            },
            liquid: Liquid {
                contact_angle_deg: 30.0,
                ..Liquid::water()
            },
            relative_humidity: 0.5,
            temperature: 300.0,
        }
    }

    /// A JKR curve under spring k from the closed form (Maugis units P = A³ − √6 A^1.5,
    /// Δ = A² − (2/3)√(6A)), at `n` points per side from Z = −span to the trigger.
    fn jkr_curve(c: &Conditions, k: f64, trigger: f64, n: usize) -> MeasuredCurve {
        let d = c.derive().unwrap();
        let u = d.units;
        let kbar = k * u.approach / u.force;
        let p = |a: f64| a.powi(3) - 6f64.sqrt() * a.powf(1.5);
        let delta = |a: f64| a * a - 2.0 / 3.0 * (6.0 * a).sqrt();
        let z = |a: f64| delta(a) + p(a) / kbar;
        // Z̄'s fold: dZ̄/dA = 0 (the retract's jump), by bisection on its derivative.
        let dz = |a: f64| {
            2.0 * a - (6.0f64).sqrt() / 3.0 / a.sqrt()
                + (3.0 * a * a - 1.5 * 6f64.sqrt() * a.sqrt()) / kbar
        };
        let root = |f: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64| {
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if (f(mid) > 0.0) == (f(hi) > 0.0) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            0.5 * (lo + hi)
        };
        let a_top = root(&|a| p(a) - trigger / u.force, 1e-9, 100.0);
        let a_fold = root(&dz, 1e-12, a_top);
        let z_off = z(a_fold);
        // The snap-in at Z̄ = 0 lands where Z̄(A) = 0 on the stable side (A > A_fold).
        let a_in = root(&|a| z(a), a_fold, a_top);
        let z_top = z(a_top);
        let span = z_top - z_off;
        let lo = z_off - 0.5 * span;
        let mut points = Vec::new();
        for side in [false, true] {
            for i in 0..n {
                let t = i as f64 / (n - 1) as f64;
                let zz = if side {
                    z_top - t * (z_top - lo)
                } else {
                    lo + t * (z_top - lo)
                };
                let f = if !side {
                    if zz < 0.0 {
                        0.0
                    } else {
                        p(root(&|a| z(a) - zz, a_in.min(a_fold), a_top * 1.01))
                    }
                } else if zz < z_off {
                    0.0
                } else {
                    p(root(&|a| z(a) - zz, a_fold, a_top * 1.01))
                };
                points.push(Measured {
                    piezo: zz * u.approach,
                    force: f * u.force,
                    retract: side,
                    sigma: None,
                });
            }
        }
        MeasuredCurve {
            relative_humidity: c.relative_humidity,
            points,
        }
    }

    #[test]
    fn jkr_exact_points_lie_on_the_model_curve() {
        let c = conditions();
        let k = 1.0;
        let curve = jkr_curve(&c, k, 2e-8, 400);
        let model: ModelRef = Arc::new(JkrModel);
        let scale = curve
            .points
            .iter()
            .map(|p| p.force.abs())
            .fold(0.0, f64::max);
        let mut worst: f64 = 0.0;
        let fc = model
            .force_curve(
                &c,
                &[k],
                Some(2.5e-8),
                &curve_settings(&Settings::default()),
            )
            .unwrap()
            .force_curves
            .pop()
            .unwrap();
        let sides = [Side::new(&fc.shape, 0), Side::new(&fc.shape, 1)];
        for p in &curve.points {
            let (d, _) = sides[usize::from(p.retract)].distance(k, p.piezo, p.force);
            worst = worst.max(d.abs());
        }
        assert!(worst < 1e-9 * scale, "{:e}", worst / scale);
    }

    #[test]
    fn a_noise_free_jkr_curve_gives_back_its_parameters() {
        let truth = conditions();
        let k = 1.0;
        let mut curve = jkr_curve(&truth, k, 2e-8, 1000);
        let (z0, f0) = (3e-9, 5e-10);
        for p in &mut curve.points {
            p.piezo += z0;
            p.force += f0;
        }
        let mut start = truth;
        start.liquid.contact_angle_deg = 30.0 * 1.3;
        let spec = CurveFitSpec {
            stiffness: k,
            curves: vec![curve],
            parameters: vec![(
                FitParameter::ContactAngle,
                Bounds {
                    initial: 39.0,
                    min: 0.0,
                    max: 89.0,
                },
            )],
            nuisance: vec![(Nuisance::ZOffset, None), (Nuisance::ForceOffset, None)],
            adhesion_start: None,
        };
        let model: ModelRef = Arc::new(JkrModel);
        let clock = web_time::Instant::now();
        let r = fit_curves(&model, &start, &spec, &Settings::default()).unwrap();
        eprintln!(
            "{:?} s, {} iterations, {} cycles",
            clock.elapsed(),
            r.iterations,
            r.evaluations
        );
        eprintln!("{:?}", r.parameters);
        eprintln!("{:?}", r.curves[0].nuisance);
        eprintln!("{:?}", r.warnings);
        let theta = r.parameters[0].value;
        assert!((theta - 30.0).abs() < 1e-6 * 30.0, "{theta}");
        let o = r.curves[0].offsets;
        assert!((o[0] - z0).abs() < 1e-6 * z0, "{o:?}");
        assert!((o[1] - f0).abs() < 1e-6 * f0, "{o:?}");
    }

    #[test]
    fn the_residual_stays_continuous_as_the_snap_off_passes_a_point() {
        // A point at mid-height of the retract's jump, the curve moved past it in steps of
        // 1e-4 nm (as z_offset or any parameter moving the jump does): the signed distance is
        // 1-Lipschitz in (k·Z, F), so it changes by at most k·step; a vertical residual would
        // change by half the snap-off force at the crossing.
        let c = conditions();
        let k = 1.0;
        let model: ModelRef = Arc::new(JkrModel);
        let fc = model
            .force_curve(
                &c,
                &[k],
                Some(2.5e-8),
                &curve_settings(&Settings::default()),
            )
            .unwrap()
            .force_curves
            .pop()
            .unwrap();
        let jump = fc.retract_jump.as_ref().unwrap();
        let (zj, fj) = (jump.piezo, jump.state.force);
        let side = Side::new(&fc.shape, 1);
        let step = 1e-13;
        let f = 0.5 * fj;
        let mut previous: Option<f64> = None;
        let mut worst: f64 = 0.0;
        let mut signs = (false, false);
        for i in -200..=200 {
            let z = zj + f64::from(i) * step;
            let (d, _) = side.distance(k, z, f);
            if let Some(p) = previous {
                worst = worst.max((d - p).abs());
            }
            signs.0 |= d < 0.0 && z < zj;
            signs.1 |= d > 0.0 && z > zj;
            previous = Some(d);
        }
        assert!(
            worst <= k * step * (1.0 + 1e-6),
            "{worst:e} > {:e}",
            k * step
        );
        // Left of the jump the point is below the free line, right of it above the branch.
        assert!(signs.0 && signs.1);
        assert!(0.5 * fj.abs() > 1e4 * k * step);
    }
}
