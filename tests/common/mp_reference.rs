//! The meniscus fold C solved in arbitrary precision (dashu-float, 192 bits ≈ 57 digits): an
//! independent reference for the tests, from the model's equations alone (nothing of the engine
//! or of the library's f64 gap function).
//!
//! Maugis units, contact branch: contact radius A, meniscus width u, the edge condition
//! λ f(A, u) = 2 with f(A, u) = A u + (u² − A²) atan2(u, A), and the force P = A³ − (πλ/2) u².
//! Along the branch du/dA = −f_A/f_u, so
//!
//!   dP/dA = 3A² + πλ u f_A/f_u,
//!   f_A = 2A (A u/(A² + u²) − atan2(u, A)),   f_u = 2u atan2(u, A) + 2A u²/(A² + u²),
//!
//! and C is the zero of dP/dA. For small t = u/A the closed forms of f and f_A lose about
//! 2 log₂(1/t) bits to cancellation (f = A² (4t³/3 − 8t⁵/15 + …) from terms of size A² t):
//! they are evaluated with that many bits more than the working precision.
//!
//! It replaces the library's former double-double solve (src/models/double_double.rs): on
//! λ = 1e-4 … 5e4 the two agreed to 2.4e-32 relative in A, u and P, and exactly in f64.

use dashu_float::round::mode::HalfEven;
use dashu_float::FBig;

type F = FBig<HalfEven>;

/// Working precision in bits.
const PRECISION: usize = 192;

/// The constants of one solve at `bits` bits.
struct Ctx {
    bits: usize,
    lambda: F,
    pi: F,
}

impl Ctx {
    fn new(lambda: f64, bits: usize) -> Ctx {
        Ctx {
            bits,
            lambda: num(lambda, bits),
            pi: F::pi(bits),
        }
    }

    /// Rounds `x` to the working precision.
    fn round(&self, x: F) -> F {
        x.with_precision(self.bits).value()
    }
}

/// The exact value of an f64 at `bits` bits.
fn num(x: f64, bits: usize) -> F {
    F::try_from(x)
        .expect("a finite f64")
        .with_precision(bits)
        .value()
}

fn f64_of(x: &F) -> f64 {
    x.to_f64().value()
}

/// (f, f_A, f_u) at (A, u), A, u > 0, to the working precision: the closed forms with the bits
/// that their cancellation at small u/A costs added.
fn gap(ctx: &Ctx, a: &F, u: &F) -> (F, F, F) {
    let t = f64_of(u) / f64_of(a);
    let lost = if t < 1.0 {
        2 * (-t.log2()).ceil() as usize
    } else {
        0
    };
    let bits = ctx.bits + lost + 16;
    let a = a.clone().with_precision(bits).value();
    let u = u.clone().with_precision(bits).value();
    let phi = u.atan2(&a);
    let (a2, u2) = (&a * &a, &u * &u);
    let c2 = &a2 + &u2;
    let f = &a * &u + (&u2 - &a2) * &phi;
    let fa = (&a * &u / &c2 - &phi) * &a * 2u8;
    let fu = (&u * &phi + &a * &u2 / &c2) * 2u8;
    (ctx.round(f), ctx.round(fa), ctx.round(fu))
}

/// u on the meniscus edge λ f(A, u) = 2 at contact radius A, by Newton from `guess` (f is
/// increasing and convex in u; a step is never allowed to more than halve u). Newton converges
/// quadratically with a constant u f_uu/(2 f_u) ≤ 1, so once a step is below 2^-(bits/2 + 12)
/// of u the error left after it is below 2^-(bits + 24).
fn edge(ctx: &Ctx, a: &F, guess: &F) -> Option<F> {
    let two = num(2.0, ctx.bits);
    let done = 2f64.powi(-(ctx.bits as i32 / 2 + 12));
    let mut u = guess.clone();
    for _ in 0..400 {
        let (f, _, fu) = gap(ctx, a, &u);
        let step = (&ctx.lambda * f - &two) / (&ctx.lambda * fu);
        let ratio = f64_of(&step) / f64_of(&u);
        if !ratio.is_finite() {
            return None;
        }
        u = if ratio < 0.5 { &u - &step } else { &u / 2u8 };
        if ratio.abs() <= done {
            return Some(u);
        }
    }
    None
}

