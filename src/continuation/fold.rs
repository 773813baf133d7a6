//! Two-parameter continuation of a fold: the fold of a one-parameter problem, continued in a
//! second parameter p (AUTO's fold continuation; BifurcationKit's minimally augmented fold
//! system). The extended system
//!
//!   F(x, p) = [ G(x; p) ; φ(x; p) ] = 0,   (x, p) ∈ R^(N+1),
//!
//! is itself a curve, traced by the same engine. The parameter is data: a [`Lens`] says how to
//! read it from a problem and how to make the same problem at another value (BifurcationKit's
//! `BifurcationProblem(F, u0, par, lens)`), so a fold can be continued in any parameter a
//! problem has. φ is either the generic fold condition of a coordinate combination cᵀx (cᵀτ = 0
//! ⇔ [J; cᵀ] is singular; φ = det([J; cᵀ])/(∏‖rows of J‖·|c|), a scale-free minimally augmented
//! form for small systems) or one of the problem's own indicator functions. Folds of p on the
//! extended curve are cusps (two folds merge).

use nalgebra::{SMatrix, SVector};

use super::corrector::{correct, polish, ScaledChart, Stats};
use super::error::{ContinuationError, CorrectorFailure, Location};
use super::linalg::{coordinate_fold_condition, fold_condition, lu_solve_arrays};
use super::problem::{
    Chart, Event, EventAction, HyperplanePoint, Linear, NoIndicator, OneChart, Problem, Shortcuts,
    Solve,
};
use super::settings::Settings;

/// A scalar parameter of a problem chosen by a lens: how to read it and how to make the same
/// problem at another value. Setting should be cheap: a fold curve sets it at every evaluation.
pub trait Lens<P> {
    /// The parameter's name in outputs.
    fn name(&self) -> &'static str;
    /// Its value in `problem`.
    fn get(&self, problem: &P) -> f64;
    /// `problem` with the parameter set to `value`.
    fn set(&self, problem: &P, value: f64) -> P;
}

/// A [`Lens`] made of two functions (see [`lens`]).
#[derive(Clone, Copy, Debug)]
pub struct FnLens<G, S> {
    name: &'static str,
    get: G,
    set: S,
}

/// A lens from a getter and a setter.
///
/// ```
/// use pulloff::continuation::{lens, Lens};
///
/// #[derive(Clone, Copy)]
/// struct Pitchfork { imperfection: f64 }
/// let eps = lens("imperfection", |p: &Pitchfork| p.imperfection, |_p: &Pitchfork, v| Pitchfork { imperfection: v });
/// let q = eps.set(&Pitchfork { imperfection: 0.1 }, 0.2);
/// assert_eq!(eps.get(&q), 0.2);
/// ```
pub fn lens<P, G: Fn(&P) -> f64, S: Fn(&P, f64) -> P>(
    name: &'static str,
    get: G,
    set: S,
) -> FnLens<G, S> {
    FnLens { name, get, set }
}

impl<P, G: Fn(&P) -> f64, S: Fn(&P, f64) -> P> Lens<P> for FnLens<G, S> {
    fn name(&self) -> &'static str {
        self.name
    }
    fn get(&self, problem: &P) -> f64 {
        (self.get)(problem)
    }
    fn set(&self, problem: &P, value: f64) -> P {
        (self.set)(problem, value)
    }
}

/// Joins a point x ∈ R^N of a problem and a parameter value p into a point (x, p) of its fold
/// curve.
pub fn with_parameter<const N: usize, const N1: usize>(
    x: &SVector<f64, N>,
    p: f64,
) -> SVector<f64, N1> {
    const { assert!(N1 == N + 1, "a fold curve has one more unknown") };
    SVector::from_fn(|i, _| if i < N { x[i] } else { p })
}

/// Splits a point (x, p) of a fold curve into the problem's point and the parameter.
pub(crate) fn split_parameter<const N: usize, const N1: usize>(
    y: &SVector<f64, N1>,
) -> (SVector<f64, N>, f64) {
    const { assert!(N1 == N + 1, "a fold curve has one more unknown") };
    (SVector::from_fn(|i, _| y[i]), y[N])
}

