//! Fitting a model to measured pull-offs (docs/physics.md, "Fitting models to measured pull-off
//! forces", (73)–(83)): which contact angle, radius, modulus, surface tension, molecular volume or
//! film thickness explains the data, how well each is determined, and how well the model does.
//!
//! Weighted least squares χ² = Σ ((yᵢ − fᵢ(β))/σᵢ)², minimised by argmin's trust region
//! (Steihaug's conjugate gradients on the Gauss–Newton model ½‖r + JΔq‖²) in unbounded variables
//! q: each parameter β = lo + (hi − lo)/(1 + e^(−q)) stays inside its bounds. A trial point where
//! the model has no value costs +∞, so the trust region rejects it and shrinks. argmin's
//! Gauss–Newton with line search was tried first and left: it inverts JᵀJ and stops with an
//! error where that is singular, which is exactly the unidentifiable fit a user most needs told
//! about. The vectors are argmin-math's `Vec<f64>` backend, not its nalgebra 0.34 one: with 1 to
//! 6 parameters the solver's own work is a small part of a fit, whose model evaluations take
//! nearly all of it (the README's "Speed against error" gives the measurement), and a second
//! nalgebra in the build buys nothing. The model's derivatives with respect to β come
//! from the fold system itself where the model is a λ family and the pull-off a fold (one linear
//! solve: [`Model::pulloff_lambda_derivative`], then the chain rule through λ and the units);
//! elsewhere from central differences of the model. Standard errors from (JᵀWJ)⁻¹ at the
//! optimum, scaled by χ²/dof when the data carry no σ.

use std::f64::consts::PI;

use std::cell::{Cell, RefCell};

use argmin::core::{
    CostFunction, Error as ArgminError, Executor, Gradient, Hessian, IterState,
    Problem as ArgminProblem, Solver, State as _, TerminationReason, TerminationStatus, KV,
};
use argmin::solver::trustregion::{Steihaug, TrustRegion};
use nalgebra::{DMatrix, DVector};
use thiserror::Error;

use crate::continuation::{Record, Settings};

use super::path::recording;
use super::{Conditions, Model, ModelError, ModelRef, PathRequest, Sweep, Which};

/// A parameter a fit can adjust.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FitParameter {
    /// θ (degrees).
    ContactAngle,
    /// R (m).
    Radius,
    /// E (Pa).
    YoungsModulus,
    /// γ (N/m).
    SurfaceTension,
    /// v_m (m³).
    MolecularVolume,
    /// h_m (m), the molecular film of the meniscus model.
    FilmThickness,
}

impl FitParameter {
    /// Every one, in a fixed order.
    pub(crate) const ALL: [FitParameter; 6] = [
        FitParameter::ContactAngle,
        FitParameter::Radius,
        FitParameter::YoungsModulus,
        FitParameter::SurfaceTension,
        FitParameter::MolecularVolume,
        FitParameter::FilmThickness,
    ];

    /// Its name in scenes and results.
    pub fn name(self) -> &'static str {
        match self {
            FitParameter::ContactAngle => "contact_angle_deg",
            FitParameter::Radius => "radius",
            FitParameter::YoungsModulus => "youngs_modulus",
            FitParameter::SurfaceTension => "surface_tension",
            FitParameter::MolecularVolume => "molecular_volume",
            FitParameter::FilmThickness => "film_thickness",
        }
    }

    /// The parameter called `name`.
    pub(crate) fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|p| p.name() == name)
    }

    /// Its value in `conditions` or the model's options.
    pub fn get(self, c: &Conditions, model: &dyn Model) -> Option<f64> {
        Some(match self {
            FitParameter::ContactAngle => c.liquid.contact_angle_deg,
            FitParameter::Radius => c.sphere.radius,
            FitParameter::YoungsModulus => c.sphere.youngs_modulus,
            FitParameter::SurfaceTension => c.liquid.surface_tension,
            FitParameter::MolecularVolume => c.liquid.molecular_volume,
            FitParameter::FilmThickness => return model.option("film_thickness"),
        })
    }

    /// `conditions` and `model` with the parameter set to `value`.
    pub(crate) fn apply(
        self,
        c: &mut Conditions,
        model: &mut ModelRef,
        value: f64,
    ) -> Result<(), FitError> {
        match self {
            FitParameter::ContactAngle => c.liquid.contact_angle_deg = value,
            FitParameter::Radius => c.sphere.radius = value,
            FitParameter::YoungsModulus => c.sphere.youngs_modulus = value,
            FitParameter::SurfaceTension => c.liquid.surface_tension = value,
            FitParameter::MolecularVolume => c.liquid.molecular_volume = value,
            FitParameter::FilmThickness => {
                *model =
                    model
                        .with_option("film_thickness", value)
                        .ok_or(FitError::NotAParameter {
                            parameter: self.name(),
                            model: model.tag(),
                        })?;
            }
        }
        Ok(())
    }

    /// (∂ln λ/∂β, ∂ln(πwR)/∂β, ∂ln(ℓ²/R)/∂β) at value β (docs/physics.md (82)): how λ, the force
    /// unit and the approach unit move; `None` for a parameter that does not act through them.
    fn log_derivatives(self, value: f64) -> Option<[f64; 3]> {
        Some(match self {
            // w ∝ cos θ: ∂ln w/∂θ = −tan θ (per radian).
            FitParameter::ContactAngle => {
                let t = value.to_radians().tan() * PI / 180.0;
                [t / 3.0, -t, -2.0 * t / 3.0]
            }
            FitParameter::Radius => [1.0 / (3.0 * value), 1.0 / value, 1.0 / (3.0 * value)],
            FitParameter::YoungsModulus => [-2.0 / (3.0 * value), 0.0, -2.0 / (3.0 * value)],
            // p* = kT ln(1/RH)/v_m does not depend on γ; w ∝ γ.
            FitParameter::SurfaceTension => {
                [-1.0 / (3.0 * value), 1.0 / value, 2.0 / (3.0 * value)]
            }
            FitParameter::MolecularVolume => [-1.0 / value, 0.0, 0.0],
            FitParameter::FilmThickness => return None,
        })
    }
}

