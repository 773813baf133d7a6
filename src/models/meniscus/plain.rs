//! The meniscus model without film exclusion: coordinates x = (P, A, Δ, u), u = √(A₁² − A²)
//! (docs/physics.md (31)). Two charts:
//! - contact (A > 0):  λ·f(A, u) = 2,  P = A³ − (πλ/2) u²,  Δ = A²;
//! - bridge (A = 0):   u²/2 − Δ = z̄* = 2/(πλ),  P = −(πλ/2) u²   (u = A₁ there).
//!
//! C is the fold of P on the contact chart at A > 0, located as the zero of the slope dP/dΔ
//! along the branch (implicit u(A)); F also turns in A at the point contact A = 0, but dP/dΔ
//! stays −πλ/2 there, so only C counts. D, the crossing A = 0, switches to the bridge; H is the
//! fold of Δ on the bridge (u → 0), where the bridge ruptures.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{matrix, vector, SMatrix, SVector};

use crate::continuation::{
    lens, solve_at, Chart, ChartEntry, Direction, Event, EventAction, FnLens, FoldCondition,
    FoldCurve, Heading, HyperplanePoint, Problem, Settings, Shortcuts, Start, Stats,
};
use crate::models::gap::Shape;
use crate::models::path::{direct_trace, LandmarkSpec, PathModel, Roles, Trace};
use crate::models::{Derived, ModelError, State};

use super::params::Params;
use super::{Geometry, APPROACH, FORCE, RADIUS, WIDTH};

/// The two charts of the meniscus model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MeniscusChart {
    /// In contact (A > 0), the meniscus around it.
    Contact,
    /// Out of contact (A = 0), held by a water bridge.
    Bridge,
}

impl Chart for MeniscusChart {
    fn name(self) -> &'static str {
        match self {
            MeniscusChart::Contact => "contact",
            MeniscusChart::Bridge => "bridge",
        }
    }
}

/// The indicator function of the meniscus models.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Slope {
    /// dP/dΔ along the contact branch, normalised (its zero is the fold C).
    Load,
}

impl crate::continuation::IndicatorId for Slope {}

/// The meniscus model without film exclusion (see the module documentation). Cheap to copy:
/// a fold curve in λ makes one per evaluation.
#[derive(Clone, Copy, Debug)]
pub struct Meniscus {
    pub(super) p: Params,
    /// ln λ, as the lens of ln λ set it (the closed forms' fitted guesses are in ln λ: no
    /// logarithm of the λ just made from it).
    ln_lambda: f64,
    /// The contact radius and meniscus width at zero load (point A).
    pub(super) zero_load: (f64, f64),
    scales: SVector<f64, 4>,
}

const CONTACT_EVENTS: [Event<MeniscusChart, Slope>; 2] = [
    // dP/dΔ turns from positive (stable) to negative at the fold.
    Event::indicator("C", Slope::Load, EventAction::Report).crossing_only(Direction::Falling),
    Event::crossing(
        "D",
        RADIUS,
        0.0,
        EventAction::SwitchChart(MeniscusChart::Bridge),
    ),
];
const BRIDGE_EVENTS: [Event<MeniscusChart, Slope>; 1] =
    [Event::fold("H", APPROACH, EventAction::Terminate)];

pub(super) const LANDMARKS: [LandmarkSpec; 3] = [
    LandmarkSpec {
        event: "C",
        label: "C",
        roles: Roles::FixedLoad,
        description: "fixed-load pull-off: fold dF/da = 0 on the contact branch",
    },
    LandmarkSpec {
        event: "D",
        label: "D",
        roles: Roles::FixedLoad,
        description: "point contact a = 0, delta = 0: the meniscus becomes a bridge (the \
                      fixed-load pull-off where the force has no fold C before it)",
    },
    LandmarkSpec {
        event: "H",
        label: "H",
        roles: Roles::FixedGrips,
        description: "fixed-grips pull-off: the bridge ruptures, a1 = 0, delta = -z*",
    },
];

