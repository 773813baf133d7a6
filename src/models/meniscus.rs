//! The paper's meniscus model (PHYSICS.md, (1)–(10)) in Maugis units.
//!
//! Coordinates x = (P, A, Δ, u): force, contact radius, approach and u = √(A₁² − A²), the width
//! of the meniscus annulus in the stable form of `gap`. Two charts:
//! - contact (A > 0):  λ·f(A, u) = 2,  P = A³ − (πλ/2) u²,  Δ = A²;
//! - bridge (A = 0):   u²/2 − Δ = z̄* = 2/(πλ),  P = −(πλ/2) u²   (u = A₁ there).
//!
//! C is the fold of P on the contact chart at A > 0, located as the zero of the slope dP/dΔ
//! along the branch (implicit u(A)); F also turns in A at the point contact A = 0, but dP/dΔ
//! stays −πλ/2 there, so only C counts. D, the crossing A = 0, switches to the bridge; H is the
//! fold of Δ on the bridge (u → 0), where the bridge ruptures.
//!
//! With a molecular film in "exclude" mode a fifth coordinate u_m marks the dry inner edge of the
//! meniscus (z = h_m), and the bridge has a dry core until Δ = −h̄_m.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{matrix, vector, SMatrix, SVector};

use std::sync::OnceLock;

use crate::continuation::{
    continuation, solve_at, ChartEntry, ChartId, CoordinateBound, Direction, Event, EventAction,
    FoldCondition, FoldCurve, Heading, Parametric, Problem, Settings, Start, Stats,
};

use super::gap::Shape;
use super::{
    direct_trace, stable_root, Derived, LandmarkSpec, Model, ModelError, ModelKind, Roles, State,
    Trace,
};

const P: usize = 0;
const A: usize = 1;
const D: usize = 2;
const U: usize = 3;
const UM: usize = 4;

/// Undeformed shape outside the contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Geometry {
    /// r²/2R: exact Hertz.
    #[default]
    Paraboloid,
    /// R − √(R² − r²) in the undeformed part of the gap.
    Sphere,
}

/// What a molecular water film of thickness h_m does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilmMode {
    /// Only flag z* < h_m (no meniscus can form there: the paper's dashed curve).
    Validity,
    /// The Laplace pressure acts only where h_m ≤ z ≤ z*.
    Exclude,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MolecularFilm {
    /// h_m (m).
    pub thickness: f64,
    pub mode: FilmMode,
}

/// Options of the meniscus model; the defaults cost nothing.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MeniscusOptions {
    pub geometry: Geometry,
    pub film: Option<MolecularFilm>,
}

/// The parameters every chart needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Params {
    pub lambda: f64,
    /// z̄* = 2/(πλ).
    pub zbar: f64,
    pub shape: Shape,
}

impl Params {
    pub fn new(derived: &Derived, geometry: Geometry) -> Self {
        Self {
            lambda: derived.lambda,
            zbar: 2.0 / (PI * derived.lambda),
            shape: Shape {
                sphere_slenderness: match geometry {
                    Geometry::Paraboloid => None,
                    Geometry::Sphere => Some(derived.units.slenderness),
                },
            },
        }
    }

    /// u solving λ·gap(A, u) = level·2 (level = h/z* for the film edge, 1 for the meniscus).
    fn edge(&self, a: f64, level: f64) -> Option<f64> {
        self.edge_from(a, level, None)
    }

    /// As [`Params::edge`], starting Newton from `guess` where one is known (the u of a nearby
    /// A), else from the better of the thin-annulus estimate (3A·level/(2λ))^(1/3) and the
    /// upper bound.
    fn edge_from(&self, a: f64, level: f64, guess: Option<f64>) -> Option<f64> {
        let target = 2.0 * level;
        // f ≥ (π/2)(u² − A²), so u² ≤ A² + 2·target/(πλ) bounds the root; the exact sphere
        // also ends at its equator, ρ = R.
        let mut hi = (a * a + 2.0 * target / (PI * self.lambda)).sqrt() * 1.000_001 + 1e-300;
        if let Some(eps) = self.shape.sphere_slenderness {
            let room = 1.0 / (eps * eps) - a * a;
            if !(room > 0.0) {
                return None;
            }
            hi = hi.min(room.sqrt() * (1.0 - 1e-12));
        }
        // The gap grows and is convex in u: Newton converges monotonically from above the root
        // (one step from below lands above it); bisection guards the bracket all the same.
        let g = |u: f64| {
            let p = self.shape.contact_gap(a, u);
            (self.lambda * p.value - target, self.lambda * p.d_u)
        };
        let mut lo = 0.0;
        let (mut value, mut slope) = g(hi);
        if !(value >= 0.0) {
            return None;
        }
        let thin = if a > 0.0 {
            (1.5 * a * level / self.lambda).cbrt()
        } else {
            hi
        };
        let mut u = hi;
        for candidate in guess.into_iter().chain(std::iter::once(thin)) {
            if candidate > lo && candidate < hi {
                let (v, d) = g(candidate);
                if v.abs() < value.abs() {
                    if v > 0.0 {
                        hi = u;
                    }
                    (u, value, slope) = (candidate, v, d);
                } else if v < 0.0 {
                    lo = candidate;
                }
            }
        }
        for _ in 0..200 {
            if value == 0.0 {
                return Some(u);
            }
            if value > 0.0 {
                hi = hi.min(u);
            } else {
                lo = lo.max(u);
            }
            let mut next = u - value / slope;
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            if (next - u).abs() <= 4.0 * f64::EPSILON * u.abs() {
                return Some(next);
            }
            u = next;
            (value, slope) = g(u);
        }
        None
    }