/// What the measurements are of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Observable {
    /// The pull-off force under fixed load (N, tensile negative).
    FixedLoad,
    /// The rupture distance −δ†† under fixed grips (m, positive).
    FixedGrips,
    /// A quantity of the jump under a spring of this stiffness (N/m).
    Spring {
        /// k (N/m).
        stiffness: f64,
        /// What of the jump.
        quantity: SpringQuantity,
    },
}

/// What of a jump under a spring is measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpringQuantity {
    /// The force just before the jump (N, tensile negative).
    JumpForce,
    /// How far the piezo travels from the zero-load contact to the jump: Z(A) − Z(jump) (m).
    SnapOffDistance,
    /// The whole force curve (a fit of measured curves, not of one value per measurement).
    ForceCurve,
}

impl Observable {
    /// Whether it is a force (else a distance).
    pub(crate) fn is_force(&self) -> bool {
        matches!(
            self,
            Observable::FixedLoad
                | Observable::Spring {
                    quantity: SpringQuantity::JumpForce,
                    ..
                }
        )
    }
}

/// One measurement: at a value of a sweep variable (the other inputs from the scene).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DataPoint {
    /// The variable that differs from point to point.
    pub sweep: Sweep,
    /// The sweep variable's value at this measurement (SI; θ in degrees, RH a fraction).
    pub at: f64,
    /// The measured value (N or m).
    pub value: f64,
    /// Its standard deviation, if known.
    pub sigma: Option<f64>,
}

/// A fitted parameter's start and bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Where the fit starts.
    pub initial: f64,
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
}

/// Positive bounds wider than this ratio are mapped in log space (see [`Bounds::at`]).
const DECADES: f64 = 1e3;

/// The solver's unbounded variable q and the parameter β within its bounds. β = lo + (hi −
/// lo) σ(q), σ the logistic function; where the bounds are positive and span more than three
/// decades (a modulus from 1 kPa to 100 GPa), ln β = ln lo + (ln hi − ln lo) σ(q) instead, so that
/// a step in q is a relative step in β at every scale and a bound is reached as a ratio, not as a
/// fraction of the (then enormous) linear range.
impl Bounds {
    fn logarithmic(&self) -> bool {
        self.min > 0.0 && self.max > DECADES * self.min
    }

    /// β at q.
    pub(crate) fn at(&self, q: f64) -> f64 {
        if self.logarithmic() {
            let (lo, hi) = (self.min.ln(), self.max.ln());
            (lo + (hi - lo) * logistic(q))
                .exp()
                .clamp(self.min, self.max)
        } else {
            self.min + (self.max - self.min) * logistic(q)
        }
    }

    /// dβ/dq at q.
    pub(crate) fn slope(&self, q: f64) -> f64 {
        let s = logistic(q);
        if self.logarithmic() {
            self.at(q) * (self.max.ln() - self.min.ln()) * s * (1.0 - s)
        } else {
            (self.max - self.min) * s * (1.0 - s)
        }
    }

    /// The q where β = `beta` (kept 1e-12 of the map inside the bounds).
    pub(crate) fn q_of(&self, beta: f64) -> f64 {
        let s = if self.logarithmic() {
            (beta.ln() - self.min.ln()) / (self.max.ln() - self.min.ln())
        } else {
            (beta - self.min) / (self.max - self.min)
        };
        let s = s.clamp(1e-12, 1.0 - 1e-12);
        (s / (1.0 - s)).ln()
    }

    /// Whether β sits at a bound: within 1e-5 of the map's range of it (the logistic map
    /// reaches a bound only asymptotically), in ln β where the map is logarithmic.
    pub(crate) fn at_bound(&self, beta: f64) -> bool {
        if self.logarithmic() {
            let room = (self.max.ln() - self.min.ln()) * 1e-5;
            beta.ln() - self.min.ln() <= room || self.max.ln() - beta.ln() <= room
        } else {
            let room = (self.max - self.min) * 1e-5;
            beta - self.min <= room || self.max - beta <= room
        }
    }
}

/// What to fit.
#[derive(Clone, Debug, PartialEq)]
pub struct FitSpec {
    /// What the data measure.
    pub observable: Observable,
    /// The measured points, each at its own value of a sweep variable.
    pub data: Vec<DataPoint>,
    /// The adjusted parameters, each with its bounds.
    pub parameters: Vec<(FitParameter, Bounds)>,
}

/// A fitted parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fitted {
    /// Which parameter was adjusted.
    pub parameter: FitParameter,
    /// Its best value.
    pub value: f64,
    /// Its standard error.
    pub standard_error: f64,
}

/// The result of a fit.
#[derive(Clone, Debug, PartialEq)]
pub struct FitResult {
    /// The parameters, in the order asked.
    pub parameters: Vec<Fitted>,
    /// Their correlation matrix.
    pub correlation: Vec<Vec<f64>>,
    /// χ² (with σ = 1 where the data carry none).
    pub chi_square: f64,
    /// χ²/dof.
    pub reduced_chi_square: f64,
    /// n − p.
    pub degrees_of_freedom: usize,
    /// Akaike's criterion: χ² + 2p with σ given; n ln(χ²/n) + 2p without.
    pub aic: f64,
    /// Bayes' criterion: χ² + p ln n with σ given; n ln(χ²/n) + p ln n without.
    pub bic: f64,
    /// Whether the solver reported convergence.
    pub converged: bool,
    /// Gauss–Newton iterations.
    pub iterations: u64,
    /// Model evaluations (each point of each residual vector).
    pub evaluations: usize,
    /// The weighted residuals (yᵢ − fᵢ)/σᵢ at the optimum.
    pub residuals: Vec<f64>,
    /// The model's values fᵢ at the optimum.
    pub predicted: Vec<f64>,
    /// Whether the data carried σ.
    pub weighted: bool,
    /// Parameters the data cannot determine, bounds reached, and so on.
    pub warnings: Vec<String>,
}

