//! Elliptic integrals by Carlson's symmetric forms (duplication theorem), with parameter m = k²
//! as in scipy and mpmath: F(φ|m), E(φ|m), K(m), E(m). Used by the Maugis–Dugdale gap profile.
//!
//! Kept here rather than taken from the `ellip` crate (1.2.4), on a side-by-side measurement
//! (2026-12-14; 256-bit references by Carlson duplication in dashu-float, checked against the
//! AGM to 1e-67 and against the integrands by differentiation; 3,000 random (φ, m) with
//! φ ∈ (0, π/2), m ∈ (0, 1) down to 1 − m = 1e-12, and 3,000 arguments as `dugdale_gap` forms
//! them; errors relative, in ε = 2.2e-16):
//! - `ellip` needed Rust 1.88 (through its dependency num-lazy-proc 0.3) when pulloff supported
//!   1.82; since nalgebra 0.35 raised pulloff's own minimum to 1.89 that reason is gone, and the
//!   accuracy below decides.
//! - `ellip`'s E(φ|m) is off by up to 1.9e7 ε near m → 1, φ → π/2 (4e6 times what the
//!   conditioning explains): E(1.5707 | 1 − 1e-9) comes out 1.000000000199, above 1 (exact
//!   0.99999999982447; this code: 25 ε). And `dugdale_gap`'s differences E(m) − E(φ|m) and
//!   K(m) − F(φ|m) carry errors of up to 1,074 ε of its bracket with `ellip` against 41 ε here,
//!   where complete and incomplete integrals share one Carlson path and their errors cancel.
//! - `ellip` is faster (a `dugdale_gap`'s four integrals: 226 ns against 713 ns), but the
//!   function only draws profiles, a few hundred points each, so that gains nothing visible.
//!
//! Elsewhere the two are alike: where well conditioned, at most 2–26 ε for `ellip` and 3–8 ε
//! here; `ellip`'s E(m) stays within 3 ε as m → 1, this one within 41 ε.

/// Carlson's R_F(x, y, z), at most one argument zero.
pub(crate) fn carlson_rf(mut x: f64, mut y: f64, mut z: f64) -> f64 {
    for _ in 0..60 {
        let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
        let l = sx * sy + sy * sz + sz * sx;
        x = 0.25 * (x + l);
        y = 0.25 * (y + l);
        z = 0.25 * (z + l);
        let mu = (x + y + z) / 3.0;
        let dx = 1.0 - x / mu;
        let dy = 1.0 - y / mu;
        let dz = 1.0 - z / mu;
        if dx.abs().max(dy.abs()).max(dz.abs()) < 1e-4 {
            let e2 = dx * dy - dz * dz;
            let e3 = dx * dy * dz;
            return (1.0 - e2 / 10.0 + e3 / 14.0 + e2 * e2 / 24.0 - 3.0 * e2 * e3 / 44.0)
                / mu.sqrt();
        }
    }
    f64::NAN
}

/// Carlson's R_D(x, y, z) = R_J(x, y, z, z), z > 0.
pub(crate) fn carlson_rd(mut x: f64, mut y: f64, mut z: f64) -> f64 {
    let mut sum = 0.0;
    let mut factor = 1.0;
    for _ in 0..60 {
        let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
        let l = sx * sy + sy * sz + sz * sx;
        sum += factor / (sz * (z + l));
        factor *= 0.25;
        x = 0.25 * (x + l);
        y = 0.25 * (y + l);
        z = 0.25 * (z + l);
        let mu = (x + y + 3.0 * z) / 5.0;
        let dx = 1.0 - x / mu;
        let dy = 1.0 - y / mu;
        let dz = 1.0 - z / mu;
        if dx.abs().max(dy.abs()).max(dz.abs()) < 1e-4 {
            let ea = dx * dy;
            let eb = dz * dz;
            let ec = ea - eb;
            let ed = ea - 6.0 * eb;
            let ee = ed + ec + ec;
            let series = 1.0
                + ed * (-3.0 / 14.0 + 9.0 / 88.0 * ed - 4.5 / 26.0 * dz * ee)
                + dz * (ee / 6.0 + dz * (-9.0 / 22.0 * ec + dz * 1.5 / 26.0 * ea));
            return 3.0 * sum + factor * series / (mu * mu.sqrt());
        }
    }
    f64::NAN
}

