//! Newton's method on the bordered system G(x) = 0, borderᵀ (y − anchor) = target, in scaled
//! coordinates y = x / scale. The Jacobian at the converged point is returned for the tangent.

use nalgebra::{SMatrix, SVector};

use super::error::CorrectorFailure;
use super::linalg::{lu_solve_arrays, solve_bordered, tangent};
use super::problem::{Problem, Solve};
use super::settings::Settings;

/// Largest absolute value (NaN if any is NaN), without nalgebra's generic SIMD reductions.
fn max_abs(v: &[f64]) -> f64 {
    let mut m = 0.0f64;
    for &x in v {
        let a = x.abs();
        if !(a <= m) {
            m = a;
        }
    }
    m
}

/// Work counters of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected (halved) steps.
    pub rejected_steps: usize,
    /// Evaluations of G.
    pub residual_evaluations: usize,
    /// Evaluations of dG/dx.
    pub jacobian_evaluations: usize,
    /// Newton updates.
    pub newton_iterations: usize,
    /// Corrections made while locating folds and events.
    pub event_corrections: usize,
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Self) {
        self.accepted_steps += o.accepted_steps;
        self.rejected_steps += o.rejected_steps;
        self.residual_evaluations += o.residual_evaluations;
        self.jacobian_evaluations += o.jacobian_evaluations;
        self.newton_iterations += o.newton_iterations;
        self.event_corrections += o.event_corrections;
    }
}

/// A problem seen on one chart in scaled coordinates, counting its evaluations.
pub(crate) struct ScaledChart<'a, P: Problem<M, N>, const M: usize, const N: usize> {
    pub problem: &'a P,
    pub chart: P::Chart,
    pub scale: SVector<f64, N>,
}

impl<P: Problem<M, N>, const M: usize, const N: usize> ScaledChart<'_, P, M, N> {
    pub(crate) fn unscale(&self, y: &SVector<f64, N>) -> SVector<f64, N> {
        y.component_mul(&self.scale)
    }

    /// G and dG/dy at y.
    pub(crate) fn evaluate(
        &self,
        y: &SVector<f64, N>,
        stats: &mut Stats,
    ) -> (SVector<f64, M>, SMatrix<f64, M, N>) {
        let x = self.unscale(y);
        stats.residual_evaluations += 1;
        stats.jacobian_evaluations += 1;
        let (g, mut j) = self.problem.evaluate(self.chart, &x);
        for c in 0..N {
            let s = self.scale[c];
            for i in 0..M {
                j[(i, c)] *= s;
            }
        }
        (g, j)
    }
}

/// A converged correction.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Corrected<const M: usize, const N: usize> {
    pub y: SVector<f64, N>,
    /// dG/dy at `y`.
    pub jac: SMatrix<f64, M, N>,
    pub iterations: usize,
    /// The unit tangent at `y` (scaled, either orientation) where the problem gave the curve's
    /// direction.
    pub direction: Option<SVector<f64, N>>,
    /// Whether the point is the problem's own ([`Problem::hyperplane_point`]).
    pub own: bool,
}

impl<const M: usize, const N: usize> Corrected<M, N> {
    /// The unit tangent at the point oriented so that borderᵀτ > 0: the problem's direction
    /// where it gave one, else the null vector of [J; borderᵀ].
    pub(crate) fn tangent(&self, border: &SVector<f64, N>) -> Option<SVector<f64, N>> {
        match self.direction {
            Some(d) => {
                let side = d.dot(border);
                (side != 0.0).then(|| if side > 0.0 { d } else { -d })
            }
            None => tangent(&self.jac, border),
        }
    }
}

impl<P: Problem<M, N>, const M: usize, const N: usize> ScaledChart<'_, P, M, N> {
    /// The problem's own point on the hyperplane borderᵀ(y − anchor) = target
    /// ([`Problem::hyperplane_point`]), if it answers with a point on the curve and the
    /// hyperplane to the Newton tolerance.
    pub(crate) fn hyperplane_point(
        &self,
        settings: &Settings,
        stats: &mut Stats,
        y0: &SVector<f64, N>,
        anchor: &SVector<f64, N>,
        border: &SVector<f64, N>,
        target: f64,
    ) -> Option<Corrected<M, N>> {
        // borderᵀ(x/scale − anchor) = target  ⇔  normalᵀx = offset.
        let normal = border.component_div(&self.scale);
        let offset = target + border.dot(anchor);
        let own = self
            .problem
            .hyperplane_point(self.chart, &normal, offset, &self.unscale(y0))?;
        stats.residual_evaluations += 1;
        stats.jacobian_evaluations += 1;
        let y = own.x.component_div(&self.scale);
        let off = (target - border.dot(&(y - anchor))).abs();
        let mut size = 0.0;
        for &v in own.residual.iter() {
            size = f64::max(size, v.abs());
        }
        if !(size <= settings.newton_tolerance && off <= settings.newton_tolerance) {
            return None;
        }
        let mut jac = own.jacobian;
        let mut size = 0.0f64;
        for c in 0..N {
            let s = self.scale[c];
            for i in 0..M {
                jac[(i, c)] *= s;
                size = size.max(jac[(i, c)].abs());
            }
        }
        let direction = own.direction.and_then(|d| {
            let t = d.component_div(&self.scale);
            let t = t / t.norm();
            // On the curve's tangent: J·τ vanishes to rounding of J (NaN anywhere fails).
            let off = jac * t;
            (0..M).all(|i| off[i].abs() <= 1e-10 * size).then_some(t)
        });
        // NaN or infinity in J (the point itself was checked above).
        if !(size.is_finite() && jac.iter().all(|v| !v.is_nan())) {
            return None;
        }
        Some(Corrected {
            y,
            jac,
            iterations: 0,
            direction,
            own: true,
        })
    }
}