/// Why a fit could not be made.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum FitError {
    /// The model failed at some point of the data.
    #[error("the model fails at {sweep} = {at} with {parameters}: {source}")]
    Model {
        /// The sweep variable.
        sweep: &'static str,
        /// The sweep variable's value at the data point where the model failed.
        at: f64,
        /// The parameters tried.
        parameters: String,
        /// The model's error there.
        #[source]
        source: Box<ModelError>,
    },
    /// The model has no value of the observable there (no such pull-off).
    #[error("{model} has no {what} at {sweep} = {at}")]
    NoValue {
        /// The model's tag (its kind with its options).
        model: String,
        /// The missing quantity.
        what: &'static str,
        /// The sweep variable.
        sweep: &'static str,
        /// The sweep variable's value where the observable is missing.
        at: f64,
    },
    /// The parameter is not one of the model's.
    #[error("{parameter} is not a parameter of {model}")]
    NotAParameter {
        /// The fit parameter's name.
        parameter: &'static str,
        /// The tag (kind with options) of the model that lacks it.
        model: String,
    },
    /// Fewer points than parameters, or none.
    #[error("{points} data points cannot determine {parameters} parameters")]
    TooFewPoints {
        /// The number of data points given.
        points: usize,
        /// The number of parameters to fit.
        parameters: usize,
    },
    /// The solver failed.
    #[error("the least-squares solver failed: {0}")]
    Solver(String),
}

/// The model's value of `observable` at `conditions` (SI), and its derivative with respect to
/// each parameter of `with` where the fold system gives it (else `None`: the caller differences).
fn value_and_gradient(
    model: &ModelRef,
    c: &Conditions,
    observable: Observable,
    settings: &Settings,
    with: &[(FitParameter, f64)],
) -> Result<(f64, Option<Vec<f64>>), ModelError> {
    let which = match observable {
        Observable::FixedLoad => Some(Which::FixedLoad),
        Observable::FixedGrips => Some(Which::FixedGrips),
        Observable::Spring { .. } => None,
    };
    let family = [
        Sweep::RelativeHumidity,
        Sweep::YoungsModulus,
        Sweep::Radius,
        Sweep::ContactAngle,
    ]
    .iter()
    .all(|s| model.lambda_family(*s));
    let logs: Option<Vec<[f64; 3]>> = with.iter().map(|&(p, v)| p.log_derivatives(v)).collect();
    if let (Some(which), true, Some(logs)) = (which, family, logs) {
        if let Some(result) = model.pulloff_lambda_derivative(c, which, settings) {
            let (state, d) = result?;
            let units = c.derive()?.units;
            let (v, dv_dln_lambda, unit_index, unit) = match which {
                // F = P πwR.
                Which::FixedLoad => (state.force, d.force, 1, units.force),
                // −δ†† = −Δ ℓ²/R.
                Which::FixedGrips => (-state.approach, -d.approach, 2, units.approach),
            };
            let value = v * unit;
            let gradient = logs
                .iter()
                .map(|l| (dv_dln_lambda * l[0] + v * l[unit_index]) * unit)
                .collect();
            return Ok((value, Some(gradient)));
        }
    }
    Ok((value_of(model, c, observable, settings)?, None))
}

/// The model's value of `observable` at `conditions` (SI).
fn value_of(
    model: &ModelRef,
    c: &Conditions,
    observable: Observable,
    settings: &Settings,
) -> Result<f64, ModelError> {
    let missing = |what: &str| ModelError::Unsupported(format!("{} has no {what}", model.tag()));
    match observable {
        Observable::FixedLoad | Observable::FixedGrips => {
            let request = PathRequest {
                settings: recording(settings, Record::EventsOnly),
                ..PathRequest::default()
            };
            let run = model.pulloff(c, &request)?;
            if observable == Observable::FixedLoad {
                run.pulloffs
                    .fixed_load
                    .map(|s| s.force)
                    .ok_or_else(|| missing("fixed-load pull-off"))
            } else {
                run.pulloffs
                    .fixed_grips
                    .map(|s| -s.approach)
                    .ok_or_else(|| missing("fixed-grips pull-off"))
            }
        }
        Observable::Spring {
            stiffness,
            quantity,
        } => {
            let request = PathRequest {
                settings: recording(settings, Record::EventsOnly),
                springs: vec![stiffness],
                ..PathRequest::default()
            };
            let run = model.pulloff(c, &request)?;
            let s = run
                .springs
                .first()
                .ok_or_else(|| missing("spring result"))?;
            let jump = s.jump.ok_or_else(|| missing("jump under this spring"))?;
            match quantity {
                SpringQuantity::JumpForce => Ok(jump.force),
                SpringQuantity::ForceCurve => Err(missing("single value of a whole force curve")),
                SpringQuantity::SnapOffDistance => {
                    let start = run
                        .landmarks
                        .first()
                        .ok_or_else(|| missing("start point"))?
                        .state;
                    let za = start.approach + start.force / stiffness;
                    Ok(za - s.piezo.ok_or_else(|| missing("piezo position"))?)
                }
            }
        }
    }
}

