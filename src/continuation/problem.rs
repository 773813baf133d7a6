//! What the engine continues: a residual G: R^N → R^M with N = M + 1, its Jacobian, the names of
//! its coordinates, and optionally several charts (smooth pieces) joined by events.

use nalgebra::{SMatrix, SVector};

/// Index of a chart of a [`Problem`]; a problem with one smooth piece has only chart 0.
pub type ChartId = usize;

/// What is watched along the curve between two accepted points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EventKind {
    /// Turning point of a coordinate: its tangent component changes sign.
    Fold { coordinate: usize },
    /// A coordinate crosses a value.
    Crossing { coordinate: usize, value: f64 },
    /// A function of the point, [`Problem::indicator`] number `id`, changes sign: for turning
    /// points that a single tangent component does not describe (for example "F turns where
    /// a > 0", which must not count the turn every path of a sphere has at a = 0: a model can
    /// write dF/dδ along its branch as a function of the point).
    Indicator { id: usize },
}

/// What the engine does once an event is located.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventAction {
    /// Record it and go on.
    Report,
    /// Record it and end the branch there.
    Terminate,
    /// Record it, end the current chart there and continue on another from the located point.
    SwitchChart(ChartId),
}

/// A named event of one chart.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event {
    pub name: &'static str,
    pub kind: EventKind,
    pub action: EventAction,
    /// Which sign changes count (as in ODE solvers' event directions).
    pub direction: Direction,
}

/// Which way the watched value must cross zero for an event to count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    Either,
    /// From positive to negative.
    Falling,
    /// From negative to positive.
    Rising,
}

impl Event {
    pub const fn fold(name: &'static str, coordinate: usize, action: EventAction) -> Self {
        Self {
            name,
            kind: EventKind::Fold { coordinate },
            action,
            direction: Direction::Either,
        }
    }

    pub const fn indicator(name: &'static str, id: usize, action: EventAction) -> Self {
        Self {
            name,
            kind: EventKind::Indicator { id },
            action,
            direction: Direction::Either,
        }
    }

    /// The same event, counted only when its value crosses zero in `direction`.
    pub const fn crossing_only(self, direction: Direction) -> Self {
        Self { direction, ..self }
    }

    pub const fn crossing(
        name: &'static str,
        coordinate: usize,
        value: f64,
        action: EventAction,
    ) -> Self {
        Self {
            name,
            kind: EventKind::Crossing { coordinate, value },
            action,
            direction: Direction::Either,
        }
    }
}

/// Which way to go along a coordinate: used to orient the first tangent of a chart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Heading {
    pub coordinate: usize,
    pub increasing: bool,
}

impl Heading {
    pub const fn increasing(coordinate: usize) -> Self {
        Self {
            coordinate,
            increasing: true,
        }
    }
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
    pub point: SVector<f64, N>,
    pub heading: Option<Heading>,
}

/// A one-dimensional solution curve G(x) = 0 with G: R^N → R^M, N = M + 1.
///
/// Coordinates are in the problem's own units; [`Problem::scales`] gives their natural sizes so
/// that arclength weighs them alike.
pub trait Problem<const M: usize, const N: usize> {
    /// Names of the N coordinates, in order (used in messages and outputs).
    fn coordinate_names(&self) -> [&'static str; N];

    /// Names of the charts; the default is one chart.
    fn chart_names(&self) -> &[&'static str] {
        &["curve"]
    }

    /// G(x) on `chart`.
    fn residual(&self, chart: ChartId, x: &SVector<f64, N>) -> SVector<f64, M>;

    /// dG/dx on `chart`; the default is a central finite difference of [`Problem::residual`].
    fn jacobian(&self, chart: ChartId, x: &SVector<f64, N>) -> SMatrix<f64, M, N> {
        finite_difference_jacobian(|y| self.residual(chart, y), x, &self.scales())
    }

    /// G and dG/dx together: models that share work between them (a gap function with its
    /// partials) override this; the engine calls only this one.
    fn evaluate(
        &self,
        chart: ChartId,
        x: &SVector<f64, N>,
    ) -> (SVector<f64, M>, SMatrix<f64, M, N>) {
        (self.residual(chart, x), self.jacobian(chart, x))
    }

    /// Natural size of each coordinate: the engine works in x / scale.
    fn scales(&self) -> SVector<f64, N> {
        SVector::repeat(1.0)
    }

    /// Events watched on `chart`.
    fn events(&self, _chart: ChartId) -> &[Event] {
        &[]
    }

    /// Indicator function `id` of `chart` at `x`; its sign changes mark an
    /// [`EventKind::Indicator`] event. Located events are refined by Newton on [G; indicator],
    /// so it should be smooth and of natural size 1 near its zero.
    fn indicator(&self, _chart: ChartId, _id: usize, _x: &SVector<f64, N>) -> f64 {
        0.0
    }

    /// Maps a located switching event on chart `from` to the start point on chart `to`.
    fn enter_chart(&self, _from: ChartId, _to: ChartId, x: &SVector<f64, N>) -> ChartEntry<N> {
        ChartEntry {
            point: *x,
            heading: None,
        }
    }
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
}
