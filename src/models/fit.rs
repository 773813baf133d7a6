//! Fitting a model to measured pull-offs (docs/physics.md, "Fitting models to measured pull-off
//! forces", (73)–(83)): which contact angle, radius, modulus, surface tension, molecular volume or
//! film thickness explains the data, how well each is determined, and how well the model does.
//!
//! Weighted least squares χ² = Σ ((yᵢ − fᵢ(β))/σᵢ)², minimised by Levenberg–Marquardt in
//! unbounded variables q: each parameter β = lo + (hi − lo)/(1 + e^(−q)) stays inside its bounds.
//! (argmin's Gauss–Newton, tried first, stops with an error where JᵀJ is singular, exactly the
//! unidentifiable fits a user most needs told about, and cannot treat a trial point where the
//! model has no value as a rejected step; the damped solve here does both.) The model's derivatives with respect to β come
//! from the fold system itself where the model is a λ family and the pull-off a fold (one linear
//! solve: [`Model::pulloff_lambda_derivative`], then the chain rule through λ and the units);
//! elsewhere from central differences of the model. Standard errors from (JᵀWJ)⁻¹ at the
//! optimum, scaled by χ²/dof when the data carry no σ.

use std::f64::consts::PI;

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
    pub const ALL: [FitParameter; 6] = [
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
    pub fn from_name(name: &str) -> Option<Self> {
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
    fn apply(self, c: &mut Conditions, model: &mut ModelRef, value: f64) -> Result<(), FitError> {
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
}

impl Observable {
    /// Whether it is a force (else a distance).
    pub fn is_force(&self) -> bool {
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
    /// Its value.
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

/// What to fit.
#[derive(Clone, Debug, PartialEq)]
pub struct FitSpec {
    /// What the data measure.
    pub observable: Observable,
    /// The measurements.
    pub data: Vec<DataPoint>,
    /// The adjusted parameters, each with its bounds.
    pub parameters: Vec<(FitParameter, Bounds)>,
}

/// A fitted parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fitted {
    /// Which.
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
        /// Its value.
        at: f64,
        /// The parameters tried.
        parameters: String,
        /// Why.
        #[source]
        source: Box<ModelError>,
    },
    /// The model has no value of the observable there (no such pull-off).
    #[error("{model} has no {what} at {sweep} = {at}")]
    NoValue {
        /// The model.
        model: String,
        /// The missing quantity.
        what: &'static str,
        /// The sweep variable.
        sweep: &'static str,
        /// Its value.
        at: f64,
    },
    /// The parameter is not one of the model's.
    #[error("{parameter} is not a parameter of {model}")]
    NotAParameter {
        /// The parameter.
        parameter: &'static str,
        /// The model.
        model: String,
    },
    /// Fewer points than parameters, or none.
    #[error("{points} data points cannot determine {parameters} parameters")]
    TooFewPoints {
        /// Points.
        points: usize,
        /// Parameters.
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

/// A number in messages: plain between 1e-3 and 1e5, else in exponent form (shortest digits).
fn number(v: f64) -> String {
    if v == 0.0 || (1e-3..1e5).contains(&v.abs()) {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

fn logistic(q: f64) -> f64 {
    if q >= 0.0 {
        1.0 / (1.0 + (-q).exp())
    } else {
        let e = q.exp();
        e / (1.0 + e)
    }
}

/// The least-squares problem in the unbounded variables q.
struct Problem<'a> {
    model: &'a ModelRef,
    base: &'a Conditions,
    spec: &'a FitSpec,
    settings: &'a Settings,
    /// Weighted residuals are divided by this (the data's typical size when σ is absent), so that
    /// the solver's tolerances are relative.
    scale: f64,
    evaluations: usize,
}

impl Problem<'_> {
    fn parameters(&self, q: &DVector<f64>) -> Vec<(FitParameter, f64)> {
        self.spec
            .parameters
            .iter()
            .zip(q.iter())
            .map(|(&(p, b), &qi)| (p, b.min + (b.max - b.min) * logistic(qi)))
            .collect()
    }

    fn describe(values: &[(FitParameter, f64)]) -> String {
        values
            .iter()
            .map(|(p, v)| format!("{} = {}", p.name(), number(*v)))
            .collect::<Vec<_>>()
            .join(", ")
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
        &mut self,
        values: &[(FitParameter, f64)],
        derivatives: bool,
    ) -> Result<(Vec<f64>, Vec<Vec<f64>>), FitError> {
        let (base, model) = self.configured(values)?;
        let observable = self.spec.observable;
        let mut f = Vec::with_capacity(self.spec.data.len());
        let mut grad = Vec::with_capacity(self.spec.data.len());
        for d in &self.spec.data {
            let c = d.sweep.conditions(&base, d.at);
            let fail = |source: ModelError| FitError::Model {
                sweep: d.sweep.name(),
                at: d.at,
                parameters: Self::describe(values),
                source: Box::new(source),
            };
            self.evaluations += 1;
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
                            self.evaluations += 1;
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
        &mut self,
        q: &DVector<f64>,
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
                    let s = logistic(qj);
                    let dbeta_dq = (b.max - b.min) * s * (1.0 - s);
                    jac[(i, j)] = -g[i][j] * dbeta_dq * w;
                }
            }
        }
        Ok((r, jac))
    }
}

/// How a Levenberg–Marquardt run ended.
struct Minimum {
    q: DVector<f64>,
    iterations: u64,
    converged: bool,
}

/// Levenberg–Marquardt on ½‖r(q)‖² (docs/physics.md (74)): the step (JᵀJ + μ D) Δq = −Jᵀr with
/// D = diag(JᵀJ), μ lowered after a step that reduces the cost as predicted and raised after
/// one that does not (Nielsen's rule); a trial point where the model fails counts as a step
/// that does not reduce the cost. Converged when the parameters β move by less than 1e-10
/// relative, when the residuals are orthogonal to the Jacobian's columns to 1e-12, or when they
/// vanish.
fn levenberg_marquardt(problem: &mut Problem, q0: DVector<f64>) -> Result<Minimum, FitError> {
    const MAX_ITERATIONS: u64 = 200;
    let p = q0.len();
    let mut q = q0;
    let (mut r, jac) = problem.evaluate(&q, true)?;
    let mut jac = jac.expect("asked for");
    let mut cost = 0.5 * r.norm_squared();
    let mut mu = -1.0;
    let mut nu = 2.0;
    let size = |r: &DVector<f64>| r.norm_squared();
    let floor = 1e-30 * problem.spec.data.len() as f64;
    for iteration in 1..=MAX_ITERATIONS {
        let a = jac.transpose() * &jac;
        let g = jac.transpose() * &r;
        // Orthogonality of r to each column of J (MINPACK's gtol), or r = 0.
        let rn = r.norm();
        let orthogonal = (0..p).all(|j| {
            let cn = jac.column(j).norm();
            cn == 0.0 || g[j].abs() <= 1e-12 * cn * rn
        });
        if size(&r) <= floor || orthogonal {
            return Ok(Minimum {
                q,
                iterations: iteration - 1,
                converged: true,
            });
        }
        let diag: Vec<f64> = (0..p)
            .map(|j| a[(j, j)].max(1e-300 * (1.0 + a.diagonal().max())))
            .collect();
        if mu < 0.0 {
            mu = 1e-3 * diag.iter().cloned().fold(0.0, f64::max);
        }
        loop {
            let mut damped = a.clone();
            for j in 0..p {
                damped[(j, j)] += mu * diag[j];
            }
            let step = damped.cholesky().map(|c| c.solve(&(-&g)));
            let Some(step) = step.filter(|s| s.iter().all(|x| x.is_finite())) else {
                mu *= nu;
                nu *= 2.0;
                if !(mu.is_finite() && mu < 1e300) {
                    return Ok(Minimum {
                        q,
                        iterations: iteration,
                        converged: false,
                    });
                }
                continue;
            };
            let trial = &q + &step;
            let predicted =
                0.5 * step.dot(&(step.component_mul(&DVector::from_column_slice(&diag)) * mu - &g));
            let tried = problem.evaluate(&trial, false);
            let new_cost = match &tried {
                Ok((rt, _)) => 0.5 * rt.norm_squared(),
                Err(FitError::Model { .. }) => f64::INFINITY,
                Err(_) => return Err(tried.unwrap_err()),
            };
            let rho = (cost - new_cost) / predicted;
            if new_cost < cost && rho > 0.0 {
                let before = problem.parameters(&q);
                let after = problem.parameters(&trial);
                let small = before.iter().zip(&after).zip(&problem.spec.parameters).all(
                    |(((_, b0), (_, b1)), (_, bounds))| {
                        (b1 - b0).abs() <= 1e-10 * b1.abs().max(1e-6 * (bounds.max - bounds.min))
                    },
                );
                let (rt, jt) = problem.evaluate(&trial, true)?;
                q = trial;
                r = rt;
                jac = jt.expect("asked for");
                cost = 0.5 * r.norm_squared();
                mu *= (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
                nu = 2.0;
                if small {
                    return Ok(Minimum {
                        q,
                        iterations: iteration,
                        converged: true,
                    });
                }
                break;
            }
            mu *= nu;
            nu *= 2.0;
            if !(mu.is_finite() && mu < 1e300) {
                // No step reduces the cost: q is a minimum to rounding.
                return Ok(Minimum {
                    q,
                    iterations: iteration,
                    converged: true,
                });
            }
        }
    }
    Ok(Minimum {
        q,
        iterations: MAX_ITERATIONS,
        converged: false,
    })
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
    let mut problem = Problem {
        model,
        base,
        spec,
        settings,
        scale,
        evaluations: 0,
    };
    // q from the initial values (inside their bounds: checked by the caller).
    let q0 = DVector::from_iterator(
        p,
        spec.parameters.iter().map(|(_, b)| {
            let s = ((b.initial - b.min) / (b.max - b.min)).clamp(1e-12, 1.0 - 1e-12);
            (s / (1.0 - s)).ln()
        }),
    );
    let Minimum {
        q,
        iterations,
        converged,
    } = levenberg_marquardt(&mut problem, q0)?;
    // At the optimum: residuals and the Jacobian in β (not q) for the covariance.
    let values = problem.parameters(&q);
    let (f, g) = problem.predict(&values, true)?;
    let mut residuals = Vec::with_capacity(n);
    let mut jac = DMatrix::zeros(n, p);
    for (i, d) in spec.data.iter().enumerate() {
        let s = d.sigma.unwrap_or(1.0);
        residuals.push((d.value - f[i]) / s);
        for j in 0..p {
            jac[(i, j)] = g[i][j] / s;
        }
    }
    let chi_square: f64 = residuals.iter().map(|r| r * r).sum();
    let dof = n - p;
    let reduced = if dof > 0 {
        chi_square / dof as f64
    } else {
        f64::NAN
    };
    let mut warnings = Vec::new();
    // Covariance (JᵀJ)⁻¹, scaled by χ²/dof without σ; columns scaled to size 1 first so that
    // the condition number says how well the data determine the parameters, whatever their
    // units.
    let norms: Vec<f64> = (0..p)
        .map(|j| jac.column(j).norm().max(f64::MIN_POSITIVE))
        .collect();
    let mut scaled = jac.clone();
    for (j, &nj) in norms.iter().enumerate() {
        scaled.column_mut(j).unscale_mut(nj);
    }
    let jtj = scaled.transpose() * &scaled;
    let svd = jtj.clone().svd(false, false);
    let (smax, smin) = (svd.singular_values.max(), svd.singular_values.min());
    let factor = if weighted { 1.0 } else { reduced };
    let mut parameters: Vec<Fitted> = values
        .iter()
        .map(|&(parameter, value)| Fitted {
            parameter,
            value,
            standard_error: f64::NAN,
        })
        .collect();
    let mut correlation = vec![vec![f64::NAN; p]; p];
    let inverse = (smin > 1e-12 * smax)
        .then(|| jtj.clone().try_inverse())
        .flatten();
    match &inverse {
        Some(inv) => {
            for j in 0..p {
                let var = inv[(j, j)] * factor / (norms[j] * norms[j]);
                if var >= 0.0 {
                    parameters[j].standard_error = var.sqrt();
                }
                for k in 0..p {
                    correlation[j][k] = inv[(j, k)] / (inv[(j, j)] * inv[(k, k)]).sqrt();
                }
            }
            for j in 0..p {
                for k in j + 1..p {
                    if correlation[j][k].abs() > 0.99 {
                        warnings.push(format!(
                            "{} and {} are correlated at {:.4}: the data determine a \
                             combination of them better than each",
                            values[j].0.name(),
                            values[k].0.name(),
                            correlation[j][k]
                        ));
                    }
                }
            }
        }
        None => {
            warnings.push(format!(
                "the data cannot determine the parameters independently: JᵀJ is singular to \
                 working precision (condition number {:.1e}); no standard errors or \
                 correlations are given",
                smax / smin.max(f64::MIN_POSITIVE)
            ));
            // Which parameters act alike: the cosines between the Jacobian's columns.
            for j in 0..p {
                if jac.column(j).norm() == 0.0 {
                    warnings.push(format!(
                        "{} does not change the model's values at these data",
                        values[j].0.name()
                    ));
                }
                for k in j + 1..p {
                    let cosine = jtj[(j, k)];
                    if cosine.abs() > 0.99 {
                        warnings.push(format!(
                            "{} and {} change the model's values alike (cosine {:.6} between \
                             their effects): only a combination of them is determined",
                            values[j].0.name(),
                            values[k].0.name(),
                            cosine
                        ));
                    }
                }
            }
        }
    }
    for (&(param, b), fitted) in spec.parameters.iter().zip(&parameters) {
        let room = (b.max - b.min) * 1e-6;
        if fitted.value - b.min <= room || b.max - fitted.value <= room {
            warnings.push(format!(
                "{} = {} sits at a bound of [{}, {}]: the best fit lies outside, its standard \
                 error is not meaningful",
                param.name(),
                number(fitted.value),
                number(b.min),
                number(b.max)
            ));
        }
    }
    if !converged {
        warnings.push(format!(
            "the solver stopped after {iterations} iterations without converging"
        ));
    }
    let (nf, pf) = (n as f64, p as f64);
    let (aic, bic) = if weighted {
        (chi_square + 2.0 * pf, chi_square + pf * nf.ln())
    } else {
        let l = nf * (chi_square / nf).max(f64::MIN_POSITIVE).ln();
        (l + 2.0 * pf, l + pf * nf.ln())
    };
    // NaN never leaves: what is undefined is absent from the results (see the report).
    let evaluations = problem.evaluations;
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
                    parameters: Problem::describe(values),
                    source: Box::new(source),
                }
            })
        })
        .collect()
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
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform on (0, 1), never 0.
    pub fn uniform(&mut self) -> f64 {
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
/// with the point; none when `noise` is 0) from a [`Noise`] seeded by `seed`.
pub fn synthesize(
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
    Ok(points
        .iter()
        .zip(values)
        .map(|(&(sweep, at), f)| {
            let sigma = (noise > 0.0).then(|| noise * f.abs());
            DataPoint {
                sweep,
                at,
                value: f + sigma.map_or(0.0, |s| s * rng.normal()),
                sigma,
            }
        })
        .collect())
}
