//! Physical models as residuals for the engine, in Maugis units (PHYSICS.md), with the landmarks
//! a user cares about. The models know nothing about step sizes; the engine knows nothing about
//! adhesion.

pub mod bradley;
pub mod conditions;
pub mod dmt;
pub mod double_double;
pub mod elliptic;
pub mod gap;
pub mod jkr;
pub mod locus;
pub mod maugis_dugdale;
pub mod meniscus;
mod path;
pub mod profile;
pub mod reference;
mod run;

pub use conditions::{Conditions, Derived, InputError, Liquid, MaugisUnits, Sphere};
pub use path::{direct_trace, stable_root, trace, Landmark, Trace, TracePoint};
pub use run::{run, ModelSpec, Run, SiLandmark, SiPoint};

use nalgebra::SVector;
use thiserror::Error;

use crate::continuation::{ChartId, ContinuationError, Problem, Settings, Start};

/// The models pulloff knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ModelKind {
    Meniscus,
    Jkr,
    Dmt,
    Bradley,
    MaugisDugdale,
    Grobelny,
}

impl ModelKind {
    pub const ALL: [ModelKind; 6] = [
        ModelKind::Meniscus,
        ModelKind::Jkr,
        ModelKind::Dmt,
        ModelKind::Bradley,
        ModelKind::MaugisDugdale,
        ModelKind::Grobelny,
    ];

    /// The name used in scenes and outputs.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Meniscus => "meniscus",
            ModelKind::Jkr => "jkr",
            ModelKind::Dmt => "dmt",
            ModelKind::Bradley => "bradley",
            ModelKind::MaugisDugdale => "maugis_dugdale",
            ModelKind::Grobelny => "grobelny",
        }
    }
}

/// A state of the sphere in Maugis units: force P = F/(πwR), contact radius A = a/ℓ, approach
/// Δ = δR/ℓ², and the outer radius of the meniscus (or Dugdale zone) where the model has one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    pub force: f64,
    pub contact_radius: f64,
    pub approach: f64,
    pub meniscus_radius: Option<f64>,
}

/// The same state in SI units (N, m, m, m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SiState {
    pub force: f64,
    pub contact_radius: f64,
    pub approach: f64,
    pub meniscus_radius: Option<f64>,
}

impl State {
    pub fn si(&self, units: &MaugisUnits) -> SiState {
        SiState {
            force: units.force_si(self.force),
            contact_radius: units.length_si(self.contact_radius),
            approach: units.approach_si(self.approach),
            meniscus_radius: self.meniscus_radius.map(|r| units.length_si(r)),
        }
    }
}

/// Which pull-off a landmark is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Roles {
    pub fixed_load: bool,
    pub fixed_grips: bool,
}

impl Roles {
    pub const NONE: Roles = Roles {
        fixed_load: false,
        fixed_grips: false,
    };
    pub const FIXED_LOAD: Roles = Roles {
        fixed_load: true,
        fixed_grips: false,
    };
    pub const FIXED_GRIPS: Roles = Roles {
        fixed_load: false,
        fixed_grips: true,
    };
    pub const BOTH: Roles = Roles {
        fixed_load: true,
        fixed_grips: true,
    };
}

/// A landmark of a model's path: the engine event that marks it, its label (as in the paper's
/// figures) and which pull-off it can be. Where several landmarks can be the same pull-off, the
/// first of them in the model's list that was located is it (the meniscus model with the film
/// excluded may have no fold C: its force then falls monotonically to D, which is the pull-off).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandmarkSpec {
    pub event: &'static str,
    pub label: &'static str,
    pub roles: Roles,
    pub description: &'static str,
}

/// Failures of a model run.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ModelError {
    #[error(transparent)]
    Input(#[from] InputError),
    #[error("no start point at force P = {force:.6e} (Maugis units): {reason}")]
    Start { force: f64, reason: String },
    #[error("continuation failed: {0}")]
    Continuation(#[from] ContinuationError),
    #[error("{0}")]
    Unsupported(String),
}

/// A physical model the engine can trace: a [`Problem`] plus where its detachment path starts,
/// what its points mean, and which of its events are the pull-offs.
pub trait Model<const M: usize, const N: usize>: Problem<M, N> {
    fn kind(&self) -> ModelKind;

    /// The start of the detachment path on the stable contact branch at force `force`.
    fn start(&self, force: f64) -> Result<Start<N>, ModelError>;

    /// The physical state of a point of `chart`.
    fn state(&self, chart: ChartId, x: &SVector<f64, N>) -> State;

    /// The landmarks located along the path.
    fn landmarks(&self) -> &[LandmarkSpec];

    /// Why a pull-off is absent when its landmark was not met (said as a warning).
    fn missing_pulloff(&self, fixed_grips: bool) -> String {
        format!(
            "{}: no {} pull-off was found on the traced path",
            self.kind().name(),
            if fixed_grips {
                "fixed-grips"
            } else {
                "fixed-load"
            }
        )
    }

    /// Warnings that hold for the whole run (outside the model's validity, and so on).
    fn warnings(&self) -> Vec<String> {
        Vec::new()
    }

    /// The landmarks without the path, where the model can find them directly (a pull-off-only
    /// run: "model only what a scene needs"); `None` traces the path instead.
    fn direct(&self, _settings: &Settings, _start_force: f64) -> Option<Result<Trace, ModelError>> {
        None
    }
}