/// The problem's own point of the curve where coordinate `coordinate` equals `value` (problem
/// units), near `y0`; `None` where it has none ([`Problem::hyperplane_point`]).
pub(crate) fn correct_on_hyperplane<P: Problem<M, N>, const M: usize, const N: usize>(
    chart: &ScaledChart<'_, P, M, N>,
    settings: &Settings,
    stats: &mut Stats,
    y0: &SVector<f64, N>,
    coordinate: usize,
    value: f64,
) -> Option<Corrected<M, N>> {
    let mut border = SVector::<f64, N>::zeros();
    border[coordinate] = 1.0;
    let anchor = SVector::<f64, N>::zeros();
    chart.hyperplane_point(
        settings,
        stats,
        y0,
        &anchor,
        &border,
        value / chart.scale[coordinate],
    )
}

/// Newton from `y0` onto G = 0 ∩ {borderᵀ (y − anchor) = target} (the problem's own point on
/// that hyperplane where it has one).
pub(crate) fn correct<P: Problem<M, N>, const M: usize, const N: usize>(
    chart: &ScaledChart<'_, P, M, N>,
    settings: &Settings,
    stats: &mut Stats,
    y0: SVector<f64, N>,
    anchor: &SVector<f64, N>,
    border: &SVector<f64, N>,
    target: f64,
) -> Result<Corrected<M, N>, CorrectorFailure> {
    if let Some(c) = chart.hyperplane_point(settings, stats, &y0, anchor, border, target) {
        return Ok(c);
    }
    newton(chart, settings, stats, y0, anchor, border, target)
}

/// Newton from `y0` onto G = 0 ∩ {borderᵀ (y − anchor) = target}.
pub(crate) fn newton<P: Problem<M, N>, const M: usize, const N: usize>(
    chart: &ScaledChart<'_, P, M, N>,
    settings: &Settings,
    stats: &mut Stats,
    y0: SVector<f64, N>,
    anchor: &SVector<f64, N>,
    border: &SVector<f64, N>,
    target: f64,
) -> Result<Corrected<M, N>, CorrectorFailure> {
    let mut y = y0;
    let mut last_update = 0.0;
    let mut first_residual = f64::NAN;
    let mut iteration = 0;
    loop {
        let (g, jac) = chart.evaluate(&y, stats);
        let norm = max_abs(g.as_slice());
        if !norm.is_finite() || !max_abs(jac.as_slice()).is_finite() {
            return Err(CorrectorFailure::NonFinite { iteration });
        }
        // The constraint row is linear, so any Newton update satisfies it; a guess accepted
        // without one (iteration 0) must be checked against it too.
        let on_constraint = iteration > 0
            || (target - border.dot(&(y - anchor))).abs() <= settings.newton_tolerance;
        if norm <= settings.newton_tolerance
            && last_update <= settings.newton_step_tolerance
            && on_constraint
        {
            return Ok(Corrected {
                y,
                jac,
                iterations: iteration,
                direction: None,
                own: false,
            });
        }
        if iteration == 0 {
            first_residual = norm.max(settings.newton_tolerance);
        } else if norm > settings.tuning.divergence_factor * first_residual && norm > 1e-6 {
            return Err(CorrectorFailure::Diverged {
                iteration,
                from: first_residual,
                to: norm,
            });
        }
        if iteration == settings.max_newton_iterations {
            return Err(CorrectorFailure::MaxIterations {
                iterations: iteration,
                residual: norm,
            });
        }
        let mut rhs = SVector::<f64, N>::zeros();
        for i in 0..M {
            rhs[i] = -g[i];
        }
        rhs[M] = target - border.dot(&(y - anchor));
        let delta = solve_bordered(&jac, border, &rhs)
            .ok_or(CorrectorFailure::SingularSystem { iteration })?;
        stats.newton_iterations += 1;
        last_update = max_abs(delta.as_slice());
        y += delta;
        iteration += 1;
    }
}

