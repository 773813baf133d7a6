//! The paraboloid meniscus's fold C and zero-load point A in closed form in the angle
//! θ = atan2(u, A) (docs/physics.md (32)–(35)): with A = ρ cos θ, u = ρ sin θ the gap is
//! f = ρ² h(θ), h = sin θ cos θ − θ cos 2θ, and with a = θ − sin θ cos θ, b = θ + sin θ cos θ
//!
//! - the edge λ f = 2 gives ρ² = 2/(λ h);
//! - C, dP/dA = 3A² + πλ u f_A/f_u = 0, is A = πλ a/(3b), so that λ³ = 18 cos²θ b²/(π² a² h);
//! - A, P = A³ − (πλ/2) u² = 0, is A = (πλ/2) tan²θ, so that λ³ = 8 cos⁶θ/(π² sin⁴θ h).
//!
//! Each is one equation in θ alone, solved by Newton on its logarithm from a first guess fitted
//! in ln λ (`fold_fit`, written by scripts/fold_fit.py), which Newton makes exact: one sine and
//! cosine at the guess, then each update a rotation of them (no transcendental function per
//! iteration). Near θ = 0 (large λ) a and h cancel and come from their series; near θ = π/2
//! (small λ) the unknown is π/2 − θ, so that cos θ keeps its digits.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use super::fold_fit::{Fit, FOLD, ZERO_LOAD};

/// θ through its small variable x (θ, or π/2 − θ where `complement`), with sin x and cos x.
#[derive(Clone, Copy, Debug)]
struct Angle {
    x: f64,
    s: f64,
    c: f64,
    complement: bool,
}

/// sin x and cos x for 0 ≤ x ≤ π/4 by their Taylor series (the first term left out is below
/// 1e-18 of the sum): a quarter of the library's sin_cos, which reduces any argument.
fn sin_cos_quarter(x: f64) -> (f64, f64) {
    const SIN: [f64; 9] = taylor(1);
    const COS: [f64; 10] = taylor(0);
    let y = x * x;
    let s = SIN.iter().rev().fold(0.0, |acc, &c| c - y * acc);
    let c = COS.iter().rev().fold(0.0, |acc, &c| c - y * acc);
    (x * s, c)
}

/// 1/(2k + first)! for k = 0, 1, …
const fn taylor<const K: usize>(first: usize) -> [f64; K] {
    let mut t = [0.0; K];
    let mut fact = 1.0;
    let mut n = 1;
    while n <= first {
        fact *= n as f64;
        n += 1;
    }
    let mut k = 0;
    while k < K {
        t[k] = 1.0 / fact;
        fact *= (2 * k + first + 1) as f64 * (2 * k + first + 2) as f64;
        k += 1;
    }
    t
}

impl Angle {
    /// θ by its small variable x ∈ (0, π/2) (changed to the other one above π/4).
    fn new(x: f64, complement: bool) -> Self {
        let (x, complement) = if x > FRAC_PI_4 {
            (FRAC_PI_2 - x, !complement)
        } else {
            (x, complement)
        };
        let (s, c) = sin_cos_quarter(x);
        Self {
            x,
            s,
            c,
            complement,
        }
    }

    fn theta(&self) -> f64 {
        if self.complement {
            FRAC_PI_2 - self.x
        } else {
            self.x
        }
    }

    /// (sin θ, cos θ).
    fn sin_cos_theta(&self) -> (f64, f64) {
        if self.complement {
            (self.c, self.s)
        } else {
            (self.s, self.c)
        }
    }

    /// Keeps x ≤ π/4 by changing to the other variable.
    fn normalise(&mut self) {
        if self.x > FRAC_PI_4 {
            self.x = FRAC_PI_2 - self.x;
            std::mem::swap(&mut self.s, &mut self.c);
            self.complement = !self.complement;
        }
    }

