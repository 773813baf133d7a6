//! Maugis–Dugdale (docs/physics.md, (48)–(58)) in the stable form of `gap`: with u = √(c² − A²) (c the outer
//! radius of the Dugdale zone) and φ = atan2(u, A),
//!   (λ/2) f(A, u) + (4λ²/3) g(A, u) = 1,   P = A³ − λ k(A, u),   Δ = A² − (4/3) λ u,
//! where f is the same Hertz-gap function as the meniscus model (the Dugdale zone ends where the
//! Hertz part of the gap reaches h₀), so one function serves both. Coordinates (P, A, Δ, u), one
//! chart ending at A = 0. P and Δ both turn in A there, so the folds are located as zeros of
//! (dP/dA)/A and (dΔ/dA)/A along the branch, which stay finite and nonzero at A = 0.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{matrix, vector, SMatrix, SVector};
use schemars::JsonSchema;
use serde::Deserialize;

use crate::continuation::{
    brent_root, lens, Direction, Event, EventAction, FnLens, FoldCondition, Heading, IndicatorId,
    OneChart, Problem, Record, Settings, Start,
};

use super::elliptic::{ellip_e, ellip_e_inc, ellip_f, ellip_k};
use super::gap::{dugdale_g, dugdale_k, hertz_gap};
use super::locus::{fold_locus, FoldSpec, LambdaFamily};
use super::path::{path_run, stable_root, LandmarkSpec, PathModel, PathRequest, Roles, Run};
use super::spring;
use super::{
    Conditions, Family, InputError, Locus, Model, ModelError, ModelFamily, ModelRef, Profile, Rgb,
    State, Sweep, Which,
};

/// The Maugis–Dugdale path problem at one λ. Cheap to copy (a fold curve in λ makes one per
/// evaluation).
#[derive(Clone, Copy, Debug)]
pub struct MaugisDugdale {
    lambda: f64,
    scales: SVector<f64, 4>,
}

/// The slopes along the contact branch whose zeros are the two folds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MdSlope {
    /// (dP/dA)/A, normalised: the fixed-load fold C.
    Load,
    /// (dΔ/dA)/A: the fixed-grips fold G.
    Approach,
}

impl IndicatorId for MdSlope {}

const EVENTS: [Event<OneChart, MdSlope>; 3] = [
    // Both slopes turn from positive (stable) to negative at their folds.
    Event::indicator("C", MdSlope::Load, EventAction::Report).crossing_only(Direction::Falling),
    Event::indicator("G", MdSlope::Approach, EventAction::Report)
        .crossing_only(Direction::Falling),
    Event::crossing("end", 1, 0.0, EventAction::Terminate),
];

