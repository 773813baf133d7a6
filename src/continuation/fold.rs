//! Two-parameter continuation of a fold: the fold of a one-parameter problem, continued in a
//! second parameter p (AUTO's fold continuation; BifurcationKit's minimally augmented fold
//! system). The extended system
//!
//!   F(x, p) = [ G(x, p) ; φ(x, p) ] = 0,   (x, p) ∈ R^(N+1),
//!
//! is itself a curve, traced by the same engine. φ is either the generic fold condition of a
//! coordinate k (the tangent's k-component vanishes ⇔ the Jacobian without column k is singular;
//! φ = det(J₋ₖ)/∏‖rows of J‖, a scale-free minimally augmented form for small systems) or a model's
//! own indicator function. Folds of p on the extended curve are cusps (two folds merge).

use nalgebra::{SMatrix, SVector};

use super::corrector::{correct, polish, ScaledChart, Stats};
use super::error::{ContinuationError, CorrectorFailure, Location};
use super::linalg::{fold_condition, lu_solve_arrays};
use super::problem::{finite_difference_jacobian, ChartId, Event, EventAction, Problem};
use super::settings::Settings;

/// A problem with a second, scalar parameter p.
pub trait Parametric<const M: usize, const N: usize>: Problem<M, N> {
    /// Name of p in outputs.
    fn parameter_name(&self) -> &'static str;

    /// G(x) at parameter p.
    fn residual_at(&self, chart: ChartId, x: &SVector<f64, N>, p: f64) -> SVector<f64, M>;

    /// dG/dx at parameter p; central differences by default.
    fn jacobian_at(&self, chart: ChartId, x: &SVector<f64, N>, p: f64) -> SMatrix<f64, M, N> {
        finite_difference_jacobian(|y| self.residual_at(chart, y, p), x, &self.scales())
    }

    /// G and dG/dx at parameter p together (models sharing work between them override it).
    fn evaluate_at(
        &self,
        chart: ChartId,
        x: &SVector<f64, N>,
        p: f64,
    ) -> (SVector<f64, M>, SMatrix<f64, M, N>) {
        (self.residual_at(chart, x, p), self.jacobian_at(chart, x, p))
    }

    /// The problem's indicator `id` at parameter p (see [`Problem::indicator`]; the tangent is
    /// not available on a fold curve, so indicators used here must depend on x only).
    fn indicator_at(&self, _chart: ChartId, _id: usize, _x: &SVector<f64, N>, _p: f64) -> f64 {
        0.0
    }
}

/// What makes a point a fold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FoldCondition {
    /// The tangent component of this coordinate vanishes.
    Tangent { coordinate: usize },
    /// The problem's indicator function vanishes.
    Indicator { id: usize },
}

/// The curve of folds of `problem` on `chart` as p varies: coordinates (x, p), N1 = N + 1 and
/// M1 = M + 1 (written out because const generic arithmetic is not stable).
pub struct FoldCurve<'a, P, const M: usize, const N: usize, const M1: usize, const N1: usize> {
    problem: &'a P,
    chart: ChartId,
    condition: FoldCondition,
    parameter_scale: f64,
    names: [&'static str; N1],
    events: Vec<Event>,
}

impl<'a, P: Parametric<M, N>, const M: usize, const N: usize, const M1: usize, const N1: usize>
    FoldCurve<'a, P, M, N, M1, N1>
{
    /// `parameter_scale`: the natural size of p (arclength weight). `events` are watched on the
    /// fold curve besides the cusp (a fold of p), e.g. the fold leaving the model's domain.
    pub fn new(
        problem: &'a P,
        chart: ChartId,
        condition: FoldCondition,
        parameter_scale: f64,
        mut events: Vec<Event>,
    ) -> Self {
        const {
            assert!(
                N1 == N + 1 && M1 == M + 1,
                "a fold curve has one more equation and unknown"
            )
        };
        let inner = problem.coordinate_names();
        let names = std::array::from_fn(|i| {
            if i < N {
                inner[i]
            } else {
                problem.parameter_name()
            }
        });
        events.push(Event::fold("cusp", N, EventAction::Report));
        Self {
            problem,
            chart,
            condition,
            parameter_scale,
            names,
            events,
        }
    }

    fn split(y: &SVector<f64, N1>) -> (SVector<f64, N>, f64) {
        (SVector::from_fn(|i, _| y[i]), y[N])
    }

    /// Joins a point of the problem and a parameter value.
    pub fn join(x: &SVector<f64, N>, p: f64) -> SVector<f64, N1> {
        SVector::from_fn(|i, _| if i < N { x[i] } else { p })
    }

    /// φ(x, p).
    pub fn condition_value(&self, x: &SVector<f64, N>, p: f64) -> f64 {
        match self.condition {
            FoldCondition::Indicator { id } => self.problem.indicator_at(self.chart, id, x, p),
            FoldCondition::Tangent { coordinate } => {
                fold_condition(&self.problem.jacobian_at(self.chart, x, p), coordinate)
            }
        }
    }
}