/// Parameters as messages name them: "contact_angle_deg = 30, radius = 5e-8".
pub(crate) fn describe(values: &[(FitParameter, f64)]) -> String {
    values
        .iter()
        .map(|(p, v)| format!("{} = {}", p.name(), number(*v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The warnings of a fit's goodness: χ²/dof more than 3 standard deviations of χ² above 1 with
/// σ given (the model does not describe `what` within their σ), and no convergence.
pub(crate) fn verdicts(
    what: &str,
    (weighted, dof, reduced): (bool, usize, f64),
    (converged, iterations): (bool, u64),
    warnings: &mut Vec<String>,
) {
    if weighted && dof > 0 && reduced > 1.0 + 3.0 * (2.0 / dof as f64).sqrt() {
        warnings.push(format!(
            "χ²/dof = {} with {dof} degrees of freedom, more than 3 standard deviations of χ² \
             above 1: the model does not describe the {what} within their sigma, and the \
             standard errors, which assume it does, are too small",
            three_digits(reduced)
        ));
    }
    if !converged {
        warnings.push(format!(
            "the solver stopped after {iterations} iterations without converging"
        ));
    }
}

/// A number in messages: plain between 1e-3 and 1e5 (20, 0.1), else in exponent form with the
/// shortest digits (1e-12, never 0.000000000001 nor the 301 digits of 1e-300).
pub(crate) fn number(v: f64) -> String {
    if v == 0.0 || (1e-3..1e5).contains(&v.abs()) {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

/// [`number`] rounded to three significant digits, for diagnostics.
pub(crate) fn three_digits(v: f64) -> String {
    number(format!("{v:.2e}").parse().unwrap_or(v))
}

pub(crate) fn logistic(q: f64) -> f64 {
    if q >= 0.0 {
        1.0 / (1.0 + (-q).exp())
    } else {
        let e = q.exp();
        e / (1.0 + e)
    }
}

/// A point q, its residuals and their Jacobian ∂r/∂q.
type Evaluated = (Vec<f64>, DVector<f64>, DMatrix<f64>);

/// The least-squares problem in the unbounded variables q.
struct Problem<'a> {
    model: &'a ModelRef,
    base: &'a Conditions,
    spec: &'a FitSpec,
    settings: &'a Settings,
    /// Weighted residuals are divided by this (the data's typical size when σ is absent), so that
    /// the solver's tolerances are relative.
    scale: f64,
    evaluations: Cell<usize>,
}

/// A least-squares problem in unbounded variables q (each parameter β = lo + (hi − lo)/(1 +
/// e^(−q))), as the trust region sees it.
pub(crate) trait Objective {
    /// The residuals at q and, if `jacobian`, their Jacobian ∂r/∂q. [`FitError::Model`] means
    /// the model has no value there: a trial point the trust region rejects.
    fn evaluate(
        &self,
        q: &[f64],
        jacobian: bool,
    ) -> Result<(DVector<f64>, Option<DMatrix<f64>>), FitError>;
}

/// An [`Objective`] being solved: the last point whose Jacobian was computed, whether the last
/// trial point had no model value (it then counts as a step that does not reduce the cost), and
/// the first error that is not of that kind.
struct Solving<'a, O> {
    objective: &'a O,
    cache: RefCell<Option<Evaluated>>,
    trial_failed: &'a Cell<bool>,
    error: RefCell<Option<FitError>>,
}

impl Problem<'_> {
    fn parameters(&self, q: &[f64]) -> Vec<(FitParameter, f64)> {
        self.spec
            .parameters
            .iter()
            .zip(q.iter())
            .map(|(&(p, b), &qi)| (p, b.at(qi)))
            .collect()
    }

    /// The model and base conditions with the parameters set.
    fn configured(
        &self,
        values: &[(FitParameter, f64)],
    ) -> Result<(Conditions, ModelRef), FitError> {
        let mut c = *self.base;
        let mut m = self.model.clone();
        for &(p, v) in values {
            p.apply(&mut c, &mut m, v)?;
        }
        Ok((c, m))
    }

    /// Predictions fᵢ at parameters `values`, and their derivatives ∂fᵢ/∂βⱼ if `derivatives`.
    fn predict(
        &self,
        values: &[(FitParameter, f64)],
        derivatives: bool,
    ) -> Result<(Vec<f64>, Vec<Vec<f64>>), FitError> {
        let (base, model) = self.configured(values)?;
        let observable = self.spec.observable;
        let mut f = Vec::with_capacity(self.spec.data.len());
        let mut grad = Vec::with_capacity(self.spec.data.len());
        for d in &self.spec.data {
            // A stop asked by the caller ends the fit (not a failed trial point).
            super::interrupt::poll().map_err(|e| FitError::Solver(e.to_string()))?;
            let c = d.sweep.conditions(&base, d.at);
            let fail = |source: ModelError| FitError::Model {
                sweep: d.sweep.name(),
                at: d.at,
                parameters: describe(values),
                source: Box::new(source),
            };
            self.evaluations.set(self.evaluations.get() + 1);
            if !derivatives {
                f.push(value_of(&model, &c, observable, self.settings).map_err(fail)?);
                continue;
            }
            let (v, g) =
                value_and_gradient(&model, &c, observable, self.settings, values).map_err(fail)?;
            let g = match g {
                Some(g) => g,
                None => {
                    // Central differences in each parameter, steps relative to its value.
                    let mut g = Vec::with_capacity(values.len());
                    for j in 0..values.len() {
                        let v0 = values[j].1;
                        let h = 1e-6 * v0.abs().max(1e-300);
                        let mut shifted = [values.to_vec(), values.to_vec()];
                        shifted[0][j].1 = v0 + h;
                        shifted[1][j].1 = v0 - h;
                        let mut ends = [0.0; 2];
                        for (end, at) in ends.iter_mut().zip(&shifted) {
                            let (cs, ms) = self.configured(at)?;
                            self.evaluations.set(self.evaluations.get() + 1);
                            *end = value_of(
                                &ms,
                                &d.sweep.conditions(&cs, d.at),
                                observable,
                                self.settings,
                            )
                            .map_err(fail)?;
                        }
                        g.push((ends[0] - ends[1]) / ((v0 + h) - (v0 - h)));
                    }
                    g
                }
            };
            f.push(v);
            grad.push(g);
        }
        Ok((f, grad))
    }

    /// Residuals rᵢ = (yᵢ − fᵢ)/(σᵢ·scale) at q, and their Jacobian ∂r/∂q if `jacobian`.
    fn evaluate(
        &self,
        q: &[f64],
        jacobian: bool,
    ) -> Result<(DVector<f64>, Option<DMatrix<f64>>), FitError> {
        let values = self.parameters(q);
        let (f, g) = self.predict(&values, jacobian)?;
        let n = self.spec.data.len();
        let p = values.len();
        let mut r = DVector::zeros(n);
        let mut jac = jacobian.then(|| DMatrix::zeros(n, p));
        for (i, d) in self.spec.data.iter().enumerate() {
            let w = 1.0 / (d.sigma.unwrap_or(1.0) * self.scale);
            r[i] = (d.value - f[i]) * w;
            if let Some(jac) = jac.as_mut() {
                for (j, (&(_, b), &qj)) in self.spec.parameters.iter().zip(q.iter()).enumerate() {
                    jac[(i, j)] = -g[i][j] * b.slope(qj) * w;
                }
            }
        }
        Ok((r, jac))
    }
}

impl Objective for Problem<'_> {
    fn evaluate(
        &self,
        q: &[f64],
        jacobian: bool,
    ) -> Result<(DVector<f64>, Option<DMatrix<f64>>), FitError> {
        Problem::evaluate(self, q, jacobian)
    }
}

impl<O: Objective> Solving<'_, O> {
    /// Residuals and Jacobian at q, from the cache when q was the last point asked.
    fn jacobian_at(&self, q: &[f64]) -> Result<(DVector<f64>, DMatrix<f64>), ArgminError> {
        if let Some((k, r, j)) = self.cache.borrow().as_ref() {
            if k == q {
                return Ok((r.clone(), j.clone()));
            }
        }
        match self.objective.evaluate(q, true) {
            Ok((r, Some(j))) => {
                *self.cache.borrow_mut() = Some((q.to_vec(), r.clone(), j.clone()));
                Ok((r, j))
            }
            Ok((_, None)) => unreachable!("a Jacobian was asked for"),
            Err(e) => Err(self.fail(e)),
        }
    }

    fn fail(&self, e: FitError) -> ArgminError {
        let message = e.to_string();
        self.error.borrow_mut().get_or_insert(e);
        ArgminError::msg(message)
    }
}

// The least-squares problem as argmin sees it: the cost ½‖r‖², its gradient Jᵀr and the
// Gauss–Newton Hessian JᵀJ, in argmin-math's Vec backend.
impl<O: Objective> CostFunction for Solving<'_, O> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, q: &Vec<f64>) -> Result<f64, ArgminError> {
        match self.objective.evaluate(q, false) {
            Ok((r, _)) => {
                self.trial_failed.set(false);
                Ok(0.5 * r.norm_squared())
            }
            // No model value there: a step the trust region rejects.
            Err(FitError::Model { .. }) => {
                self.trial_failed.set(true);
                Ok(f64::INFINITY)
            }
            Err(e) => Err(self.fail(e)),
        }
    }
}

