//! The gap outside a Hertz contact, in forms that keep their digits (docs/physics.md (3), (11)–(18), (32)–(35)).
//!
//! In Maugis units (radii in ℓ, gaps in ℓ²/R) the gap at radius ρ = √(A² + u²) outside a Hertz
//! contact of radius A is z̄ = f(A, u)/π with
//!
//!   f(A, u) = A² H(u/A) = A u + (u² − A²) φ,   φ = atan2(u, A),   H(t) = t − (1 − t²) arctan t.
//!
//! The unknown u = √(ρ² − A²) replaces ρ: no difference of squares is ever formed, and f stays
//! analytic through A = 0 (the point contact D), where it is (π/2) u². For t = u/A < 0.4 the
//! closed form cancels (f ≈ 4A²t³/3), so f and its derivatives come from their Taylor series.
//! The Maugis–Dugdale zone uses the same f and two companions g and k.

use std::f64::consts::PI;

/// Below this t = u/A the series are used.
const SERIES_BELOW: f64 = 0.4;
/// Terms of each series: 0.4^(2·24) ≈ 1e-19.
const TERMS: usize = 24;

/// A value with its two partial derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Partials {
    /// The function's value at (A, u).
    pub value: f64,
    /// ∂/∂A.
    pub d_a: f64,
    /// ∂/∂u.
    pub d_u: f64,
    /// ∂/∂A divided by A, finite at A = 0 (where ∂/∂A vanishes): the slopes dP/dΔ of the
    /// contact branches use it, so that they stay defined through the point contact.
    pub d_a_over_a: f64,
}

/// Coefficients of the alternating series in s = t² (j = 1, 2, …):
/// H(t)/t³ = Σ (−s)^(j−1) 4j/(4j²−1), H′(t)/t² = Σ (−s)^(j−1) 4j/(2j−1),
/// (2H − tH′)/t³ = −Σ (−s)^(j−1) 4j/(2j+1).
const fn series(kind: u8) -> [f64; TERMS] {
    let mut c = [0.0; TERMS];
    let mut i = 0;
    while i < TERMS {
        let j = (i + 1) as f64;
        c[i] = match kind {
            0 => 4.0 * j / (4.0 * j * j - 1.0),
            1 => 4.0 * j / (2.0 * j - 1.0),
            _ => 4.0 * j / (2.0 * j + 1.0),
        };
        i += 1;
    }
    c
}

const H_SERIES: [f64; TERMS] = series(0);
const H_PRIME_SERIES: [f64; TERMS] = series(1);
const H_DA_SERIES: [f64; TERMS] = series(2);

/// Σ c_j (−s)^(j−1) by Horner, with only as many terms as s needs: the first one left out,
/// about s^n, stays below 2e-17 of the sum.
fn alternating(c: &[f64; TERMS], s: f64) -> f64 {
    let n = if s < 1e-4 {
        5
    } else if s < 1e-2 {
        9
    } else if s < 0.04 {
        12
    } else if s < 0.09 {
        16
    } else {
        TERMS
    };
    c[..n].iter().rev().fold(0.0, |acc, &cj| cj - s * acc)
}

/// H(t) = t − (1 − t²) arctan t for t ≥ 0, to full relative precision.
pub fn h(t: f64) -> f64 {
    if t < SERIES_BELOW {
        t * t * t * alternating(&H_SERIES, t * t)
    } else {
        t - (1.0 - t * t) * t.atan()
    }
}

/// f(A, u) = A² H(u/A) = π × (Hertz gap at radius √(A² + u²)), for u > 0 and any A with
/// |A| < u when A ≤ 0 (the analytic continuation past the point contact).
pub fn hertz_gap(a: f64, u: f64) -> Partials {
    if a > 0.0 && u < SERIES_BELOW * a {
        let t = u / a;
        let s = t * t;
        let t3 = s * t;
        let d_a_over_a = -t3 * alternating(&H_DA_SERIES, s);
        Partials {
            value: a * a * t3 * alternating(&H_SERIES, s),
            d_a: a * d_a_over_a,
            d_u: a * s * alternating(&H_PRIME_SERIES, s),
            d_a_over_a,
        }
    } else {
        let phi = u.atan2(a);
        let c2 = a * a + u * u;
        let d_a_over_a = 2.0 * (a * u / c2 - phi);
        Partials {
            value: a * u + (u * u - a * a) * phi,
            d_a: a * d_a_over_a,
            d_u: 2.0 * u * phi + 2.0 * a * u * u / c2,
            d_a_over_a,
        }
    }
}