/// The lens of ln λ on the model: one parameter sets the whole path (docs/physics.md, "Maugis
/// units and the one parameter λ"); equal steps in ln λ weigh the decades of a humidity sweep
/// alike. The zero-load state and the scales stay those of the model it is set on.
pub(crate) type LnLambda = FnLens<fn(&Meniscus) -> f64, fn(&Meniscus, f64) -> Meniscus>;

impl Meniscus {
    /// The model at `derived` with `geometry`.
    pub fn new(derived: &Derived, geometry: Geometry) -> Result<Self, ModelError> {
        if geometry == Geometry::Sphere && !(derived.meniscus_height < derived.radius) {
            return Err(ModelError::Unsupported(format!(
                "the exact-sphere geometry needs the meniscus height below the radius: z* = \
                 {:.4e} m >= R = {:.4e} m (the bridge would reach past the equator)",
                derived.meniscus_height, derived.radius
            )));
        }
        Self::from_params(Params::new(derived, geometry))
    }

    /// The paraboloid model by its one parameter λ.
    pub fn with_lambda(lambda: f64) -> Result<Self, ModelError> {
        if !(lambda.is_finite() && lambda > 0.0) {
            return Err(ModelError::Unsupported(format!(
                "the meniscus model needs a finite lambda > 0, got {lambda}"
            )));
        }
        Self::from_params(Params {
            lambda,
            zbar: 2.0 / (PI * lambda),
            shape: Shape::PARABOLOID,
        })
    }

    fn from_params(p: Params) -> Result<Self, ModelError> {
        let ln_lambda = p.lambda.ln();
        let (a0, u0) = zero_load_contact(&p, ln_lambda).ok_or_else(|| ModelError::Start {
            force: 0.0,
            reason: "no contact state at zero load".into(),
        })?;
        let u_d = (2.0 * p.zbar).sqrt();
        let scales = vector![2.0, a0, (a0 * a0).max(p.zbar), u0.max(u_d)];
        Ok(Self {
            p,
            ln_lambda,
            zero_load: (a0, u0),
            scales,
        })
    }

    /// The same model at λ = e^`ln_lambda` (zero-load state and scales kept).
    fn at_ln_lambda(&self, ln_lambda: f64) -> Self {
        self.at(ln_lambda.exp(), ln_lambda)
    }

    fn at(&self, lambda: f64, ln_lambda: f64) -> Self {
        Self {
            p: self.p.with_lambda(lambda),
            ln_lambda,
            ..*self
        }
    }

    /// The lens of ln λ.
    pub fn ln_lambda() -> LnLambda {
        lens(
            "ln_lambda",
            (|m: &Meniscus| m.ln_lambda) as fn(&Meniscus) -> f64,
            (|m: &Meniscus, v: f64| m.at_ln_lambda(v)) as fn(&Meniscus, f64) -> Meniscus,
        )
    }

    /// The contact radius and meniscus width at zero load.
    pub fn zero_load(&self) -> (f64, f64) {
        self.zero_load
    }

    /// The contact state at contact radius A: (P, u), or `None` if it has no meniscus edge.
    pub fn contact_state(&self, a: f64) -> Option<(f64, f64)> {
        let u = self.p.edge(a, 1.0)?;
        Some((a * a * a - 0.5 * PI * self.p.lambda * u * u, u))
    }

    /// dP/dA along the contact branch at A: 3A² + πλ u f_A / f_u (implicit u(A)).
    pub fn force_slope(&self, a: f64) -> Option<f64> {
        let u = self.p.edge(a, 1.0)?;
        let g = self.p.shape.contact_gap(a, u);
        Some(3.0 * a * a + PI * self.p.lambda * u * g.d_a / g.d_u)
    }

    /// The Grobelny et al. variant (docs/physics.md (47)): the capillary force at zero applied
    /// load, taken alone as the pull-off force (F_H dropped from (5)), at the zero-load state.
    pub(crate) fn grobelny_pulloff(&self) -> State {
        let (a0, u0) = self.zero_load;
        State {
            force: -0.5 * PI * self.p.lambda * u0 * u0,
            contact_radius: a0,
            approach: a0 * a0,
            meniscus_radius: Some(a0.hypot(u0)),
        }
    }
}