impl<O: Objective> Gradient for Solving<'_, O> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, q: &Vec<f64>) -> Result<Vec<f64>, ArgminError> {
        let (r, j) = self.jacobian_at(q)?;
        Ok((j.transpose() * r).iter().copied().collect())
    }
}

impl<O: Objective> Hessian for Solving<'_, O> {
    type Param = Vec<f64>;
    type Hessian = Vec<Vec<f64>>;
    fn hessian(&self, q: &Vec<f64>) -> Result<Vec<Vec<f64>>, ArgminError> {
        let (_, j) = self.jacobian_at(q)?;
        let h = j.transpose() * &j;
        Ok((0..h.nrows())
            .map(|a| (0..h.ncols()).map(|b| h[(a, b)]).collect())
            .collect())
    }
}

type Trust = TrustRegion<Steihaug<Vec<f64>, f64>, f64>;
type LsState = IterState<Vec<f64>, Vec<f64>, (), Vec<Vec<f64>>, (), f64>;

/// argmin's trust region (Steihaug's conjugate gradients on the subproblem) with the
/// convergence tests of a least-squares fit, which argmin's trust region does not have: the
/// residuals orthogonal to every column of J to 1e-12 (MINPACK's gtol), or the residuals
/// vanishing, or an accepted step moving every parameter β by less than 1e-10 relative, or 60
/// rejected steps in a row (the radius then is 4⁻⁶⁰ of the last step: no step reduces the cost).
struct LeastSquares<'a> {
    inner: Trust,
    bounds: Vec<Bounds>,
    previous: Option<Vec<f64>>,
    rejected: u32,
    trial_failed: &'a Cell<bool>,
    floor: f64,
    /// Why it stopped, when it stopped by itself: converged, or no value near the point.
    outcome: Option<bool>,
}

impl LeastSquares<'_> {
    fn beta(&self, q: &[f64]) -> Vec<f64> {
        self.bounds.iter().zip(q).map(|(b, &qi)| b.at(qi)).collect()
    }

    fn stop(&mut self, converged: bool) -> TerminationStatus {
        self.outcome = Some(converged);
        TerminationStatus::Terminated(if converged {
            TerminationReason::SolverConverged
        } else {
            TerminationReason::SolverExit("no model value near the point".into())
        })
    }
}

impl<'p, O: Objective> Solver<Solving<'p, O>, LsState> for LeastSquares<'_> {
    fn name(&self) -> &str {
        "trust-region least squares"
    }

    fn init(
        &mut self,
        problem: &mut ArgminProblem<Solving<'p, O>>,
        state: LsState,
    ) -> Result<(LsState, Option<KV>), ArgminError> {
        self.inner.init(problem, state)
    }

    fn next_iter(
        &mut self,
        problem: &mut ArgminProblem<Solving<'p, O>>,
        state: LsState,
    ) -> Result<(LsState, Option<KV>), ArgminError> {
        self.previous = state.get_param().cloned();
        self.inner.next_iter(problem, state)
    }

    fn terminate(&mut self, state: &LsState) -> TerminationStatus {
        let (Some(q), Some(g), Some(h)) =
            (state.get_param(), state.get_gradient(), state.get_hessian())
        else {
            return TerminationStatus::NotTerminated;
        };
        let cost = state.get_cost();
        if cost <= self.floor {
            return self.stop(true);
        }
        let rn = (2.0 * cost).sqrt();
        let orthogonal = g
            .iter()
            .zip(h)
            .enumerate()
            .all(|(j, (gj, row))| gj.abs() <= 1e-12 * row[j].max(0.0).sqrt() * rn);
        if orthogonal {
            return self.stop(true);
        }
        let Some(previous) = self.previous.clone() else {
            return TerminationStatus::NotTerminated;
        };
        if previous == *q {
            self.rejected += 1;
            if self.rejected >= 60 {
                return self.stop(!self.trial_failed.get());
            }
            return TerminationStatus::NotTerminated;
        }
        self.rejected = 0;
        let (before, after) = (self.beta(&previous), self.beta(q));
        let small = before
            .iter()
            .zip(&after)
            .zip(&self.bounds)
            .all(|((b0, b1), b)| (b1 - b0).abs() <= 1e-10 * b1.abs().max(1e-6 * (b.max - b.min)));
        if small {
            return self.stop(true);
        }
        TerminationStatus::NotTerminated
    }
}

