//! Pull-off loci: a fold of a model's path continued in ln λ by the engine's fold curve, then
//! read off at requested parameter values. One λ-family serves every sweep whose inputs enter
//! the model only through λ (humidity, modulus, radius or contact angle for the paraboloid
//! meniscus, Maugis–Dugdale and JKR); the SI values follow from each point's own units.

use nalgebra::SVector;

use crate::continuation::{
    continuation, continuation_partial, CoordinateBound, Event, EventAction, FoldCondition,
    FoldCurve, Heading, Parametric, Settings, Start, Stats, Termination,
};

use super::{Conditions, Derived, InputError, Model, ModelError, State};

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
}

impl Sweep {
    pub fn name(self) -> &'static str {
        match self {
            Sweep::RelativeHumidity => "relative_humidity",
            Sweep::YoungsModulus => "youngs_modulus",
            Sweep::Radius => "radius",
            Sweep::ContactAngle => "contact_angle_deg",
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
        }
        c
    }

    pub fn derive(self, base: &Conditions, value: f64) -> Result<Derived, InputError> {
        self.conditions(base, value).derive()
    }

    /// The parameter value at which λ equals `lambda`, from a reference pair (value, λ).
    pub fn value_at(self, (value, lambda_ref): (f64, f64), lambda: f64) -> f64 {
        let r = lambda / lambda_ref;
        match self {
            Sweep::RelativeHumidity => (value.ln() * r).exp(),
            Sweep::YoungsModulus => value * r.powf(-1.5),
            Sweep::Radius => value * r.powi(3),
            Sweep::ContactAngle => (value.to_radians().cos() * r.powi(-3))
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees(),
        }
    }
}

/// A point of a fold's locus (Maugis units at its own λ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FoldPoint {
    pub lambda: f64,
    pub state: State,
}

/// A fold continued in λ.
#[derive(Clone, Debug, PartialEq)]
pub struct FoldLocus {
    /// Where the continuation landed, in increasing λ.
    pub accepted: Vec<FoldPoint>,
    /// At the requested λ values, in their order (`None` where the fold does not exist).
    pub sampled: Vec<Option<FoldPoint>>,
    /// Events on the fold curve: a cusp, or the fold leaving the domain (its λ and state).
    pub events: Vec<(&'static str, FoldPoint)>,
    pub stats: Stats,
}

/// How to find and continue one fold of a model.
#[derive(Clone, Debug)]
pub struct FoldSpec {
    /// The event of the model's own path that marks the fold (e.g. "C").
    pub landmark: &'static str,
    pub condition: FoldCondition,
    /// Events on the fold curve that end it (e.g. the fold reaching A = 0).
    pub ends: Vec<Event>,
}

/// Continues the fold `spec` of `model` (built at λ₀ = its own λ) in ln λ over [λ_lo, λ_hi]
/// (λ₀ inside), and reads it at `requested` λ values.
pub fn fold_locus<
    Mo: Model<M, N> + Parametric<M, N>,
    const M: usize,
    const N: usize,
    const M1: usize,
    const N1: usize,
>(
    model: &Mo,
    lambda0: f64,
    spec: &FoldSpec,
    (lambda_lo, lambda_hi): (f64, f64),
    requested: &[f64],
    settings: &Settings,
) -> Result<FoldLocus, ModelError> {
    let quiet = Settings {
        store_points: false,
        ..settings.clone()
    };
    let path = continuation(model, &model.start(0.0)?, &quiet)?;
    let fold = path
        .events_named(spec.landmark)
        .next()
        .ok_or_else(|| ModelError::Unsupported(model.missing_pulloff(false)))?;
    let chart = fold.chart;
    let curve: FoldCurve<'_, Mo, M, N, M1, N1> =
        FoldCurve::new(model, chart, spec.condition, 1.0, spec.ends.clone());
    let p0 = lambda0.ln();
    let (lo, hi) = (lambda_lo.ln().min(p0), lambda_hi.ln().max(p0));
    let start_point = FoldCurve::<'_, Mo, M, N, M1, N1>::join(&fold.x, p0);
    let mut stats = path.stats;
    let mut accepted: Vec<SVector<f64, N1>> = Vec::new();
    let mut events = Vec::new();
    for increasing in [false, true] {
        let limit = if increasing { hi } else { lo };
        if (limit - p0).abs() < 1e-14 {
            continue;
        }
        let run = Settings {
            store_points: true,
            bounds: vec![CoordinateBound {
                coordinate: N,
                min: lo,
                max: hi,
            }],
            ..settings.clone()
        };
        let start = Start {
            chart: 0,
            point: start_point,
            fixed: N,
            heading: Heading {
                coordinate: N,
                increasing,
            },
        };
        let (branch, failure) = continuation_partial(&curve, &start, &run);
        stats += branch.stats;
        if let Some(e) = failure {
            return Err(e.into());
        }
        if matches!(
            branch.termination,
            Termination::MaxSteps | Termination::MaxArclength
        ) {
            return Err(ModelError::Unsupported(format!(
                "the fold curve did not reach ln(lambda) = {limit} within max_steps"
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
    if accepted.is_empty() {
        accepted.push(start_point);
    }
    let point = |y: &SVector<f64, N1>| {
        let x = SVector::<f64, N>::from_fn(|i, _| y[i]);
        FoldPoint {
            lambda: y[N].exp(),
            state: model.state(chart, &x),
        }
    };
    // The curve covers [first, last] of the accepted parameters (an end event may cut it).
    let covered = (accepted[0][N], accepted[accepted.len() - 1][N]);
    let sampled = requested
        .iter()
        .map(|&lambda| {
            let p = lambda.ln();
            if p < covered.0 - 1e-12 || p > covered.1 + 1e-12 {
                return Ok(None);
            }
            let k = accepted
                .partition_point(|y| y[N] < p)
                .clamp(1, accepted.len().max(2) - 1);
            let guess = if accepted.len() == 1 {
                accepted[0]
            } else {
                let (a, b) = (&accepted[k - 1], &accepted[k]);
                let f = if b[N] != a[N] {
                    (p - a[N]) / (b[N] - a[N])
                } else {
                    0.0
                };
                a + (b - a) * f
            };
            // Newton on the fold system at this λ (the curve's own tangent direction is not
            // needed once λ is fixed).
            let x0 = SVector::<f64, N>::from_fn(|i, _| guess[i]);
            let x = curve.solve_fixed(&x0, p, settings, &mut stats)?;
            Ok(Some(point(&FoldCurve::<'_, Mo, M, N, M1, N1>::join(&x, p))))
        })
        .collect::<Result<Vec<_>, ModelError>>()?;
    Ok(FoldLocus {
        accepted: accepted.iter().map(point).collect(),
        sampled,
        events: events.iter().map(|(n, y)| (*n, point(y))).collect(),
        stats,
    })
}

/// The Maugis–Dugdale curve-end event: the fixed-grips fold reaching a = 0 (contact radius, the
/// model's coordinate 1).
pub fn fold_reaches_point_contact() -> Event {
    Event::crossing("fold reaches a = 0", 1, 0.0, EventAction::Terminate)
}