/// The fold condition of the coordinate combination `l` on the Jacobian `jac` of a problem with
/// coordinate scales `scales`: zero exactly where the rate of `l` along the curve vanishes
/// (det([J; cᵀ]) over the row norms, in scaled coordinates; for one coordinate the M×M minor of
/// J without it). Of natural size 1.
pub(crate) fn combination_fold_condition<const M: usize, const N: usize>(
    jac: &SMatrix<f64, M, N>,
    scales: &SVector<f64, N>,
    l: &Linear,
) -> f64 {
    if l.weights[1] == 0.0 || l.coordinates[0] == l.coordinates[1] {
        // One coordinate: scaling columns does not move the minor's zero.
        return coordinate_fold_condition(jac, l.coordinates[0]);
    }
    let c = SVector::<f64, N>::from_fn(|j, _| {
        let mut w = 0.0;
        for (&k, &wk) in l.coordinates.iter().zip(&l.weights) {
            if k == j {
                w += wk;
            }
        }
        w * scales[j]
    });
    let mut scaled = *jac;
    for col in 0..N {
        for row in 0..M {
            scaled[(row, col)] *= scales[col];
        }
    }
    fold_condition(&scaled, &c)
}

/// What makes a point a fold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FoldCondition<I> {
    /// The rate of this coordinate combination along the tangent vanishes.
    Tangent(Linear),
    /// The problem's indicator function vanishes.
    Indicator(I),
}

impl<I> FoldCondition<I> {
    /// The fold of coordinate `k`.
    pub const fn coordinate(k: usize) -> Self {
        FoldCondition::Tangent(Linear::coordinate(k))
    }
}

/// The curve of folds of `problem` on one chart as the parameter of `lens` varies: coordinates
/// (x, p). It is a [`Problem`] of one more equation and unknown, implemented for problems of
/// 1 to 5 equations, so the engine traces it like any other.
pub struct FoldCurve<'a, P: Problem<M, N>, L, const M: usize, const N: usize> {
    problem: &'a P,
    lens: L,
    chart: P::Chart,
    condition: FoldCondition<P::Indicator>,
    parameter_scale: f64,
    events: Vec<Event<OneChart, NoIndicator>>,
}

impl<'a, P: Problem<M, N>, L: Lens<P>, const M: usize, const N: usize> FoldCurve<'a, P, L, M, N> {
    /// The fold curve of `problem`'s fold `condition` on `chart`, in the parameter of `lens`.
    /// `parameter_scale`: the natural size of p (arclength weight). `ends` are watched on the
    /// fold curve besides the cusp (a fold of p), e.g. the fold leaving the model's domain.
    pub fn new(
        problem: &'a P,
        lens: L,
        chart: P::Chart,
        condition: FoldCondition<P::Indicator>,
        parameter_scale: f64,
        mut ends: Vec<Event<OneChart, NoIndicator>>,
    ) -> Self {
        ends.push(Event::fold("cusp", N, EventAction::Report));
        Self {
            problem,
            lens,
            chart,
            condition,
            parameter_scale,
            events: ends,
        }
    }

    /// The problem at parameter `p`.
    pub(crate) fn at(&self, p: f64) -> P {
        self.lens.set(self.problem, p)
    }

    /// φ(x) for the problem `q` (at some parameter).
    pub(crate) fn condition_value(&self, q: &P, x: &SVector<f64, N>) -> f64 {
        match self.condition {
            FoldCondition::Indicator(id) => q.indicator(self.chart, id, x),
            FoldCondition::Tangent(l) => {
                combination_fold_condition(&q.jacobian(self.chart, x), &q.scales(), &l)
            }
        }
    }

    /// ∂φ/∂x where the problem knows it (an indicator with its
    /// [`Problem::indicator_gradient`]); `None`: the caller differences φ.
    fn condition_gradient(&self, q: &P, x: &SVector<f64, N>) -> Option<SVector<f64, N>> {
        match self.condition {
            FoldCondition::Indicator(id) => q.indicator_gradient(self.chart, id, x),
            FoldCondition::Tangent(_) => None,
        }
    }

