//! Double-double arithmetic (about 32 significant digits) and the meniscus fold solved in it: an
//! independent, higher-precision reference for the hard cases. Nothing of the engine or of the
//! f64 gap function is used here. (Moved out of the library with its refactor; included by
//! `tests/hard_cases.rs` with `#[path]`, next to the argmin references of `src/cli/reference.rs`
//! as `crate::reference`.)

use std::ops::{Add, Div, Mul, Neg, Sub};

/// An unevaluated sum hi + lo with |lo| ≤ ulp(hi)/2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dd {
    pub hi: f64,
    pub lo: f64,
}

fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

impl Dd {
    pub const ZERO: Dd = Dd { hi: 0.0, lo: 0.0 };
    pub const ONE: Dd = Dd { hi: 1.0, lo: 0.0 };
    /// π to 32 digits.
    pub const PI: Dd = Dd {
        hi: std::f64::consts::PI,
        lo: 1.224_646_799_147_353_2e-16,
    };

    pub fn new(x: f64) -> Dd {
        Dd { hi: x, lo: 0.0 }
    }

    pub fn to_f64(self) -> f64 {
        self.hi + self.lo
    }

    pub fn abs(self) -> Dd {
        if self.hi < 0.0 {
            -self
        } else {
            self
        }
    }

    pub fn sqrt(self) -> Dd {
        if self.hi <= 0.0 {
            return Dd::ZERO;
        }
        // One Newton step on the f64 root doubles the digits.
        let r = Dd::new(self.hi.sqrt());
        r + (self - r * r) / (r * Dd::new(2.0))
    }

    pub fn powi(self, n: u32) -> Dd {
        (0..n).fold(Dd::ONE, |acc, _| acc * self)
    }

    /// arctan x: halve the argument (atan x = 2 atan(x / (1 + √(1 + x²)))) until |x| < 1/64,
    /// then the Taylor series to 1e-33.
    pub fn atan(self) -> Dd {
        let mut x = self;
        let mut doublings = 0;
        while x.hi.abs() > 1.0 / 64.0 {
            x = x / (Dd::ONE + (Dd::ONE + x * x).sqrt());
            doublings += 1;
        }
        let x2 = x * x;
        let mut term = x;
        let mut sum = x;
        for k in 1..30 {
            term = -(term * x2);
            let next = term / Dd::new((2 * k + 1) as f64);
            sum = sum + next;
            if next.hi.abs() < 1e-34 * sum.hi.abs() {
                break;
            }
        }
        sum * Dd::new(2f64.powi(doublings))
    }

    /// atan2(y, x) for y > 0.
    pub fn atan2_pos(y: Dd, x: Dd) -> Dd {
        if x.hi > y.hi {
            (y / x).atan()
        } else {
            Dd::PI / Dd::new(2.0) - (x / y).atan()
        }
    }
}

impl Add for Dd {
    type Output = Dd;
    fn add(self, b: Dd) -> Dd {
        let (s, e) = two_sum(self.hi, b.hi);
        let (t, f) = two_sum(self.lo, b.lo);
        let (s, e) = two_sum(s, e + t);
        let (hi, lo) = two_sum(s, e + f);
        Dd { hi, lo }
    }
}