/// The contact radius and meniscus width at zero load (point A): for the paraboloid the closed
/// form in θ, else Newton on the branch from it (or from the asymptotes' guess).
fn zero_load_contact(p: &Params, ln_lambda: f64) -> Option<(f64, f64)> {
    let paraboloid = super::angle::zero_load(p.lambda, ln_lambda, &mut 0);
    if p.shape.sphere_slenderness.is_none() && paraboloid.is_some() {
        return paraboloid;
    }
    let guess = paraboloid.map_or_else(|| zero_load_guess(p.lambda), |(a, _)| a);
    p.contact_newton(0.0, guess).or_else(|| {
        let a0 = p.stable_contact(0.0, guess).ok()?;
        Some((a0, p.edge(a0, 1.0)?))
    })
}

/// A first guess of the zero-load contact radius from the two asymptotes of the model: dry
/// (thin annulus, (4/3)u³/A = 2/λ, so A^(7/3) = (π/2)(3/2)^(2/3) λ^(1/3)) and humid (DMT,
/// A³ ≈ 2), whichever is larger.
fn zero_load_guess(lambda: f64) -> f64 {
    let dry = (FRAC_PI_2 * 1.5f64.powf(2.0 / 3.0) * lambda.cbrt()).powf(3.0 / 7.0);
    dry.max(2f64.cbrt())
}

impl Problem<3, 4> for Meniscus {
    type Chart = MeniscusChart;
    type Indicator = Slope;
    fn coordinate_names(&self) -> [&'static str; 4] {
        ["force", "contact_radius", "approach", "meniscus_width"]
    }
    fn scales(&self) -> SVector<f64, 4> {
        self.scales
    }
    fn events(&self, chart: MeniscusChart) -> &[Event<MeniscusChart, Slope>] {
        match chart {
            MeniscusChart::Contact => &CONTACT_EVENTS,
            MeniscusChart::Bridge => &BRIDGE_EVENTS,
        }
    }

    fn residual(&self, chart: MeniscusChart, x: &SVector<f64, 4>) -> SVector<f64, 3> {
        match chart {
            MeniscusChart::Contact => self.p.contact(x).0,
            MeniscusChart::Bridge => self.p.bridge_residual(x),
        }
    }

    fn jacobian(&self, chart: MeniscusChart, x: &SVector<f64, 4>) -> SMatrix<f64, 3, 4> {
        match chart {
            MeniscusChart::Contact => self.p.contact(x).1,
            MeniscusChart::Bridge => self.p.bridge_jacobian(x),
        }
    }

    fn indicator(&self, _: MeniscusChart, _: Slope, x: &SVector<f64, 4>) -> f64 {
        self.p.fold_indicator(x[RADIUS], &[(x[WIDTH], 1.0)])
    }

    fn enter_chart(
        &self,
        _from: MeniscusChart,
        _to: MeniscusChart,
        x: &SVector<f64, 4>,
    ) -> ChartEntry<4> {
        // At D, u = A₁ on both charts; A = 0 and Δ = 0 exactly.
        let mut point = *x;
        point[RADIUS] = 0.0;
        point[APPROACH] = 0.0;
        ChartEntry {
            point,
            heading: Some(Heading::decreasing(APPROACH)),
        }
    }
    fn shortcuts(&self) -> Option<&dyn Shortcuts<3, 4, MeniscusChart, Slope>> {
        Some(self)
    }
}