/// Fits `model` (the other inputs from `base`) to `spec`'s data.
pub fn fit(
    model: &ModelRef,
    base: &Conditions,
    spec: &FitSpec,
    settings: &Settings,
) -> Result<FitResult, FitError> {
    let (n, p) = (spec.data.len(), spec.parameters.len());
    if n < p || n == 0 || p == 0 {
        return Err(FitError::TooFewPoints {
            points: n,
            parameters: p,
        });
    }
    let weighted = spec.data.iter().all(|d| d.sigma.is_some());
    let scale = if weighted {
        1.0
    } else {
        (spec.data.iter().map(|d| d.value * d.value).sum::<f64>() / n as f64)
            .sqrt()
            .max(f64::MIN_POSITIVE)
    };
    let problem = Problem {
        model,
        base,
        spec,
        settings,
        scale,
        evaluations: Cell::new(0),
    };
    let bounds: Vec<Bounds> = spec.parameters.iter().map(|(_, b)| *b).collect();
    let (q, iterations, converged) = solve(&problem, &bounds, n)?;
    // At the optimum: residuals and the Jacobian in β (not q) for the covariance.
    let values = problem.parameters(&q);
    let (f, g) = problem.predict(&values, true)?;
    let (residuals, jac) = weighted_residuals(spec, &f, &g);
    let chi_square: f64 = residuals.iter().map(|r| r * r).sum();
    let dof = n - p;
    let reduced = if dof > 0 {
        chi_square / dof as f64
    } else {
        f64::NAN
    };
    let mut warnings = Vec::new();
    let (parameters, correlation) =
        uncertainties(spec, &values, (&jac, &f), weighted, reduced, &mut warnings);
    verdicts(
        "data",
        (weighted, dof, reduced),
        (converged, iterations),
        &mut warnings,
    );
    let (aic, bic) = information_criteria(chi_square, n, p, weighted);
    // NaN never leaves: what is undefined is absent from the results (see the report).
    let evaluations = problem.evaluations.get();
    Ok(FitResult {
        parameters,
        correlation,
        chi_square,
        reduced_chi_square: reduced,
        degrees_of_freedom: dof,
        aic,
        bic,
        converged,
        iterations,
        evaluations,
        residuals,
        predicted: f,
        weighted,
        warnings,
    })
}

/// `objective` (`n` residuals, parameters within `bounds`) solved by the trust-region least
/// squares from the bounds' initial values: the best q, the iterations taken, and whether the
/// solver converged; the first error the objective met that is not a trial point without value.
pub(crate) fn solve<O: Objective>(
    objective: &O,
    bounds: &[Bounds],
    n: usize,
) -> Result<(Vec<f64>, u64, bool), FitError> {
    let p = bounds.len();
    let trial_failed = Cell::new(false);
    // q from the initial values (inside their bounds: checked by the caller).
    let q0: Vec<f64> = bounds.iter().map(|b| b.q_of(b.initial)).collect();
    let steihaug = Steihaug::new()
        .with_epsilon(f64::MIN_POSITIVE)
        .map_err(|e| FitError::Solver(e.to_string()))?
        .with_max_iters(p as u64);
    let solver = LeastSquares {
        inner: TrustRegion::new(steihaug)
            .with_radius(1.0)
            .map_err(|e| FitError::Solver(e.to_string()))?,
        bounds: bounds.to_vec(),
        previous: None,
        rejected: 0,
        trial_failed: &trial_failed,
        floor: 1e-30 * n as f64,
        outcome: None,
    };
    const MAX_ITERATIONS: u64 = 200;
    let solving = Solving {
        objective,
        cache: RefCell::new(None),
        trial_failed: &trial_failed,
        error: RefCell::new(None),
    };
    let run = Executor::new(solving, solver)
        .configure(|s| s.param(q0.clone()).max_iters(MAX_ITERATIONS))
        .ctrlc(false)
        .run();
    match run {
        Ok(mut result) => {
            let solving = result
                .problem
                .take_problem()
                .ok_or_else(|| FitError::Solver("argmin kept the problem".into()))?;
            if let Some(e) = solving.error.borrow_mut().take() {
                return Err(e);
            }
            let state = &result.state;
            let q = state
                .get_best_param()
                .or(state.get_param())
                .cloned()
                .unwrap_or(q0);
            Ok((q, state.get_iter(), result.solver.outcome == Some(true)))
        }
        Err(e) => Err(FitError::Solver(e.to_string())),
    }
}

/// The residuals (yᵢ − fᵢ)/σᵢ of the predictions `f` and their Jacobian in β from the
/// derivatives `g` (σᵢ = 1 where the data have none).
fn weighted_residuals(spec: &FitSpec, f: &[f64], g: &[Vec<f64>]) -> (Vec<f64>, DMatrix<f64>) {
    let (n, p) = (spec.data.len(), spec.parameters.len());
    let mut residuals = Vec::with_capacity(n);
    let mut jac = DMatrix::zeros(n, p);
    for (i, d) in spec.data.iter().enumerate() {
        let s = d.sigma.unwrap_or(1.0);
        residuals.push((d.value - f[i]) / s);
        for j in 0..p {
            jac[(i, j)] = g[i][j] / s;
        }
    }
    (residuals, jac)
}

/// The fitted parameters `values` with their standard errors, and their correlation matrix, from
/// the Jacobian `jac` at the predictions `f` (the noise the data's σ when `weighted`, else
/// estimated by χ²/dof = `reduced`); NaN where the data do not determine them (`warnings` say why).
fn uncertainties(
    spec: &FitSpec,
    values: &[(FitParameter, f64)],
    (jac, f): (&DMatrix<f64>, &[f64]),
    weighted: bool,
    reduced: f64,
    warnings: &mut Vec<String>,
) -> (Vec<Fitted>, Vec<Vec<f64>>) {
    let noise = if weighted { 1.0 } else { reduced.sqrt() };
    // The model's values are located to about 1e-13 of themselves: an effect below 1e-10 of
    // them is rounding, not a dependence.
    let scale: f64 = f
        .iter()
        .zip(&spec.data)
        .map(|(f, d)| (f / d.sigma.unwrap_or(1.0)).powi(2))
        .sum::<f64>()
        .sqrt();
    let names: Vec<String> = values.iter().map(|(p, _)| p.name().to_string()).collect();
    let bounds: Vec<Bounds> = spec.parameters.iter().map(|(_, b)| *b).collect();
    let beta: Vec<f64> = values.iter().map(|(_, v)| *v).collect();
    let (errors, correlation) = standard_errors(
        &names,
        &bounds,
        &beta,
        jac,
        (noise, scale),
        if weighted { 1.0 } else { reduced },
        warnings,
    );
    let parameters = values
        .iter()
        .zip(errors)
        .map(|(&(parameter, value), standard_error)| Fitted {
            parameter,
            value,
            standard_error,
        })
        .collect();
    (parameters, correlation)
}