/// Up to two Newton iterations past the tolerance on the same bordered system, while the residual
/// keeps falling: a located event then carries every coordinate to rounding level, small ones
/// included (|G| ≤ tol alone leaves a coordinate of size 1e-6 with only six digits).
pub(crate) fn polish<P: Problem<M, N>, const M: usize, const N: usize>(
    chart: &ScaledChart<'_, P, M, N>,
    stats: &mut Stats,
    y: SVector<f64, N>,
    anchor: &SVector<f64, N>,
    border: &SVector<f64, N>,
    target: f64,
) -> Corrected<M, N> {
    let (mut g, jac) = chart.evaluate(&y, stats);
    let mut best = Corrected {
        y,
        jac,
        iterations: 0,
        direction: None,
        own: false,
    };
    for _ in 0..2 {
        let mut rhs = SVector::<f64, N>::zeros();
        for i in 0..M {
            rhs[i] = -g[i];
        }
        rhs[M] = target - border.dot(&(best.y - anchor));
        let Some(delta) = solve_bordered(&best.jac, border, &rhs) else {
            break;
        };
        if delta.amax() == 0.0 {
            break;
        }
        let y = best.y + delta;
        let (g_new, jac) = chart.evaluate(&y, stats);
        stats.newton_iterations += 1;
        if !(g_new.amax() <= g.amax()) || jac.iter().any(|v| !v.is_finite()) {
            break;
        }
        best = Corrected {
            y,
            jac,
            iterations: best.iterations + 1,
            direction: None,
            own: false,
        };
        g = g_new;
    }
    best
}

/// Newton on the square system [G(y); φ(y)] = 0 from `y0`, φ's gradient from `gradient` where
/// it answers, else by forward differences (exact for a coordinate): the located event to rounding level, whatever the arclength scale
/// of the step that bracketed it. Returns the best point, its residual max-norm (of G and
/// φ together) and whether Newton settled (its update fell to rounding level or stopped
/// improving the residual) before `iterations` ran out; `None` if no point could be evaluated.
// The condition, its gradient and how to difference it are three views of one φ: kept apart so
// that each event kind passes only what it has.
#[allow(clippy::too_many_arguments)]
pub(crate) fn refine<P: Problem<M, N>, const M: usize, const N: usize>(
    chart: &ScaledChart<'_, P, M, N>,
    iterations: usize,
    stats: &mut Stats,
    y0: SVector<f64, N>,
    phi: &dyn Fn(&SVector<f64, N>, &SMatrix<f64, M, N>) -> f64,
    gradient: &dyn Fn(&SVector<f64, N>) -> Option<SVector<f64, N>>,
    coordinate: Option<usize>,
    needs_jacobian: bool,
) -> Option<(Corrected<M, N>, f64, bool)> {
    let sqrt_eps = f64::EPSILON.sqrt();
    let mut y = y0;
    let mut best: Option<(f64, Corrected<M, N>)> = None;
    for iteration in 0..iterations {
        let (g, jac) = chart.evaluate(&y, stats);
        let value = phi(&y, &jac);
        let norm = max_abs(g.as_slice()).max(value.abs());
        if !norm.is_finite() {
            return best.map(|b| (b.1, b.0, false));
        }
        if best.as_ref().is_some_and(|b| norm >= b.0) && iteration > 1 {
            // No longer improving: rounding level reached.
            return best.map(|b| (b.1, b.0, true));
        }
        best = Some((
            norm,
            Corrected {
                y,
                jac,
                iterations: iteration,
                direction: None,
                own: false,
            },
        ));
        if norm == 0.0 {
            return best.map(|b| (b.1, b.0, true));
        }
        let mut a = [[0.0; N]; N];
        let mut rhs = [0.0; N];
        let known = if coordinate.is_none() {
            gradient(&y)
        } else {
            None
        };
        for j in 0..N {
            for i in 0..M {
                a[j][i] = jac[(i, j)];
            }
            a[j][M] = match (coordinate, &known) {
                (Some(k), _) => f64::from(u8::from(j == k)),
                (None, Some(g)) => g[j],
                (None, None) => {
                    // Relative to the coordinate itself: a fold can sit at A ~ 1e-8 of its scale.
                    let h = sqrt_eps * y[j].abs().max(1e-12);
                    let mut up = y;
                    up[j] += h;
                    let jac_up = if needs_jacobian {
                        chart.evaluate(&up, stats).1
                    } else {
                        jac
                    };
                    (phi(&up, &jac_up) - value) / (up[j] - y[j])
                }
            };
        }
        for i in 0..M {
            rhs[i] = -g[i];
        }
        rhs[M] = -value;
        let Some(delta) = lu_solve_arrays(a, rhs) else {
            break;
        };
        // An update below rounding in every coordinate: y is the root to working precision,
        // and another evaluation could not improve it.
        if (0..N).all(|j| delta[j] == 0.0 || delta[j].abs() <= 4.0 * f64::EPSILON * y[j].abs()) {
            return best.map(|b| (b.1, b.0, true));
        }
        stats.newton_iterations += 1;
        for j in 0..N {
            y[j] += delta[j];
        }
    }
    best.map(|b| (b.1, b.0, false))
}