impl<P: Parametric<M, N>, const M: usize, const N: usize, const M1: usize, const N1: usize>
    FoldCurve<'_, P, M, N, M1, N1>
{
    /// The fold at the fixed parameter `p`, by Newton on the N×N system [G(x, p); φ(x, p)] = 0
    /// (the minimally augmented fold system) from `guess`, with φ's gradient by central
    /// differences. Converges when |G|, |φ| ≤ `newton_tolerance` and the update has reached
    /// rounding level; fails after `max_newton_iterations` + 4 iterations.
    pub fn solve_fixed(
        &self,
        guess: &SVector<f64, N>,
        p: f64,
        settings: &Settings,
        stats: &mut Stats,
    ) -> Result<SVector<f64, N>, ContinuationError> {
        const {
            assert!(
                N1 == N + 1 && M1 == M + 1,
                "a fold curve has one more equation and unknown"
            )
        };
        let scales = self.problem.scales();
        let sqrt_eps = f64::EPSILON.sqrt();
        let mut x = *guess;
        let fail =
            |failure: CorrectorFailure, x: &SVector<f64, N>| ContinuationError::StartFailed {
                failure,
                location: Location {
                    chart: "fold",
                    arclength: 0.0,
                    point: self
                        .names
                        .iter()
                        .copied()
                        .zip(x.iter().copied().chain(std::iter::once(p)))
                        .collect(),
                },
            };
        let mut last_update = f64::INFINITY;
        let max = settings.max_newton_iterations + 4;
        for iteration in 0..=max {
            let (g, gx) = self.problem.evaluate_at(self.chart, &x, p);
            let phi = self.condition_value(&x, p);
            stats.residual_evaluations += 1;
            stats.jacobian_evaluations += 1;
            let norm = g.amax().max(phi.abs());
            if !norm.is_finite() {
                return Err(fail(CorrectorFailure::NonFinite { iteration }, &x));
            }
            let update_small = last_update <= 64.0 * f64::EPSILON;
            if norm <= settings.newton_tolerance
                && (update_small || last_update <= settings.newton_tolerance)
            {
                return Ok(x);
            }
            if iteration == max {
                return Err(fail(
                    CorrectorFailure::MaxIterations {
                        iterations: iteration,
                        residual: norm,
                    },
                    &x,
                ));
            }
            let mut a = [[0.0; N]; N];
            let mut rhs = [0.0; N];
            // φ's gradient by forward differences: its O(√ε) error only slows the last Newton
            // step a little, and the answer is set by the residuals, not by the Jacobian.
            for j in 0..N {
                for i in 0..M {
                    a[j][i] = gx[(i, j)];
                }
                let h = sqrt_eps * x[j].abs().max(scales[j]);
                let mut up = x;
                up[j] += h;
                a[j][M] = (self.condition_value(&up, p) - phi) / (up[j] - x[j]);
            }
            for i in 0..M {
                rhs[i] = -g[i];
            }
            rhs[M] = -phi;
            let delta = lu_solve_arrays(a, rhs)
                .ok_or_else(|| fail(CorrectorFailure::SingularSystem { iteration }, &x))?;
            stats.newton_iterations += 1;
            last_update = (0..N)
                .map(|j| (delta[j] / scales[j]).abs())
                .fold(0.0, f64::max);
            for j in 0..N {
                x[j] += delta[j];
            }
        }
        Err(fail(
            CorrectorFailure::MaxIterations {
                iterations: max,
                residual: f64::NAN,
            },
            &x,
        ))
    }
}

impl<P: Parametric<M, N>, const M: usize, const N: usize, const M1: usize, const N1: usize>
    Problem<M1, N1> for FoldCurve<'_, P, M, N, M1, N1>
{
    fn coordinate_names(&self) -> [&'static str; N1] {
        self.names
    }

    fn chart_names(&self) -> &[&'static str] {
        &["fold curve"]
    }

    fn residual(&self, _: ChartId, y: &SVector<f64, N1>) -> SVector<f64, M1> {
        let (x, p) = Self::split(y);
        let g = self.problem.residual_at(self.chart, &x, p);
        let phi = self.condition_value(&x, p);
        SVector::from_fn(|i, _| if i < M { g[i] } else { phi })
    }

    fn jacobian(&self, _: ChartId, y: &SVector<f64, N1>) -> SMatrix<f64, M1, N1> {
        let (x, p) = Self::split(y);
        let gx = self.problem.jacobian_at(self.chart, &x, p);
        let scales = self.problem.scales();
        let cbrt_eps = f64::EPSILON.cbrt();
        let hp = cbrt_eps * p.abs().max(self.parameter_scale);
        let gp = (self.problem.residual_at(self.chart, &x, p + hp)
            - self.problem.residual_at(self.chart, &x, p - hp))
            / (2.0 * hp);
        let mut out = SMatrix::<f64, M1, N1>::zeros();
        for i in 0..M {
            for j in 0..N {
                out[(i, j)] = gx[(i, j)];
            }
            out[(i, N)] = gp[i];
        }
        for j in 0..N1 {
            let h = if j < N {
                cbrt_eps * y[j].abs().max(scales[j])
            } else {
                hp
            };
            let (mut up, mut down) = (*y, *y);
            up[j] += h;
            down[j] -= h;
            let (xu, pu) = Self::split(&up);
            let (xd, pd) = Self::split(&down);
            out[(M, j)] =
                (self.condition_value(&xu, pu) - self.condition_value(&xd, pd)) / (up[j] - down[j]);
        }
        out
    }

    fn scales(&self) -> SVector<f64, N1> {
        let s = self.problem.scales();
        Self::join(&s, self.parameter_scale)
    }

    fn events(&self, _: ChartId) -> &[Event] {
        &self.events
    }
}