    /// θ moved by `d_theta` (kept inside (0, π/2)); sine and cosine by rotation for small moves.
    fn shift(&mut self, d_theta: f64) {
        let d = if self.complement { -d_theta } else { d_theta };
        let (lo, hi) = (0.25 * self.x, FRAC_PI_2 - 0.25 * (FRAC_PI_2 - self.x));
        let x = self.x + d;
        if (lo..=hi).contains(&x) && d.abs() <= 1e-3 {
            // sin d and cos d by their series: |d| ≤ 1e-3 leaves terms below 1e-25.
            let d2 = d * d;
            let sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0));
            let cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0));
            let (s, c) = (self.s * cd + self.c * sd, self.c * cd - self.s * sd);
            (self.x, self.s, self.c) = (x, s, c);
            self.normalise();
        } else {
            *self = Angle::new(x.clamp(lo, hi), self.complement);
        }
    }

    /// a = θ − sin θ cos θ and h = sin θ cos θ − θ cos 2θ (series in 2θ below θ = 1/2, where the
    /// closed forms cancel), b = θ + sin θ cos θ, and sin θ, cos θ.
    fn parts(&self) -> Parts {
        let theta = self.theta();
        let (st, ct) = self.sin_cos_theta();
        let sc = st * ct;
        let (a, h) = if !self.complement && theta < 0.5 {
            // a = (x³/2) Σ (−y)^(k−1)/(2k+1)!, h = x³ Σ (−y)^(k−1) k/(2k+1)!, x = 2θ, y = x².
            let x = 2.0 * theta;
            let y = x * x;
            let x3 = x * y;
            let (mut sa, mut sh) = (0.0, 0.0);
            for &(ca, ch) in SERIES.iter().rev() {
                sa = ca - y * sa;
                sh = ch - y * sh;
            }
            (0.5 * x3 * sa, x3 * sh)
        } else {
            (theta - sc, sc - theta * (ct * ct - st * st))
        };
        Parts {
            theta,
            st,
            ct,
            a,
            b: theta + sc,
            h,
        }
    }
}

/// (1/(2k+1)!, k/(2k+1)!) for k = 1 … 10: at y ≤ 1 the first term left out is below 1e-19.
const SERIES: [(f64, f64); 10] = {
    let mut t = [(0.0, 0.0); 10];
    let mut k = 1;
    let mut fact = 1.0; // (2k+1)!
    while k <= 10 {
        fact *= (2 * k) as f64 * (2 * k + 1) as f64;
        t[k - 1] = (1.0 / fact, k as f64 / fact);
        k += 1;
    }
    t
};

struct Parts {
    theta: f64,
    st: f64,
    ct: f64,
    a: f64,
    b: f64,
    h: f64,
}

/// Which closed-form condition.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Condition {
    /// The fixed-load fold C.
    Fold,
    /// Zero load, the point A.
    ZeroLoad,
}

/// ln(λ(θ)³/λ³) and its θ-derivative.
fn equation(cond: Condition, p: &Parts, lambda3: f64) -> (f64, f64) {
    let (st, ct) = (p.st, p.ct);
    let tan = st / ct;
    let wet = 4.0 * p.theta * st * ct / p.h; // d ln h / dθ
    let (ratio, slope) = match cond {
        Condition::Fold => (
            18.0 * ct * ct * p.b * p.b / (PI * PI * p.a * p.a * p.h * lambda3),
            -2.0 * tan + 4.0 * ct * ct / p.b - 4.0 * st * st / p.a - wet,
        ),
        Condition::ZeroLoad => {
            let c2 = ct * ct;
            (
                8.0 * c2 * c2 * c2 / (PI * PI * st * st * st * st * p.h * lambda3),
                -6.0 * tan - 4.0 / tan - wet,
            )
        }
    };
    let q = ratio - 1.0;
    // ln r, by its Padé form near r = 1 (same root and slope there: Newton stays quadratic).
    let log = if q.abs() < 1e-2 {
        2.0 * q / (ratio + 1.0)
    } else {
        ratio.ln()
    };
    (log, slope)
}

/// The first guess: the fitted ln x at ln λ, extended linearly beyond the fitted range.
fn guess(fit: &Fit, ell: f64) -> Angle {
    let complement = ell < fit.split;
    let (pieces, start) = if complement {
        (fit.complement, fit.start[0])
    } else {
        (fit.direct, fit.start[1])
    };
    let n = pieces.len();
    let pos = ell - start;
    let k = (pos.max(0.0) as usize).min(n - 1);
    let t = 2.0 * (pos - k as f64) - 1.0;
    let coeffs = &pieces[k];
    let ln_x = if (-1.0..=1.0).contains(&t) {
        coeffs.iter().rev().fold(0.0, |acc, &c| acc * t + c)
    } else {
        // Beyond the ends: the end's value and slope (the curves are asymptotically linear).
        let end = t.clamp(-1.0, 1.0);
        let value = coeffs.iter().rev().fold(0.0, |acc, &c| acc * end + c);
        let slope = coeffs
            .iter()
            .enumerate()
            .skip(1)
            .rev()
            .fold(0.0, |acc, (i, &c)| acc * end + i as f64 * c);
        value + slope * (t - end)
    };
    let x = ln_x.exp().min(FRAC_PI_4);
    Angle::new(x, complement)
}