/// g(A, u) = u φ − √(A² + u²) + A = A [t arctan t − √(1+t²) + 1], the second Maugis–Dugdale
/// integral, written as u φ − u²/(A + c) so that nothing cancels (c = √(A² + u²)).
pub(crate) fn dugdale_g(a: f64, u: f64) -> Partials {
    let phi = u.atan2(a);
    let c = a.hypot(u);
    let apc = a + c;
    let d_a_over_a = -u * u / (c * c * apc);
    Partials {
        value: u * phi - u * u / apc,
        d_a: a * d_a_over_a,
        d_u: phi - u * u * u / (c * c * apc),
        d_a_over_a,
    }
}

/// k(A, u) = A u + (A² + u²) φ: the Dugdale force integral, P = A³ − λ k.
pub(crate) fn dugdale_k(a: f64, u: f64) -> Partials {
    let phi = u.atan2(a);
    Partials {
        value: a * u + (a * a + u * u) * phi,
        d_a: 2.0 * a * phi,
        d_u: 2.0 * a + 2.0 * u * phi,
        d_a_over_a: 2.0 * phi,
    }
}

/// Exact sphere minus its paraboloid, in Maugis gap units, at ρ² (ε = ℓ/R):
/// (1/ε²)[1 − √(1 − ε²ρ²) − ε²ρ²/2] = ε² ρ⁴ / (2 (1 + √(1 − ε²ρ²))²); and d/d(ρ²).
/// `None` when ρ ≥ R (no sphere there).
pub(crate) fn sphere_excess(rho2: f64, slenderness: f64) -> Option<(f64, f64)> {
    let e2 = slenderness * slenderness;
    let x = e2 * rho2;
    if !(x < 1.0) {
        return None;
    }
    let root = (1.0 - x).sqrt();
    let d = 1.0 + root;
    let value = e2 * rho2 * rho2 / (2.0 * d * d);
    // d/dρ² of (1/ε²)[1 − √(1−x) − x/2] = (1/2)[1/√(1−x) − 1] = x / (2 √(1−x) d).
    let slope = x / (2.0 * root * d);
    Some((value, slope))
}

/// The sphere's undeformed shape: the paraboloid ρ²/2 (exact Hertz), or the exact sphere
/// (docs/physics.md (39)–(41)), which adds `sphere_excess` to the gap outside the contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shape {
    /// ℓ/R when the exact sphere is used, `None` for the paraboloid.
    pub sphere_slenderness: Option<f64>,
}

impl Shape {
    /// The paraboloid r²/2R.
    pub(crate) const PARABOLOID: Shape = Shape {
        sphere_slenderness: None,
    };

    /// π × the gap at ρ² = A² + u² outside a Hertz contact of radius A (so that the meniscus
    /// edge solves λ·contact_gap = 2), with partials in A and u. NaN beyond the sphere's equator.
    pub(crate) fn contact_gap(&self, a: f64, u: f64) -> Partials {
        let mut p = hertz_gap(a, u);
        if let Some(eps) = self.sphere_slenderness {
            let (v, slope) = sphere_excess(a * a + u * u, eps).unwrap_or((f64::NAN, f64::NAN));
            p.value += PI * v;
            p.d_a += PI * slope * 2.0 * a;
            p.d_u += PI * slope * 2.0 * u;
            p.d_a_over_a += PI * slope * 2.0;
        }
        p
    }