/// A starting value for `edge` in plain f64 (only a guess: `edge` refines it in full
/// precision): a few Newton steps on the closed form, which keeps enough digits for a guess
/// down to u/A ~ 1e-6, from the crude √(A² + 4/(πλ)), which it falls back to if they fail.
fn edge_guess(lambda: f64, a: f64) -> f64 {
    let crude = (a * a + 4.0 / (std::f64::consts::PI * lambda)).sqrt();
    let mut u = crude;
    for _ in 0..60 {
        let phi = u.atan2(a);
        let f = a * u + (u * u - a * a) * phi;
        let fu = 2.0 * u * phi + 2.0 * a * u * u / (a * a + u * u);
        let step = (f - 2.0 / lambda) / fu;
        if !step.is_finite() {
            return crude;
        }
        u = if step < 0.5 * u { u - step } else { 0.5 * u };
        if step.abs() <= 1e-10 * u {
            break;
        }
    }
    if u > 0.0 && u.is_finite() {
        u
    } else {
        crude
    }
}

/// dP/dA along the contact branch at (A, u), u on its edge.
fn slope(ctx: &Ctx, a: &F, u: &F) -> F {
    let (_, fa, fu) = gap(ctx, a, u);
    a * a * 3u8 + &ctx.pi * &ctx.lambda * u * fa / fu
}

/// The fold C = (A, u, P) at λ to `bits` bits: the secant method on dP/dA = 0 from two contact
/// radii near `a_guess`.
fn fold(lambda: f64, a_guess: f64, bits: usize) -> Option<(F, F, F)> {
    let ctx = Ctx::new(lambda, bits);
    let mut a0 = num(a_guess * (1.0 + 1e-6), bits);
    let mut a1 = num(a_guess, bits);
    let u0 = edge(&ctx, &a0, &num(edge_guess(lambda, f64_of(&a0)), bits))?;
    let mut u1 = edge(&ctx, &a1, &u0)?;
    let mut s0 = slope(&ctx, &a0, &u0);
    let mut s1 = slope(&ctx, &a1, &u1);
    // The secant's error after a step is about K e_n e_(n−1) (K = s''/(2s′), of order 1/A), so
    // it stops when the product of its last two steps is below 2^-(bits + 16) of A².
    let tol = 2f64.powi(-(bits as i32 + 16));
    let mut last_step = 1f64;
    for _ in 0..200 {
        let denom = &s1 - &s0;
        // An exact zero of the slope, or two equal slopes (both rounding noise), is converged.
        if f64_of(&s1) == 0.0 || f64_of(&denom) == 0.0 {
            break;
        }
        let a2 = &a1 - &s1 * (&a1 - &a0) / denom;
        let a2_f = f64_of(&a2);
        if !(a2_f > 0.0 && a2_f.is_finite()) {
            return None;
        }
        let step = (f64_of(&(&a2 - &a1)) / a2_f).abs();
        let done = step * last_step <= tol;
        last_step = step;
        a0 = a1;
        s0 = s1;
        a1 = a2;
        u1 = edge(&ctx, &a1, &u1)?;
        s1 = slope(&ctx, &a1, &u1);
        if done {
            break;
        }
    }
    // The slope's size relative to its terms says whether the secant converged.
    let residual = (f64_of(&s1) / f64_of(&a1).powi(2)).abs();
    if residual.is_nan() || residual > 2f64.powi(-(bits as i32 / 2)) {
        return None;
    }
    let p = &a1 * &a1 * &a1 - &ctx.pi * &ctx.lambda * &u1 * &u1 / 2u8;
    Some((a1, u1, p))
}

