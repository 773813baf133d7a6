//! JKR (PHYSICS.md, "Models it is compared against") in Maugis units:
//! P = A³ − √(6A³), Δ = A² − (2/3)√(6A). Traced in b = √A, in which the path is smooth through
//! its end A = 0: coordinates (P, b, Δ), G = (P − b⁶ + √6 b³, Δ − b⁴ + (2/3)√6 b).
//! Fixed load P at the fold of P (A³ = 3/2), fixed grips P′ at the fold of Δ (A³ = 1/6).

use nalgebra::{matrix, vector, SMatrix, SVector};

use crate::continuation::{ChartId, Event, EventAction, Heading, Parametric, Problem, Start};

use super::{stable_root, LandmarkSpec, Model, ModelError, ModelKind, Roles, State};

const SQRT6: f64 = 2.449_489_742_783_178;

#[derive(Clone, Debug)]
pub struct Jkr {
    events: Vec<Event>,
}

impl Default for Jkr {
    fn default() -> Self {
        Self {
            events: vec![
                Event::fold("fixed load", 0, EventAction::Report),
                Event::fold("fixed grips", 2, EventAction::Report),
                Event::crossing("end", 1, 0.0, EventAction::Terminate),
            ],
        }
    }
}

impl Jkr {
    /// P(A) on the contact branch.
    pub fn force(a: f64) -> f64 {
        a * a * a - SQRT6 * a.powf(1.5)
    }

    /// Δ(A) on the contact branch.
    pub fn approach(a: f64) -> f64 {
        a * a - 2.0 / 3.0 * (6.0 * a).sqrt()
    }
}

const LANDMARKS: [LandmarkSpec; 3] = [
    LandmarkSpec {
        event: "fixed load",
        label: "P",
        roles: Roles::FIXED_LOAD,
        description: "JKR fixed-load pull-off: F = -3 pi R gamma",
    },
    LandmarkSpec {
        event: "fixed grips",
        label: "P'",
        roles: Roles::FIXED_GRIPS,
        description: "JKR fixed-grips pull-off: F = -(5/3) pi R gamma",
    },
    LandmarkSpec {
        event: "end",
        label: "O",
        roles: Roles::NONE,
        description: "end of the JKR branch, a = 0",
    },
];

impl Problem<2, 3> for Jkr {
    fn coordinate_names(&self) -> [&'static str; 3] {
        ["force", "sqrt_contact_radius", "approach"]
    }
    fn residual(&self, _: ChartId, x: &SVector<f64, 3>) -> SVector<f64, 2> {
        let b = x[1];
        let b3 = b * b * b;
        vector![
            x[0] - b3 * b3 + SQRT6 * b3,
            x[2] - b3 * b + 2.0 / 3.0 * SQRT6 * b
        ]
    }
    fn jacobian(&self, _: ChartId, x: &SVector<f64, 3>) -> SMatrix<f64, 2, 3> {
        let b = x[1];
        let b2 = b * b;
        matrix![
            1.0, -6.0 * b2 * b2 * b + 3.0 * SQRT6 * b2, 0.0;
            0.0, -4.0 * b2 * b + 2.0 / 3.0 * SQRT6, 1.0
        ]
    }
    fn scales(&self) -> SVector<f64, 3> {
        vector![1.5, 1.0, 1.0]
    }
    fn events(&self, _: ChartId) -> &[Event] {
        &self.events
    }
}

/// JKR in Maugis units has no parameter: a fold curve of it in any parameter is a line, and its
/// SI locus (against E, R or w) comes from the units alone.
impl Parametric<2, 3> for Jkr {
    fn parameter_name(&self) -> &'static str {
        "ln_lambda"
    }
    fn residual_at(&self, c: ChartId, x: &SVector<f64, 3>, _: f64) -> SVector<f64, 2> {
        self.residual(c, x)
    }
    fn jacobian_at(&self, c: ChartId, x: &SVector<f64, 3>, _: f64) -> SMatrix<f64, 2, 3> {
        self.jacobian(c, x)
    }
}

impl Model<2, 3> for Jkr {
    fn kind(&self) -> ModelKind {
        ModelKind::Jkr
    }

    fn start(&self, force: f64) -> Result<Start<3>, ModelError> {
        let a = stable_root(force, |a| Some(Jkr::force(a)), 1.0)
            .map_err(|reason| ModelError::Start { force, reason })?;
        Ok(Start {
            chart: 0,
            point: vector![Jkr::force(a), a.sqrt(), Jkr::approach(a)],
            fixed: 1,
            heading: Heading::decreasing(1),
        })
    }

    fn state(&self, _: ChartId, x: &SVector<f64, 3>) -> State {
        State {
            force: x[0],
            contact_radius: x[1] * x[1],
            approach: x[2],
            meniscus_radius: None,
        }
    }

    fn landmarks(&self) -> &[LandmarkSpec] {
        &LANDMARKS
    }
}