/// The lens of ln λ on the model.
pub type LnLambda = FnLens<fn(&MaugisDugdale) -> f64, fn(&MaugisDugdale, f64) -> MaugisDugdale>;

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
    /// The model at λ (> 0, finite), with its zero-load state for the scales.
    pub fn new(lambda: f64) -> Result<Self, ModelError> {
        if !(lambda.is_finite() && lambda > 0.0) {
            return Err(ModelError::Unsupported(format!(
                "Maugis-Dugdale needs a finite lambda > 0, got {lambda}"
            )));
        }
        let mut model = Self {
            lambda,
            scales: vector![2.0, 1.0, 1.0, 1.0],
        };
        let a0 = stable_root(0.0, |a| model.contact_state(a).map(|s| s.0), 1.0)
            .map_err(|source| ModelError::Branch { force: 0.0, source })?;
        let (_, u0) = model.contact_state(a0).ok_or_else(|| ModelError::Start {
            force: 0.0,
            reason: "no Dugdale zone at zero load".into(),
        })?;
        let u_end = model.zone_width(0.0).unwrap_or(u0);
        let d_end = 4.0 / 3.0 * lambda * u_end;
        model.scales = vector![2.0, a0, (a0 * a0).max(d_end), u0.max(u_end)];
        Ok(model)
    }

    /// λ.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// The lens of ln λ (scales kept).
    pub fn ln_lambda() -> LnLambda {
        lens(
            "ln_lambda",
            (|m: &MaugisDugdale| m.lambda.ln()) as fn(&MaugisDugdale) -> f64,
            (|m: &MaugisDugdale, v: f64| MaugisDugdale {
                lambda: v.exp(),
                ..*m
            }) as fn(&MaugisDugdale, f64) -> MaugisDugdale,
        )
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
    pub fn slope_at(&self, a: f64, id: MdSlope) -> Option<f64> {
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
    type Chart = OneChart;
    type Indicator = MdSlope;
    fn coordinate_names(&self) -> [&'static str; 4] {
        ["force", "contact_radius", "approach", "zone_width"]
    }
    fn residual(&self, _: OneChart, x: &SVector<f64, 4>) -> SVector<f64, 3> {
        residual(self.lambda, x)
    }
    fn jacobian(&self, _: OneChart, x: &SVector<f64, 4>) -> SMatrix<f64, 3, 4> {
        jacobian(self.lambda, x)
    }
    fn evaluate(&self, _: OneChart, x: &SVector<f64, 4>) -> (SVector<f64, 3>, SMatrix<f64, 3, 4>) {
        evaluate(self.lambda, x)
    }
    fn scales(&self) -> SVector<f64, 4> {
        self.scales
    }
    fn events(&self, _: OneChart) -> &[Event<OneChart, MdSlope>] {
        &EVENTS
    }
    fn indicator(&self, _: OneChart, id: MdSlope, x: &SVector<f64, 4>) -> f64 {
        slope(self.lambda, id, x)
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
fn slope(l: f64, id: MdSlope, x: &SVector<f64, 4>) -> f64 {
    let (a, u) = (x[1], x[3]);
    let f = hertz_gap(a, u);
    let g = dugdale_g(a, u);
    let c = 4.0 * l * l / 3.0;
    // u_A / A from the zone equation.
    let u_a_over_a = -(0.5 * l * f.d_a_over_a + c * g.d_a_over_a) / (0.5 * l * f.d_u + c * g.d_u);
    if id == MdSlope::Load {
        // Normalised by its natural size √(9A² + (πλ)²): both terms are O(λ) at small λ.
        let k = dugdale_k(a, u);
        (3.0 * a - l * (k.d_a_over_a + k.d_u * u_a_over_a)) / (3.0 * a).hypot(PI * l)
    } else {
        2.0 - 4.0 / 3.0 * l * u_a_over_a
    }
}

impl PathModel<3, 4> for MaugisDugdale {
    fn start(&self, force: f64) -> Result<Start<OneChart, 4>, ModelError> {
        let a = stable_root(
            force,
            |a| self.contact_state(a).map(|s| s.0),
            self.scales[1],
        )
        .map_err(|source| ModelError::Branch { force, source })?;
        let (p, u) = self.contact_state(a).ok_or_else(|| ModelError::Start {
            force,
            reason: format!("no Dugdale zone at A = {a:?}"),
        })?;
        Ok(Start {
            chart: OneChart,
            point: vector![p, a, a * a - 4.0 / 3.0 * self.lambda * u, u],
            fixed: 1,
            heading: Heading::decreasing(1),
        })
    }

    fn state(&self, _: OneChart, x: &SVector<f64, 4>) -> State {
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
                 fold exists only for lambda above 0.937947)",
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

/// Maugis–Dugdale gap at x = r/a ≥ 1 (docs/physics.md (55)–(58)):
/// h̄ = (A²/π)[√(x²−1) + (x²−2) arccos(1/x)] + (8λA/(3π))[s arccos(1/x) − I(x)].
pub fn dugdale_gap(lambda: f64, a: f64, m: f64, x: f64) -> f64 {
    let s = (m * m - 1.0).sqrt();
    let hertz = hertz_gap(a, a * (x * x - 1.0).sqrt()).value / PI;
    let integral = if x <= m {
        let k2 = (x / m).powi(2);
        m * (ellip_e(k2) - ellip_e_inc((1.0 / x).asin(), k2))
    } else {
        let k2 = (m / x).powi(2);
        let phi = (1.0 / m).asin();
        x * ((ellip_e(k2) - ellip_e_inc(phi, k2)) - (1.0 - k2) * (ellip_k(k2) - ellip_f(phi, k2)))
    };
    hertz + 8.0 * lambda * a / (3.0 * PI) * (s * (1.0 / x).acos() - integral)
}

/// Maugis–Dugdale has no options (its λ comes from the conditions: σ₀ = p*, h₀ = z*).
#[derive(Clone, Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MaugisDugdaleOptions {}

/// The Maugis–Dugdale model as the rest of the program sees it.
#[derive(Clone, Copy, Debug, Default)]
pub struct MaugisDugdaleModel;

impl ModelFamily for MaugisDugdaleModel {
    const KIND: &'static str = "maugis_dugdale";
    const SUMMARY: &'static str =
        "Maugis-Dugdale with the meniscus as the Dugdale zone (sigma0 = p*, h0 = z*)";
    type Options = MaugisDugdaleOptions;
    fn build(_: MaugisDugdaleOptions) -> Result<ModelRef, InputError> {
        Ok(std::sync::Arc::new(MaugisDugdaleModel))
    }
}

/// Its registration.
pub const FAMILY: Family = Family::of::<MaugisDugdaleModel>();

/// The fixed-grips fold reaching a = 0 (contact radius, coordinate 1) ends its fold curve.
pub fn fold_reaches_point_contact() -> Event<OneChart, crate::continuation::NoIndicator> {
    Event::crossing("fold reaches a = 0", 1, 0.0, EventAction::Terminate)
}

impl Model for MaugisDugdaleModel {
    fn kind(&self) -> &'static str {
        MaugisDugdaleModel::KIND
    }
    fn label(&self) -> String {
        "Maugis-Dugdale".into()
    }
    fn colour(&self) -> Rgb {
        Rgb(130, 50, 170)
    }
    fn zone_label(&self) -> &'static str {
        "c"
    }
    fn path(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        let d = conditions.derive()?;
        path_run(&MaugisDugdale::new(d.lambda)?, &d, request, Record::Points, Vec::new())
    }
    fn pulloff(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        let d = conditions.derive()?;
        let model = MaugisDugdale::new(d.lambda)?;
        path_run(&model, &d, request, Record::EventsOnly, Vec::new())
    }
    fn profile(&self, conditions: &Conditions, force: f64) -> Result<Profile, ModelError> {
        let d = conditions.derive()?;
        let lambda = d.lambda;
        let x = MaugisDugdale::new(lambda)?.start(force / d.units.force)?.point;
        let (a, c) = (x[1], x[1].hypot(x[3]));
        let m = c / a;
        Ok(Profile::new(&d, x[0], a, Some(c), move |rho| {
            dugdale_gap(lambda, a, m, rho / a)
        }))
    }
    fn lambda_family(&self, sweep: Sweep) -> bool {
        sweep != Sweep::Stiffness
    }

    fn pulloff_lambda_derivative(
        &self,
        conditions: &Conditions,
        which: Which,
        settings: &Settings,
    ) -> Option<Result<(State, State), ModelError>> {
        let run = || -> Result<(State, State), ModelError> {
            let d = conditions.derive()?;
            let m = MaugisDugdale::new(d.lambda)?;
            let (name, id) = match which {
                Which::FixedLoad => ("C", MdSlope::Load),
                Which::FixedGrips => ("G", MdSlope::Approach),
            };
            // The fold's guess from the path.
            let quiet = crate::models::path::recording(settings, Record::EventsOnly);
            let path = crate::continuation::continuation(&m, &m.start(0.0)?, &quiet)?;
            let guess = path
                .events_named(name)
                .next()
                .map(|e| e.x)
                .ok_or_else(|| ModelError::Unsupported(m.missing_pulloff(which == Which::FixedGrips)))?;
            let (x, dx) = super::fold_sensitivity(
                &m,
                MaugisDugdale::ln_lambda(),
                OneChart,
                FoldCondition::Indicator(id),
                &guess,
                settings,
            )?;
            let state = m.state(OneChart, &x);
            let c = x[1].hypot(x[3]);
            Ok((
                state,
                State {
                    force: dx[0],
                    contact_radius: dx[1],
                    approach: dx[2],
                    meniscus_radius: Some(if c > 0.0 {
                        (x[1] * dx[1] + x[3] * dx[3]) / c
                    } else {
                        0.0
                    }),
                },
            ))
        };
        Some(run())
    }
    fn locus(
        &self,
        base: &Conditions,
        sweep: Sweep,
        values: &[f64],
        settings: &Settings,
    ) -> Result<Locus, ModelError> {
        if sweep == Sweep::Stiffness {
            let d = base.derive()?;
            return spring::locus(&MaugisDugdale::new(d.lambda)?, &d, values, settings);
        }
        let lambdas: Vec<f64> = values
            .iter()
            .map(|&v| sweep.derive(base, v).map(|d| d.lambda))
            .collect::<Result<_, _>>()?;
        let Some(&first) = lambdas.first() else {
            return Ok(Locus {
                entries: Vec::new(),
                events: Vec::new(),
                warnings: Vec::new(),
                stats: Default::default(),
                continued: true,
            });
        };
        let load_model = MaugisDugdale::new(first)?;
        // The fixed-grips fold exists only at large λ: start it at the largest.
        let largest = lambdas.iter().copied().fold(first, f64::max);
        let grips_model = MaugisDugdale::new(largest)?;
        let load = |ln: &[f64], range: (f64, f64)| {
            let spec = FoldSpec {
                landmark: "C",
                condition: FoldCondition::Indicator(MdSlope::Load),
                ends: vec![],
            };
            fold_locus(&load_model, MaugisDugdale::ln_lambda(), &spec, range, ln, settings)
        };
        let grips = |ln: &[f64], range: (f64, f64)| {
            let spec = FoldSpec {
                landmark: "G",
                condition: FoldCondition::Indicator(MdSlope::Approach),
                ends: vec![fold_reaches_point_contact()],
            };
            fold_locus(&grips_model, MaugisDugdale::ln_lambda(), &spec, range, ln, settings)
        };
        let family = LambdaFamily {
            base,
            sweep,
            values,
            settings,
        };
        family.locus(&load, Some(&grips))
    }
}