    /// (A, u) on the stable branch where P = `force`, by Newton on the two equations together
    /// (λ·gap(A, u) = 2, A³ − (πλ/2)u² = P) from A = `guess` and its meniscus edge: a few
    /// gap evaluations instead of an edge solve per step. `None` if it does not land on the
    /// stable side (dP/dA > 0), for the caller to fall back on [`Params::stable_contact`].
    pub fn contact_newton(&self, force: f64, guess: f64) -> Option<(f64, f64)> {
        let (mut a, mut u) = (guess, self.edge(guess, 1.0)?);
        let pl = PI * self.lambda;
        for _ in 0..30 {
            let g = self.shape.contact_gap(a, u);
            let e1 = self.lambda * g.value - 2.0;
            let e2 = a * a * a - 0.5 * pl * u * u - force;
            // [λ g_A, λ g_u; 3A², −πλu] (da, du) = −(e1, e2).
            let (j11, j12, j21, j22) = (
                self.lambda * g.d_a,
                self.lambda * g.d_u,
                3.0 * a * a,
                -pl * u,
            );
            let det = j11 * j22 - j12 * j21;
            if !(det.abs() > 0.0) {
                return None;
            }
            let da = (-e1 * j22 + e2 * j12) / det;
            let du = (-j11 * e2 + j21 * e1) / det;
            // Damped where a full step would leave A > 0, u > 0.
            let mut f = 1.0;
            while !(a + f * da > 0.0 && u + f * du > 0.0) && f > 1e-3 {
                f *= 0.5;
            }
            a += f * da;
            u += f * du;
            if da.abs() <= 8.0 * f64::EPSILON * a && du.abs() <= 8.0 * f64::EPSILON * u {
                let g = self.shape.contact_gap(a, u);
                let stable = 3.0 * a * a + pl * u * g.d_a / g.d_u > 0.0;
                return stable.then_some((a, u));
            }
        }
        None
    }

    /// The contact radius on the stable branch where P = `force`: Newton on P(A) with the
    /// analytic slope, from the right of the root (P grows like A³ there), falling back to the
    /// bracketing search if Newton strays off the stable side.
    pub fn stable_contact(&self, force: f64, guess: f64) -> Result<f64, String> {
        let last_u = std::cell::Cell::new(None);
        let at = |a: f64| -> Option<(f64, f64)> {
            let u = self.edge_from(a, 1.0, last_u.get())?;
            last_u.set(Some(u));
            let g = self.shape.contact_gap(a, u);
            let pf = a * a * a - 0.5 * PI * self.lambda * u * u;
            Some((
                pf - force,
                3.0 * a * a + PI * self.lambda * u * g.d_a / g.d_u,
            ))
        };
        let newton = || -> Option<f64> {
            let mut a = guess;
            let (mut value, mut slope) = at(a)?;
            for _ in 0..40 {
                if value > 0.0 && slope > 0.0 {
                    break;
                }
                a *= 1.5;
                (value, slope) = at(a)?;
            }
            for _ in 0..60 {
                if !(slope > 0.0) {
                    return None;
                }
                let next = a - value / slope;
                if !(next > 0.0) {
                    return None;
                }
                if (next - a).abs() <= 4.0 * f64::EPSILON * a {
                    return Some(next);
                }
                a = next;
                (value, slope) = at(a)?;
            }
            None
        };
        match newton() {
            Some(a) => Ok(a),
            None => stable_root(force, |a| at(a).map(|v| v.0 + force), guess),
        }
    }

    /// The same model at another λ (the meniscus height z̄* = 2/(πλ) follows).
    pub fn with_lambda(&self, lambda: f64) -> Self {
        Self {
            lambda,
            zbar: 2.0 / (PI * lambda),
            shape: self.shape,
        }
    }

