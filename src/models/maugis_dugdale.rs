//! Maugis–Dugdale (docs/physics.md, (48)–(58)) in the stable form of `gap`: with u = √(c² − A²) (c the outer
//! radius of the Dugdale zone) and φ = atan2(u, A),
//!   (λ/2) f(A, u) + (4λ²/3) g(A, u) = 1,   P = A³ − λ k(A, u),   Δ = A² − (4/3) λ u,
//! where f is the same Hertz-gap function as the meniscus model (the Dugdale zone ends where the
//! Hertz part of the gap reaches h₀), so one function serves both. Coordinates (P, A, Δ, u), one
//! chart ending at A = 0. P and Δ both turn in A there, so the folds are located as zeros of
//! (dP/dA)/A and (dΔ/dA)/A along the branch, which stay finite and nonzero at A = 0.
//!
//! A pull-off run traces nothing (docs/physics.md, "Direct fold solves"): on each ray
//! (A, u) = ρ (cos φ, sin φ) the zone equation is a quadratic in ρ, so the branch is an explicit
//! curve in φ, and each fold is a one-dimensional root of its slope in φ, found by Newton's
//! method with the exact derivative (Brent's on a bracket as the fallback) in u/A (thin zones)
//! or A/u (wide zones, near A = 0), whichever keeps its digits there.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{matrix, vector, SMatrix, SVector};

use crate::continuation::{
    brent_root, lens, ChartEntry, Direction, Event, EventAction, FnLens, FoldCondition, Heading,
    IndicatorId, Problem, Record, Settings, Shortcuts, Start, Stats,
};

use super::elliptic::{ellip_e, ellip_e_inc, ellip_f, ellip_k};
use super::gap::{dugdale_g, dugdale_k, h as hertz_h, hertz_gap};
use super::locus::{fold_run, FoldSpec, LambdaFamily};
use super::path::{
    direct_trace, path_run, recording, stable_root, trace, LandmarkSpec, PathModel, PathRequest,
    Roles, Run, Trace,
};
use super::spring;
use super::warning::{Format, Piece};
use super::{
    Conditions, Derived, Locus, Model, ModelError, Profile, Pulloffs, SiState, State, Sweep,
    Warning, Which,
};

/// The Maugis–Dugdale path problem at one λ. Cheap to copy (a fold curve in λ makes one per
/// evaluation).
#[derive(Clone, Copy, Debug)]
pub struct MaugisDugdale {
    lambda: f64,
    scales: SVector<f64, 4>,
    /// Whether the path goes on past the contact branch's A = 0 end onto the branch out of
    /// contact ([`MdChart::Bridge`]) to the free state, as springs and force curves need.
    detach: bool,
}

/// The charts of the Maugis–Dugdale path: the contact branch (A > 0), and the branch out of
/// contact (A = 0), where the sphere's surface, pulled by the Dugdale stress σ₀ over the
/// disc r < c, bulges towards the flat without touching it (docs/physics.md, "Maugis–Dugdale
/// out of contact"): P = −(π/2)λc̄², Δ = c̄²/2 − (8/3π)λc̄ − 2/(πλ), from the A = 0 end of the
/// contact branch (c̄ = u there) to c̄ = 0, the free state at Δ = −h̄₀ = −2/(πλ).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MdChart {
    /// The contact branch (its name stays "curve", as paths have always printed it).
    Contact,
    /// The branch out of contact, A = 0 (coordinate 3 is the zone radius c̄).
    Bridge,
}

impl crate::continuation::Chart for MdChart {
    fn name(self) -> &'static str {
        match self {
            MdChart::Contact => "curve",
            MdChart::Bridge => "bridge",
        }
    }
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

const EVENTS: [Event<MdChart, MdSlope>; 3] = [
    // Both slopes turn from positive (stable) to negative at their folds.
    Event::indicator("C", MdSlope::Load, EventAction::Report).crossing_only(Direction::Falling),
    Event::indicator("G", MdSlope::Approach, EventAction::Report).crossing_only(Direction::Falling),
    Event::crossing("end", 1, 0.0, EventAction::Terminate),
];

/// The contact branch's events when the path goes on out of contact: at A = 0 it switches.
const EVENTS_DETACHING: [Event<MdChart, MdSlope>; 3] = [
    EVENTS[0],
    EVENTS[1],
    Event::crossing("end", 1, 0.0, EventAction::SwitchChart(MdChart::Bridge)),
];

/// The branch out of contact ends at c̄ = 0, the free state.
const BRIDGE_EVENTS: [Event<MdChart, MdSlope>; 1] =
    [Event::crossing("free", 3, 0.0, EventAction::Terminate)];

