//! Maugis–Dugdale (PHYSICS.md) in the stable form of `gap`: with u = √(c² − A²) (c the outer
//! radius of the Dugdale zone) and φ = atan2(u, A),
//!   (λ/2) f(A, u) + (4λ²/3) g(A, u) = 1,   P = A³ − λ k(A, u),   Δ = A² − (4/3) λ u,
//! where f is the same Hertz-gap function as the meniscus model (the Dugdale zone ends where the
//! Hertz part of the gap reaches h₀), so one function serves both. Coordinates (P, A, Δ, u), one
//! chart ending at A = 0. P and Δ both turn in A there, so the folds are located as zeros of
//! (dP/dA)/A and (dΔ/dA)/A along the branch, which stay finite and nonzero at A = 0.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{matrix, vector, SMatrix, SVector};

use crate::continuation::{
    brent_root, ChartId, Direction, Event, EventAction, Heading, Parametric, Problem, Start,
};

use super::gap::{dugdale_g, dugdale_k, hertz_gap};
use super::{stable_root, LandmarkSpec, Model, ModelError, ModelKind, Roles, State};

#[derive(Clone, Debug)]
pub struct MaugisDugdale {
    lambda: f64,
    scales: SVector<f64, 4>,
    events: Vec<Event>,
}

const LANDMARKS: [LandmarkSpec; 3] = [
    LandmarkSpec {
        event: "C",
        label: "C",
        roles: Roles::FIXED_LOAD,
        description: "Maugis-Dugdale fixed-load pull-off: fold of P",
    },
    LandmarkSpec {
        event: "G",
        label: "G",
        roles: Roles::FIXED_GRIPS,
        description: "Maugis-Dugdale fixed-grips pull-off: fold of delta on the contact branch",
    },
    LandmarkSpec {
        event: "end",
        label: "E",
        roles: Roles::NONE,
        description: "end of the contact branch, a = 0",
    },
];

impl MaugisDugdale {
    pub fn new(lambda: f64) -> Result<Self, ModelError> {
        if !(lambda.is_finite() && lambda > 0.0) {
            return Err(ModelError::Unsupported(format!(
                "Maugis-Dugdale needs a finite lambda > 0, got {lambda}"
            )));
        }
        let mut model = Self {
            lambda,
            scales: vector![2.0, 1.0, 1.0, 1.0],
            events: vec![
                // Both slopes turn from positive (stable) to negative at their folds.
                Event::indicator("C", 0, EventAction::Report).crossing_only(Direction::Falling),
                Event::indicator("G", 1, EventAction::Report).crossing_only(Direction::Falling),
                Event::crossing("end", 1, 0.0, EventAction::Terminate),
            ],
        };
        let a0 = stable_root(0.0, |a| model.contact_state(a).map(|s| s.0), 1.0)
            .map_err(|reason| ModelError::Start { force: 0.0, reason })?;
        let (_, u0) = model.contact_state(a0).ok_or_else(|| ModelError::Start {
            force: 0.0,
            reason: "no Dugdale zone at zero load".into(),
        })?;
        let u_end = model.zone_width(0.0).unwrap_or(u0);
        let d_end = 4.0 / 3.0 * lambda * u_end;
        model.scales = vector![2.0, a0, (a0 * a0).max(d_end), u0.max(u_end)];
        Ok(model)
    }

    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    fn zone_equation(&self, a: f64, u: f64) -> (f64, f64, f64) {
        zone_equation(self.lambda, a, u)
    }

    /// u of the Dugdale zone at contact radius A.
    pub fn zone_width(&self, a: f64) -> Option<f64> {
        // Both terms grow with u and g ≥ 0, so (λ/2) f ≤ 1 and f ≥ (π/2)(u² − A²) bound u.
        let hi = (a * a + 4.0 / (PI * self.lambda)).sqrt() * 1.000_001 + 1e-300;
        let g = |u: f64| self.zone_equation(a, u).0;
        let f_hi = g(hi);
        if !(f_hi >= 0.0) {
            return None;
        }
        brent_root::<()>(|u| Ok(g(u)), 0.0, hi, -1.0, f_hi, 0.0, 200)
            .ok()
            .map(|r| r.0)
    }