/// Newton onto the curve of `problem` with coordinate `coordinate` held at `value`, from `guess`
/// (natural-parameter correction, then polished): the point of a traced curve at a requested
/// parameter value.
pub fn solve_at<P: Problem<M, N>, const M: usize, const N: usize>(
    problem: &P,
    chart: ChartId,
    guess: &SVector<f64, N>,
    coordinate: usize,
    value: f64,
    settings: &Settings,
    stats: &mut Stats,
) -> Result<SVector<f64, N>, ContinuationError> {
    let scale = problem.scales();
    let sc = ScaledChart {
        problem,
        chart,
        scale,
    };
    let mut y0 = guess.component_div(&scale);
    y0[coordinate] = value / scale[coordinate];
    let mut border = SVector::<f64, N>::zeros();
    border[coordinate] = 1.0;
    let c = correct(&sc, settings, stats, y0, &y0, &border, 0.0).map_err(|failure| {
        ContinuationError::StartFailed {
            failure,
            location: Location {
                chart: problem.chart_names().get(chart).copied().unwrap_or("?"),
                arclength: 0.0,
                point: problem
                    .coordinate_names()
                    .iter()
                    .copied()
                    .zip(guess.iter().copied())
                    .collect(),
            },
        }
    })?;
    let p = polish(&sc, stats, c.y, &y0, &border, 0.0);
    Ok(p.y.component_mul(&scale))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::continuation::{continuation, Heading, Start};
    use nalgebra::{matrix, vector};

    /// x³ − p x − λ = 0 in (x, λ), p the second parameter: folds of λ at x = ±√(p/3), so the
    /// fold curve is λ = ∓(2/3)√(p/3)·p, and the two branches meet in a cusp at p = 0.
    struct Cusp {
        p: f64,
    }

    impl Problem<1, 2> for Cusp {
        fn coordinate_names(&self) -> [&'static str; 2] {
            ["x", "lambda"]
        }
        fn residual(&self, c: ChartId, x: &SVector<f64, 2>) -> SVector<f64, 1> {
            self.residual_at(c, x, self.p)
        }
    }

    impl Parametric<1, 2> for Cusp {
        fn parameter_name(&self) -> &'static str {
            "p"
        }
        fn residual_at(&self, _: ChartId, x: &SVector<f64, 2>, p: f64) -> SVector<f64, 1> {
            vector![x[0].powi(3) - p * x[0] - x[1]]
        }
        fn jacobian_at(&self, _: ChartId, x: &SVector<f64, 2>, p: f64) -> SMatrix<f64, 1, 2> {
            matrix![3.0 * x[0] * x[0] - p, -1.0]
        }
    }

    #[test]
    fn the_fold_curve_of_the_cusp_is_traced_and_its_cusp_found() {
        let problem = Cusp { p: 1.0 };
        let curve: FoldCurve<'_, Cusp, 1, 2, 2, 3> = FoldCurve::new(
            &problem,
            0,
            FoldCondition::Tangent { coordinate: 1 },
            1.0,
            vec![],
        );
        let x0 = (1.0f64 / 3.0).sqrt();
        let start = Start {
            chart: 0,
            point: vector![x0, x0.powi(3) - x0, 1.0],
            fixed: 2,
            heading: Heading::decreasing(2),
        };
        let settings = Settings {
            max_arclength: 4.0,
            ..Settings::default()
        };
        let b = continuation(&curve, &start, &settings).unwrap();
        for pt in &b.points {
            let (x, p) = (pt.x[0], pt.x[2]);
            assert!((3.0 * x * x - p).abs() < 1e-10, "on the fold: {}", pt.x);
        }
        let cusp: Vec<_> = b.events_named("cusp").collect();
        assert_eq!(cusp.len(), 1);
        assert!(
            cusp[0].x[2].abs() < 1e-10 && cusp[0].x[0].abs() < 1e-5,
            "{}",
            cusp[0].x
        );
        // And a point at a requested parameter value.
        let mut stats = Stats::default();
        let y = solve_at(&curve, 0, &b.points[3].x, 2, 0.5, &settings, &mut stats).unwrap();
        assert!((y[0] - (0.5f64 / 3.0).sqrt()).abs() < 1e-12, "{y}");
    }
}