/// The standard errors and correlation matrix of parameters `names` (bounds `bounds`, values
/// `beta`) from the Jacobian `jac` of the residuals in units of the noise, `noise` the noise
/// in those units and `scale` the size of the model's values in them (what the computing
/// precision is relative to), (JᵀJ)⁻¹ multiplied by `factor`; NaN where the data do not
/// determine them (`warnings` say why).
pub(crate) fn standard_errors(
    names: &[String],
    bounds: &[Bounds],
    beta: &[f64],
    jac: &DMatrix<f64>,
    (noise, scale): (f64, f64),
    factor: f64,
    warnings: &mut Vec<String>,
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let p = beta.len();
    let mut errors = vec![f64::NAN; p];
    let mut correlation = vec![vec![f64::NAN; p]; p];
    let free = identifiable(names, bounds, beta, jac, (noise, scale), warnings);
    covariance(
        jac,
        &free,
        factor,
        names,
        (&mut errors, &mut correlation),
        warnings,
    );
    // A standard error wider than the whole allowed range says nothing the bounds do not.
    for (j, b) in bounds.iter().enumerate() {
        if errors[j] > b.max - b.min {
            warnings.push(format!(
                "{} is not determined by these data: its standard error, {}, is wider than its \
                 whole allowed range [{}, {}] (the curvature of χ² there is nearly flat, or \
                 shared with other parameters), so none is given",
                names[j],
                three_digits(errors[j]),
                number(b.min),
                number(b.max)
            ));
            errors[j] = f64::NAN;
            for (a, row) in correlation.iter_mut().enumerate() {
                row[j] = f64::NAN;
                if a == j {
                    row.iter_mut().for_each(|v| *v = f64::NAN);
                }
            }
        }
    }
    (errors, correlation)
}

/// AIC and BIC of a fit of `p` parameters to `n` points with χ² `chi_square`: from χ² itself
/// when weighted, else from the likelihood of an unknown common σ.
pub(crate) fn information_criteria(
    chi_square: f64,
    n: usize,
    p: usize,
    weighted: bool,
) -> (f64, f64) {
    let (nf, pf) = (n as f64, p as f64);
    if weighted {
        (chi_square + 2.0 * pf, chi_square + pf * nf.ln())
    } else {
        let l = nf * (chi_square / nf).max(f64::MIN_POSITIVE).ln();
        (l + 2.0 * pf, l + pf * nf.ln())
    }
}

/// The model's values of `observable` at the data's points with parameters `values`: the
/// fitted curve (for plots) or synthetic data.
pub fn predict(
    model: &ModelRef,
    base: &Conditions,
    observable: Observable,
    points: &[(Sweep, f64)],
    values: &[(FitParameter, f64)],
    settings: &Settings,
) -> Result<Vec<f64>, FitError> {
    let mut c = *base;
    let mut m = model.clone();
    for &(p, v) in values {
        p.apply(&mut c, &mut m, v)?;
    }
    points
        .iter()
        .map(|&(sweep, at)| {
            value_of(&m, &sweep.conditions(&c, at), observable, settings).map_err(|source| {
                FitError::Model {
                    sweep: sweep.name(),
                    at,
                    parameters: describe(values),
                    source: Box::new(source),
                }
            })
        })
        .collect()
}

/// The fitted curve of `observable` against `sweep` at `xs` (ascending), parameters `values`:
/// for the fixed-load and fixed-grips pull-offs the model's pull-off locus (its folds continued
/// in the sweep where the model can, so the curve also holds the points where the continuation
/// landed, and follows the fold exactly between the requested values), else one evaluation per
/// value. Points where the model has no value are left out.
pub fn curve(
    model: &ModelRef,
    base: &Conditions,
    observable: Observable,
    sweep: Sweep,
    xs: &[f64],
    values: &[(FitParameter, f64)],
    settings: &Settings,
) -> Result<Vec<(f64, f64)>, FitError> {
    let mut c = *base;
    let mut m = model.clone();
    for &(p, v) in values {
        p.apply(&mut c, &mut m, v)?;
    }
    let settings = recording(settings, Record::EventsOnly);
    let at_fold = |e: &super::LocusPoint| match observable {
        Observable::FixedLoad => e.pulloffs.fixed_load.map(|s| s.force),
        _ => e.pulloffs.fixed_grips.map(|s| -s.approach),
    };
    // A locus over the stiffness holds the jumps, not the pull-offs: those come one by one.
    let from_locus = matches!(observable, Observable::FixedLoad | Observable::FixedGrips)
        && sweep != Sweep::Stiffness;
    if from_locus {
        if let Ok(locus) = m.locus(&c, sweep, xs, &settings) {
            return Ok(locus
                .points()
                .into_iter()
                .filter_map(|(e, _)| at_fold(e).map(|y| (e.value, y)))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect());
        }
    }
    Ok(xs
        .iter()
        .filter_map(|&x| {
            let y = value_of(&m, &sweep.conditions(&c, x), observable, &settings).ok()?;
            y.is_finite().then_some((x, y))
        })
        .collect())
}

/// The derivatives ∂f/∂β of `observable` at one point, by the fold system where the model gives
/// it (`None` elsewhere): for tests and diagnostics.
pub fn gradient(
    model: &ModelRef,
    conditions: &Conditions,
    observable: Observable,
    values: &[(FitParameter, f64)],
    settings: &Settings,
) -> Result<Option<Vec<f64>>, ModelError> {
    value_and_gradient(model, conditions, observable, settings, values).map(|(_, g)| g)
}

/// A small reproducible source of Gaussian noise (SplitMix64, then Box–Muller) for synthetic
/// data: the same seed gives the same numbers on every platform.
#[derive(Clone, Debug)]
pub struct Noise {
    state: u64,
    spare: Option<f64>,
}