impl Shortcuts<3, 4, MeniscusChart, Slope> for Meniscus {
    fn evaluate(
        &self,
        chart: MeniscusChart,
        x: &SVector<f64, 4>,
    ) -> Option<(SVector<f64, 3>, SMatrix<f64, 3, 4>)> {
        Some({
            match chart {
                MeniscusChart::Contact => self.p.contact(x),
                MeniscusChart::Bridge => (self.p.bridge_residual(x), self.p.bridge_jacobian(x)),
            }
        })
    }
    fn indicator_gradient(
        &self,
        chart: MeniscusChart,
        _: Slope,
        x: &SVector<f64, 4>,
    ) -> Option<SVector<f64, 4>> {
        if chart != MeniscusChart::Contact {
            return None;
        }
        let [d_a, d_u] = self.p.fold_indicator_gradient(x[RADIUS], x[WIDTH])?;
        Some(vector![0.0, d_a, 0.0, d_u])
    }
    /// The paraboloid's folds in closed form: C (dP/dΔ = 0 on the contact chart) by
    /// its closed form in θ = atan2(u, A), H (the fold of Δ on the bridge) at u = 0, Δ = −z̄*, P = 0,
    /// and the fold of a two-coordinate combination on the contact chart by a scalar solve in
    /// θ.
    fn fold_point(
        &self,
        chart: MeniscusChart,
        condition: FoldCondition<Slope>,
        guess: &SVector<f64, 4>,
    ) -> Option<SVector<f64, 4>> {
        if self.p.shape.sphere_slenderness.is_some() {
            return None;
        }
        match (chart, condition) {
            (MeniscusChart::Contact, FoldCondition::Indicator(Slope::Load)) => {
                let (a, u) = super::angle::fold(self.p.lambda, self.ln_lambda, &mut 0)?;
                let pf = a * a * a - 0.5 * PI * self.p.lambda * u * u;
                Some(vector![pf, a, a * a, u])
            }
            (MeniscusChart::Bridge, FoldCondition::Tangent(l))
                if l == crate::continuation::Linear::coordinate(APPROACH) =>
            {
                Some(vector![0.0, 0.0, -self.p.zbar, 0.0])
            }
            // A two-coordinate combination's fold on the contact chart (a spring's
            // Z̄ = Δ + P/k̄) by the secant method in θ on the chart's exact points. (A single
            // coordinate's is not asked here: Δ's rate vanishes at the point contact D, which
            // is the chart's end, not a fold on it.)
            (MeniscusChart::Contact, FoldCondition::Tangent(l))
                if l.coordinates[0] != l.coordinates[1] && l.weights[1] != 0.0 =>
            {
                let [i, j] = l.coordinates;
                let [wi, wj] = l.weights;
                let x = super::angle::contact_rate_zero(
                    self.p.lambda,
                    |dx| wi * dx[i] + wj * dx[j],
                    guess[WIDTH].atan2(guess[RADIUS]),
                )?;
                Some(SVector::from(x))
            }
            _ => None,
        }
    }
    /// The paraboloid's charts in closed form: the contact chart by Newton in θ = atan2(u, A)
    /// (A = ρ cos θ, u = ρ sin θ, ρ² = 2/(λ h(θ)): no arctangent per iteration), the bridge as
    /// the parabola it is (a quadratic in u).
    fn hyperplane_point(
        &self,
        chart: MeniscusChart,
        normal: &SVector<f64, 4>,
        offset: f64,
        guess: &SVector<f64, 4>,
    ) -> Option<HyperplanePoint<3, 4>> {
        if self.p.shape.sphere_slenderness.is_some() {
            return None;
        }
        let lambda = self.p.lambda;
        let k = 0.5 * PI * lambda;
        match chart {
            MeniscusChart::Contact => {
                let n = [normal[0], normal[1], normal[2], normal[3]];
                let c = super::angle::contact_on_plane(
                    lambda,
                    &n,
                    offset,
                    (guess[RADIUS], guess[WIDTH]),
                )?;
                let [pf, a, d, u] = c.x;
                // f = ρ² h, f_A = −2A(θ − sin θ cos θ), f_u = 2u(θ + sin θ cos θ).
                let g = vector![
                    lambda * (a * a + u * u) * c.h - 2.0,
                    pf - a * a * a + k * u * u,
                    d - a * a
                ];
                let j = matrix![
                    0.0, -2.0 * lambda * a * c.a, 0.0, 2.0 * lambda * u * c.b;
                    1.0, -3.0 * a * a, 0.0, 2.0 * k * u;
                    0.0, -2.0 * a, 1.0, 0.0
                ];
                // The curve's direction from the edge row at the point itself (f_A dA + f_u du
                // = 0: (dA, du) ∝ (u b, A a)), not dx/dθ of the last iterate, one update away.
                let (da, du) = (u * c.b, a * c.a);
                let direction = vector![3.0 * a * a * da - 2.0 * k * u * du, da, 2.0 * a * da, du];
                Some(HyperplanePoint {
                    x: vector![pf, a, d, u],
                    residual: g,
                    jacobian: j,
                    direction: Some(direction),
                })
            }
            MeniscusChart::Bridge => {
                // P = −k u², Δ = u²/2 − z̄* (A = 0): nᵀx = offset is α u² + n_u u + β = 0.
                let alpha = -normal[FORCE] * k + 0.5 * normal[APPROACH];
                let beta = -normal[APPROACH] * self.p.zbar - offset;
                let nu = normal[WIDTH];
                let target = guess[WIDTH];
                let u = if alpha == 0.0 {
                    -beta / nu
                } else {
                    let disc = nu * nu - 4.0 * alpha * beta;
                    if !(disc >= 0.0) {
                        return None;
                    }
                    let q = -0.5 * (nu + disc.sqrt().copysign(nu));
                    let r1 = q / alpha;
                    let r2 = if q != 0.0 { beta / q } else { r1 };
                    if (r1 - target).abs() <= (r2 - target).abs() {
                        r1
                    } else {
                        r2
                    }
                };
                if !u.is_finite() {
                    return None;
                }
                let x = vector![-k * u * u, 0.0, 0.5 * u * u - self.p.zbar, u];
                Some(HyperplanePoint {
                    x,
                    residual: self.p.bridge_residual(&x),
                    jacobian: self.p.bridge_jacobian(&x),
                    direction: Some(vector![-2.0 * k * u, 0.0, u, 1.0]),
                })
            }
        }
    }
    /// The paraboloid's charts are solved on a hyperplane in closed form (the contact chart
    /// over 0 < θ < 3π/4, the bridge's quadratic): no point there is, as a rule, a step past
    /// the point contact.
    fn hyperplane_complete(&self, _chart: MeniscusChart) -> bool {
        self.p.shape.sphere_slenderness.is_none()
    }
    /// dP/dΔ from the edge row's partials: u f_A/(A f_u) is λ f_A/A over λ f_u (`None` at
    /// A = 0, where f_A/A is a limit).
    fn indicator_from_jacobian(
        &self,
        chart: MeniscusChart,
        _: Slope,
        x: &SVector<f64, 4>,
        jacobian: &SMatrix<f64, 3, 4>,
    ) -> Option<f64> {
        let (a, u) = (x[RADIUS], x[WIDTH]);
        let (ea, eu) = (jacobian[(0, RADIUS)], jacobian[(0, WIDTH)]);
        if chart != MeniscusChart::Contact || a == 0.0 || eu == 0.0 {
            return None;
        }
        let slope = 1.5 * a + 0.5 * PI * self.p.lambda * u * (ea / a) / eu;
        let b = PI * self.p.lambda / 3.0;
        let v = slope / (1.5 * (a * a + b * b).sqrt());
        v.is_finite().then_some(v)
    }
    /// In ln λ on the contact chart with the fold indicator: λ∂G/∂λ = (λf, (πλ/2)u², 0) (the
    /// gap does not depend on λ) and, with s = dP/dΔ = 1.5A + (πλ/2)u f_A/(A f_u) and the
    /// indicator s/(1.5√(A² + b²)), b = πλ/3: λ∂s/∂λ = s − 1.5A, λ∂√(A² + b²)/∂λ = b²/√(A² + b²).
    fn parameter_partials(
        &self,
        chart: MeniscusChart,
        parameter: &'static str,
        condition: FoldCondition<Slope>,
        x: &SVector<f64, 4>,
    ) -> Option<(SVector<f64, 3>, f64)> {
        if parameter != "ln_lambda"
            || chart != MeniscusChart::Contact
            || condition != FoldCondition::Indicator(Slope::Load)
        {
            return None;
        }
        let (a, u) = (x[RADIUS], x[WIDTH]);
        let lambda = self.p.lambda;
        let g = self.p.shape.contact_gap(a, u);
        let k = 0.5 * PI * lambda;
        let slope = 1.5 * a + k * u * g.d_a_over_a / g.d_u;
        let b = PI * lambda / 3.0;
        let r = (a * a + b * b).sqrt();
        let d_phi = (slope - 1.5 * a) / (1.5 * r) - slope * b * b / (1.5 * r * r * r);
        let d_g = vector![lambda * g.value, k * u * u, 0.0];
        (d_phi.is_finite() && d_g.iter().all(|v| v.is_finite())).then_some((d_g, d_phi))
    }
}