    fn location(&self, x: &SVector<f64, N>, p: f64) -> Location {
        Location {
            chart: "fold",
            arclength: 0.0,
            point: self
                .problem
                .coordinate_names()
                .iter()
                .copied()
                .chain(std::iter::once(self.lens.name()))
                .zip(x.iter().copied().chain(std::iter::once(p)))
                .collect(),
        }
    }

    /// The N×N Jacobian of [G; φ] in x at parameter p (φ's gradient by forward differences,
    /// steps relative to the coordinate or its scale) and the residual [G; φ].
    fn fold_system(&self, q: &P, x: &SVector<f64, N>) -> ([[f64; N]; N], [f64; N], f64) {
        const { assert!(N == M + 1, "a curve needs N = M + 1 unknowns") };
        let (g, gx) = q.evaluate(self.chart, x);
        let phi = self.condition_value(q, x);
        let scales = q.scales();
        let sqrt_eps = f64::EPSILON.sqrt();
        let gradient = self.condition_gradient(q, x);
        let mut a = [[0.0; N]; N];
        let mut r = [0.0; N];
        for j in 0..N {
            for i in 0..M {
                a[j][i] = gx[(i, j)];
            }
            a[j][M] = match &gradient {
                Some(g) => g[j],
                None => {
                    let h = sqrt_eps * x[j].abs().max(scales[j]);
                    let mut up = *x;
                    up[j] += h;
                    (self.condition_value(q, &up) - phi) / (up[j] - x[j])
                }
            };
        }
        for i in 0..M {
            r[i] = g[i];
        }
        r[M] = phi;
        let norm = g.amax().max(phi.abs());
        (a, r, norm)
    }