    /// G on (P, A, Δ, u): chart 0 the contact branch, chart 1 the bridge.
    pub fn residual(&self, chart: ChartId, x: &SVector<f64, 4>) -> SVector<f64, 3> {
        if chart != 0 {
            return self.bridge_residual(x);
        }
        let (pf, a, d, u) = (x[P], x[A], x[D], x[U]);
        let (edge, _) = contact_edge_rows(self, a, u);
        vector![
            edge,
            pf - a * a * a + 0.5 * PI * self.lambda * u * u,
            d - a * a
        ]
    }

    /// G and dG/dx with one evaluation of the gap.
    pub fn evaluate(
        &self,
        chart: ChartId,
        x: &SVector<f64, 4>,
    ) -> (SVector<f64, 3>, SMatrix<f64, 3, 4>) {
        if chart != 0 {
            return (self.bridge_residual(x), self.bridge_jacobian(x));
        }
        let (pf, a, d, u) = (x[P], x[A], x[D], x[U]);
        let (edge, [ea, eu]) = contact_edge_rows(self, a, u);
        let pl = PI * self.lambda;
        (
            vector![edge, pf - a * a * a + 0.5 * pl * u * u, d - a * a],
            matrix![
                0.0, ea, 0.0, eu;
                1.0, -3.0 * a * a, 0.0, pl * u;
                0.0, -2.0 * a, 1.0, 0.0
            ],
        )
    }

    pub fn jacobian(&self, chart: ChartId, x: &SVector<f64, 4>) -> SMatrix<f64, 3, 4> {
        if chart != 0 {
            return self.bridge_jacobian(x);
        }
        let (a, u) = (x[A], x[U]);
        let (_, [ea, eu]) = contact_edge_rows(self, a, u);
        matrix![
            0.0, ea, 0.0, eu;
            1.0, -3.0 * a * a, 0.0, PI * self.lambda * u;
            0.0, -2.0 * a, 1.0, 0.0
        ]
    }

    /// The water bridge of (10) on (P, A, Δ, u): A = 0, height(u²) − Δ = z̄*, P = −(πλ/2)u².
    /// Bradley's model shares it.
    pub fn bridge_residual(&self, x: &SVector<f64, 4>) -> SVector<f64, 3> {
        let (h, _) = self.shape.height(x[U] * x[U]);
        let w = self.bridge_row_scale();
        vector![
            x[A],
            (h - x[D] - self.zbar) / w,
            x[P] + 0.5 * PI * self.lambda * x[U] * x[U]
        ]
    }

    pub fn bridge_jacobian(&self, x: &SVector<f64, 4>) -> SMatrix<f64, 3, 4> {
        let u = x[U];
        let (_, dh) = self.shape.height(u * u);
        let w = self.bridge_row_scale();
        matrix![
            0.0, 1.0, 0.0, 0.0;
            0.0, 0.0, -1.0 / w, 2.0 * u * dh / w;
            1.0, 0.0, 0.0, PI * self.lambda * u
        ]
    }

    /// The bridge's height row has terms of size z̄* = 2/(πλ) (6e5 at λ = 1e-6): divided by
    /// it, the Newton tolerance stays a relative one there.
    pub fn bridge_row_scale(&self) -> f64 {
        self.zbar.max(1.0)
    }

    /// dP/dΔ along the contact branch, P = A³ − (πλ/2) Σ sign·u², each u on its own edge
    /// λ·gap(A, u) = const: 3A²/(2A) + (πλ/2) Σ sign·u (∂_A gap / A) / ∂_u gap. Finite at A = 0.
    pub fn slope(&self, a: f64, edges: &[(f64, f64)]) -> f64 {
        let mut s = 1.5 * a;
        for &(u, sign) in edges {
            let g = self.shape.contact_gap(a, u);
            s += sign * 0.5 * PI * self.lambda * u * g.d_a_over_a / g.d_u;
        }
        s
    }

    /// The fold indicator: dP/dΔ divided by its natural size 1.5·√(A² + (πλ/3)²), both of
    /// whose terms are O(λ) near the small-λ fold (A ≈ πλ/3), so that a Newton tolerance on
    /// it is a relative one for every λ. Same sign and zeros as the slope.
    pub fn fold_indicator(&self, a: f64, edges: &[(f64, f64)]) -> f64 {
        self.slope(a, edges) / (1.5 * a.hypot(PI * self.lambda / 3.0))
    }

    /// Bridge from the apex height: u such that height(u²) − Δ = level·z̄*.
    pub fn bridge_width(&self, delta: f64, level: f64) -> f64 {
        // Paraboloid: u² = 2(Δ + level z̄*); the sphere adds a small excess, solved by Newton.
        let target = delta + level * self.zbar;
        let mut rho2 = 2.0 * target;
        for _ in 0..4 {
            let (h, dh) = self.shape.height(rho2);
            rho2 -= (h - target) / dh;
        }
        rho2.max(0.0).sqrt()
    }
}

