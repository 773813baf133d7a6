//! What the engine continues: a residual G: R^N → R^M with N = M + 1, its Jacobian, the names of
//! its coordinates, and optionally several charts (smooth pieces) joined by events.

use std::fmt::Debug;

use nalgebra::{SMatrix, SVector};

use super::fold::FoldCondition;

/// The charts of a problem: its smooth pieces, each with its own residual and events. A problem
/// with one smooth piece uses [`OneChart`]; a problem with several defines an enum, so that a
/// chart id can never be out of range.
pub trait Chart: Copy + Eq + Debug + 'static {
    /// The chart's name in messages and outputs.
    fn name(self) -> &'static str;
}

/// The only chart of a problem with one smooth piece.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct OneChart;

impl Chart for OneChart {
    fn name(self) -> &'static str {
        "curve"
    }
}

/// The indicator functions of a problem (see [`Problem::indicator`]): an enum of the problem's
/// own, or [`NoIndicator`] for a problem that has none.
pub trait IndicatorId: Copy + Eq + Debug + 'static {}

/// No indicator functions: this type has no values, so an indicator event cannot be written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum NoIndicator {}

impl IndicatorId for NoIndicator {}

/// A linear combination `c₀·x[i₀] + c₁·x[i₁]` of two coordinates (problem units), such as the
/// piezo position Z = δ + F/k of a spring-loaded sphere. A single coordinate is
/// `Linear::coordinate`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linear {
    /// The two coordinate indices.
    pub coordinates: [usize; 2],
    /// Their weights.
    pub weights: [f64; 2],
}

impl Linear {
    /// The coordinate `k` alone.
    pub(crate) const fn coordinate(k: usize) -> Self {
        Self {
            coordinates: [k, k],
            weights: [1.0, 0.0],
        }
    }

    /// `x[a] + weight·x[b]`.
    pub const fn plus(a: usize, b: usize, weight: f64) -> Self {
        Self {
            coordinates: [a, b],
            weights: [1.0, weight],
        }
    }

    /// Whether every coordinate index is below `n`.
    pub(crate) fn fits(&self, n: usize) -> bool {
        self.coordinates.iter().all(|&c| c < n)
    }
}

/// What is watched along the curve between two accepted points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EventKind<I> {
    /// Turning point of a coordinate or of a linear combination of two: its rate along the
    /// tangent changes sign.
    Fold(Linear),
    /// A coordinate crosses a value.
    Crossing {
        /// The coordinate's index.
        coordinate: usize,
        /// The value it crosses (problem units).
        value: f64,
    },
    /// A function of the point, the problem's [`Problem::indicator`] `I`, changes sign: for
    /// turning points that a single tangent component does not describe (for example "F turns
    /// where a > 0", which must not count the turn every path of a sphere has at a = 0: a model
    /// can write dF/dδ along its branch as a function of the point).
    Indicator(I),
}

/// What the engine does once an event is located.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventAction<C> {
    /// Record it and go on.
    Report,
    /// Record it and end the branch there.
    Terminate,
    /// Record it, end the current chart there and continue on another from the located point.
    SwitchChart(C),
}

/// Which way the watched value must cross zero for an event to count (as in ODE solvers' event
/// directions).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// Any sign change.
    Either,
    /// From positive to negative.
    Falling,
    /// From negative to positive.
    Rising,
}

impl Direction {
    /// Whether a change from `before` to `after` (of different signs, or `after` zero) counts.
    pub(crate) fn admits(self, before: f64) -> bool {
        match self {
            Direction::Either => true,
            Direction::Falling => before > 0.0,
            Direction::Rising => before < 0.0,
        }
    }
}

/// A named event of one chart.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event<C, I> {
    /// Its name in results ("C", "H", …).
    pub name: &'static str,
    /// What is watched.
    pub kind: EventKind<I>,
    /// What happens once it is located.
    pub action: EventAction<C>,
    /// Which sign changes count.
    pub direction: Direction,
}

impl<C, I> Event<C, I> {
    /// The fold of coordinate `coordinate`.
    pub const fn fold(name: &'static str, coordinate: usize, action: EventAction<C>) -> Self {
        Self {
            name,
            kind: EventKind::Fold(Linear::coordinate(coordinate)),
            action,
            direction: Direction::Either,
        }
    }

    /// A sign change of the problem's indicator `id`.
    pub const fn indicator(name: &'static str, id: I, action: EventAction<C>) -> Self {
        Self {
            name,
            kind: EventKind::Indicator(id),
            action,
            direction: Direction::Either,
        }
    }

    /// Coordinate `coordinate` crossing `value`.
    pub const fn crossing(
        name: &'static str,
        coordinate: usize,
        value: f64,
        action: EventAction<C>,
    ) -> Self {
        Self {
            name,
            kind: EventKind::Crossing { coordinate, value },
            action,
            direction: Direction::Either,
        }
    }

