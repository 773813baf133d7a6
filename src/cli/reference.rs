//! Independent references for the continuation's landmarks: plain one-dimensional solves with
//! argmin's Brent root finder, a code path that shares the physics functions but none of the
//! engine (no tangents, no arclength, no bordered systems).

// Shared by the CLI's bench, the tests and examples (through `#[path]`): each uses a part.
#![allow(dead_code)]
// `!(x > 0.0)` rejects NaN together with out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use argmin::core::{CostFunction, Error as ArgminError, Executor};
use argmin::solver::brent::BrentRoot;

use pulloff::models::maugis_dugdale::{MaugisDugdale, MdSlope};
use pulloff::models::meniscus::Meniscus;

struct Scalar<F: Fn(f64) -> Option<f64>>(F);

impl<F: Fn(f64) -> Option<f64>> CostFunction for Scalar<F> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, x: &f64) -> Result<f64, ArgminError> {
        (self.0)(*x).ok_or_else(|| ArgminError::msg(format!("no value at {x}")))
    }
}

/// Root of `f` on [lo, hi] by argmin's Brent (relative tolerance `tol`).
pub(crate) fn argmin_root(
    f: impl Fn(f64) -> Option<f64>,
    lo: f64,
    hi: f64,
    tol: f64,
) -> Result<f64, String> {
    let result = Executor::new(Scalar(f), BrentRoot::new(lo, hi, tol))
        .configure(|s| s.max_iters(500))
        .run()
        .map_err(|e| e.to_string())?;
    result
        .state
        .best_param
        .or(result.state.param)
        .ok_or_else(|| "argmin returned no root".to_string())
}

/// (λ, πwR, ℓ) of the paraboloid meniscus written out from the symbol table of docs/physics.md
/// (ν = 0.3, v_m = 3e-29 m³, T = 300 K): at `rh` for radius `r`, modulus `e`, contact angle
/// `theta` (degrees) and surface tension `gamma`.
pub(crate) fn meniscus_groups(rh: f64, r: f64, e: f64, theta: f64, gamma: f64) -> (f64, f64, f64) {
    use std::f64::consts::PI;
    let (nu, vm, kt) = (0.3, 3.0e-29, 1.380_649e-23 * 300.0);
    let k = 4.0 * e / (3.0 * (1.0 - nu * nu));
    let p_star = kt * (1.0 / rh).ln() / vm;
    let w = 2.0 * gamma * theta.to_radians().cos();
    let lambda = 2.0 * p_star * (r / (PI * w * k * k)).cbrt();
    let ell = (PI * w * r * r / k).cbrt();
    (lambda, PI * w * r, ell)
}

/// The fixed-load pull-off force (N) of the paraboloid meniscus at `rh` for radius `r`, modulus
/// 1 GPa, angle `theta` (degrees), γ = 0.072 N/m: [`meniscus_groups`], then the fold C by
/// [`meniscus_fold`].
pub(crate) fn meniscus_fixed_load_force(rh: f64, r: f64, theta: f64) -> Result<f64, String> {
    let (lambda, unit, _) = meniscus_groups(rh, r, 1e9, theta, 0.072);
    let m = Meniscus::with_lambda(lambda).map_err(|e| e.to_string())?;
    Ok(meniscus_fold(&m, 4.0 + 2.0 * lambda)?.1 * unit)
}

/// The meniscus fold C by Brent on dP/dA = 0 (analytic slope, u(A) solved per A).
/// Brackets the root by scanning A downward from the zero-load radius.
pub(crate) fn meniscus_fold(model: &Meniscus, a_start: f64) -> Result<(f64, f64), String> {
    let slope = |a: f64| model.force_slope(a);
    let mut hi = a_start;
    let s_hi = slope(hi).ok_or("no slope at the start")?;
    if !(s_hi > 0.0) {
        return Err(format!("dP/dA = {s_hi} at the start is not positive"));
    }
    let mut lo = hi;
    loop {
        lo *= 0.8;
        if lo < 1e-300 {
            return Err("dP/dA never changes sign".into());
        }
        if slope(lo).ok_or("no slope")? <= 0.0 {
            break;
        }
        hi = lo;
    }
    let a = argmin_root(slope, lo, hi, 1e-15)?;
    let (p, _) = model.contact_state(a).ok_or("no state at the fold")?;
    Ok((a, p))
}

/// A Maugis–Dugdale fold by Brent on its branch slope: `id` Load the fixed-load fold (dP/dA = 0),
/// Approach the fixed-grips one (dΔ/dA = 0), scanning A downward from `a_start` for the sign change.
/// Returns (A, P, Δ), or `None` if the slope keeps its sign down to A = 1e-9·a_start.
pub(crate) fn maugis_dugdale_fold(
    model: &MaugisDugdale,
    a_start: f64,
    id: MdSlope,
) -> Result<Option<(f64, f64, f64)>, String> {
    let slope = |a: f64| model.slope_at(a, id);
    let mut hi = a_start;
    if !(slope(hi).ok_or("no slope at the start")? > 0.0) {
        return Err("the slope at the start is not positive".into());
    }
    let mut lo = hi;
    loop {
        lo *= 0.9;
        if lo < 1e-9 * a_start {
            return Ok(None);
        }
        if slope(lo).ok_or("no slope")? <= 0.0 {
            break;
        }
        hi = lo;
    }
    let a = argmin_root(slope, lo, hi, 1e-15)?;
    let (p, d, _) = model.point(a).ok_or("no state at the fold")?;
    Ok(Some((a, p, d)))
}