/// Newton on `cond` at λ (its logarithm `ln_lambda`) from the fitted guess; `None` if it does
/// not converge.
fn solve(cond: Condition, lambda: f64, ln_lambda: f64, iterations: &mut usize) -> Option<Parts> {
    let lambda3 = lambda * lambda * lambda;
    if !(lambda3.is_finite() && lambda3 > 0.0) {
        return None;
    }
    let fit = match cond {
        Condition::Fold => &FOLD,
        Condition::ZeroLoad => &ZERO_LOAD,
    };
    let mut angle = guess(fit, ln_lambda);
    for _ in 0..60 {
        let p = angle.parts();
        let (e, de) = equation(cond, &p, lambda3);
        if !(e.is_finite() && de.is_finite() && de != 0.0) {
            return None;
        }
        let d = -e / de;
        let before = angle.x;
        angle.shift(d);
        *iterations += 1;
        // Quadratic convergence: after a relative update below 3e-8 the error is below 1e-15,
        // and so is that of a, b and h moved to first order (a' = 2 sin²θ, b' = 2 cos²θ,
        // h' = 2θ sin 2θ).
        if d.abs() <= 3e-8 * before {
            let (st, ct) = angle.sin_cos_theta();
            let p = Parts {
                theta: angle.theta(),
                st,
                ct,
                a: p.a + 2.0 * p.st * p.st * d,
                b: p.b + 2.0 * p.ct * p.ct * d,
                h: p.h + 4.0 * p.theta * p.st * p.ct * d,
            };
            return (p.a > 0.0 && p.h > 0.0 && p.ct > 0.0 && p.st > 0.0).then_some(p);
        }
    }
    None
}

/// The fold C of the paraboloid meniscus at λ (its logarithm `ln_lambda`): (A, u), or `None`
/// where Newton fails.
pub(super) fn fold(lambda: f64, ln_lambda: f64, iterations: &mut usize) -> Option<(f64, f64)> {
    let p = solve(Condition::Fold, lambda, ln_lambda, iterations)?;
    let a = PI * lambda * p.a / (3.0 * p.b);
    let u = a * p.st / p.ct;
    (a.is_finite() && u.is_finite() && a > 0.0 && u > 0.0).then_some((a, u))
}

/// The zero-load point A of the paraboloid meniscus at λ (its logarithm `ln_lambda`): (A, u),
/// or `None` where Newton fails.
pub(super) fn zero_load(lambda: f64, ln_lambda: f64, iterations: &mut usize) -> Option<(f64, f64)> {
    let p = solve(Condition::ZeroLoad, lambda, ln_lambda, iterations)?;
    let tan = p.st / p.ct;
    let a = 0.5 * PI * lambda * tan * tan;
    let u = a * tan;
    (a.is_finite() && u.is_finite() && a > 0.0 && u > 0.0).then_some((a, u))
}

/// A point of the paraboloid's contact chart at angle θ (docs/physics.md (32)–(35) in the
/// angle): x = (P, A, Δ, u) and dx/dθ, with a = θ − sin θ cos θ, b = θ + sin θ cos θ and
/// h = f/ρ², θ itself. θ runs past π/2 (A < 0, the chart's analytic continuation beyond the
/// point contact, through which a step reaches D).
#[derive(Clone, Copy, Debug)]
pub(super) struct ChartPoint {
    pub x: [f64; 4],
    pub dx: [f64; 4],
    pub a: f64,
    pub b: f64,
    pub h: f64,
}

/// θ by its small variable as in [`Angle`], with the complement allowed below 0 (θ > π/2).
#[derive(Clone, Copy, Debug)]
struct ChartAngle {
    x: f64,
    s: f64,
    c: f64,
    complement: bool,
}

impl ChartAngle {
    fn new(x: f64, complement: bool) -> Option<Self> {
        let (x, complement) = if x > FRAC_PI_4 {
            (FRAC_PI_2 - x, !complement)
        } else {
            (x, complement)
        };
        // Direct: 0 < θ ≤ π/4; complement: π/4 ≤ θ < 3π/4.
        if !(x.is_finite() && x >= -FRAC_PI_4 && (complement || x > 0.0)) {
            return None;
        }
        let (s, c) = sin_cos_quarter(x);
        Some(Self {
            x,
            s,
            c,
            complement,
        })
    }

