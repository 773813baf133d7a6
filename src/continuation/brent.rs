//! Brent's method (zeroin: inverse quadratic interpolation, secant, bisection) on a bracket whose end
//! values are already known. Used to locate folds and events along an accepted step; it allocates
//! nothing and lets the function fail.

/// Root of `f` in [a, b] where `fa = f(a)` and `fb = f(b)` have opposite signs (or one is zero).
/// Stops when the bracket is below `2 eps |x| + xtol / 2` or after `max_evaluations` calls.
/// Returns the root and the value there.
pub(crate) fn brent_root<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    a: f64,
    b: f64,
    fa: f64,
    fb: f64,
    xtol: f64,
    max_evaluations: usize,
) -> Result<(f64, f64), E> {
    if fa == 0.0 {
        return Ok((a, fa));
    }
    if fb == 0.0 {
        return Ok((b, fb));
    }
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..max_evaluations {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * xtol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return Ok((b, fb));
        }
        if e.abs() < tol || fa.abs() <= fb.abs() {
            d = m;
            e = m;
        } else {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qa = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            let e_old = e;
            e = d;
            if 2.0 * p < 3.0 * m * q - (tol * q).abs() && p < (0.5 * e_old * q).abs() {
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = f(b)?;
    }
    Ok((b, fb))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root(f: impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, usize) {
        let mut calls = 0;
        let (x, _) = brent_root::<()>(
            |x| {
                calls += 1;
                Ok(f(x))
            },
            a,
            b,
            f(a),
            f(b),
            1e-15,
            100,
        )
        .unwrap();
        (x, calls)
    }

    #[test]
    fn finds_simple_roots_quickly() {
        let (x, n) = root(|x| x * x - 2.0, 0.0, 2.0);
        assert!((x - 2f64.sqrt()).abs() < 1e-15, "{x}");
        assert!(n < 12, "{n} evaluations");
        let (x, _) = root(|x| x.cos() - x, 0.0, 1.0);
        assert!((x - 0.739_085_133_215_160_6).abs() < 1e-15);
    }

    #[test]
    fn survives_flat_and_steep_functions() {
        let (x, _) = root(|x| (x - 0.3).powi(3), 0.0, 1.0);
        assert!((x - 0.3).abs() < 1e-5, "{x}");
        let (x, _) = root(|x| if x < 0.7 { -1.0 } else { 1.0 }, 0.0, 1.0);
        assert!((x - 0.7).abs() < 1e-14, "{x}");
    }
}