/// Incomplete integral of the first kind F(φ|m), 0 ≤ φ ≤ π/2, m sin²φ < 1.
pub(crate) fn ellip_f(phi: f64, m: f64) -> f64 {
    let (s, c) = phi.sin_cos();
    s * carlson_rf(c * c, 1.0 - m * s * s, 1.0)
}

/// Incomplete integral of the second kind E(φ|m), 0 ≤ φ ≤ π/2, m sin²φ ≤ 1.
pub(crate) fn ellip_e_inc(phi: f64, m: f64) -> f64 {
    let (s, c) = phi.sin_cos();
    let (c2, d) = (c * c, 1.0 - m * s * s);
    s * carlson_rf(c2, d, 1.0) - m / 3.0 * s * s * s * carlson_rd(c2, d, 1.0)
}

/// Complete integral of the first kind K(m), m < 1.
pub(crate) fn ellip_k(m: f64) -> f64 {
    carlson_rf(0.0, 1.0 - m, 1.0)
}

/// Complete integral of the second kind E(m), m ≤ 1.
pub(crate) fn ellip_e(m: f64) -> f64 {
    if m == 1.0 {
        return 1.0;
    }
    carlson_rf(0.0, 1.0 - m, 1.0) - m / 3.0 * carlson_rd(0.0, 1.0 - m, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn complete_integrals_match_known_values() {
        // K(0.5), E(0.5) (Abramowitz & Stegun table 17.1).
        assert!((ellip_k(0.5) - 1.854_074_677_301_372).abs() < 1e-14);
        assert!((ellip_e(0.5) - 1.350_643_881_047_675_5).abs() < 1e-14);
        assert!((ellip_k(0.0) - FRAC_PI_2).abs() < 1e-15);
        assert!((ellip_e(0.0) - FRAC_PI_2).abs() < 1e-15);
        // Legendre's relation at m = 0.3: E K' + E' K − K K' = π/2.
        let m = 0.3;
        let (k, e, k1, e1) = (ellip_k(m), ellip_e(m), ellip_k(1.0 - m), ellip_e(1.0 - m));
        assert!((e * k1 + e1 * k - k * k1 - FRAC_PI_2).abs() < 1e-14);
    }

    #[test]
    fn incomplete_integrals_match_quadrature() {
        for (phi, m) in [(0.3, 0.2), (1.0, 0.9), (FRAC_PI_2, 0.5), (0.7, 0.99)] {
            let n = 20_000;
            let h = phi / n as f64;
            // Simpson's rule on the integrands.
            let simpson = |g: &dyn Fn(f64) -> f64| {
                (0..=n)
                    .map(|i| {
                        let w = if i == 0 || i == n {
                            1.0
                        } else if i % 2 == 1 {
                            4.0
                        } else {
                            2.0
                        };
                        w * g(i as f64 * h)
                    })
                    .sum::<f64>()
                    * h
                    / 3.0
            };
            let f = simpson(&|t: f64| 1.0 / (1.0 - m * t.sin().powi(2)).sqrt());
            let e = simpson(&|t: f64| (1.0 - m * t.sin().powi(2)).sqrt());
            assert!((ellip_f(phi, m) - f).abs() < 1e-10, "F({phi}|{m})");
            assert!((ellip_e_inc(phi, m) - e).abs() < 1e-10, "E({phi}|{m})");
        }
        assert!((ellip_f(FRAC_PI_2, 0.5) - ellip_k(0.5)).abs() < 1e-15);
    }
}