impl PathModel<3, 4> for Meniscus {
    fn start(&self, force: f64) -> Result<Start<MeniscusChart, 4>, ModelError> {
        let (a, u) = if force == 0.0 {
            self.zero_load
        } else if let Some(state) = self.p.contact_newton(force, self.zero_load.0) {
            state
        } else {
            let a = self
                .p
                .stable_contact(force, self.zero_load.0)
                .map_err(|source| ModelError::Branch { force, source })?;
            let u = self.p.edge(a, 1.0).ok_or_else(|| ModelError::Start {
                force,
                reason: format!("no meniscus edge at A = {a:?}"),
            })?;
            (a, u)
        };
        let pf = a * a * a - 0.5 * PI * self.p.lambda * u * u;
        Ok(Start {
            chart: MeniscusChart::Contact,
            point: vector![pf, a, a * a, u],
            fixed: RADIUS,
            heading: Heading::decreasing(RADIUS),
        })
    }

    fn state(&self, chart: MeniscusChart, x: &SVector<f64, 4>) -> State {
        meniscus_state(chart == MeniscusChart::Contact, x)
    }

    fn landmarks(&self) -> &[LandmarkSpec] {
        &LANDMARKS
    }

    /// The paraboloid's charts as explicit curves: the contact chart in θ = atan2(u, A)
    /// (A = ρ cos θ, u = ρ sin θ, ρ² = 2/(λ h(θ))), the bridge in u.
    fn curve_parameter(&self, chart: MeniscusChart, x: &SVector<f64, 4>) -> Option<f64> {
        if self.p.shape.sphere_slenderness.is_some() {
            return None;
        }
        match chart {
            MeniscusChart::Contact => Some(x[WIDTH].atan2(x[RADIUS])),
            MeniscusChart::Bridge => Some(x[WIDTH]),
        }
    }