/// Contact-chart rows shared by both variants: the meniscus edge and the approach.
fn contact_edge_rows(p: &Params, a: f64, u: f64) -> (f64, [f64; 2]) {
    let g = p.shape.contact_gap(a, u);
    (
        p.lambda * g.value - 2.0,
        [p.lambda * g.d_a, p.lambda * g.d_u],
    )
}

/// The meniscus model without film exclusion: coordinates (P, A, Δ, u).
#[derive(Clone, Debug)]
pub struct Meniscus {
    p: Params,
    /// Run-wide warnings (the film's validity check).
    validity: Vec<String>,
    /// The contact radius and meniscus width at zero load (point A).
    zero_load: (f64, f64),
    scales: SVector<f64, 4>,
    events: [Vec<Event>; 2],
}

const LANDMARKS: [LandmarkSpec; 3] = [
    LandmarkSpec {
        event: "C",
        label: "C",
        roles: Roles::FIXED_LOAD,
        description: "fixed-load pull-off: fold dF/da = 0 on the contact branch",
    },
    LandmarkSpec {
        event: "D",
        label: "D",
        roles: Roles::FIXED_LOAD,
        description: "point contact a = 0, delta = 0: the meniscus becomes a bridge (the \
                      fixed-load pull-off where the force has no fold C before it)",
    },
    LandmarkSpec {
        event: "H",
        label: "H",
        roles: Roles::FIXED_GRIPS,
        description: "fixed-grips pull-off: the bridge ruptures, a1 = 0, delta = -z*",
    },
];

impl Meniscus {
    /// The model for `derived`; `options.film` in exclude mode needs [`MeniscusWithFilm`].
    pub fn new(derived: &Derived, options: MeniscusOptions) -> Result<Self, ModelError> {
        if matches!(options.film, Some(f) if f.mode == FilmMode::Exclude) {
            return Err(ModelError::Unsupported(
                "film exclusion needs MeniscusWithFilm".into(),
            ));
        }
        if options.geometry == Geometry::Sphere && !(derived.meniscus_height < derived.radius) {
            return Err(ModelError::Unsupported(format!(
                "the exact-sphere geometry needs the meniscus height below the radius: z* = \
                 {:.4e} m >= R = {:.4e} m (the bridge would reach past the equator)",
                derived.meniscus_height, derived.radius
            )));
        }
        Self::from_params(
            Params::new(derived, options.geometry),
            film_validity_warnings(derived, options.film),
        )
    }

    /// The paraboloid model by its one parameter λ (PHYSICS.md: "one parameter, λ, sets the
    /// whole path").
    pub fn with_lambda(lambda: f64) -> Result<Self, ModelError> {
        if !(lambda.is_finite() && lambda > 0.0) {
            return Err(ModelError::Unsupported(format!(
                "the meniscus model needs a finite lambda > 0, got {lambda}"
            )));
        }
        let p = Params {
            lambda,
            zbar: 2.0 / (PI * lambda),
            shape: Shape::PARABOLOID,
        };
        Self::from_params(p, Vec::new())
    }

    fn from_params(p: Params, validity: Vec<String>) -> Result<Self, ModelError> {
        let (a0, u0) = zero_load_contact(&p).ok_or_else(|| ModelError::Start {
            force: 0.0,
            reason: "no contact state at zero load".into(),
        })?;
        let u_d = (2.0 * p.zbar).sqrt();
        let scales = vector![2.0, a0, (a0 * a0).max(p.zbar), u0.max(u_d)];
        Ok(Self {
            p,
            validity,
            zero_load: (a0, u0),
            scales,
            events: [
                vec![
                    // dP/dΔ turns from positive (stable) to negative at the fold.
                    Event::indicator("C", 0, EventAction::Report).crossing_only(Direction::Falling),
                    Event::crossing("D", A, 0.0, EventAction::SwitchChart(1)),
                ],
                vec![Event::fold("H", D, EventAction::Terminate)],
            ],
        })
    }