    /// (P, u) at contact radius A.
    pub fn contact_state(&self, a: f64) -> Option<(f64, f64)> {
        let u = self.zone_width(a)?;
        Some((a * a * a - self.lambda * dugdale_k(a, u).value, u))
    }

    /// (dP/dA)/A (`id` 0) or (dΔ/dA)/A (`id` 1) along the contact branch at A.
    pub fn slope_at(&self, a: f64, id: usize) -> Option<f64> {
        let (p, u) = self.contact_state(a)?;
        let x = vector![p, a, a * a - 4.0 / 3.0 * self.lambda * u, u];
        Some(slope(self.lambda, id, &x))
    }

    /// (P, Δ, m = c/A) at contact radius A.
    pub fn point(&self, a: f64) -> Option<(f64, f64, f64)> {
        let (p, u) = self.contact_state(a)?;
        Some((p, a * a - 4.0 / 3.0 * self.lambda * u, a.hypot(u) / a))
    }

    /// The A = 0 end of the contact branch, in closed form: (π λ/4) u² + (4λ²/3)(π/2 − 1) u = 1.
    pub fn end_width(&self) -> f64 {
        let l = self.lambda;
        let qa = 0.25 * PI * l;
        let qb = 4.0 * l * l / 3.0 * (FRAC_PI_2 - 1.0);
        2.0 / (qb + (qb * qb + 4.0 * qa).sqrt())
    }
}

impl Problem<3, 4> for MaugisDugdale {
    fn coordinate_names(&self) -> [&'static str; 4] {
        ["force", "contact_radius", "approach", "zone_width"]
    }
    fn residual(&self, _: ChartId, x: &SVector<f64, 4>) -> SVector<f64, 3> {
        residual(self.lambda, x)
    }
    fn jacobian(&self, _: ChartId, x: &SVector<f64, 4>) -> SMatrix<f64, 3, 4> {
        jacobian(self.lambda, x)
    }
    fn evaluate(&self, _: ChartId, x: &SVector<f64, 4>) -> (SVector<f64, 3>, SMatrix<f64, 3, 4>) {
        evaluate(self.lambda, x)
    }
    fn scales(&self) -> SVector<f64, 4> {
        self.scales
    }
    fn events(&self, _: ChartId) -> &[Event] {
        &self.events
    }
    fn indicator(&self, _: ChartId, id: usize, x: &SVector<f64, 4>) -> f64 {
        slope(self.lambda, id, x)
    }
}

impl Parametric<3, 4> for MaugisDugdale {
    /// ln λ: a sweep of humidity spans decades of λ, and equal steps in ln λ weigh them alike.
    fn parameter_name(&self) -> &'static str {
        "ln_lambda"
    }
    fn residual_at(&self, _: ChartId, x: &SVector<f64, 4>, ln_lambda: f64) -> SVector<f64, 3> {
        residual(ln_lambda.exp(), x)
    }
    fn jacobian_at(&self, _: ChartId, x: &SVector<f64, 4>, ln_lambda: f64) -> SMatrix<f64, 3, 4> {
        jacobian(ln_lambda.exp(), x)
    }
    fn indicator_at(&self, _: ChartId, id: usize, x: &SVector<f64, 4>, ln_lambda: f64) -> f64 {
        slope(ln_lambda.exp(), id, x)
    }
}

/// The zone equation (λ/2) f + (4λ²/3) g − 1 and its partials in A and u.
fn zone_equation(l: f64, a: f64, u: f64) -> (f64, f64, f64) {
    let f = hertz_gap(a, u);
    let g = dugdale_g(a, u);
    let c = 4.0 * l * l / 3.0;
    (
        0.5 * l * f.value + c * g.value - 1.0,
        0.5 * l * f.d_a + c * g.d_a,
        0.5 * l * f.d_u + c * g.d_u,
    )
}

fn residual(l: f64, x: &SVector<f64, 4>) -> SVector<f64, 3> {
    let (a, u) = (x[1], x[3]);
    vector![
        zone_equation(l, a, u).0,
        x[0] - a * a * a + l * dugdale_k(a, u).value,
        x[2] - a * a + 4.0 / 3.0 * l * u
    ]
}