    /// The same event, counted only when its value crosses zero in `direction`.
    pub(crate) const fn crossing_only(self, direction: Direction) -> Self
    where
        C: Copy,
        I: Copy,
    {
        Self { direction, ..self }
    }
}

/// Which way to go along a coordinate: used to orient the first tangent of a chart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Heading {
    /// The coordinate's index.
    pub coordinate: usize,
    /// Whether it should grow along the first tangent.
    pub increasing: bool,
}

impl Heading {
    /// Go where `coordinate` grows.
    pub const fn increasing(coordinate: usize) -> Self {
        Self {
            coordinate,
            increasing: true,
        }
    }
    /// Go where `coordinate` falls.
    pub const fn decreasing(coordinate: usize) -> Self {
        Self {
            coordinate,
            increasing: false,
        }
    }
}

/// Where a chart switch lands: the start point on the new chart and, where the tangents of the two
/// charts can be orthogonal (a right-angle corner), which way to go on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChartEntry<const N: usize> {
    /// The first guess of the new chart's first point (corrected there with the heading's
    /// coordinate, or the old tangent, held).
    pub point: SVector<f64, N>,
    /// Which way to go on the new chart; `None`: along the old tangent.
    pub heading: Option<Heading>,
}

/// A one-dimensional solution curve G(x) = 0 with G: R^N → R^M, N = M + 1.
///
/// Coordinates are in the problem's own units; [`Problem::scales`] gives their natural sizes so
/// that arclength weighs them alike.
///
/// ```
/// use pulloff::continuation::{NoIndicator, OneChart, Problem};
/// use pulloff::nalgebra::{matrix, vector, SMatrix, SVector};
///
/// /// The unit circle x² + y² = 1.
/// struct Circle;
///
/// impl Problem<1, 2> for Circle {
///     type Chart = OneChart;
///     type Indicator = NoIndicator;
///     fn coordinate_names(&self) -> [&'static str; 2] {
///         ["x", "y"]
///     }
///     fn residual(&self, _: OneChart, v: &SVector<f64, 2>) -> SVector<f64, 1> {
///         vector![v[0] * v[0] + v[1] * v[1] - 1.0]
///     }
///     fn jacobian(&self, _: OneChart, v: &SVector<f64, 2>) -> SMatrix<f64, 1, 2> {
///         matrix![2.0 * v[0], 2.0 * v[1]]
///     }
/// }
/// assert_eq!(Circle.residual(OneChart, &vector![0.6, 0.8])[0], 0.0);
/// ```
pub trait Problem<const M: usize, const N: usize> {
    /// The problem's charts ([`OneChart`] for one smooth piece).
    type Chart: Chart;
    /// The problem's indicator functions ([`NoIndicator`] if it has none).
    type Indicator: IndicatorId;

    /// Names of the N coordinates, in order (used in messages and outputs).
    fn coordinate_names(&self) -> [&'static str; N];

    /// G(x) on `chart`.
    fn residual(&self, chart: Self::Chart, x: &SVector<f64, N>) -> SVector<f64, M>;

    /// dG/dx on `chart`; the default is a central finite difference of [`Problem::residual`].
    fn jacobian(&self, chart: Self::Chart, x: &SVector<f64, N>) -> SMatrix<f64, M, N> {
        finite_difference_jacobian(|y| self.residual(chart, y), x, &self.scales())
    }

    /// Natural size of each coordinate: the engine works in x / scale.
    fn scales(&self) -> SVector<f64, N> {
        SVector::repeat(1.0)
    }

    /// Events watched on `chart`.
    fn events(&self, _chart: Self::Chart) -> &[Event<Self::Chart, Self::Indicator>] {
        &[]
    }

    /// Indicator function `id` on `chart` at `x`; its sign changes mark an
    /// [`EventKind::Indicator`] event. Located events are refined by Newton on [G; indicator],
    /// so it should be smooth and of natural size 1 near its zero.
    fn indicator(&self, _chart: Self::Chart, _id: Self::Indicator, _x: &SVector<f64, N>) -> f64 {
        0.0
    }

    /// The problem's [`Shortcuts`], if it has any: `Some(self)` from a problem that implements
    /// that trait too; `None` (the default) has the engine compute everything from
    /// [`Problem::residual`], [`Problem::jacobian`] and [`Problem::indicator`].
    fn shortcuts(&self) -> Option<&dyn Shortcuts<M, N, Self::Chart, Self::Indicator>> {
        None
    }

    /// Maps a located switching event on chart `from` to the start point on chart `to`.
    fn enter_chart(
        &self,
        _from: Self::Chart,
        _to: Self::Chart,
        x: &SVector<f64, N>,
    ) -> ChartEntry<N> {
        ChartEntry {
            point: *x,
            heading: None,
        }
    }
}

/// The optional speed hooks of a [`Problem`]: work a problem can do faster or more exactly than
/// the engine's general methods (shared work between G and dG/dx, closed-form folds, its own
/// solutions on a hyperplane, parameter partials). Every hook may answer `None` (the default),
/// and the engine then does the general thing; a problem opts in by implementing this trait and
/// returning `Some(self)` from [`Problem::shortcuts`]. `C` and `I` are the problem's chart and
/// indicator types.
pub trait Shortcuts<const M: usize, const N: usize, C, I> {
    /// G and dG/dx together, where the problem shares work between them (a gap function with its
    /// partials); `None` (the default) has the engine call the residual and the Jacobian.
    fn evaluate(
        &self,
        _chart: C,
        _x: &SVector<f64, N>,
    ) -> Option<(SVector<f64, M>, SMatrix<f64, M, N>)> {
        None
    }