    pub fn lambda(&self) -> f64 {
        self.p.lambda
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

    /// The Grobelny et al. variant (PHYSICS.md): the capillary force at zero applied load, taken
    /// alone as the pull-off force (F_H dropped from (5)); returned at the zero-load state.
    pub fn grobelny_pulloff(&self) -> Option<State> {
        let (a0, u0) = self.zero_load;
        Some(State {
            force: -0.5 * PI * self.p.lambda * u0 * u0,
            contact_radius: a0,
            approach: a0 * a0,
            meniscus_radius: Some(a0.hypot(u0)),
        })
    }
}

/// The contact radius and meniscus width at zero load (point A).
fn zero_load_contact(p: &Params) -> Option<(f64, f64)> {
    p.contact_newton(0.0, zero_load_guess(p.lambda))
        .or_else(|| {
            let a0 = p.stable_contact(0.0, zero_load_guess(p.lambda)).ok()?;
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
    fn coordinate_names(&self) -> [&'static str; 4] {
        ["force", "contact_radius", "approach", "meniscus_width"]
    }
    fn chart_names(&self) -> &[&'static str] {
        &["contact", "bridge"]
    }
    fn scales(&self) -> SVector<f64, 4> {
        self.scales
    }
    fn events(&self, chart: ChartId) -> &[Event] {
        &self.events[chart.min(1)]
    }

    fn residual(&self, chart: ChartId, x: &SVector<f64, 4>) -> SVector<f64, 3> {
        self.p.residual(chart, x)
    }

    fn jacobian(&self, chart: ChartId, x: &SVector<f64, 4>) -> SMatrix<f64, 3, 4> {
        self.p.jacobian(chart, x)
    }

    fn evaluate(
        &self,
        chart: ChartId,
        x: &SVector<f64, 4>,
    ) -> (SVector<f64, 3>, SMatrix<f64, 3, 4>) {
        self.p.evaluate(chart, x)
    }

    fn indicator(&self, _: ChartId, _: usize, x: &SVector<f64, 4>) -> f64 {
        self.p.fold_indicator(x[A], &[(x[U], 1.0)])
    }

    fn enter_chart(&self, _from: ChartId, _to: ChartId, x: &SVector<f64, 4>) -> ChartEntry<4> {
        // At D, u = A₁ on both charts; A = 0 and Δ = 0 exactly.
        let mut point = *x;
        point[A] = 0.0;
        point[D] = 0.0;
        ChartEntry {
            point,
            heading: Some(Heading::decreasing(D)),
        }
    }
}

impl Parametric<3, 4> for Meniscus {
    fn evaluate_at(
        &self,
        chart: ChartId,
        x: &SVector<f64, 4>,
        ln_lambda: f64,
    ) -> (SVector<f64, 3>, SMatrix<f64, 3, 4>) {
        self.p.with_lambda(ln_lambda.exp()).evaluate(chart, x)
    }
    /// ln λ: a sweep of humidity spans decades of λ, and equal steps in ln λ weigh them alike.
    fn parameter_name(&self) -> &'static str {
        "ln_lambda"
    }
    fn residual_at(&self, chart: ChartId, x: &SVector<f64, 4>, ln_lambda: f64) -> SVector<f64, 3> {
        self.p.with_lambda(ln_lambda.exp()).residual(chart, x)
    }
    fn jacobian_at(
        &self,
        chart: ChartId,
        x: &SVector<f64, 4>,
        ln_lambda: f64,
    ) -> SMatrix<f64, 3, 4> {
        self.p.with_lambda(ln_lambda.exp()).jacobian(chart, x)
    }
    fn indicator_at(&self, _: ChartId, _: usize, x: &SVector<f64, 4>, ln_lambda: f64) -> f64 {
        self.p
            .with_lambda(ln_lambda.exp())
            .slope(x[A], &[(x[U], 1.0)])
    }
}

/// Decades of λ the fold table covers: [10^FIRST_DECADE, 10^(FIRST_DECADE + DECADES)].
const FIRST_DECADE: i32 = -7;
const DECADES: usize = 14;

/// The meniscus fold C over one decade of λ, [10^k, 10^(k+1)], traced by fold continuation from
/// a model built at its lower end, the first time a run needs it (once per process): rows
/// (ln λ, P, A, Δ, u) in increasing ln λ. Only a first guess for [`Meniscus::direct`], whose
/// Newton solve makes the answer exact.
fn fold_table(decade: i32) -> Option<&'static [[f64; 5]]> {
    static TABLES: [OnceLock<Option<Vec<[f64; 5]>>>; DECADES] =
        [const { OnceLock::new() }; DECADES];
    let slot = usize::try_from(decade - FIRST_DECADE)
        .ok()
        .filter(|&i| i < DECADES)?;
    TABLES[slot]
        .get_or_init(|| {
            let settings = Settings {
                store_points: true,
                ds: 0.02,
                ds_max: 0.05,
                ..Settings::default()
            };
            let (lo, hi) = (10f64.powi(decade).ln(), 10f64.powi(decade + 1).ln());
            let m = Meniscus::with_lambda(lo.exp()).ok()?;
            let quiet = Settings {
                store_points: false,
                ..settings.clone()
            };
            let st = m.start(0.0).ok()?;
            let path = continuation(&m, &st, &quiet).ok()?;
            let c = path.events_named("C").next()?.x;
            let curve: FoldCurve<'_, Meniscus, 3, 4, 4, 5> =
                FoldCurve::new(&m, 0, FoldCondition::Indicator { id: 0 }, 1.0, vec![]);
            let run = Settings {
                bounds: vec![CoordinateBound {
                    coordinate: 4,
                    min: lo - 1e-9,
                    max: hi,
                }],
                ..settings.clone()
            };
            let start = Start {
                chart: 0,
                point: FoldCurve::<'_, Meniscus, 3, 4, 4, 5>::join(&c, lo),
                fixed: 4,
                heading: Heading::increasing(4),
            };
            let b = continuation(&curve, &start, &run).ok()?;
            let rows: Vec<[f64; 5]> = b
                .points
                .iter()
                .map(|p| [p.x[4], p.x[0], p.x[1], p.x[2], p.x[3]])
                .collect();
            (rows.len() > 1).then_some(rows)
        })
        .as_deref()
}

impl Meniscus {
    /// C, D and H without the path: C by Newton on the fold system [G; dP/dΔ] = 0 at this λ from
    /// the fold table's guess, D by Newton at A = 0 on the contact chart, H by Newton on the
    /// bridge's fold system (whose solution, a₁ = 0 and δ = −z*, it reaches at once).
    fn direct_landmarks(&self, settings: &Settings, start_force: f64) -> Option<Trace> {
        let ln_lambda = self.p.lambda.ln();
        let table = fold_table(self.p.lambda.log10().floor() as i32)?;
        // λ at the very ends of its decade (10^k itself) interpolates from the end rows.
        let (first, last) = (table[0][0], table[table.len() - 1][0]);
        if !(ln_lambda >= first - 1e-6 && ln_lambda <= last + 1e-6) {
            return None;
        }
        let k = table
            .partition_point(|r| r[0] < ln_lambda)
            .clamp(1, table.len() - 1);
        let (r0, r1) = (&table[k - 1], &table[k]);
        let f = (ln_lambda - r0[0]) / (r1[0] - r0[0]);
        let guess = SVector::<f64, 4>::from_fn(|i, _| r0[i + 1] + f * (r1[i + 1] - r0[i + 1]));
        let mut stats = Stats::default();
        let load: FoldCurve<'_, Meniscus, 3, 4, 4, 5> =
            FoldCurve::new(self, 0, FoldCondition::Indicator { id: 0 }, 1.0, vec![]);
        let c = load
            .solve_fixed(&guess, ln_lambda, settings, &mut stats)
            .ok()?;
        // The fold of the stable branch: between the point contact and the zero-load state.
        if !(c[A] > 0.0 && c[A] < self.zero_load.0 && c[U] > 0.0) {
            return None;
        }
        let u_d = self.p.bridge_width(0.0, 1.0);
        let d_guess = vector![-0.5 * PI * self.p.lambda * u_d * u_d, 0.0, 0.0, u_d];
        let d = solve_at(self, 0, &d_guess, A, 0.0, settings, &mut stats).ok()?;
        let grips: FoldCurve<'_, Meniscus, 3, 4, 4, 5> = FoldCurve::new(
            self,
            1,
            FoldCondition::Tangent { coordinate: D },
            1.0,
            vec![],
        );
        let h_guess = vector![0.0, 0.0, -self.p.zbar, 0.0];
        let h = grips
            .solve_fixed(&h_guess, ln_lambda, settings, &mut stats)
            .ok()?;
        let start = self.start(start_force).ok()?.point;
        Some(direct_trace(
            self,
            self.state(0, &start),
            &[
                ("C", self.state(0, &c)),
                ("D", self.state(0, &d)),
                ("H", self.state(1, &h)),
            ],
            stats,
        ))
    }
}

