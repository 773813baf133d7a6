//! The meniscus model's equations in Maugis units (docs/physics.md, (24)–(35)), shared by both of
//! its variants and by Bradley's and Grobelny's models: the meniscus edge λ·f(A, u) = 2 and its
//! solvers, the contact branch's rows, the water bridge (10) and the slope dP/dΔ along the branch.

use std::f64::consts::PI;

use nalgebra::{matrix, vector, SMatrix, SVector};

use crate::models::gap::Shape;
use crate::models::path::{stable_root, BranchError};
use crate::models::Derived;

use super::{Geometry, APPROACH, FORCE, RADIUS, WIDTH};

/// The parameters every chart needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Params {
    /// λ.
    pub lambda: f64,
    /// z̄* = 2/(πλ).
    pub zbar: f64,
    /// Paraboloid or exact sphere.
    pub shape: Shape,
}

impl Params {
    /// The parameters at `derived` for `geometry`.
    pub(crate) fn new(derived: &Derived, geometry: Geometry) -> Self {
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
    pub(crate) fn edge(&self, a: f64, level: f64) -> Option<f64> {
        self.edge_from(a, level, None)
    }

    /// As [`Params::edge`], starting Newton from `guess` where one is known (the u of a nearby
    /// A), else from the better of the thin-annulus estimate (3A·level/(2λ))^(1/3) and the
    /// upper bound.
    pub(crate) fn edge_from(&self, a: f64, level: f64, guess: Option<f64>) -> Option<f64> {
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
    pub(crate) fn contact_newton(&self, force: f64, guess: f64) -> Option<(f64, f64)> {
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
    pub(crate) fn stable_contact(&self, force: f64, guess: f64) -> Result<f64, BranchError> {
        let last_u = std::cell::Cell::new(None);
        // P(A) itself and its slope; the residual P − force is formed where it is used (the
        // bracketing fallback needs P to full precision even when |force| is huge, and
        // (P − force) + force would lose it).
        let at = |a: f64| -> Option<(f64, f64)> {
            let u = self.edge_from(a, 1.0, last_u.get())?;
            last_u.set(Some(u));
            let g = self.shape.contact_gap(a, u);
            let pf = a * a * a - 0.5 * PI * self.lambda * u * u;
            Some((pf, 3.0 * a * a + PI * self.lambda * u * g.d_a / g.d_u))
        };
        let residual = |a: f64| at(a).map(|(pf, slope)| (pf - force, slope));
        let newton = || -> Option<f64> {
            let mut a = guess;
            let (mut value, mut slope) = residual(a)?;
            for _ in 0..40 {
                if value > 0.0 && slope > 0.0 {
                    break;
                }
                a *= 1.5;
                (value, slope) = residual(a)?;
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
                (value, slope) = residual(a)?;
            }
            None
        };
        match newton() {
            Some(a) => Ok(a),
            None => stable_root(force, |a| at(a).map(|v| v.0), guess),
        }
    }

    /// The same model at another λ (the meniscus height z̄* = 2/(πλ) follows).
    pub(crate) fn with_lambda(&self, lambda: f64) -> Self {
        Self {
            lambda,
            zbar: 2.0 / (PI * lambda),
            shape: self.shape,
        }
    }

    /// G and dG/dx of the contact branch on (P, A, Δ, u), with one evaluation of the gap:
    /// λ·f(A, u) = 2, P = A³ − (πλ/2) u², Δ = A².
    pub(crate) fn contact(&self, x: &SVector<f64, 4>) -> (SVector<f64, 3>, SMatrix<f64, 3, 4>) {
        let (pf, a, d, u) = (x[FORCE], x[RADIUS], x[APPROACH], x[WIDTH]);
        let (edge, [ea, eu]) = self.edge_rows(a, u);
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

    /// The meniscus edge row λ·f(A, u) − 2 and its partials in A and u.
    pub(crate) fn edge_rows(&self, a: f64, u: f64) -> (f64, [f64; 2]) {
        let g = self.shape.contact_gap(a, u);
        (
            self.lambda * g.value - 2.0,
            [self.lambda * g.d_a, self.lambda * g.d_u],
        )
    }

    /// The water bridge of (10) on (P, A, Δ, u): A = 0, height(u²) − Δ = z̄*, P = −(πλ/2)u².
    /// Bradley's model shares it.
    pub(crate) fn bridge_residual(&self, x: &SVector<f64, 4>) -> SVector<f64, 3> {
        let (h, _) = self.shape.height(x[WIDTH] * x[WIDTH]);
        let w = self.bridge_row_scale();
        vector![
            x[RADIUS],
            (h - x[APPROACH] - self.zbar) / w,
            x[FORCE] + 0.5 * PI * self.lambda * x[WIDTH] * x[WIDTH]
        ]
    }

    /// dG/dx of the bridge.
    pub(crate) fn bridge_jacobian(&self, x: &SVector<f64, 4>) -> SMatrix<f64, 3, 4> {
        let u = x[WIDTH];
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
    pub(crate) fn bridge_row_scale(&self) -> f64 {
        self.zbar.max(1.0)
    }

    /// dP/dΔ along the contact branch, P = A³ − (πλ/2) Σ sign·u², each u on its own edge
    /// λ·gap(A, u) = const: 3A²/(2A) + (πλ/2) Σ sign·u (∂_A gap / A) / ∂_u gap. Finite at A = 0.
    pub(crate) fn slope(&self, a: f64, edges: &[(f64, f64)]) -> f64 {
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
    pub(crate) fn fold_indicator(&self, a: f64, edges: &[(f64, f64)]) -> f64 {
        let b = PI * self.lambda / 3.0;
        // √ of the sum: A and λ are far from overflow here, and hypot costs 4x as much.
        self.slope(a, edges) / (1.5 * (a * a + b * b).sqrt())
    }

    /// The gradient in (A, u) of [`Params::fold_indicator`] with one meniscus edge, for the
    /// paraboloid (`None` for the exact sphere), from f's second derivatives, which need no
    /// second arctangent: with g₁ = f_A/A, g₂ = f_u and c² = A² + u², ∂g₁/∂A = 4u³/c⁴,
    /// ∂g₁/∂u = −4Au²/c⁴, ∂g₂/∂A = −4A²u²/c⁴, ∂g₂/∂u = g₂/u + 4A³u/c⁴.
    pub(crate) fn fold_indicator_gradient(&self, a: f64, u: f64) -> Option<[f64; 2]> {
        if self.shape.sphere_slenderness.is_some() || !(u > 0.0) {
            return None;
        }
        let g = self.shape.contact_gap(a, u);
        let (g1, g2) = (g.d_a_over_a, g.d_u);
        let c2 = a * a + u * u;
        let c4 = c2 * c2;
        let g1a = 4.0 * u * u * u / c4;
        let g1u = -4.0 * a * u * u / c4;
        let g2a = -4.0 * a * a * u * u / c4;
        let g2u = g2 / u + 4.0 * a * a * a * u / c4;
        let k = 0.5 * PI * self.lambda;
        let slope = 1.5 * a + k * u * g1 / g2;
        let slope_a = 1.5 + k * u * (g1a * g2 - g1 * g2a) / (g2 * g2);
        let slope_u = k * (g1 / g2 + u * (g1u * g2 - g1 * g2u) / (g2 * g2));
        let b = PI * self.lambda / 3.0;
        let r = (a * a + b * b).sqrt();
        let size = 1.5 * r;
        let grad = [
            (slope_a * size - slope * 1.5 * a / r) / (size * size),
            slope_u / size,
        ];
        grad.iter().all(|v| v.is_finite()).then_some(grad)
    }

    /// Bridge from the apex height: u such that height(u²) − Δ = level·z̄*.
    pub(crate) fn bridge_width(&self, delta: f64, level: f64) -> f64 {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fold_indicator_gradient_matches_differences() {
        for lambda in [1e-4, 0.05, 0.7, 3.0, 200.0] {
            let p = Params {
                lambda,
                zbar: 2.0 / (PI * lambda),
                shape: Shape::PARABOLOID,
            };
            for (a, u) in [(0.0, 2.0), (1e-3, 1.5), (0.3, 0.9), (1.2, 0.3), (2.0, 0.05)] {
                let phi = |a: f64, u: f64| p.fold_indicator(a, &[(u, 1.0)]);
                let [ga, gu] = p.fold_indicator_gradient(a, u).unwrap();
                // Steps on the scales the indicator varies on: A against πλ/3, u against itself.
                let (ha, hu) = (1e-5 * (a + PI * lambda / 3.0), 1e-6 * u);
                let fa = (phi(a + ha, u) - phi(a - ha, u)) / (2.0 * ha);
                let fu = (phi(a, u + hu) - phi(a, u - hu)) / (2.0 * hu);
                assert!(
                    (ga - fa).abs() < 1e-6 * (1.0 + fa.abs()),
                    "{lambda} {a} {u}: {ga} {fa}"
                );
                assert!(
                    (gu - fu).abs() < 1e-6 * (1.0 + fu.abs()),
                    "{lambda} {a} {u}: {gu} {fu}"
                );
            }
        }
    }
}