/// The lens of ln λ on the model.
pub(crate) type LnLambda =
    FnLens<fn(&MaugisDugdale) -> f64, fn(&MaugisDugdale, f64) -> MaugisDugdale>;

const LANDMARKS: [LandmarkSpec; 3] = [
    LandmarkSpec {
        event: "C",
        label: "C",
        roles: Roles::FixedLoad,
        description: "Maugis-Dugdale fixed-load pull-off: fold of P",
    },
    LandmarkSpec {
        event: "G",
        label: "G",
        roles: Roles::FixedGrips,
        description: "Maugis-Dugdale fixed-grips pull-off: fold of delta on the contact branch",
    },
    LandmarkSpec {
        event: "end",
        label: "E",
        roles: Roles::None,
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
            detach: false,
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

    /// The same model with its path going on out of contact after A = 0 (`on`), to the free
    /// state, or ending at A = 0: springs and force curves need the branch out of contact (a
    /// stiff spring follows it, and the approach snaps in from its end), a bare path does not.
    pub(crate) fn detaching(self, on: bool) -> Self {
        Self { detach: on, ..self }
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
    pub(crate) fn zone_width(&self, a: f64) -> Option<f64> {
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
    pub(crate) fn contact_state(&self, a: f64) -> Option<(f64, f64)> {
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
    pub(crate) fn end_width(&self) -> f64 {
        let l = self.lambda;
        let qa = 0.25 * PI * l;
        let qb = 4.0 * l * l / 3.0 * (FRAC_PI_2 - 1.0);
        2.0 / (qb + (qb * qb + 4.0 * qa).sqrt())
    }

    /// d²Δ/dA² at the A = 0 end of the branch, docs/physics.md (54): negative where the
    /// fixed-grips fold G exists (λ > λ*), positive where the branch reaches A = 0 still stable
    /// under fixed grips.
    pub fn end_curvature(&self) -> f64 {
        let l = self.lambda;
        let u0 = self.end_width();
        let u2 = (0.5 * PI * l + 4.0 * l * l / (3.0 * u0))
            / (0.5 * PI * l * u0 + 4.0 * l * l / 3.0 * (FRAC_PI_2 - 1.0));
        2.0 - 4.0 / 3.0 * l * u2
    }
}

/// A direction of the (A, u) plane: (cos φ, sin φ) and φ = atan2(u, A).
#[derive(Clone, Copy, Debug)]
struct Ray {
    cos: f64,
    sin: f64,
    angle: f64,
}

/// The ratio a direct solve iterates in: u/A where the zone is thin (A > u, the JKR side),
/// A/u where it is wide (the DMT side and A = 0 itself, A/u = 0), so that the small one of A and
/// u keeps its relative digits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ratio {
    /// r = u/A.
    Thin,
    /// r = A/u.
    Wide,
}

impl Ratio {
    fn ray(self, r: f64) -> Ray {
        let n = 1.0 / (1.0 + r * r).sqrt();
        match self {
            Ratio::Thin => Ray {
                cos: n,
                sin: r * n,
                angle: r.atan(),
            },
            Ratio::Wide => Ray {
                cos: r * n,
                sin: n,
                angle: FRAC_PI_2 - r.atan(),
            },
        }
    }

    /// The ratio at τ = ln(u/A) (+∞ is A = 0).
    fn at(self, tau: f64) -> f64 {
        match self {
            Ratio::Thin => tau.exp(),
            Ratio::Wide => (-tau).exp(),
        }
    }
}

/// The ray at τ = ln(u/A).
fn ray_at(tau: f64) -> Ray {
    if tau <= 0.0 {
        Ratio::Thin.ray(tau.exp())
    } else {
        Ratio::Wide.ray((-tau).exp())
    }
}

/// The contact branch on a ray, whose radius ρ = √(A² + u²) solves the zone equation (51), on
/// the ray (λ/2) f₁ ρ² + (4λ²/3) g₁ ρ = 1 (f = ρ² f₁, g = ρ g₁, q = ρ² q₁ are homogeneous): its
/// force P, and the slopes −(dP/dφ)/cos φ and −(dΔ/dφ)/cos φ: positive on the stable side, zero at
/// the folds C and G, and finite at A = 0, where dP/dφ and dΔ/dφ vanish with cos φ. Each with
/// its φ-derivative, for Newton's method.
#[derive(Clone, Copy, Debug)]
struct OnRay {
    force: f64,
    /// dP/dφ.
    force_rate: f64,
    /// −(dP/dφ)/cos φ and its φ-derivative.
    load: (f64, f64),
    /// −(dΔ/dφ)/cos φ and its φ-derivative.
    approach: (f64, f64),
}

/// ρ on ray `r` (the stable root of the quadratic), with f₁ and g₁ there.
fn ray_radius(l: f64, r: Ray) -> (f64, f64, f64) {
    let (c, s, phi) = (r.cos, r.sin, r.angle);
    // f₁ = f(cos φ, sin φ) of `gap::hertz_gap`, its series where the closed form cancels.
    let f1 = if s < 0.4 * c {
        c * c * hertz_h(s / c)
    } else {
        c * s + (s * s - c * c) * phi
    };
    let g1 = s * phi - s * s / (1.0 + c);
    let qb = 4.0 * l * l / 3.0 * g1;
    (2.0 / (qb + (qb * qb + 2.0 * l * f1).sqrt()), f1, g1)
}

fn on_ray(l: f64, r: Ray) -> OnRay {
    let (c, s, phi) = (r.cos, r.sin, r.angle);
    let k = 4.0 * l * l / 3.0;
    let (rho, f1, g1) = ray_radius(l, r);
    // The rates f₁′ = 4φ sin φ cos φ, g₁′ = φ cos φ, q₁′ = 2 cos² φ.
    let q1 = c * s + phi;
    let (f1_rate, g1_rate) = (4.0 * phi * s * c, phi * c);
    let qb = k * g1;
    let rho2 = rho * rho;
    // dρ/dφ = cos φ · r1 (the zone equation differentiated), and r1′.
    let den = l * f1 * rho + qb;
    let num = 2.0 * l * phi * s * rho2 + k * phi * rho;
    let r1 = -num / den;
    let rho_rate = c * r1;
    let num_rate = 2.0 * l * (s + phi * c) * rho2
        + 4.0 * l * phi * s * rho * rho_rate
        + k * (rho + phi * rho_rate);
    let den_rate = l * f1_rate * rho + l * f1 * rho_rate + k * g1_rate;
    let r1_rate = -(num_rate + r1 * den_rate) / den;
    let (c2, c3) = (c * c, c * c * c);
    // P = ρ³c³ − λρ²q₁: (dP/dφ)/c and its rate.
    let p1 = 3.0 * rho2 * r1 * c3
        - 3.0 * rho2 * rho * c * s
        - 2.0 * l * rho * r1 * q1
        - 2.0 * l * rho2 * c;
    let p1_rate = 6.0 * rho * rho_rate * r1 * c3 + 3.0 * rho2 * r1_rate * c3
        - 9.0 * rho2 * r1 * c2 * s
        - 9.0 * rho2 * rho_rate * c * s
        - 3.0 * rho2 * rho * (c2 - s * s)
        - 2.0 * l * (rho_rate * r1 * q1 + rho * r1_rate * q1 + 2.0 * rho * r1 * c2)
        - 2.0 * l * (2.0 * rho * rho_rate * c - rho2 * s);
    // Δ = ρ²c² − (4/3)λρs: (dΔ/dφ)/c and its rate.
    let d1 = 2.0 * rho * r1 * c2 - 2.0 * rho2 * s - 4.0 / 3.0 * l * (r1 * s + rho);
    let d1_rate = 2.0 * rho_rate * r1 * c2 + 2.0 * rho * r1_rate * c2
        - 4.0 * rho * r1 * c * s
        - 4.0 * rho * rho_rate * s
        - 2.0 * rho2 * c
        - 4.0 / 3.0 * l * (r1_rate * s + r1 * c + rho_rate);
    OnRay {
        force: rho2 * (rho * c3 - l * q1),
        force_rate: c * p1,
        load: (-p1, -p1_rate),
        approach: (-d1, -d1_rate),
    }
}

/// Newton's method in the ratio of the ray (switching ratios where it passes 1) for the zero of
/// `f`, which gives a value and its φ-derivative, from τ = ln(u/A) = `guess`, kept on the
/// large-A side of the ray whose u/A is `bound` (if any). Its derivative is exact, so a step
/// below 1e-9 of the ratio leaves one of order 1e-18 to take: it is taken without another
/// evaluation. `None` if it does not settle within 40 iterations.
fn branch_newton(
    f: impl Fn(Ray) -> (f64, f64),
    guess: f64,
    bound: Option<f64>,
    evaluations: &mut usize,
) -> Option<Ray> {
    let (mut ratio, mut r) = if guess <= 0.0 {
        (Ratio::Thin, guess.exp())
    } else {
        (Ratio::Wide, (-guess).exp())
    };
    // u/A of a ratio.
    let u_over_a = |ratio: Ratio, r: f64| match ratio {
        Ratio::Thin => r,
        Ratio::Wide => 1.0 / r,
    };
    if let Some(bound) = bound {
        if u_over_a(ratio, r) >= bound {
            let inside = bound / 1.001;
            (ratio, r) = if inside <= 1.0 {
                (Ratio::Thin, inside)
            } else {
                (Ratio::Wide, 1.0 / inside)
            };
        }
    }
    for _ in 0..40 {
        *evaluations += 1;
        let (v, rate) = f(ratio.ray(r));
        // dφ/dr = ±1/(1 + r²).
        let d_r = match ratio {
            Ratio::Thin => rate,
            Ratio::Wide => -rate,
        } / (1.0 + r * r);
        let mut next = if v == 0.0 { r } else { r - v / d_r };
        if !next.is_finite() {
            return None;
        }
        if next <= 0.0 {
            next = 0.5 * r;
        }
        if let Some(bound) = bound {
            if u_over_a(ratio, next) >= bound {
                // Halfway (in ln(u/A)) to the bound, not across it.
                let mid = (u_over_a(ratio, r) * bound).sqrt();
                next = match ratio {
                    Ratio::Thin => mid,
                    Ratio::Wide => 1.0 / mid,
                };
            }
        }
        if (next - r).abs() <= 1e-9 * r {
            return Some(ratio.ray(next));
        }
        if next > 1.0 {
            ratio = match ratio {
                Ratio::Thin => Ratio::Wide,
                Ratio::Wide => Ratio::Thin,
            };
            next = 1.0 / next;
        }
        r = next;
    }
    None
}

/// λ* of docs/physics.md (53)–(54), where the fixed-grips fold reaches A = 0 (a guess's pole
/// only: whether G exists is decided by the slope at A = 0).
const LAMBDA_STAR: f64 = 0.937_947;

/// The larger of `a` and `b`, rounded off over about `w` (a hyperbola joining two limits of
/// a guess).
fn smooth_max(a: f64, b: f64, w: f64) -> f64 {
    0.5 * (a + b) + (0.25 * (a - b) * (a - b) + w * w).sqrt()
}

/// τ = ln(u/A) beyond which a search takes A = 0 itself.
const TAU_POINT_CONTACT: f64 = 40.0;

/// The root in τ = ln(u/A) of `f` (of the ray), positive on the stable side (small τ) and
/// negative beyond, searched out from `guess`, up to `end` where its value `f_end` (≤ 0) is
/// known: a bracket in τ, then Brent's method in the ratio that keeps the digits there. `None`
/// if no bracket is found (a value not finite, say). Counts the evaluations in `evaluations`.
fn branch_root(
    f: impl Fn(Ray) -> f64,
    guess: f64,
    (end, f_end): (f64, f64),
    evaluations: &mut usize,
) -> Option<Ray> {
    let mut count = 0;
    let mut at = |tau: f64| {
        count += 1;
        if tau >= end {
            f_end
        } else {
            f(ray_at(tau))
        }
    };
    let mut step = 0.125;
    let (mut lo, mut hi) = ((guess - step).min(end), (guess + step).min(end));
    let (mut f_lo, mut f_hi) = (at(lo), at(hi));
    let mut tries = 0;
    while !(f_lo > 0.0) {
        tries += 1;
        if tries > 64 || !f_lo.is_finite() && tries > 8 {
            return None;
        }
        if f_lo < 0.0 {
            (hi, f_hi) = (lo, f_lo);
        }
        step *= 2.0;
        lo -= step;
        f_lo = at(lo);
    }
    while !(f_hi <= 0.0) {
        tries += 1;
        if tries > 64 {
            return None;
        }
        if f_hi > 0.0 {
            (lo, f_lo) = (hi, f_hi);
        }
        step *= 2.0;
        hi = if hi + step >= TAU_POINT_CONTACT {
            end
        } else {
            (hi + step).min(end)
        };
        f_hi = at(hi);
    }
    *evaluations += count;
    let ratio = if hi == f64::INFINITY || lo + hi > 0.0 {
        Ratio::Wide
    } else {
        Ratio::Thin
    };
    if f_hi == 0.0 {
        return Some(ray_at(hi));
    }
    let (r_lo, r_hi) = (
        ratio.at(lo),
        if hi == f64::INFINITY {
            0.0
        } else {
            ratio.at(hi)
        },
    );
    let (r, _) = brent_root::<()>(
        |r| {
            *evaluations += 1;
            Ok(f(ratio.ray(r)))
        },
        r_lo,
        r_hi,
        f_lo,
        f_hi,
        0.0,
        200,
    )
    .ok()?;
    Some(ratio.ray(r))
}

impl MaugisDugdale {
    /// The model at λ without the scales a continuation needs: for the direct solves only.
    fn unscaled(lambda: f64) -> Option<Self> {
        (lambda.is_finite() && lambda > 0.0).then_some(Self {
            lambda,
            scales: vector![2.0, 1.0, 1.0, 1.0],
            detach: false,
        })
    }

    /// The branch point (P, A, Δ, u) on ray `r`, P and Δ by (51) from A = ρ cos φ, u = ρ sin φ.
    fn point_on(&self, r: Ray) -> SVector<f64, 4> {
        let l = self.lambda;
        let rho = ray_radius(l, r).0;
        let (a, u) = (rho * r.cos, rho * r.sin);
        vector![
            a * a * a - l * dugdale_k(a, u).value,
            a,
            a * a - 4.0 / 3.0 * l * u,
            u
        ]
    }

    /// The fold `id` (C for [`MdSlope::Load`], G for [`MdSlope::Approach`]) as (P, A, Δ, u),
    /// solved directly (module documentation), with the number of branch evaluations; `None`
    /// where the branch has no such fold (G below λ* = 0.937947: the slope of Δ is still
    /// positive at A = 0).
    pub(crate) fn fold_solved(&self, id: MdSlope) -> Option<(SVector<f64, 4>, usize)> {
        self.fold_at(id, self.lambda.ln())
    }

    /// [`MaugisDugdale::fold_solved`] with ln λ given.
    fn fold_at(&self, id: MdSlope, ln_l: f64) -> Option<(SVector<f64, 4>, usize)> {
        let l = self.lambda;
        let slope = move |r: Ray| {
            let b = on_ray(l, r);
            match id {
                MdSlope::Load => b.load,
                MdSlope::Approach => b.approach,
            }
        };
        let mut evaluations = 0;
        // G exists only where Δ is past its fold at A = 0 (λ > λ*): d²Δ/dA² < 0 there.
        if id == MdSlope::Approach && !(self.end_curvature() < 0.0) {
            return None;
        }
        // The folds' limits as guesses for τ = ln(u/A): C at A ≈ (2π/3)λ, u ≈ 2/√(πλ) as λ → 0
        // (DMT), both folds at the JKR radii A³ = 3/2 and 1/6 with u ≈ √(3A/2)/λ as λ → ∞, G
        // running off to A = 0 as λ falls to λ*; joined, and their constants nudged, to within
        // 0.04 (C) and 0.1 (G) of the folds' τ over λ from 1e-8 to 1e5.
        let guess = match id {
            MdSlope::Load => smooth_max(-0.588 - 1.5 * ln_l, 0.095 - ln_l, 0.09),
            MdSlope::Approach => {
                let near = LAMBDA_STAR / l;
                0.501 - ln_l - 0.69 * (1.0 - near).max(1e-300).ln() - 0.36 * near
            }
        };
        let newton = branch_newton(slope, guess, None, &mut evaluations);
        let ray = match newton {
            Some(ray) => ray,
            None => {
                evaluations += 1;
                let f_end = slope(Ratio::Wide.ray(0.0)).0;
                if !(f_end < 0.0) {
                    return None;
                }
                branch_root(
                    |r| slope(r).0,
                    guess,
                    (f64::INFINITY, f_end),
                    &mut evaluations,
                )?
            }
        };
        evaluations += 1;
        Some((self.point_on(ray), evaluations))
    }

    /// The fold `id` as (P, A, Δ, u), solved directly: see `MaugisDugdale::fold_solved`.
    pub fn fold(&self, id: MdSlope) -> Option<SVector<f64, 4>> {
        self.fold_solved(id).map(|(x, _)| x)
    }

    /// The state on the stable branch at force `force` (Maugis units), solved directly on the
    /// rays between the fold C (`fold`, as [`MaugisDugdale::fold_solved`] gives it) and large A;
    /// `None` below the fold's force (no such state) or if no bracket is found.
    fn start_solved(
        &self,
        force: f64,
        fold: &SVector<f64, 4>,
        ln_l: f64,
        evaluations: &mut usize,
    ) -> Option<SVector<f64, 4>> {
        let l = self.lambda;
        let below = fold[0] - force;
        if !(below <= 0.0) {
            return None;
        }
        // The zero-load limits, A³ = 2, u ≈ 2/√(πλ) (DMT) and A³ = 6, u ≈ √(3A/2)/λ (JKR), joined
        // to within 0.02 of its τ over λ from 1e-8 to 1e5 (another force starts from there too).
        let guess = -smooth_max(0.10 + 0.5 * ln_l, 0.066 + ln_l, 0.24);
        let newton = branch_newton(
            |r| {
                let b = on_ray(l, r);
                (b.force - force, b.force_rate)
            },
            guess,
            Some(fold[3] / fold[1]),
            evaluations,
        );
        let r = match newton {
            Some(r) => r,
            None => {
                let tau_c = (fold[3] / fold[1]).ln();
                branch_root(
                    |r| on_ray(l, r).force - force,
                    guess.min(tau_c),
                    (tau_c, below),
                    evaluations,
                )?
            }
        };
        *evaluations += 1;
        Some(self.point_on(r))
    }

    /// The landmarks without the path: the start at `start_force` (Maugis units), C, G (where
    /// it exists) and the end at A = 0 (its closed form, [`MaugisDugdale::end_width`]), each
    /// solved directly (module documentation). `None` where a solve finds no bracket or the
    /// start is below the pull-off: the traced route then says why.
    pub(crate) fn direct_landmarks(&self, start_force: f64) -> Option<Trace> {
        let ln_l = self.lambda.ln();
        let (c, mut evaluations) = self.fold_at(MdSlope::Load, ln_l)?;
        let start = self.start_solved(start_force, &c, ln_l, &mut evaluations)?;
        let g = self.fold_at(MdSlope::Approach, ln_l);
        let u_end = self.end_width();
        let l = self.lambda;
        let end = vector![
            -l * dugdale_k(0.0, u_end).value,
            0.0,
            -4.0 / 3.0 * l * u_end,
            u_end
        ];
        let state = |x: &SVector<f64, 4>| self.state(MdChart::Contact, x);
        let (c, end) = (("C", state(&c)), ("end", state(&end)));
        let both;
        let located: &[(&'static str, State)] = match g {
            Some((g, n)) => {
                evaluations += n;
                both = [c, ("G", state(&g)), end];
                &both
            }
            None => {
                evaluations += 1;
                &[c, end]
            }
        };
        let stats = Stats {
            residual_evaluations: evaluations + 1,
            ..Stats::default()
        };
        Some(direct_trace(self, state(&start), located, stats))
    }
}

impl Problem<3, 4> for MaugisDugdale {
    type Chart = MdChart;
    type Indicator = MdSlope;
    fn coordinate_names(&self) -> [&'static str; 4] {
        ["force", "contact_radius", "approach", "zone_width"]
    }
    fn residual(&self, chart: MdChart, x: &SVector<f64, 4>) -> SVector<f64, 3> {
        match chart {
            MdChart::Contact => residual(self.lambda, x),
            MdChart::Bridge => bridge_residual(self.lambda, x),
        }
    }
    fn jacobian(&self, chart: MdChart, x: &SVector<f64, 4>) -> SMatrix<f64, 3, 4> {
        match chart {
            MdChart::Contact => jacobian(self.lambda, x),
            MdChart::Bridge => bridge_jacobian(self.lambda, x),
        }
    }
    fn scales(&self) -> SVector<f64, 4> {
        self.scales
    }
    fn events(&self, chart: MdChart) -> &[Event<MdChart, MdSlope>] {
        match (chart, self.detach) {
            (MdChart::Contact, false) => &EVENTS,
            (MdChart::Contact, true) => &EVENTS_DETACHING,
            (MdChart::Bridge, _) => &BRIDGE_EVENTS,
        }
    }
    fn indicator(&self, chart: MdChart, id: MdSlope, x: &SVector<f64, 4>) -> f64 {
        match chart {
            MdChart::Contact => slope(self.lambda, id, x),
            // Out of contact: (dP/dc̄)/c̄ = −πλ never vanishes (no fold of P), and dΔ/dc̄ =
            // c̄ − 8λ/3π, the fold of Δ (no event watches either there).
            MdChart::Bridge => match id {
                MdSlope::Load => -PI * self.lambda,
                MdSlope::Approach => x[3] - 8.0 * self.lambda / (3.0 * PI),
            },
        }
    }
    /// From the contact branch's A = 0 end, the zone radius c̄ = u decreasing to 0.
    fn enter_chart(&self, _from: MdChart, _to: MdChart, x: &SVector<f64, 4>) -> ChartEntry<4> {
        let mut point = *x;
        point[1] = 0.0;
        ChartEntry {
            point,
            heading: Some(Heading::decreasing(3)),
        }
    }
    fn shortcuts(&self) -> Option<&dyn Shortcuts<3, 4, MdChart, MdSlope>> {
        Some(self)
    }
}

impl Shortcuts<3, 4, MdChart, MdSlope> for MaugisDugdale {
    fn evaluate(
        &self,
        chart: MdChart,
        x: &SVector<f64, 4>,
    ) -> Option<(SVector<f64, 3>, SMatrix<f64, 3, 4>)> {
        (chart == MdChart::Contact).then(|| evaluate(self.lambda, x))
    }
}

/// Out of contact (A = 0, c̄ = x[3] the zone radius): A = 0, P = −(π/2)λc̄² (the stress σ₀ over
/// the disc), and the gap at r = c reaching h₀, Δ = c̄²/2 − (8/3π)λc̄ − 2/(πλ) (the disc's own
/// displacement at its edge is 4σ₀c/πE*).
fn bridge_residual(l: f64, x: &SVector<f64, 4>) -> SVector<f64, 3> {
    let c = x[3];
    vector![
        x[1],
        x[0] + 0.5 * PI * l * c * c,
        x[2] - 0.5 * c * c + 8.0 * l * c / (3.0 * PI) + 2.0 / (PI * l)
    ]
}

fn bridge_jacobian(l: f64, x: &SVector<f64, 4>) -> SMatrix<f64, 3, 4> {
    let c = x[3];
    matrix![
        0.0, 1.0, 0.0, 0.0;
        1.0, 0.0, 0.0, PI * l * c;
        0.0, 0.0, 1.0, -c + 8.0 * l / (3.0 * PI)
    ]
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
    fn start(&self, force: f64) -> Result<Start<MdChart, 4>, ModelError> {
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
            chart: MdChart::Contact,
            point: vector![p, a, a * a - 4.0 / 3.0 * self.lambda * u, u],
            fixed: 1,
            heading: Heading::decreasing(1),
        })
    }

    fn state(&self, chart: MdChart, x: &SVector<f64, 4>) -> State {
        State {
            force: x[0],
            contact_radius: if chart == MdChart::Contact { x[1] } else { 0.0 },
            approach: x[2],
            meniscus_radius: Some(x[1].hypot(x[3])),
        }
    }

    fn landmarks(&self) -> &[LandmarkSpec] {
        &LANDMARKS
    }

    /// C and G solved directly ([`MaugisDugdale::fold`]).
    fn fold_guess(&self, condition: FoldCondition<MdSlope>) -> Option<SVector<f64, 4>> {
        match condition {
            FoldCondition::Indicator(id) => self.fold(id),
            FoldCondition::Tangent(_) => None,
        }
    }

    fn missing_pulloff(&self, which: Which) -> Warning {
        static NO_GRIPS_FOLD: [Piece; 3] = [
            Piece::Text("maugis_dugdale: no fixed-grips pull-off at lambda = "),
            Piece::Value(0, Format::Fixed4),
            Piece::Text(
                ": delta has no fold on the contact branch, which reaches a = 0 still stable \
                 under fixed grips (the fold exists only for lambda above 0.937947)",
            ),
        ];
        static NO_LOAD_FOLD: [Piece; 2] = [
            Piece::Text("maugis_dugdale: no fold of the force was found at lambda = "),
            Piece::Value(0, Format::Fixed4),
        ];
        let pieces = match which {
            Which::FixedGrips => &NO_GRIPS_FOLD[..],
            Which::FixedLoad => &NO_LOAD_FOLD[..],
        };
        Warning::of(pieces, ("", ""), [self.lambda, 0.0])
    }
}

/// Maugis–Dugdale gap at x = r/a ≥ 1 (docs/physics.md (55)–(58)):
/// h̄ = (A²/π)[√(x²−1) + (x²−2) arccos(1/x)] + (8λA/(3π))[s arccos(1/x) − I(x)].
pub(crate) fn dugdale_gap(lambda: f64, a: f64, m: f64, x: f64) -> f64 {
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

/// The Maugis–Dugdale model as the rest of the program sees it. It has no options: its λ comes
/// from the conditions (σ₀ = p*, h₀ = z*).
#[derive(Clone, Copy, Debug, Default)]
pub struct MaugisDugdaleModel;

impl MaugisDugdaleModel {
    /// Its name in scenes and outputs.
    pub(crate) const KIND: &'static str = "maugis_dugdale";
}

/// The fixed-grips fold reaching a = 0 (contact radius, coordinate 1) ends its fold curve.
pub(crate) fn fold_reaches_point_contact(
) -> Event<crate::continuation::OneChart, crate::continuation::NoIndicator> {
    Event::crossing("fold reaches a = 0", 1, 0.0, EventAction::Terminate)
}

impl Model for MaugisDugdaleModel {
    fn kind(&self) -> &'static str {
        MaugisDugdaleModel::KIND
    }
    fn name(&self) -> String {
        "Maugis-Dugdale".into()
    }
    fn path(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        super::checked(self, conditions, request)?;
        let d = conditions.derive()?;
        let model = MaugisDugdale::new(d.lambda)?.detaching(!request.springs.is_empty());
        path_run(&model, &d, request, Record::Points, Vec::new())
    }
    /// The folds solved directly (`MaugisDugdale::direct_landmarks`): no path is traced,
    /// unless springs need it (their jumps), or a direct solve found nothing (the traced route
    /// then says why, as before).
    fn pulloff(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        super::checked(self, conditions, request)?;
        let d = conditions.derive()?;
        if request.springs.is_empty() {
            let direct = MaugisDugdale::unscaled(d.lambda)
                .and_then(|m| m.direct_landmarks(request.start_force / d.units.force));
            if let Some(t) = direct {
                return Ok(Run::from_trace(&d, t, Vec::new()));
            }
        }
        let model = MaugisDugdale::new(d.lambda)?.detaching(!request.springs.is_empty());
        path_run(&model, &d, request, Record::EventsOnly, Vec::new())
    }
    /// The direct folds' pull-offs; where a direct solve finds nothing, the traced path's, its
    /// warnings as values too (so an array's warnings of one kind stay one group); springs: the
    /// run's.
    fn pulloffs(
        &self,
        conditions: &Conditions,
        derived: &Derived,
        request: &PathRequest,
        warnings: &mut Vec<Warning>,
    ) -> Result<Pulloffs<SiState>, ModelError> {
        if request.springs.is_empty() {
            let p0 = request.start_force / derived.units.force;
            let direct =
                MaugisDugdale::unscaled(derived.lambda).and_then(|m| m.direct_landmarks(p0));
            let t = match direct {
                Some(t) => t,
                None => {
                    let model = MaugisDugdale::new(derived.lambda)?.detaching(false);
                    let settings = recording(&request.settings, Record::EventsOnly);
                    trace(&model, &settings, p0)?
                }
            };
            return Ok(t.pulloffs_si(derived, warnings));
        }
        super::pulloffs_of_run(self, conditions, request, warnings)
    }
    fn profile(&self, conditions: &Conditions, force: f64) -> Result<Profile, ModelError> {
        let d = conditions.derive()?;
        let lambda = d.lambda;
        let x = MaugisDugdale::new(lambda)?
            .start(force / d.units.force)?
            .point;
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
            // The fold's guess solved directly, else from the path.
            let guess = match m.fold(id) {
                Some(x) => x,
                None => {
                    let quiet = crate::models::path::recording(settings, Record::EventsOnly);
                    let path = crate::continuation::continuation(&m, &m.start(0.0)?, &quiet)?;
                    let fold = path.events_named(name).next().map(|e| e.x);
                    fold.ok_or_else(|| {
                        ModelError::Unsupported(m.missing_pulloff(which).to_string())
                    })?
                }
            };
            let (x, dx) = super::fold_sensitivity(
                &m,
                MaugisDugdale::ln_lambda(),
                MdChart::Contact,
                FoldCondition::Indicator(id),
                &guess,
                settings,
            )?;
            let state = m.state(MdChart::Contact, &x);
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
            let model = MaugisDugdale::new(d.lambda)?.detaching(true);
            return spring::locus(&model, &d, values, settings);
        }
        let lambdas: Vec<f64> = values
            .iter()
            .map(|&v| sweep.derive(base, v).map(|d| d.lambda))
            .collect::<Result<_, _>>()?;
        let Some(&first) = lambdas.first() else {
            return Ok(Locus {
                requested: Vec::new(),
                continuation: Vec::new(),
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
        let load = FoldSpec {
            landmark: "C",
            condition: FoldCondition::Indicator(MdSlope::Load),
            ends: vec![],
        };
        let grips = FoldSpec {
            landmark: "G",
            condition: FoldCondition::Indicator(MdSlope::Approach),
            ends: vec![fold_reaches_point_contact()],
        };
        let load = fold_run(&load_model, MaugisDugdale::ln_lambda(), load, settings);
        let grips = fold_run(&grips_model, MaugisDugdale::ln_lambda(), grips, settings);
        let family = LambdaFamily {
            base,
            sweep,
            values,
        };
        family.locus(&load, Some(&grips))
    }
}
