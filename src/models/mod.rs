//! Physical models as residuals for the engine, in Maugis units (docs/physics.md, "Maugis units"),
//! with the landmarks a user cares about. The models know nothing about step sizes; the engine
//! knows nothing about adhesion.
//!
//! The rest of the program sees a model only through one object-safe façade, [`Model`]: its
//! path, pull-offs, profile and loci, in SI, with its label, colour and warnings. Each model's
//! module answers all of it, and checks its options' ranges where it is built. How a scene names
//! a model and reads its options (JSON and its schema) is the scene's
//! ([`FAMILIES`](crate::scene::FAMILIES)).

pub mod bradley;
pub(crate) mod conditions;
pub(crate) mod curve_fit;
pub(crate) mod cycle;
pub mod dmt;
pub(crate) mod elliptic;
pub mod fit;
pub mod gap;
pub mod grobelny;
pub(crate) mod interrupt;
pub mod jkr;
pub mod lennard_jones;
pub(crate) mod locus;
pub mod maugis_dugdale;
pub mod meniscus;
pub mod path;
pub(crate) mod profile;
pub(crate) mod spring;
pub(crate) mod warning;

pub use self::{
    conditions::{Conditions, Derived, InputError, Liquid, MaugisUnits, Sphere},
    cycle::{ForceCurve, SiCurvePoint, SiCycleJump},
    interrupt::while_checking,
    locus::{fold_locus, FoldSpec, Locus, LocusEvent, LocusPoint, LocusPulloff, Sweep},
    path::{
        path_run, Control, LandmarkSpec, PathModel, PathRequest, Pulloffs, Roles, Run, SiLandmark,
        SiPoint, Trace, APPROACH, FORCE,
    },
    profile::Profile,
    spring::{JumpAt, LandingOn, SpringPulloff, STIFFNESS},
    warning::{Warning, WarningKind},
};

use std::fmt::Debug;
use std::sync::Arc;

use thiserror::Error;

use crate::continuation::{ContinuationError, Settings};

/// A state of the sphere in Maugis units: force P = F/(πwR), contact radius A = a/ℓ, approach
/// Δ = δR/ℓ², and the outer radius of the meniscus (or Dugdale zone) where the model has one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    /// P = F/(πwR), the force in Maugis units (compressive positive).
    pub force: f64,
    /// A = a/ℓ, the contact radius in Maugis units.
    pub contact_radius: f64,
    /// Δ = δR/ℓ², the approach in Maugis units.
    pub approach: f64,
    /// A₁ (or the Dugdale zone's C).
    pub meniscus_radius: Option<f64>,
}

/// The same state in SI units (N, m, m, m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SiState {
    /// F (N), compressive positive.
    pub force: f64,
    /// a (m).
    pub contact_radius: f64,
    /// δ (m).
    pub approach: f64,
    /// a₁ (m), where the model has a meniscus or cohesive zone.
    pub meniscus_radius: Option<f64>,
}

impl State {
    /// All zero, no meniscus (a rate where none was asked for).
    pub(crate) const ZERO: State = State {
        force: 0.0,
        contact_radius: 0.0,
        approach: 0.0,
        meniscus_radius: None,
    };

    /// The same state in SI units (N, m, m, m), converted with `units`.
    pub fn si(&self, units: &MaugisUnits) -> SiState {
        SiState {
            force: units.force_si(self.force),
            contact_radius: units.length_si(self.contact_radius),
            approach: units.approach_si(self.approach),
            meniscus_radius: self.meniscus_radius.map(|r| units.length_si(r)),
        }
    }
}