/// G and dG/dx with one evaluation of each gap integral.
fn evaluate(l: f64, x: &SVector<f64, 4>) -> (SVector<f64, 3>, SMatrix<f64, 3, 4>) {
    let (a, u) = (x[1], x[3]);
    let (z, za, zu) = zone_equation(l, a, u);
    let k = dugdale_k(a, u);
    (
        vector![
            z,
            x[0] - a * a * a + l * k.value,
            x[2] - a * a + 4.0 / 3.0 * l * u
        ],
        matrix![
            0.0, za, 0.0, zu;
            1.0, -3.0 * a * a + l * k.d_a, 0.0, l * k.d_u;
            0.0, -2.0 * a, 1.0, 4.0 / 3.0 * l
        ],
    )
}

fn jacobian(l: f64, x: &SVector<f64, 4>) -> SMatrix<f64, 3, 4> {
    let (a, u) = (x[1], x[3]);
    let (_, za, zu) = zone_equation(l, a, u);
    let k = dugdale_k(a, u);
    matrix![
        0.0, za, 0.0, zu;
        1.0, -3.0 * a * a + l * k.d_a, 0.0, l * k.d_u;
        0.0, -2.0 * a, 1.0, 4.0 / 3.0 * l
    ]
}

/// (dP/dA)/A (id 0, normalised) or (dΔ/dA)/A (id 1) along the branch: finite at A = 0.
fn slope(l: f64, id: usize, x: &SVector<f64, 4>) -> f64 {
    let (a, u) = (x[1], x[3]);
    let f = hertz_gap(a, u);
    let g = dugdale_g(a, u);
    let c = 4.0 * l * l / 3.0;
    // u_A / A from the zone equation.
    let u_a_over_a = -(0.5 * l * f.d_a_over_a + c * g.d_a_over_a) / (0.5 * l * f.d_u + c * g.d_u);
    if id == 0 {
        // Normalised by its natural size √(9A² + (πλ)²): both terms are O(λ) at small λ.
        let k = dugdale_k(a, u);
        (3.0 * a - l * (k.d_a_over_a + k.d_u * u_a_over_a)) / (3.0 * a).hypot(PI * l)
    } else {
        2.0 - 4.0 / 3.0 * l * u_a_over_a
    }
}

impl Model<3, 4> for MaugisDugdale {
    fn kind(&self) -> ModelKind {
        ModelKind::MaugisDugdale
    }

    fn start(&self, force: f64) -> Result<Start<4>, ModelError> {
        let a = stable_root(
            force,
            |a| self.contact_state(a).map(|s| s.0),
            self.scales[1],
        )
        .map_err(|reason| ModelError::Start { force, reason })?;
        let (p, u) = self.contact_state(a).ok_or_else(|| ModelError::Start {
            force,
            reason: format!("no Dugdale zone at A = {a}"),
        })?;
        Ok(Start {
            chart: 0,
            point: vector![p, a, a * a - 4.0 / 3.0 * self.lambda * u, u],
            fixed: 1,
            heading: Heading::decreasing(1),
        })
    }

    fn state(&self, _: ChartId, x: &SVector<f64, 4>) -> State {
        State {
            force: x[0],
            contact_radius: x[1],
            approach: x[2],
            meniscus_radius: Some(x[1].hypot(x[3])),
        }
    }

    fn landmarks(&self) -> &[LandmarkSpec] {
        &LANDMARKS
    }

    fn missing_pulloff(&self, fixed_grips: bool) -> String {
        if fixed_grips {
            format!(
                "maugis_dugdale: no fixed-grips pull-off at lambda = {:.4}: delta has no fold on \
                 the contact branch, which reaches a = 0 still stable under fixed grips (the \
                 fold exists only for lambda above about 0.7-1)",
                self.lambda
            )
        } else {
            format!(
                "maugis_dugdale: no fold of the force was found at lambda = {:.4}",
                self.lambda
            )
        }
    }
}