    /// The fold at the fixed parameter `p`: the problem's own [`Shortcuts::fold_point`] where it
    /// has one, else Newton on the N×N system [G(x; p); φ(x; p)] = 0 (the minimally augmented
    /// fold system) from `guess`. Converges when |G|, |φ| ≤
    /// `newton_tolerance` and the update has reached rounding level; fails after
    /// `max_newton_iterations + tuning.fold_extra_iterations` iterations.
    pub fn fold_at(
        &self,
        guess: &SVector<f64, N>,
        p: f64,
        settings: &Settings,
        stats: &mut Stats,
    ) -> Result<SVector<f64, N>, ContinuationError> {
        let q = self.at(p);
        if let Some(x) = q.fold_point(self.chart, self.condition, guess) {
            if x.iter().all(|v| v.is_finite()) {
                stats.residual_evaluations += 1;
                return Ok(x);
            }
        }
        let scales = q.scales();
        let mut x = *guess;
        let fail = |failure: CorrectorFailure, x: &SVector<f64, N>| ContinuationError::FoldFailed {
            failure,
            location: self.location(x, p),
        };
        let mut last_update = f64::INFINITY;
        let max = settings.max_newton_iterations + settings.tuning.fold_extra_iterations;
        for iteration in 0..=max {
            let (a, r, norm) = self.fold_system(&q, &x);
            stats.residual_evaluations += 1;
            stats.jacobian_evaluations += 1;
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
            let rhs = r.map(|v| -v);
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

    /// dx/dp along the fold curve at a fold x of parameter p: implicit differentiation of
    /// [G; φ](x, p) = 0, one linear solve of the fold system's Jacobian against −∂ₚ[G; φ]
    /// (the problem's own partials where [`Problem::parameter_partials`] knows them, else
    /// Richardson-extrapolated central differences in p through the lens). `None` where the
    /// fold system is singular (a cusp).
    pub(crate) fn parameter_derivative(
        &self,
        x: &SVector<f64, N>,
        p: f64,
    ) -> Option<SVector<f64, N>> {
        let q = self.at(p);
        let (a, _, _) = self.fold_system(&q, x);
        if let Some((gp, phip)) =
            q.parameter_partials(self.chart, self.lens.name(), self.condition, x)
        {
            let mut rhs = [0.0; N];
            for i in 0..M {
                rhs[i] = -gp[i];
            }
            rhs[M] = -phip;
            return lu_solve_arrays(a, rhs).map(SVector::from);
        }
        // ∂E/∂p by central differences at steps h and h/2 combined by Richardson: the error
        // falls from ε^(2/3) (one central difference) to about ε^(4/5), step h = ε^(1/5).
        let h = f64::EPSILON.powf(0.2) * p.abs().max(self.parameter_scale);
        let central = |h: f64| {
            let (up, down) = (self.at(p + h), self.at(p - h));
            let width = (p + h) - (p - h);
            let (gu, gd) = (up.residual(self.chart, x), down.residual(self.chart, x));
            let mut d = [0.0; N];
            for i in 0..M {
                d[i] = (gu[i] - gd[i]) / width;
            }
            d[M] = (self.condition_value(&up, x) - self.condition_value(&down, x)) / width;
            d
        };
        let (coarse, fine) = (central(h), central(0.5 * h));
        let rhs: [f64; N] = std::array::from_fn(|i| -(4.0 * fine[i] - coarse[i]) / 3.0);
        lu_solve_arrays(a, rhs).map(SVector::from)
    }

    fn extended_residual<const M1: usize, const N1: usize>(
        &self,
        y: &SVector<f64, N1>,
    ) -> SVector<f64, M1> {
        const { assert!(N1 == N + 1 && M1 == M + 1, "one more equation and unknown") };
        let (x, p) = split_parameter(y);
        let q = self.at(p);
        let g = q.residual(self.chart, &x);
        let phi = self.condition_value(&q, &x);
        SVector::from_fn(|i, _| if i < M { g[i] } else { phi })
    }

    fn extended_jacobian<const M1: usize, const N1: usize>(
        &self,
        y: &SVector<f64, N1>,
    ) -> SMatrix<f64, M1, N1> {
        self.extended_evaluate(y).1
    }

    /// [G; φ] and its Jacobian in (x, p) together, from one problem at p: ∂/∂p from the
    /// problem's [`Problem::parameter_partials`] where it has them, else central differences
    /// through the lens; φ's gradient in x from the problem where it knows it, else central
    /// differences.
    fn extended_evaluate<const M1: usize, const N1: usize>(
        &self,
        y: &SVector<f64, N1>,
    ) -> (SVector<f64, M1>, SMatrix<f64, M1, N1>) {
        const { assert!(N1 == N + 1 && M1 == M + 1, "one more equation and unknown") };
        let (x, p) = split_parameter(y);
        let q = self.at(p);
        let (g, gx) = q.evaluate(self.chart, &x);
        let phi = match self.condition {
            FoldCondition::Indicator(id) => q
                .indicator_from_jacobian(self.chart, id, &x, &gx)
                .unwrap_or_else(|| q.indicator(self.chart, id, &x)),
            FoldCondition::Tangent(l) => combination_fold_condition(&gx, &q.scales(), &l),
        };
        let cbrt_eps = f64::EPSILON.cbrt();
        let (gp, phip) =
            match q.parameter_partials(self.chart, self.lens.name(), self.condition, &x) {
                Some(partials) => partials,
                None => {
                    let hp = cbrt_eps * p.abs().max(self.parameter_scale);
                    let (qu, qd) = (self.at(p + hp), self.at(p - hp));
                    let width = (p + hp) - (p - hp);
                    (
                        (qu.residual(self.chart, &x) - qd.residual(self.chart, &x)) / width,
                        (self.condition_value(&qu, &x) - self.condition_value(&qd, &x)) / width,
                    )
                }
            };
        let scales = q.scales();
        let mut out = SMatrix::<f64, M1, N1>::zeros();
        for i in 0..M {
            for j in 0..N {
                out[(i, j)] = gx[(i, j)];
            }
            out[(i, N)] = gp[i];
        }
        let gradient = self.condition_gradient(&q, &x);
        for j in 0..N {
            out[(M, j)] = match &gradient {
                Some(g) => g[j],
                None => {
                    let h = cbrt_eps * x[j].abs().max(scales[j]);
                    let (mut up, mut down) = (x, x);
                    up[j] += h;
                    down[j] -= h;
                    (self.condition_value(&q, &up) - self.condition_value(&q, &down))
                        / (up[j] - down[j])
                }
            };
        }
        out[(M, N)] = phip;
        let residual = SVector::from_fn(|i, _| if i < M { g[i] } else { phi });
        (residual, out)
    }

    /// The fold curve's point on the hyperplane nᵀ(x, p) = `offset` near `guess`, from the
    /// problem's own fold points ([`Problem::fold_point`]): every x(p) it gives is a fold to
    /// rounding, so only p is solved for, by the secant method on f(p) = nᵀ(x(p), p) − offset
    /// from the guess's p.
    /// The curve's direction (dx/dp, 1) comes from the Jacobian at the point. `None` where the
    /// problem has no fold point there or the secant does not settle (the engine then corrects
    /// by Newton).
    fn extended_hyperplane_point<const M1: usize, const N1: usize>(
        &self,
        normal: &SVector<f64, N1>,
        offset: f64,
        guess: &SVector<f64, N1>,
    ) -> Option<HyperplanePoint<M1, N1>> {
        const { assert!(N1 == N + 1 && M1 == M + 1, "one more equation and unknown") };
        let (x_guess, mut p) = split_parameter::<N, N1>(guess);
        let (nx, np) = split_parameter::<N, N1>(normal);
        let fold = |p: f64| {
            let x = self
                .at(p)
                .fold_point(self.chart, self.condition, &x_guess)?;
            x.iter().all(|v| v.is_finite()).then_some(x)
        };
        let value = |x: &SVector<f64, N>, p: f64| nx.dot(x) + np * p - offset;
        let mut x = fold(p)?;
        let mut f = value(&x, p);
        // The first slope: a pseudo-arclength hyperplane's normal is the last tangent τ over the
        // scales, along which f' = 1/(τ_p s_p) = 1/(n_p s_p²) (the secant corrects the change of
        // tangent over the step); p = const has slope n_p; other hyperplanes ask for dx/dp.
        let sp = self.parameter_scale;
        let mut slope = if nx.iter().all(|v| *v == 0.0) {
            np
        } else if np != 0.0 {
            1.0 / (np * sp * sp)
        } else {
            let d = self.parameter_derivative(&x, p)?;
            nx.dot(&d) + np
        };
        let size = p.abs().max(self.parameter_scale);
        let mut settled = f == 0.0;
        for _ in 0..16 {
            if settled {
                break;
            }
            if !(slope.is_finite() && slope != 0.0) {
                return None;
            }
            let step = -f / slope;
            let p_new = p + step;
            if p_new == p {
                break;
            }
            let x_new = fold(p_new)?;
            let f_new = value(&x_new, p_new);
            slope = (f_new - f) / (p_new - p);
            // Superlinear: after a step this small the point is on the hyperplane to rounding.
            settled = step.abs() <= 1e-10 * size || f_new == 0.0;
            (x, p, f) = (x_new, p_new, f_new);
        }
        if !settled {
            return None;
        }
        let y = with_parameter::<N, N1>(&x, p);
        let (residual, jacobian) = self.extended_evaluate::<M1, N1>(&y);
        // J (dx, 1) = 0: [∂G/∂x; ∂φ/∂x] dx = −[∂G/∂p; ∂φ/∂p].
        let mut a = [[0.0; N]; N];
        let mut rhs = [0.0; N];
        for (j, col) in a.iter_mut().enumerate() {
            for (i, v) in col.iter_mut().enumerate() {
                *v = jacobian[(i, j)];
            }
        }
        for (i, r) in rhs.iter_mut().enumerate() {
            *r = -jacobian[(i, N)];
        }
        let direction = lu_solve_arrays(a, rhs).map(|dx| with_parameter(&SVector::from(dx), 1.0));
        Some(HyperplanePoint {
            x: y,
            residual,
            jacobian,
            direction,
        })
    }

    fn extended_names<const N1: usize>(&self) -> [&'static str; N1] {
        let inner = self.problem.coordinate_names();
        std::array::from_fn(|i| if i < N { inner[i] } else { self.lens.name() })
    }

    fn extended_scales<const N1: usize>(&self) -> SVector<f64, N1> {
        with_parameter(&self.problem.scales(), self.parameter_scale)
    }
}

macro_rules! fold_curve_problem {
    ($m:literal, $n:literal, $m1:literal, $n1:literal) => {
        impl<P: Problem<$m, $n>, L: Lens<P>> Problem<$m1, $n1> for FoldCurve<'_, P, L, $m, $n> {
            type Chart = OneChart;
            type Indicator = NoIndicator;
            fn coordinate_names(&self) -> [&'static str; $n1] {
                self.extended_names()
            }
            fn residual(&self, _: OneChart, y: &SVector<f64, $n1>) -> SVector<f64, $m1> {
                self.extended_residual(y)
            }
            fn jacobian(&self, _: OneChart, y: &SVector<f64, $n1>) -> SMatrix<f64, $m1, $n1> {
                self.extended_jacobian(y)
            }
            fn scales(&self) -> SVector<f64, $n1> {
                self.extended_scales()
            }
            fn events(&self, _: OneChart) -> &[Event<OneChart, NoIndicator>] {
                &self.events
            }
            fn shortcuts(&self) -> Option<&dyn Shortcuts<$m1, $n1, OneChart, NoIndicator>> {
                Some(self)
            }
        }

        impl<P: Problem<$m, $n>, L: Lens<P>> Shortcuts<$m1, $n1, OneChart, NoIndicator>
            for FoldCurve<'_, P, L, $m, $n>
        {
            fn evaluate(
                &self,
                _: OneChart,
                y: &SVector<f64, $n1>,
            ) -> Option<(SVector<f64, $m1>, SMatrix<f64, $m1, $n1>)> {
                Some(self.extended_evaluate(y))
            }
            fn hyperplane_point(
                &self,
                _: OneChart,
                normal: &SVector<f64, $n1>,
                offset: f64,
                guess: &SVector<f64, $n1>,
            ) -> Option<HyperplanePoint<$m1, $n1>> {
                self.extended_hyperplane_point(normal, offset, guess)
            }
        }
    };
}

fold_curve_problem!(1, 2, 2, 3);
fold_curve_problem!(2, 3, 3, 4);
fold_curve_problem!(3, 4, 4, 5);
fold_curve_problem!(4, 5, 5, 6);
fold_curve_problem!(5, 6, 6, 7);

/// Newton onto the curve of `problem` with coordinate `coordinate` held at `value`, from `guess`
/// (natural-parameter correction, then polished): the point of a traced curve at a requested
/// parameter value.
pub(crate) fn solve_at<P: Problem<M, N>, const M: usize, const N: usize>(
    problem: &P,
    chart: P::Chart,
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
                chart: chart.name(),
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
    #[derive(Clone, Copy)]
    struct Cusp {
        p: f64,
    }

    impl Problem<1, 2> for Cusp {
        type Chart = OneChart;
        type Indicator = NoIndicator;
        fn coordinate_names(&self) -> [&'static str; 2] {
            ["x", "lambda"]
        }
        fn residual(&self, _: OneChart, x: &SVector<f64, 2>) -> SVector<f64, 1> {
            vector![x[0].powi(3) - self.p * x[0] - x[1]]
        }
        fn jacobian(&self, _: OneChart, x: &SVector<f64, 2>) -> SMatrix<f64, 1, 2> {
            matrix![3.0 * x[0] * x[0] - self.p, -1.0]
        }
    }

    /// The cusp problem with its folds in closed form (x = ±√(p/3) for p > 0).
    #[derive(Clone, Copy)]
    struct ClosedCusp {
        p: f64,
    }

    impl Problem<1, 2> for ClosedCusp {
        type Chart = OneChart;
        type Indicator = NoIndicator;
        fn coordinate_names(&self) -> [&'static str; 2] {
            ["x", "lambda"]
        }
        fn residual(&self, _: OneChart, x: &SVector<f64, 2>) -> SVector<f64, 1> {
            Cusp { p: self.p }.residual(OneChart, x)
        }
        fn jacobian(&self, _: OneChart, x: &SVector<f64, 2>) -> SMatrix<f64, 1, 2> {
            Cusp { p: self.p }.jacobian(OneChart, x)
        }
        fn shortcuts(&self) -> Option<&dyn Shortcuts<1, 2, OneChart, NoIndicator>> {
            Some(self)
        }
    }

    impl Shortcuts<1, 2, OneChart, NoIndicator> for ClosedCusp {
        fn fold_point(
            &self,
            _: OneChart,
            condition: FoldCondition<NoIndicator>,
            guess: &SVector<f64, 2>,
        ) -> Option<SVector<f64, 2>> {
            if condition != FoldCondition::coordinate(1) || !(self.p > 0.0) {
                return None;
            }
            let x = (self.p / 3.0).sqrt().copysign(guess[0]);
            Some(vector![x, x * x * x - self.p * x])
        }
    }

    /// A fold curve whose problem has its folds in closed form is traced from them alone (no
    /// Newton iteration), every point a fold to rounding, its tangent (dx/dp, 1).
    #[test]
    fn a_fold_curve_of_closed_form_folds_needs_no_newton() {
        let problem = ClosedCusp { p: 1.0 };
        let p_lens = lens(
            "p",
            |c: &ClosedCusp| c.p,
            |_: &ClosedCusp, p| ClosedCusp { p },
        );
        let curve = FoldCurve::new(
            &problem,
            p_lens,
            OneChart,
            FoldCondition::coordinate(1),
            1.0,
            vec![],
        );
        let x0 = (1.0f64 / 3.0).sqrt();
        let start = Start {
            chart: OneChart,
            point: vector![x0, x0.powi(3) - x0, 1.0],
            fixed: 2,
            heading: Heading::decreasing(2),
        };
        let settings = Settings {
            max_arclength: 0.8,
            ..Settings::default()
        };
        let b = continuation(&curve, &start, &settings).unwrap();
        assert!(b.points.len() > 3);
        assert_eq!(b.stats.newton_iterations, 0, "{:?}", b.stats);
        for pt in &b.points {
            let (x, lambda, p) = (pt.x[0], pt.x[1], pt.x[2]);
            assert!(
                (3.0 * x * x - p).abs() <= 4.0 * f64::EPSILON * p,
                "on the fold: {}",
                pt.x
            );
            let exact = -(2.0 / 3.0) * (p / 3.0).sqrt() * p;
            assert!(
                (lambda - exact).abs() <= 4.0 * f64::EPSILON,
                "{lambda} vs {exact}"
            );
            // Along (dx/dp, dλ/dp, 1) = (1/(2√(3p)), −√(p/3), 1) (∂G/∂p differenced through
            // the lens: to about 1e-10).
            let t = pt.tangent / pt.tangent[2];
            assert!((t[0] - 1.0 / (2.0 * (3.0 * p).sqrt())).abs() < 1e-8, "{t}");
            assert!((t[1] + (p / 3.0).sqrt()).abs() < 1e-8, "{t}");
        }
    }

    #[test]
    fn the_fold_curve_of_the_cusp_is_traced_and_its_cusp_found() {
        let problem = Cusp { p: 1.0 };
        let p_lens = lens("p", |c: &Cusp| c.p, |_: &Cusp, p| Cusp { p });
        let curve = FoldCurve::new(
            &problem,
            p_lens,
            OneChart,
            FoldCondition::coordinate(1),
            1.0,
            vec![],
        );
        let x0 = (1.0f64 / 3.0).sqrt();
        let start = Start {
            chart: OneChart,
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
        // A point at a requested parameter value, and the fold there at fixed p.
        let mut stats = Stats::default();
        let y = solve_at(
            &curve,
            OneChart,
            &b.points[3].x,
            2,
            0.5,
            &settings,
            &mut stats,
        )
        .unwrap();
        assert!((y[0] - (0.5f64 / 3.0).sqrt()).abs() < 1e-12, "{y}");
        let (x, _) = split_parameter::<2, 3>(&y);
        let f = curve.fold_at(&x, 0.5, &settings, &mut stats).unwrap();
        assert!((f[0] - (0.5f64 / 3.0).sqrt()).abs() < 1e-15, "{f}");
        // dλ/dp along the fold: λ = −(2/3)(p/3)^(1/2) p → dλ/dp = −(p/3)^(1/2); dx/dp = 1/(2√(3p)).
        let d = curve.parameter_derivative(&f, 0.5).unwrap();
        assert!((d[1] + (0.5f64 / 3.0).sqrt()).abs() < 1e-8, "{d}");
        assert!((d[0] - 1.0 / (2.0 * 1.5f64.sqrt())).abs() < 1e-8, "{d}");
    }
}