/// The meniscus fold C = (A, u, P) at λ (Maugis units: contact radius, meniscus width, force),
/// solved in 192-bit arithmetic from a contact radius `a_guess` near it, rounded to f64.
pub fn meniscus_fold(lambda: f64, a_guess: f64) -> Option<(f64, f64, f64)> {
    let (a, u, p) = fold(lambda, a_guess, PRECISION)?;
    Some((f64_of(&a), f64_of(&u), f64_of(&p)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(x: &F, y: &F) -> f64 {
        (f64_of(&(x - y)) / f64_of(y)).abs()
    }

    /// f by its series in t = u/A: A² Σ (−1)^(j−1) 4j/(4j² − 1) t^(2j+1).
    fn gap_series(ctx: &Ctx, a: &F, u: &F) -> F {
        let t = u / a;
        let s = &t * &t;
        let mut power = &t * &s;
        let mut sum = num(0.0, ctx.bits);
        for j in 1u32..400 {
            let term = &power * (4 * j) / (4 * j * j - 1);
            sum = if j % 2 == 1 { sum + &term } else { sum - &term };
            if (f64_of(&term) / f64_of(&sum)).abs() < 2f64.powi(-(ctx.bits as i32 + 8)) {
                break;
            }
            power = &power * &s;
        }
        a * a * sum
    }

    #[test]
    fn closed_form_gap_keeps_its_digits_at_small_t() {
        let ctx = Ctx::new(1.0, PRECISION);
        let a = num(1.7, PRECISION);
        for t in [0.3, 1e-3, 1e-6, 1e-9] {
            let u = &a * num(t, PRECISION);
            let (f, _, _) = gap(&ctx, &a, &u);
            let series = gap_series(&ctx, &a, &u);
            let r = rel(&f, &series);
            assert!(r < 1e-50, "t = {t}: {r:e}");
        }
    }

    #[test]
    fn partials_match_central_differences() {
        let ctx = Ctx::new(1.0, PRECISION);
        for (a, u) in [(1.3, 0.7), (0.2, 5.0), (2.0, 1e-4)] {
            let (a, u) = (num(a, PRECISION), num(u, PRECISION));
            let (_, fa, fu) = gap(&ctx, &a, &u);
            // h relative 2^-60: truncation ~h² ≈ 1e-36, rounding ~2^-132.
            let h = num(2f64.powi(-60), PRECISION);
            let (ha, hu) = (&a * &h, &u * &h);
            let fd_a = (gap(&ctx, &(&a + &ha), &u).0 - gap(&ctx, &(&a - &ha), &u).0) / (&ha * 2u8);
            let fd_u = (gap(&ctx, &a, &(&u + &hu)).0 - gap(&ctx, &a, &(&u - &hu)).0) / (&hu * 2u8);
            assert!(rel(&fa, &fd_a) < 1e-30, "f_A {:e}", rel(&fa, &fd_a));
            assert!(rel(&fu, &fd_u) < 1e-30, "f_u {:e}", rel(&fu, &fd_u));
        }
    }

    /// The solve at 192 bits against the same at 320 bits: its digits are the precision's, not
    /// the tolerance's or the cancellation's.
    #[test]
    fn fold_is_converged_to_far_beyond_32_digits() {
        for (lambda, a_guess) in [(1e-6, 1.1e-6), (1.0, 0.55), (5.8e4, 1.5)] {
            let lo = fold(lambda, a_guess, PRECISION).unwrap();
            let hi = fold(lambda, a_guess, 320).unwrap();
            for (x, y) in [(&lo.0, &hi.0), (&lo.1, &hi.1), (&lo.2, &hi.2)] {
                assert!(rel(x, y) < 1e-45, "lambda {lambda}: {:e}", rel(x, y));
            }
        }
    }

    /// Against the fold's expansion at small λ, derived by hand from the same equations
    /// (atan2(u, A) = π/2 − A/u + A³/(3u³) − …, u ≈ 2/√(πλ)): with k = (2√π/3) λ^(3/2),
    /// A = (πλ/3)(1 − k) and P = −2 − (π³λ³/54)(1 − 2k), both up to O(λ³) relative (about
    /// 1.4 λ³ and 4.2 λ³). At λ = 1e-8 that checks A and P + 2 to 24 digits, and P to 48.
    #[test]
    fn fold_matches_its_small_lambda_expansion() {
        for lambda in [1e-6, 1e-8] {
            let (a, _, p) = fold(lambda, std::f64::consts::PI * lambda / 3.0, PRECISION).unwrap();
            let (pi, l, one) = (
                F::pi(PRECISION),
                num(lambda, PRECISION),
                num(1.0, PRECISION),
            );
            let k = pi.sqrt() * &l * l.sqrt() * 2u8 / 3u8;
            let a_asym = &pi * &l / 3u8 * (&one - &k);
            let excess_asym = -(&pi * &pi * &pi * &l * &l * &l / 54u8) * (&one - &k * 2u8);
            let (ra, rp) = (rel(&a, &a_asym), rel(&(p + 2u8), &excess_asym));
            let l3 = lambda.powi(3);
            assert!(
                ra < 2.0 * l3 && rp < 5.0 * l3,
                "lambda {lambda}: {ra:e} {rp:e}"
            );
        }
    }

    /// Against the library's own f64 Brent solve where both are easy (an independent code path:
    /// the library's gap function and argmin).
    #[test]
    fn fold_matches_the_f64_brent_solve() {
        for lambda in [0.05, 1.0, 3.0] {
            let m = pulloff::models::meniscus::Meniscus::with_lambda(lambda).unwrap();
            let (a_ref, p_ref) = crate::reference::meniscus_fold(&m, 1.5).unwrap();
            let (a, _, p) = meniscus_fold(lambda, a_ref).unwrap();
            assert!(
                (a - a_ref).abs() < 1e-13 * a && (p - p_ref).abs() < 1e-14 * p.abs(),
                "lambda {lambda}: A {a} vs {a_ref}, P {p} vs {p_ref}"
            );
        }
    }
}