impl Model<3, 4> for Meniscus {
    fn kind(&self) -> ModelKind {
        ModelKind::Meniscus
    }

    fn start(&self, force: f64) -> Result<Start<4>, ModelError> {
        let (a, u) = if force == 0.0 {
            self.zero_load
        } else if let Some(state) = self.p.contact_newton(force, self.zero_load.0) {
            state
        } else {
            let a = self
                .p
                .stable_contact(force, self.zero_load.0)
                .map_err(|reason| ModelError::Start { force, reason })?;
            let u = self.p.edge(a, 1.0).ok_or_else(|| ModelError::Start {
                force,
                reason: format!("no meniscus edge at A = {a}"),
            })?;
            (a, u)
        };
        let pf = a * a * a - 0.5 * PI * self.p.lambda * u * u;
        Ok(Start {
            chart: 0,
            point: vector![pf, a, a * a, u],
            fixed: A,
            heading: Heading::decreasing(A),
        })
    }

    fn state(&self, chart: ChartId, x: &SVector<f64, 4>) -> State {
        meniscus_state(chart, x[P], x[A], x[D], x[U])
    }

    fn landmarks(&self) -> &[LandmarkSpec] {
        &LANDMARKS
    }

    fn warnings(&self) -> Vec<String> {
        self.validity.clone()
    }

    fn direct(&self, settings: &Settings, start_force: f64) -> Option<Result<Trace, ModelError>> {
        self.direct_landmarks(settings, start_force).map(Ok)
    }
}