    /// The undeformed height above the apex at ρ² (Maugis gap units), and its ρ²-derivative.
    pub(crate) fn height(&self, rho2: f64) -> (f64, f64) {
        match self.sphere_slenderness {
            None => (0.5 * rho2, 0.5),
            Some(eps) => match sphere_excess(rho2, eps) {
                Some((v, slope)) => (0.5 * rho2 + v, 0.5 + slope),
                None => (f64::NAN, f64::NAN),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    /// H(t) in 40-digit-free form: the series summed in f64 far inside its radius, or the closed
    /// form where it has no cancellation.
    #[test]
    fn h_series_and_closed_form_meet() {
        for t in [0.35, 0.39, 0.3999999, 0.4, 0.41, 0.45] {
            let closed = t - (1.0 - t * t) * f64::atan(t);
            let series = t * t * t * alternating(&H_SERIES, t * t);
            assert!((closed - series).abs() < 1e-15 * series, "t = {t}");
            let closed_p = 2.0 * t * t.atan() + 2.0 * t * t / (1.0 + t * t);
            let series_p = t * t * alternating(&H_PRIME_SERIES, t * t);
            assert!((closed_p - series_p).abs() < 1e-15 * series_p, "t = {t}");
        }
    }

    #[test]
    fn truncated_series_keep_full_precision() {
        let full = |c: &[f64; TERMS], s: f64| c.iter().rev().fold(0.0, |acc, &cj| cj - s * acc);
        let mut t = 1e-4;
        while t < SERIES_BELOW {
            let s = t * t;
            for c in [&H_SERIES, &H_PRIME_SERIES, &H_DA_SERIES] {
                let (a, b) = (alternating(c, s), full(c, s));
                assert!((a - b).abs() <= 4.0 * f64::EPSILON * b.abs(), "t = {t}");
            }
            t *= 1.07;
        }
    }

    #[test]
    fn small_t_keeps_its_digits() {
        // H(t) = 4t³/3 − 8t⁵/15 + … : at t = 1e-6 the first two terms are exact to 1e-24.
        let t: f64 = 1e-6;
        let exact = 4.0 / 3.0 * t * t * t - 8.0 / 15.0 * t.powi(5);
        assert!((h(t) - exact).abs() < 1e-15 * exact);
        // The naive closed form has lost everything here.
        let naive = t - (1.0 - t * t) * t.atan();
        assert!((naive - exact).abs() > 1e-6 * exact);
    }

    #[test]
    fn partials_match_finite_differences() {
        for (a, u) in [
            (1.0, 0.1),
            (1.0, 0.39),
            (1.0, 0.41),
            (0.3, 2.0),
            (0.0, 1.5),
            (-0.1, 1.0),
        ] {
            for f in [hertz_gap, dugdale_g, dugdale_k] {
                let p = f(a, u);
                let h = 1e-6;
                let da = (f(a + h, u).value - f(a - h, u).value) / (2.0 * h);
                let du = (f(a, u + h).value - f(a, u - h).value) / (2.0 * h);
                assert!(
                    (p.d_a - da).abs() < 1e-8 * (1.0 + da.abs()),
                    "d_a at {a}, {u}"
                );
                assert!(
                    (p.d_u - du).abs() < 1e-8 * (1.0 + du.abs()),
                    "d_u at {a}, {u}"
                );
                if a != 0.0 {
                    assert!((p.d_a_over_a * a - p.d_a).abs() < 1e-14 * (1.0 + p.d_a.abs()));
                }
            }
        }
    }

    #[test]
    fn gap_is_continuous_through_the_point_contact() {
        let u = 1.3;
        assert!((hertz_gap(0.0, u).value - std::f64::consts::FRAC_PI_2 * u * u).abs() < 1e-15);
        assert!(hertz_gap(0.0, u).d_a.abs() < 1e-15);
        // f is analytic in A at 0: values from both sides agree with the expansion
        // (π/2)(u² − A²) + (4/3)A³/u.
        for a in [1e-4, -1e-4] {
            let expansion = FRAC_PI_2 * (u * u - a * a) + 4.0 / 3.0 * a.powi(3) / u;
            assert!((hertz_gap(a, u).value - expansion).abs() < 1e-15);
        }
    }

    #[test]
    fn dugdale_g_matches_its_definition() {
        for (a, u) in [(1.0, 0.5), (0.2, 3.0), (0.0, 1.0)] {
            let c: f64 = f64::hypot(a, u);
            let direct = u * u.atan2(a) - c + a;
            assert!((dugdale_g(a, u).value - direct).abs() < 1e-14);
        }
        // Small t: g = A (t²/2 − 5t⁴/24 + …).
        let (a, t): (f64, f64) = (2.0, 1e-5);
        let series = a * (t * t / 2.0 - 5.0 / 24.0 * t.powi(4));
        assert!((dugdale_g(a, a * t).value - series).abs() < 1e-15 * series);
    }

    #[test]
    fn sphere_excess_is_the_sphere_minus_the_paraboloid() {
        let eps = 0.01;
        let rho2 = 900.0;
        let (v, slope) = sphere_excess(rho2, eps).unwrap();
        let direct = (1.0 - (1.0 - eps * eps * rho2).sqrt() - eps * eps * rho2 / 2.0) / (eps * eps);
        assert!((v - direct).abs() < 1e-12 * direct);
        let h = 1e-3;
        let fd = (sphere_excess(rho2 + h, eps).unwrap().0
            - sphere_excess(rho2 - h, eps).unwrap().0)
            / (2.0 * h);
        assert!((slope - fd).abs() < 1e-8 * slope);
        assert!(sphere_excess(1.0 / (eps * eps), eps).is_none());
    }
}