    /// The gradient of indicator `id` at `x` (problem units), where the problem knows it; `None`
    /// (the default) lets the engine difference it.
    fn indicator_gradient(
        &self,
        _chart: C,
        _id: I,
        _x: &SVector<f64, N>,
    ) -> Option<SVector<f64, N>> {
        None
    }

    /// The problem's own solution of the fold `condition` on `chart` (a closed form, or a solve
    /// built on one), to rounding level, near `guess` where it has several; `None` (the
    /// default) lets the engine solve the fold system by Newton
    /// ([`FoldCurve::fold_at`](super::FoldCurve::fold_at) asks this first).
    fn fold_point(
        &self,
        _chart: C,
        _condition: FoldCondition<I>,
        _guess: &SVector<f64, N>,
    ) -> Option<SVector<f64, N>> {
        None
    }

    /// The point of `chart`'s curve on the hyperplane `normal`ᵀx = `offset` (problem units)
    /// nearest `guess`, with G and dG/dx there as [`Shortcuts::evaluate`] gives them (and the
    /// curve's direction, if known), where the problem can solve for it itself: a chart it
    /// knows in closed form or in a parametrisation of its own. The engine asks this before
    /// each Newton correction (a step's predictor, a crossing, a chart's first point) and takes
    /// the answer if G is within the Newton tolerance there and the point on the hyperplane;
    /// `None` (the default) lets it correct by Newton.
    fn hyperplane_point(
        &self,
        _chart: C,
        _normal: &SVector<f64, N>,
        _offset: f64,
        _guess: &SVector<f64, N>,
    ) -> Option<HyperplanePoint<M, N>> {
        None
    }

    /// Whether [`Shortcuts::hyperplane_point`] finds the points of `chart` on a hyperplane near
    /// its guess as a rule (a chart the problem knows in closed form): where it answers `None`
    /// to a step's first predictor the step most likely reaches past the chart's end, and it is
    /// shortened before Newton is tried (Newton corrects the shorter steps' predictors where the
    /// problem answers `None` again). `false` (the default): Newton from the first predictor.
    fn hyperplane_complete(&self, _chart: C) -> bool {
        false
    }

    /// Indicator `id` at `x` read off the Jacobian `jacobian` there (problem units), where the
    /// problem can (its indicator a function of dG/dx, as a slope along the curve is); `None`
    /// (the default) has the engine call [`Problem::indicator`]. It must agree with that to
    /// rounding.
    fn indicator_from_jacobian(
        &self,
        _chart: C,
        _id: I,
        _x: &SVector<f64, N>,
        _jacobian: &SMatrix<f64, M, N>,
    ) -> Option<f64> {
        None
    }