/// Failures of a model run.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ModelError {
    /// An input out of range.
    #[error(transparent)]
    Input(#[from] InputError),
    /// No start point on the stable branch at the requested force.
    #[error("no start point at force P = {force:.6e} (Maugis units): {reason}")]
    Start {
        /// The force (Maugis units).
        force: f64,
        /// Why no start point was found there.
        reason: String,
    },
    /// No start point: the contact branch has no stable state at the requested force.
    #[error("no start point at force P = {force:.6e} (Maugis units): {source}")]
    Branch {
        /// The force (Maugis units).
        force: f64,
        /// Why the contact branch has no stable state there.
        #[source]
        source: path::BranchError,
    },
    /// The engine failed (where and why is in the error).
    #[error("continuation failed: {0}")]
    Continuation(#[from] ContinuationError),
    /// The model cannot do what was asked (with the reason).
    #[error("{0}")]
    Unsupported(String),
    /// Stopped by the caller's check ([`while_checking`]).
    #[error("interrupted")]
    Interrupted,
}

/// What a model can be asked, in SI, at given conditions: the object-safe façade every model
/// implements (see the module documentation).
///
/// ```
/// use pulloff::models::meniscus::{Geometry, MeniscusModel};
/// use pulloff::models::{Conditions, Model, PathRequest};
///
/// // The meniscus model on a paraboloid, without a molecular film.
/// let model = MeniscusModel { geometry: Geometry::Paraboloid, film: None };
/// // R = 50 nm, E = 1 GPa, ν = 0.3, water at 300 K, RH = 5 %.
/// let run = model.pulloff(&Conditions::paper_sphere(0.05), &PathRequest::default()).unwrap();
/// let c = run.pulloffs.fixed_load.unwrap();
/// assert!((c.force + 5.932149e-8).abs() < 1e-13);
/// // Beyond 4πRγ, the point-contact value.
/// assert!(-c.force > run.derived.point_contact_force());
/// ```
pub trait Model: Debug + Send + Sync {
    /// The family's name as in scenes ("meniscus").
    fn kind(&self) -> &'static str;

    /// A name unique to this model and its options, for file names ("meniscus",
    /// "meniscus-film-exclude").
    fn tag(&self) -> String {
        self.kind().to_string()
    }

    /// Its name, as messages and legends give it ("JKR", "meniscus model, film excluded").
    fn name(&self) -> String;

    /// Checks the model's options against `conditions` before anything runs (a molecular film
    /// thinner than the sphere, say); `Err` names the option (relative to the model object),
    /// its value and what is allowed. Nothing to check by default. It must not depend on the
    /// humidity: an array of humidities of one sphere is checked once ([`Model::pulloffs`]).
    fn check(&self, _conditions: &Conditions) -> Result<(), InputError> {
        Ok(())
    }

    /// Whether it has a path at all (a pull-off-value model such as Grobelny's has none).
    fn traces_path(&self) -> bool {
        true
    }

    /// The detachment path at `conditions` from the load `request.start_force` (N), with its
    /// points, landmarks and pull-offs in SI and validity warnings.
    fn path(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError>;

    /// The pull-offs and landmarks only (no points): the cheapest route the model has. The
    /// default is the whole [`Model::path`]; a model with a faster route overrides it.
    fn pulloff(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        self.path(conditions, request)
    }

    /// The pull-offs alone, for arrays of many runs (the Python package's `pulloff` over
    /// 100,000 humidities): [`Model::pulloff`]'s numbers and warnings without its run record,
    /// the warnings appended to `warnings` as values. `derived` is `conditions.derive()` (or
    /// [`Derived::with_humidity`]'s equal); the caller checks the rest once for all runs:
    /// [`Model::check`] at `conditions`, `request.settings.validate()`, a finite
    /// `request.start_force`. A request with springs takes [`Model::pulloff`]'s route. The
    /// default is that route, its texts as warnings.
    fn pulloffs(
        &self,
        conditions: &Conditions,
        derived: &Derived,
        request: &PathRequest,
        warnings: &mut Vec<Warning>,
    ) -> Result<Pulloffs<SiState>, ModelError> {
        let _ = derived;
        pulloffs_of_run(self, conditions, request, warnings)
    }

    /// The force-curve cycle under each spring of `springs` (N/m): approach from out of reach,
    /// snap-in, loading to `trigger_force` (N; by default twice the fixed-load pull-off's
    /// tension), retract, snap-off (docs/physics.md, "The whole force-curve cycle"), on the
    /// path traced with `settings`. The run carries the pull-offs and spring jumps too, but no
    /// points (the cycles hold their own).
    fn force_curve(
        &self,
        conditions: &Conditions,
        springs: &[f64],
        trigger_force: Option<f64>,
        settings: &Settings,
    ) -> Result<Run, ModelError> {
        if !self.traces_path() {
            return Err(ModelError::Unsupported(format!(
                "{} has no path, so no force curve",
                self.name()
            )));
        }
        let trigger = match trigger_force {
            Some(f) => f,
            None => default_trigger_force(self, conditions, settings)?,
        };
        let mut run = self.pulloff(
            conditions,
            &PathRequest {
                settings: settings.clone(),
                start_force: trigger,
                springs: springs.to_vec(),
                cycle: true,
            },
        )?;
        if run.force_curves.len() != springs.len() {
            return Err(ModelError::Unsupported(format!(
                "{} gives no force curve at these conditions (no traced path)",
                self.name()
            )));
        }
        run.warnings.extend(self.force_curve_warnings());
        Ok(run)
    }

    /// What a force curve of this model leaves out, said with each run (nothing by default).
    fn force_curve_warnings(&self) -> Vec<String> {
        Vec::new()
    }

    /// The equilibrium at load `force` (N) and the gap around it; by default the model has no
    /// profile ([`ModelError::Unsupported`]).
    fn profile(&self, _conditions: &Conditions, _force: f64) -> Result<Profile, ModelError> {
        Err(ModelError::Unsupported(format!(
            "{} has no gap profile",
            self.name()
        )))
    }

    /// Whether every input of `sweep` enters this model only through λ (so one fold curve in λ
    /// serves the whole sweep).
    fn lambda_family(&self, _sweep: Sweep) -> bool {
        false
    }

    /// The pull-off `which` (Maugis units) and its derivative with respect to ln λ, where the
    /// model is a λ family and that pull-off a fold: implicit differentiation of its fold
    /// system [G; φ] = 0 (docs/physics.md (79)–(80)), one linear solve. `None`: the model has no
    /// such derivative (a fit then differences the model).
    fn pulloff_lambda_derivative(
        &self,
        _conditions: &Conditions,
        _which: Which,
        _settings: &Settings,
    ) -> Option<Result<(State, State), ModelError>> {
        None
    }

    /// This model with its own option `name` set to `value` (a fitted model parameter such as
    /// the meniscus's "film_thickness"); `None` if it has no such option.
    fn with_option(&self, _name: &str, _value: f64) -> Option<ModelRef> {
        None
    }

    /// The value of its option `name`, if it has one.
    fn option(&self, _name: &str) -> Option<f64> {
        None
    }

    /// The pull-offs against the parameter `sweep` at `values` (the other inputs from `base`):
    /// by continuing the folds themselves where the model can, else point by point.
    fn locus(
        &self,
        base: &Conditions,
        sweep: Sweep,
        values: &[f64],
        settings: &Settings,
    ) -> Result<Locus, ModelError> {
        locus::point_by_point(self, base, sweep, values, settings)
    }
}

/// The default trigger force of a force curve (N): twice the tension of the model's fixed-load
/// pull-off, or of 4πRγ cos θ where it has none. Every snap-in lands in tension (at Z ≤ 0 on a
/// state of δ ≥ 0), so any compressive trigger lies above the landing.
pub(crate) fn default_trigger_force<Mo: Model + ?Sized>(
    model: &Mo,
    conditions: &Conditions,
    settings: &Settings,
) -> Result<f64, ModelError> {
    let run = model.pulloff(
        conditions,
        &PathRequest {
            settings: path::recording(settings, crate::continuation::Record::EventsOnly),
            ..PathRequest::default()
        },
    )?;
    let tension = match run.pulloffs.fixed_load {
        Some(c) if c.force < 0.0 => -c.force,
        _ => run.derived.point_contact_force(),
    };
    Ok(2.0 * tension)
}

/// [`Model::pulloffs`] by way of the model's run.
pub(crate) fn pulloffs_of_run<M: Model + ?Sized>(
    model: &M,
    conditions: &Conditions,
    request: &PathRequest,
    warnings: &mut Vec<Warning>,
) -> Result<Pulloffs<SiState>, ModelError> {
    let run = model.pulloff(conditions, request)?;
    warnings.extend(run.warnings.into_iter().map(Warning::from));
    Ok(run.pulloffs)
}

/// The checks every route of a built-in model runs before it computes, the library's as the
/// scene's: the model's options against the conditions ([`Model::check`]), the request's
/// settings ([`Settings::validate`]), its start force (finite) and its springs (within
/// [`STIFFNESS`], at most 62). The conditions themselves are checked where the route derives
/// them ([`Conditions::derive`]), once.
pub(crate) fn checked<M: Model + ?Sized>(
    model: &M,
    conditions: &Conditions,
    request: &PathRequest,
) -> Result<(), ModelError> {
    model.check(conditions)?;
    request.settings.validate()?;
    if !request.start_force.is_finite() {
        return Err(InputError::new(
            "start_force",
            format!("{:?}", request.start_force),
            "a finite force in N",
        )
        .into());
    }
    path::check_springs(&request.springs)?;
    Ok(())
}

/// A shared handle to a configured model.
pub type ModelRef = Arc<dyn Model>;

/// Which of the paper's two pull-offs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Which {
    /// Under fixed load.
    FixedLoad,
    /// Under fixed grips.
    FixedGrips,
}

/// The state at a fold and its derivative with respect to the fold curve's parameter: the
/// fold of `spec` on `chart`, solved at the model's own parameter, then one linear solve.
pub(crate) fn fold_sensitivity<P, L, const M: usize, const N: usize>(
    model: &P,
    lens: L,
    chart: P::Chart,
    condition: crate::continuation::FoldCondition<P::Indicator>,
    guess: &nalgebra::SVector<f64, N>,
    settings: &Settings,
) -> Result<(nalgebra::SVector<f64, N>, nalgebra::SVector<f64, N>), ModelError>
where
    P: crate::continuation::Problem<M, N>,
    L: crate::continuation::Lens<P>,
{
    let p = lens.get(model);
    let curve = crate::continuation::FoldCurve::new(model, lens, chart, condition, 1.0, vec![]);
    let mut stats = crate::continuation::Stats::default();
    let x = curve.fold_at(guess, p, settings, &mut stats)?;
    let d = curve.parameter_derivative(&x, p).ok_or_else(|| {
        ModelError::Unsupported("the fold system is singular there (a cusp)".into())
    })?;
    Ok((x, d))
}