    fn curve_point(
        &self,
        chart: MeniscusChart,
        t: f64,
    ) -> Option<(SVector<f64, 4>, SVector<f64, 4>)> {
        if self.p.shape.sphere_slenderness.is_some() {
            return None;
        }
        match chart {
            MeniscusChart::Contact => {
                let c = super::angle::contact_at(self.p.lambda, t)?;
                Some((SVector::from(c.x), SVector::from(c.dx)))
            }
            MeniscusChart::Bridge => {
                let k = 0.5 * PI * self.p.lambda;
                Some((
                    vector![-k * t * t, 0.0, 0.5 * t * t - self.p.zbar, t],
                    vector![-2.0 * k * t, 0.0, t, 1.0],
                ))
            }
        }
    }
}

/// The state of a point of either meniscus model: a₁ = √(A² + u²) in contact, u on a bridge,
/// where A is exactly 0.
pub(super) fn meniscus_state<const N: usize>(in_contact: bool, x: &SVector<f64, N>) -> State {
    let a = if in_contact { x[RADIUS] } else { 0.0 };
    State {
        force: x[FORCE],
        contact_radius: a,
        approach: x[APPROACH],
        meniscus_radius: Some(radius_of(a, x[WIDTH])),
    }
}

/// √(A² + u²): the plain square root of the sum where it cannot overflow (hypot costs 4× as
/// much), hypot beyond.
pub(super) fn radius_of(a: f64, u: f64) -> f64 {
    if a.abs() < 1e150 && u.abs() < 1e150 {
        (a * a + u * u).sqrt()
    } else {
        a.hypot(u)
    }
}