/// The state of a point of either meniscus model: a₁ = √(A² + u²) in contact, u on a bridge
/// (chart > 0), where A is exactly 0.
fn meniscus_state(chart: ChartId, force: f64, a: f64, approach: f64, u: f64) -> State {
    let a = if chart == 0 { a } else { 0.0 };
    State {
        force,
        contact_radius: a,
        approach,
        meniscus_radius: Some(a.hypot(u)),
    }
}

fn film_validity_warnings(derived: &Derived, film: Option<MolecularFilm>) -> Vec<String> {
    match film {
        Some(f) if derived.meniscus_height < f.thickness => vec![format!(
            "z* = {:.4e} m is below the molecular film thickness h_m = {:.4e} m: no meniscus can \
             form at this humidity, the model is outside its validity",
            derived.meniscus_height, f.thickness
        )],
        _ => Vec::new(),
    }
}

/// The meniscus model with the Laplace pressure excluded where z < h_m: (P, A, Δ, u, u_m).
/// Charts: contact; bridge with a dry core (r² < 2R(h_m + δ)); bridge.
#[derive(Clone, Debug)]
pub struct MeniscusWithFilm {
    p: Params,
    /// h_m / z* < 1.
    film_level: f64,
    derived: Derived,
    film: MolecularFilm,
    scales: SVector<f64, 5>,
    events: [Vec<Event>; 3],
}

impl MeniscusWithFilm {
    /// `None` when z* ≤ h_m: no meniscus, no adhesion (the caller reports that).
    pub fn new(
        derived: &Derived,
        geometry: Geometry,
        film: MolecularFilm,
    ) -> Result<Option<Self>, ModelError> {
        let level = film.thickness / derived.meniscus_height;
        if !(level < 1.0) {
            return Ok(None);
        }
        if geometry == Geometry::Sphere && !(derived.meniscus_height < derived.radius) {
            return Err(ModelError::Unsupported(format!(
                "the exact-sphere geometry needs the meniscus height below the radius: z* = \
                 {:.4e} m >= R = {:.4e} m",
                derived.meniscus_height, derived.radius
            )));
        }
        let p = Params::new(derived, geometry);
        let model = |a0: f64, u0: f64| {
            let u_d = (2.0 * p.zbar).sqrt();
            Self {
                p,
                film_level: level,
                derived: *derived,
                film,
                scales: vector![2.0, a0, (a0 * a0).max(p.zbar), u0.max(u_d), u0.max(u_d)],
                events: [
                    vec![
                        // With the dry core the force can turn twice before D: a minimum (C,
                        // the fixed-load pull-off) and then a maximum (C').
                        Event::indicator("C", 0, EventAction::Report)
                            .crossing_only(Direction::Falling),
                        Event::indicator("C'", 0, EventAction::Report)
                            .crossing_only(Direction::Rising),
                        Event::crossing("D", A, 0.0, EventAction::SwitchChart(1)),
                    ],
                    vec![Event::fold("core closes", D, EventAction::SwitchChart(2))],
                    vec![Event::fold("H", D, EventAction::Terminate)],
                ],
            }
        };
        let probe = model(1.0, 1.0);
        let a0 = stable_root(0.0, |a| probe.contact_state(a).map(|s| s.0), 1.0)
            .map_err(|reason| ModelError::Start { force: 0.0, reason })?;
        let (_, u0, _) = probe.contact_state(a0).ok_or_else(|| ModelError::Start {
            force: 0.0,
            reason: "no contact state at zero load".into(),
        })?;
        Ok(Some(model(a0, u0)))
    }

    /// (P, u, u_m) at contact radius A.
    pub fn contact_state(&self, a: f64) -> Option<(f64, f64, f64)> {
        let u = self.p.edge(a, 1.0)?;
        let um = self.p.edge(a, self.film_level)?;
        Some((
            a * a * a - 0.5 * PI * self.p.lambda * (u * u - um * um),
            u,
            um,
        ))
    }
}

impl Problem<4, 5> for MeniscusWithFilm {
    fn coordinate_names(&self) -> [&'static str; 5] {
        [
            "force",
            "contact_radius",
            "approach",
            "meniscus_width",
            "film_edge_width",
        ]
    }
    fn chart_names(&self) -> &[&'static str] {
        &["contact", "bridge with dry core", "bridge"]
    }
    fn scales(&self) -> SVector<f64, 5> {
        self.scales
    }
    fn events(&self, chart: ChartId) -> &[Event] {
        &self.events[chart.min(2)]
    }