impl Neg for Dd {
    type Output = Dd;
    fn neg(self) -> Dd {
        Dd {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
}

impl Sub for Dd {
    type Output = Dd;
    fn sub(self, b: Dd) -> Dd {
        self + (-b)
    }
}

impl Mul for Dd {
    type Output = Dd;
    fn mul(self, b: Dd) -> Dd {
        let (p, e) = two_prod(self.hi, b.hi);
        let e = e + (self.hi * b.lo + self.lo * b.hi);
        let (hi, lo) = two_sum(p, e);
        Dd { hi, lo }
    }
}

impl Div for Dd {
    type Output = Dd;
    fn div(self, b: Dd) -> Dd {
        let q1 = self.hi / b.hi;
        let r = self - b * Dd::new(q1);
        let q2 = r.hi / b.hi;
        let r = r - b * Dd::new(q2);
        let q3 = r.hi / b.hi;
        Dd::new(q1) + Dd::new(q2) + Dd::new(q3)
    }
}

/// f(A, u) = A² H(u/A) in double-double, and ∂f/∂A, ∂f/∂u: the series in t = u/A below
/// t = 1/2, the closed form A u + (u² − A²) atan2(u, A) above it.
pub fn gap(a: Dd, u: Dd) -> (Dd, Dd, Dd) {
    let t = u / a;
    if t.hi < 0.5 {
        // H = Σ (−1)^(j−1) 4j/(4j²−1) t^(2j+1); A·H′ and 2AH − uH′ likewise (see `gap`).
        let s = t * t;
        let (mut h, mut hp, mut hda) = (Dd::ZERO, Dd::ZERO, Dd::ZERO);
        let mut power = Dd::ONE;
        for j in 1..120 {
            let jf = j as f64;
            let sign = if j % 2 == 1 { 1.0 } else { -1.0 };
            let c0 = Dd::new(4.0 * jf * sign) / Dd::new(4.0 * jf * jf - 1.0);
            let c1 = Dd::new(4.0 * jf * sign) / Dd::new(2.0 * jf - 1.0);
            let c2 = Dd::new(4.0 * jf * sign) / Dd::new(2.0 * jf + 1.0);
            h = h + c0 * power;
            hp = hp + c1 * power;
            hda = hda + c2 * power;
            power = power * s;
            if power.hi < 1e-35 {
                break;
            }
        }
        let t3 = s * t;
        (a * a * t3 * h, -(a * t3 * hda), a * s * hp)
    } else {
        let phi = Dd::atan2_pos(u, a);
        let c2 = a * a + u * u;
        let two = Dd::new(2.0);
        (
            a * u + (u * u - a * a) * phi,
            two * a * (a * u / c2 - phi),
            two * u * phi + two * a * u * u / c2,
        )
    }
}

/// u on the meniscus edge λ f(A, u) = 2 at contact radius A, by Newton from `guess`.
fn edge(lambda: Dd, a: Dd, guess: Dd) -> Dd {
    let mut u = guess;
    for _ in 0..60 {
        let (f, _, fu) = gap(a, u);
        let step = (lambda * f - Dd::new(2.0)) / (lambda * fu);
        u = u - step;
        if step.hi.abs() <= 1e-31 * u.hi.abs() {
            break;
        }
    }
    u
}

/// dP/dA along the contact branch (P = A³ − (πλ/2) u², u on its edge).
fn slope(lambda: Dd, a: Dd, u: Dd) -> Dd {
    let (_, fa, fu) = gap(a, u);
    Dd::new(3.0) * a * a + Dd::PI * lambda * u * fa / fu
}

/// The meniscus fold C = (A, u, P) at λ in double-double: the secant method on dP/dA = 0 from
/// two contact radii near an f64 estimate `a_guess`.
pub fn meniscus_fold(lambda: f64, a_guess: f64) -> Option<(f64, f64, f64)> {
    let l = Dd::new(lambda);
    let u_guess = Dd::new((a_guess * a_guess + 4.0 / (std::f64::consts::PI * lambda)).sqrt());
    let mut a0 = Dd::new(a_guess * (1.0 + 1e-6));
    let mut a1 = Dd::new(a_guess);
    let mut u1 = edge(l, a1, u_guess);
    let mut s0 = slope(l, a0, edge(l, a0, u_guess));
    let mut s1 = slope(l, a1, u1);
    for _ in 0..100 {
        if s1.hi == 0.0 {
            break;
        }
        let denom = s1 - s0;
        if denom.hi == 0.0 {
            break;
        }
        let a2 = a1 - s1 * (a1 - a0) / denom;
        if !(a2.hi > 0.0 && a2.hi.is_finite()) {
            return None;
        }
        let done = (a2 - a1).hi.abs() <= 1e-30 * a2.hi.abs();
        a0 = a1;
        s0 = s1;
        a1 = a2;
        u1 = edge(l, a1, u1);
        s1 = slope(l, a1, u1);
        if done {
            break;
        }
    }
    let p = a1 * a1 * a1 - Dd::PI * l * u1 * u1 / Dd::new(2.0);
    Some((a1.to_f64(), u1.to_f64(), p.to_f64()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic_carries_32_digits() {
        let third = Dd::ONE / Dd::new(3.0);
        let back = third * Dd::new(3.0) - Dd::ONE;
        assert!(back.to_f64().abs() < 1e-31);
        let r2 = Dd::new(2.0).sqrt();
        assert!((r2 * r2 - Dd::new(2.0)).to_f64().abs() < 1e-31);
        // atan(1) = π/4.
        let q = Dd::ONE.atan() * Dd::new(4.0) - Dd::PI;
        assert!(q.to_f64().abs() < 1e-30, "{q:?}");
        let x = Dd::new(0.3);
        assert!((x.atan().to_f64() - 0.3f64.atan()).abs() < 1e-16);
    }

    #[test]
    fn gap_agrees_across_its_two_forms() {
        let a = Dd::new(2.0);
        for t in [0.49, 0.5] {
            let u = Dd::new(2.0 * t);
            let series = {
                let (f, _, _) = gap(a, u * Dd::new(1.0 - 1e-15));
                f
            };
            let closed = {
                let phi = Dd::atan2_pos(u, a);
                a * u + (u * u - a * a) * phi
            };
            assert!(
                ((series - closed) / closed).to_f64().abs() < 1e-13,
                "t = {t}"
            );
        }
    }

    #[test]
    fn fold_matches_the_f64_code_where_both_are_easy() {
        let (a, _, p) = meniscus_fold(1.0, 0.55).unwrap();
        let m = pulloff::models::meniscus::Meniscus::with_lambda(1.0).unwrap();
        let (a_ref, p_ref) = crate::reference::meniscus_fold(&m, 1.5).unwrap();
        assert!(
            (a - a_ref).abs() < 1e-13 && (p - p_ref).abs() < 1e-14,
            "{a} {a_ref}"
        );
    }
}