    /// θ moved by `d_theta`: sine and cosine rotated for moves up to 0.05 (series of sin d
    /// and cos d whose first term left out is below 1e-16 of them there).
    fn shift(self, d_theta: f64) -> Option<Self> {
        let d = if self.complement { -d_theta } else { d_theta };
        let x = self.x + d;
        if d.abs() <= 0.05 && (x <= FRAC_PI_4) && (self.complement || x > 0.0) {
            let d2 = d * d;
            let sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)));
            let cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0)));
            return Some(Self {
                x,
                s: self.s * cd + self.c * sd,
                c: self.c * cd - self.s * sd,
                complement: self.complement,
            });
        }
        // θ stays positive: a direct variable that would cross 0 goes a quarter of the way.
        let x = if !self.complement && x <= 0.0 {
            0.25 * self.x
        } else {
            x
        };
        Self::new(x, self.complement)
    }

    fn theta(&self) -> f64 {
        if self.complement {
            FRAC_PI_2 - self.x
        } else {
            self.x
        }
    }

    /// The chart's point here.
    fn point(&self, lambda: f64) -> Option<ChartPoint> {
        let (st, ct) = if self.complement {
            (self.c, self.s)
        } else {
            (self.s, self.c)
        };
        let p = Angle {
            x: self.x,
            s: self.s,
            c: self.c,
            complement: self.complement,
        }
        .parts();
        let (theta, h) = (p.theta, p.h);
        if !(h > 0.0) {
            return None;
        }
        let rho = (2.0 / (lambda * h)).sqrt();
        let (a, u) = (rho * ct, rho * st);
        // ρ'/ρ = −h'/(2h), h' = 4θ sin θ cos θ.
        let q = 2.0 * theta * st * ct / h;
        let da = -rho * (q * ct + st);
        let du = rho * (ct - q * st);
        let k = 0.5 * PI * lambda;
        Some(ChartPoint {
            x: [a * a * a - k * u * u, a, a * a, u],
            dx: [3.0 * a * a * da - 2.0 * k * u * du, da, 2.0 * a * da, du],
            a: p.a,
            b: p.b,
            h,
        })
    }
}

/// The point of the paraboloid's contact chart at λ and angle θ ∈ (0, 3π/4) and its θ-rate,
/// θ's small variable taken as [`ChartAngle`] takes it (π/2 − θ above π/4).
pub(super) fn contact_at(lambda: f64, theta: f64) -> Option<ChartPoint> {
    let angle = if theta <= FRAC_PI_4 {
        ChartAngle::new(theta, false)?
    } else {
        ChartAngle::new(FRAC_PI_2 - theta, true)?
    };
    angle.point(lambda)
}

/// The point of the paraboloid's contact chart at λ where the rate `rate(dx/dθ)` of a linear
/// combination of its coordinates vanishes (a fold of that combination, as Z̄ = Δ + P/k̄ under a
/// spring), nearest the angle `theta`: the secant method in θ on exact points of the chart, to
/// rounding; `None` where it does not converge inside 0 < θ < 3π/4.
pub(super) fn contact_rate_zero(
    lambda: f64,
    rate: impl Fn(&[f64; 4]) -> f64,
    theta: f64,
) -> Option<[f64; 4]> {
    let f = |t: f64| contact_at(lambda, t).map(|p| (rate(&p.dx), p.x));
    let (mut t0, mut t1) = (theta, theta + 1e-7 * theta.max(1e-3));
    let (mut f0, _) = f(t0)?;
    let (mut f1, mut x1) = f(t1)?;
    for _ in 0..40 {
        if f1 == 0.0 {
            return Some(x1);
        }
        let step = f1 * (t1 - t0) / (f1 - f0);
        if !step.is_finite() {
            return None;
        }
        (t0, f0) = (t1, f1);
        t1 -= step;
        (f1, x1) = f(t1)?;
        if step.abs() <= 4.0 * f64::EPSILON * t1.abs() {
            return Some(x1);
        }
    }
    None
}

/// atan r for |r| ≤ 1 by its Padé form r(15 + 4r²)/(15 + 9r²): within 6.3e-3 at r = 1 and
/// of relative error O(r⁴) near 0, a first guess Newton corrects.
fn rough_atan(r: f64) -> f64 {
    let r2 = r * r;
    r * (15.0 + 4.0 * r2) / (15.0 + 9.0 * r2)
}