    fn residual(&self, chart: ChartId, x: &SVector<f64, 5>) -> SVector<f64, 4> {
        let (pf, a, d, u, um) = (x[P], x[A], x[D], x[U], x[UM]);
        let half = 0.5 * PI * self.p.lambda;
        match chart {
            0 => {
                let (edge, _) = contact_edge_rows(&self.p, a, u);
                let inner =
                    self.p.lambda * self.p.shape.contact_gap(a, um).value - 2.0 * self.film_level;
                vector![
                    edge,
                    pf - a * a * a + half * (u * u - um * um),
                    d - a * a,
                    inner
                ]
            }
            1 => {
                let (h, _) = self.p.shape.height(u * u);
                let (hm, _) = self.p.shape.height(um * um);
                let w = self.p.bridge_row_scale();
                vector![
                    a,
                    (h - d - self.p.zbar) / w,
                    pf + half * (u * u - um * um),
                    (hm - d - self.film_level * self.p.zbar) / w
                ]
            }
            _ => {
                let (h, _) = self.p.shape.height(u * u);
                let w = self.p.bridge_row_scale();
                vector![a, (h - d - self.p.zbar) / w, pf + half * u * u, um]
            }
        }
    }

    fn jacobian(&self, chart: ChartId, x: &SVector<f64, 5>) -> SMatrix<f64, 4, 5> {
        let (a, u, um) = (x[A], x[U], x[UM]);
        let pl = PI * self.p.lambda;
        match chart {
            0 => {
                let (_, [ea, eu]) = contact_edge_rows(&self.p, a, u);
                let g = self.p.shape.contact_gap(a, um);
                let l = self.p.lambda;
                matrix![
                    0.0, ea, 0.0, eu, 0.0;
                    1.0, -3.0 * a * a, 0.0, pl * u, -pl * um;
                    0.0, -2.0 * a, 1.0, 0.0, 0.0;
                    0.0, l * g.d_a, 0.0, 0.0, l * g.d_u
                ]
            }
            1 => {
                let (_, dh) = self.p.shape.height(u * u);
                let (_, dhm) = self.p.shape.height(um * um);
                let w = self.p.bridge_row_scale();
                matrix![
                    0.0, 1.0, 0.0, 0.0, 0.0;
                    0.0, 0.0, -1.0 / w, 2.0 * u * dh / w, 0.0;
                    1.0, 0.0, 0.0, pl * u, -pl * um;
                    0.0, 0.0, -1.0 / w, 0.0, 2.0 * um * dhm / w
                ]
            }
            _ => {
                let (_, dh) = self.p.shape.height(u * u);
                let w = self.p.bridge_row_scale();
                matrix![
                    0.0, 1.0, 0.0, 0.0, 0.0;
                    0.0, 0.0, -1.0 / w, 2.0 * u * dh / w, 0.0;
                    1.0, 0.0, 0.0, pl * u, 0.0;
                    0.0, 0.0, 0.0, 0.0, 1.0
                ]
            }
        }
    }

    fn indicator(&self, _: ChartId, _: usize, x: &SVector<f64, 5>) -> f64 {
        self.p.fold_indicator(x[A], &[(x[U], 1.0), (x[UM], -1.0)])
    }

    fn enter_chart(&self, _from: ChartId, to: ChartId, x: &SVector<f64, 5>) -> ChartEntry<5> {
        let mut point = *x;
        point[A] = 0.0;
        if to == 1 {
            point[D] = 0.0;
        } else {
            point[UM] = 0.0;
        }
        ChartEntry {
            point,
            heading: Some(Heading::decreasing(D)),
        }
    }
}

const FILM_LANDMARKS: [LandmarkSpec; 4] = [
    LANDMARKS[0],
    LandmarkSpec {
        event: "C'",
        label: "C'",
        roles: Roles::NONE,
        description: "a maximum of the force between C and D, from the dry core of the film",
    },
    LANDMARKS[1],
    LANDMARKS[2],
];

impl Model<4, 5> for MeniscusWithFilm {
    fn kind(&self) -> ModelKind {
        ModelKind::Meniscus
    }

    fn start(&self, force: f64) -> Result<Start<5>, ModelError> {
        let a = stable_root(
            force,
            |a| self.contact_state(a).map(|s| s.0),
            self.scales[A],
        )
        .map_err(|reason| ModelError::Start { force, reason })?;
        let (pf, u, um) = self.contact_state(a).ok_or_else(|| ModelError::Start {
            force,
            reason: format!("no meniscus edge at A = {a}"),
        })?;
        Ok(Start {
            chart: 0,
            point: vector![pf, a, a * a, u, um],
            fixed: A,
            heading: Heading::decreasing(A),
        })
    }

    fn state(&self, chart: ChartId, x: &SVector<f64, 5>) -> State {
        meniscus_state(chart, x[P], x[A], x[D], x[U])
    }

    fn landmarks(&self) -> &[LandmarkSpec] {
        &FILM_LANDMARKS
    }

    fn warnings(&self) -> Vec<String> {
        film_validity_warnings(&self.derived, Some(self.film))
    }
}