impl Noise {
    /// A source started from `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            state: seed,
            spare: None,
        }
    }

    /// The next 64 random bits (SplitMix64).
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform on (0, 1), never 0.
    pub(crate) fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Standard normal.
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// Synthetic measurements: the model's values of `observable` at `points` (the other inputs
/// from `base`), each with Gaussian noise of relative size `noise` (σᵢ = noise·|fᵢ|, recorded
/// with the point; none when `noise` is 0) from a [`Noise`] seeded by `seed`. The noise never
/// changes a value's sign (a draw that would is drawn again: `noise` < 1 keeps that rare), and
/// a point where the model's value is not one a fit takes (a jump force of 0 at the bridge's
/// rupture) is an error, [`FitError::NoValue`], rather than a row its own fit would refuse.
pub(crate) fn synthesize(
    model: &ModelRef,
    base: &Conditions,
    observable: Observable,
    points: &[(Sweep, f64)],
    noise: f64,
    seed: u64,
    settings: &Settings,
) -> Result<Vec<DataPoint>, FitError> {
    let values = predict(model, base, observable, points, &[], settings)?;
    let mut rng = Noise::new(seed);
    let mut data = Vec::with_capacity(points.len());
    for (&(sweep, at), f) in points.iter().zip(values) {
        // A fit takes tensile (negative) forces and positive distances only: a jump at the
        // bridge's rupture (F = 0, δ = Z) gives neither, and would be a row the fit refuses.
        let usable = if observable.is_force() {
            f < 0.0
        } else {
            f > 0.0
        };
        if !usable {
            return Err(FitError::NoValue {
                model: model.tag(),
                what: if observable.is_force() {
                    "tensile value of the observable (the jump is where the force vanishes: \
                     choose a softer spring, or snap_off_distance)"
                } else {
                    "positive value of the observable"
                },
                sweep: sweep.name(),
                at,
            });
        }
        let sigma = (noise > 0.0).then(|| noise * f.abs());
        // The noise keeps the value's sign (a normal truncated at zero, redrawn): a pull-off
        // made positive by noise is no measurement anyone would record.
        let value = match sigma {
            None => f,
            Some(s) => loop {
                let v = f + s * rng.normal();
                if v.signum() == f.signum() && v != 0.0 {
                    break v;
                }
            },
        };
        data.push(DataPoint {
            sweep,
            at,
            value,
            sigma,
        });
    }
    Ok(data)
}

/// The parameters the data can determine (the others get a warning and no standard error):
/// not at a bound (the best fit lies outside, so no curvature there describes its uncertainty),
/// and able to move the model by more than the data's noise (`noise`: 1 in units of σ, or the
/// residuals' own scatter without σ) and by more than the model's computing precision when moved
/// across their whole allowed range. The Jacobian `jac` is in residual units (divided by σ).
fn identifiable(
    names: &[String],
    bounds: &[Bounds],
    beta: &[f64],
    jac: &DMatrix<f64>,
    (noise, scale): (f64, f64),
    warnings: &mut Vec<String>,
) -> Vec<usize> {
    let mut free = Vec::new();
    for (j, ((name, &b), &value)) in names.iter().zip(bounds).zip(beta).enumerate() {
        if b.at_bound(value) {
            warnings.push(format!(
                "{} = {} sits at a bound of [{}, {}]: the best fit lies outside, so no \
                 standard error is given",
                name,
                number(value),
                number(b.min),
                number(b.max)
            ));
            continue;
        }
        // The largest change of the model, in noise units, across the whole allowed range.
        let effect = jac.column(j).norm() * (b.max - b.min);
        if !(effect > noise && effect > 1e-10 * scale) {
            warnings.push(format!(
                "{} is not determined by these data: at its fitted value, its effect on the \
                 model, taken across its whole range [{}, {}], is {} of the data's noise{}, so \
                 no standard error is given",
                name,
                number(b.min),
                number(b.max),
                three_digits(effect / noise),
                if effect > 1e-10 * scale {
                    ""
                } else {
                    " (below the model's computing precision: the observable does not depend on \
                     it there)"
                }
            ));
            continue;
        }
        free.push(j);
    }
    free
}

/// Standard errors and correlations of the parameters `free` (columns of `jac`, the others held
/// at their values) from (JᵀJ)⁻¹ × `factor`, computed with the columns scaled to size 1 so that
/// the condition number says how well the data determine them whatever their units. Where that
/// is singular, warnings say which act alike and nothing is given.
fn covariance(
    jac: &DMatrix<f64>,
    free: &[usize],
    factor: f64,
    all_names: &[String],
    (errors, correlation): (&mut [f64], &mut [Vec<f64>]),
    warnings: &mut Vec<String>,
) {
    let q = free.len();
    if q == 0 {
        return;
    }
    let norms: Vec<f64> = free.iter().map(|&j| jac.column(j).norm()).collect();
    let mut scaled = DMatrix::zeros(jac.nrows(), q);
    for (c, (&j, &nj)) in free.iter().zip(&norms).enumerate() {
        scaled.set_column(c, &(jac.column(j) / nj));
    }
    let jtj = scaled.transpose() * &scaled;
    let singular = jtj.clone().svd(false, false).singular_values;
    let (smax, smin) = (singular.max(), singular.min());
    let inverse = (smin > 1e-12 * smax)
        .then(|| jtj.clone().try_inverse())
        .flatten();
    let names: Vec<&str> = free.iter().map(|&j| all_names[j].as_str()).collect();
    let name = |c: usize| names[c];
    let Some(inv) = inverse else {
        warnings.push(format!(
            "the data cannot determine {} independently: JᵀJ is singular to working precision \
             (its smallest singular value is {} of its largest); no standard errors or \
             correlations are given",
            names.join(", "),
            three_digits(smin / smax)
        ));
        // Which parameters act alike: the cosines between the Jacobian's columns.
        for a in 0..q {
            for b in a + 1..q {
                let cosine = jtj[(a, b)];
                if cosine.abs() > 0.99 {
                    warnings.push(format!(
                        "{} and {} change the model's values alike (cosine {:.6} between their \
                         effects): only a combination of them is determined",
                        name(a),
                        name(b),
                        cosine
                    ));
                }
            }
        }
        return;
    };
    for a in 0..q {
        let var = inv[(a, a)] * factor / (norms[a] * norms[a]);
        if var >= 0.0 {
            errors[free[a]] = var.sqrt();
        }
        for b in 0..q {
            correlation[free[a]][free[b]] = inv[(a, b)] / (inv[(a, a)] * inv[(b, b)]).sqrt();
        }
    }
    for a in 0..q {
        for b in a + 1..q {
            let r = correlation[free[a]][free[b]];
            if r.abs() > 0.99 {
                warnings.push(format!(
                    "{} and {} are correlated at {:.4}: the data determine a combination of \
                     them better than each; their standard errors are marginal (each with the \
                     other free) and overstate how well that combination is known",
                    name(a),
                    name(b),
                    r
                ));
            }
        }
    }
}