/// The point of the paraboloid's contact chart at λ on the hyperplane nᵀx = offset nearest
/// the guess (A, u): Newton in θ from the guess's angle (sine and cosine rotated per update);
/// `None` where it does not converge or leaves 0 < θ < 3π/4.
pub(super) fn contact_on_plane(
    lambda: f64,
    normal: &[f64; 4],
    offset: f64,
    guess: (f64, f64),
) -> Option<ChartPoint> {
    let (ag, ug) = guess;
    if !(ug > 0.0 && ag.is_finite() && ug.is_finite()) {
        return None;
    }
    let mut angle = if ug >= ag.abs() {
        ChartAngle::new(rough_atan(ag / ug), true)?
    } else if ag > 0.0 {
        ChartAngle::new(rough_atan(ug / ag), false)?
    } else {
        return None;
    };
    let dot =
        |v: &[f64; 4]| normal[0] * v[0] + normal[1] * v[1] + normal[2] * v[2] + normal[3] * v[3];
    for _ in 0..24 {
        let p = angle.point(lambda)?;
        let d = (offset - dot(&p.x)) / dot(&p.dx);
        if !d.is_finite() {
            return None;
        }
        if d.abs() <= 1e-9 * angle.x.abs().max(1e-8) {
            // Quadratic convergence: the update is the last one that matters (the next would
            // be below 1e-18 of θ's small variable), so the point moves along its tangent
            // (x, and a' = 2 sin²θ, b' = 2 cos²θ, h' = 2θ sin 2θ, to first order).
            let (st, ct) = if angle.complement {
                (angle.c, angle.s)
            } else {
                (angle.s, angle.c)
            };
            let theta = angle.theta();
            let mut x = p.x;
            for (v, dv) in x.iter_mut().zip(&p.dx) {
                *v += dv * d;
            }
            // Δ = A² and P = A³ − (πλ/2)u² exactly at the moved A and u.
            let (a, u) = (x[1], x[3]);
            x[2] = a * a;
            x[0] = a * a * a - 0.5 * PI * lambda * u * u;
            let q = ChartPoint {
                x,
                dx: p.dx,
                a: p.a + 2.0 * st * st * d,
                b: p.b + 2.0 * ct * ct * d,
                h: p.h + 4.0 * theta * st * ct * d,
            };
            return q.x.iter().chain(&q.dx).all(|v| v.is_finite()).then_some(q);
        }
        // At most half of a small direct θ per update (the chart's size goes as θ^(−3/2)
        // there), at most 0.3 elsewhere.
        let limit = if angle.complement {
            0.3
        } else {
            (0.5 * angle.x).min(0.3)
        };
        angle = angle.shift(d.clamp(-limit, limit))?;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::gap::hertz_gap;

    /// The solutions satisfy the edge and their own condition in the (A, u) form.
    #[test]
    fn closed_forms_satisfy_the_branch_equations() {
        let mut lambda = 1e-9;
        while lambda < 1e9 {
            let mut n = 0;
            let (a, u) = fold(lambda, lambda.ln(), &mut n).unwrap();
            let g = hertz_gap(a, u);
            assert!(
                (lambda * g.value - 2.0).abs() < 1e-13,
                "edge at C, lambda {lambda}"
            );
            let slope = 3.0 * a * a + PI * lambda * u * g.d_a / g.d_u;
            let size = 3.0 * a * a;
            assert!(
                slope.abs() < 1e-13 * size,
                "fold at lambda {lambda}: {slope}"
            );
            let (a0, u0) = zero_load(lambda, lambda.ln(), &mut n).unwrap();
            let g = hertz_gap(a0, u0);
            assert!(
                (lambda * g.value - 2.0).abs() < 1e-13,
                "edge at A, lambda {lambda}"
            );
            let p = a0 * a0 * a0 - 0.5 * PI * lambda * u0 * u0;
            assert!(
                p.abs() < 1e-14 * a0 * a0 * a0,
                "zero load at lambda {lambda}: {p}"
            );
            lambda *= 1.37;
        }
    }

    #[test]
    fn quarter_sine_and_cosine_are_the_library_s() {
        let mut x = 1e-9;
        while x <= FRAC_PI_4 {
            let (s, c) = sin_cos_quarter(x);
            assert!((s - x.sin()).abs() <= 2.0 * f64::EPSILON * x.sin(), "{x}");
            assert!((c - x.cos()).abs() <= 2.0 * f64::EPSILON, "{x}");
            x *= 1.1;
        }
    }

    #[test]
    fn far_outside_the_fit_newton_still_converges() {
        for lambda in [1e-14, 1e-12, 1e12, 1e15] {
            let mut n = 0;
            assert!(
                fold(lambda, lambda.ln(), &mut n).is_some(),
                "lambda {lambda}"
            );
            assert!(
                zero_load(lambda, lambda.ln(), &mut n).is_some(),
                "lambda {lambda}"
            );
        }
    }
}