/// The landmarks solved without the path: the start, the located C, D and H, the work counters.
pub(crate) type Direct = (State, [(&'static str, State); 3], Stats);

impl Meniscus {
    /// The fold C at this λ, (P, A, Δ, u): for the paraboloid the closed form in θ
    /// (the `angle` module), else Newton on the fold system [G; dP/dΔ] = 0 from the
    /// paraboloid's fold at the same λ. `None` where that fails or lands off the stable branch.
    fn fold_c(&self, settings: &Settings, stats: &mut Stats) -> Option<SVector<f64, 4>> {
        let mut iterations = 0;
        let (a, u) = super::angle::fold(self.p.lambda, self.ln_lambda, &mut iterations)?;
        stats.newton_iterations += iterations;
        stats.residual_evaluations += iterations;
        let pl = PI * self.p.lambda;
        let c = vector![a * a * a - 0.5 * pl * u * u, a, a * a, u];
        if self.p.shape.sphere_slenderness.is_none() {
            return Some(c);
        }
        let load = FoldCurve::new(
            self,
            Meniscus::ln_lambda(),
            MeniscusChart::Contact,
            FoldCondition::Indicator(Slope::Load),
            1.0,
            vec![],
        );
        let c = load.fold_at(&c, self.p.lambda.ln(), settings, stats).ok()?;
        // The fold of the stable branch: between the point contact and the zero-load state.
        (c[RADIUS] > 0.0 && c[RADIUS] < self.zero_load.0 && c[WIDTH] > 0.0).then_some(c)
    }

    /// C, D and H without the path: C by the closed form in θ (the exact sphere: Newton on the
    /// fold system from it); D, the point contact, and H,
    /// where the bridge ruptures, from the bridge's closed forms ((27)–(28): D at A = 0, Δ = 0,
    /// u² = 2z̄*, P = −(πλ/2)u² = −2; H at u = 0, Δ = −z̄*, P = 0), the exact sphere's by Newton
    /// on the contact chart at A = 0 and on the bridge's fold system. `None` where that fails:
    /// the caller then traces the path.
    pub fn direct_landmarks(&self, settings: &Settings, start_force: f64) -> Option<Trace> {
        let (start, located, stats) = self.direct_states(settings, start_force)?;
        Some(direct_trace(self, start, &located, stats))
    }

    /// [`Meniscus::direct_landmarks`]' states: the start, C, D and H, and the work counters.
    pub(crate) fn direct_states(&self, settings: &Settings, start_force: f64) -> Option<Direct> {
        let mut stats = Stats::default();
        let c = self.fold_c(settings, &mut stats)?;
        let (d, h) = if self.p.shape.sphere_slenderness.is_none() {
            let u2 = 2.0 * self.p.zbar;
            (
                vector![-0.5 * PI * self.p.lambda * u2, 0.0, 0.0, u2.sqrt()],
                vector![0.0, 0.0, -self.p.zbar, 0.0],
            )
        } else {
            let u_d = self.p.bridge_width(0.0, 1.0);
            let d_guess = vector![-0.5 * PI * self.p.lambda * u_d * u_d, 0.0, 0.0, u_d];
            let d = solve_at(
                self,
                MeniscusChart::Contact,
                &d_guess,
                RADIUS,
                0.0,
                settings,
                &mut stats,
            )
            .ok()?;
            let grips = FoldCurve::new(
                self,
                Meniscus::ln_lambda(),
                MeniscusChart::Bridge,
                FoldCondition::coordinate(APPROACH),
                1.0,
                vec![],
            );
            let h_guess = vector![0.0, 0.0, -self.p.zbar, 0.0];
            let h = grips
                .fold_at(&h_guess, self.p.lambda.ln(), settings, &mut stats)
                .ok()?;
            (d, h)
        };
        let start = if start_force == 0.0 {
            let (a, u) = self.zero_load;
            vector![0.0, a, a * a, u]
        } else {
            self.start(start_force).ok()?.point
        };
        Some((
            self.state(MeniscusChart::Contact, &start),
            [
                ("C", self.state(MeniscusChart::Contact, &c)),
                ("D", self.state(MeniscusChart::Contact, &d)),
                ("H", self.state(MeniscusChart::Bridge, &h)),
            ],
            stats,
        ))
    }
}