    /// ∂G/∂p and ∂φ/∂p at `x` on `chart`, where p is the parameter a lens named `parameter`
    /// sets (see [`Lens::name`](super::Lens::name)) and φ the fold `condition`, where the
    /// problem knows them; `None` (the default) has a fold curve difference them through the
    /// lens.
    fn parameter_partials(
        &self,
        _chart: C,
        _parameter: &'static str,
        _condition: FoldCondition<I>,
        _x: &SVector<f64, N>,
    ) -> Option<(SVector<f64, M>, f64)> {
        None
    }
}

/// The engine's view of a problem: its [`Shortcuts`] where it has them, the general computation
/// where not. Implemented for every problem.
pub(crate) trait Solve<const M: usize, const N: usize>: Problem<M, N> {
    /// G and dG/dx.
    fn evaluate(
        &self,
        chart: Self::Chart,
        x: &SVector<f64, N>,
    ) -> (SVector<f64, M>, SMatrix<f64, M, N>) {
        match self.shortcuts().and_then(|s| s.evaluate(chart, x)) {
            Some(gj) => gj,
            None => (self.residual(chart, x), self.jacobian(chart, x)),
        }
    }
    /// [`Shortcuts::indicator_gradient`].
    fn indicator_gradient(
        &self,
        chart: Self::Chart,
        id: Self::Indicator,
        x: &SVector<f64, N>,
    ) -> Option<SVector<f64, N>> {
        self.shortcuts()?.indicator_gradient(chart, id, x)
    }
    /// [`Shortcuts::fold_point`].
    fn fold_point(
        &self,
        chart: Self::Chart,
        condition: FoldCondition<Self::Indicator>,
        guess: &SVector<f64, N>,
    ) -> Option<SVector<f64, N>> {
        self.shortcuts()?.fold_point(chart, condition, guess)
    }
    /// [`Shortcuts::hyperplane_point`].
    fn hyperplane_point(
        &self,
        chart: Self::Chart,
        normal: &SVector<f64, N>,
        offset: f64,
        guess: &SVector<f64, N>,
    ) -> Option<HyperplanePoint<M, N>> {
        self.shortcuts()?
            .hyperplane_point(chart, normal, offset, guess)
    }
    /// [`Shortcuts::hyperplane_complete`].
    fn hyperplane_complete(&self, chart: Self::Chart) -> bool {
        self.shortcuts()
            .is_some_and(|s| s.hyperplane_complete(chart))
    }
    /// [`Shortcuts::indicator_from_jacobian`].
    fn indicator_from_jacobian(
        &self,
        chart: Self::Chart,
        id: Self::Indicator,
        x: &SVector<f64, N>,
        jacobian: &SMatrix<f64, M, N>,
    ) -> Option<f64> {
        self.shortcuts()?
            .indicator_from_jacobian(chart, id, x, jacobian)
    }
    /// [`Shortcuts::parameter_partials`].
    fn parameter_partials(
        &self,
        chart: Self::Chart,
        parameter: &'static str,
        condition: FoldCondition<Self::Indicator>,
        x: &SVector<f64, N>,
    ) -> Option<(SVector<f64, M>, f64)> {
        self.shortcuts()?
            .parameter_partials(chart, parameter, condition, x)
    }
}

impl<P: Problem<M, N> + ?Sized, const M: usize, const N: usize> Solve<M, N> for P {}

/// A point a problem found on a hyperplane itself ([`Shortcuts::hyperplane_point`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HyperplanePoint<const M: usize, const N: usize> {
    /// The point (problem units).
    pub x: SVector<f64, N>,
    /// G there.
    pub residual: SVector<f64, M>,
    /// dG/dx there.
    pub jacobian: SMatrix<f64, M, N>,
    /// dx along the curve there, of any length and either orientation, where the problem
    /// knows it (the engine then solves nothing for the tangent; it checks J·direction ≈ 0).
    pub direction: Option<SVector<f64, N>>,
}

/// Central-difference Jacobian of `f` at `x`, steps relative to `scale` (error O(h²) ≈ 1e-11).
pub fn finite_difference_jacobian<const M: usize, const N: usize>(
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, M>,
    x: &SVector<f64, N>,
    scale: &SVector<f64, N>,
) -> SMatrix<f64, M, N> {
    let mut jac = SMatrix::<f64, M, N>::zeros();
    let cbrt_eps = f64::EPSILON.cbrt();
    for j in 0..N {
        let h = cbrt_eps * x[j].abs().max(scale[j].abs()).max(f64::MIN_POSITIVE);
        let mut xp = *x;
        let mut xm = *x;
        xp[j] += h;
        xm[j] -= h;
        let step = xp[j] - xm[j];
        jac.set_column(j, &((f(&xp) - f(&xm)) / step));
    }
    jac
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{matrix, vector};

    #[test]
    fn finite_difference_matches_analytic_jacobian() {
        let f = |x: &SVector<f64, 3>| vector![x[0] * x[1] - x[2].sin(), x[0].exp() + x[2] * x[2]];
        let x: SVector<f64, 3> = vector![0.3, -1.2, 0.7];
        let exact = matrix![
            x[1], x[0], -x[2].cos();
            x[0].exp(), 0.0, 2.0 * x[2]
        ];
        let fd = finite_difference_jacobian(f, &x, &SVector::repeat(1.0));
        assert!((fd - exact).amax() < 1e-9, "{fd} vs {exact}");
    }

    #[test]
    fn a_linear_combination_weighs_two_coordinates() {
        let x = vector![2.0, -1.0, 5.0];
        let apply =
            |l: Linear| l.weights[0] * x[l.coordinates[0]] + l.weights[1] * x[l.coordinates[1]];
        assert_eq!(apply(Linear::coordinate(2)), 5.0);
        assert_eq!(apply(Linear::plus(2, 0, 0.5)), 6.0);
        assert!(!Linear::plus(3, 0, 1.0).fits(3));
    }
}
