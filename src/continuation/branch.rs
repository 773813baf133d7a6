//! What a run produces: accepted points, located events, why it ended, and dense output along
//! the stored points.

use nalgebra::SVector;

use super::corrector::Stats;
use super::problem::{Chart, EventAction, EventKind};
use super::settings::WatchKind;

/// Where a branch starts: an approximate point, the coordinate held fixed while it is corrected
/// onto the curve, and which way to go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Start<C, const N: usize> {
    /// The chart the start lies on.
    pub chart: C,
    /// An approximate point (problem units).
    pub point: SVector<f64, N>,
    /// The coordinate held at its value while the point is corrected onto the curve.
    pub fixed: usize,
    /// Which way to go.
    pub heading: super::problem::Heading,
}

/// An accepted point of a branch (problem units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint<C, const N: usize> {
    /// Scaled arclength from the start.
    pub arclength: f64,
    /// The chart it lies on.
    pub chart: C,
    /// Its coordinates (problem units).
    pub x: SVector<f64, N>,
    /// dx/ds, the rate of each coordinate along the branch per unit of scaled arclength.
    pub tangent: SVector<f64, N>,
}

/// How well a located event is located.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EventStatus {
    /// Newton on [G; condition] = 0 converged: the event is at rounding level.
    Converged,
    /// The refinement failed: the point is the best corrected point of a bracket in scaled
    /// arclength [from, to] of width about `event_tolerance`, on the curve but the condition
    /// only as small as the bracket makes it.
    Bracketed {
        /// Arclength where the bracket starts.
        from: f64,
        /// Arclength where it ends.
        to: f64,
    },
    /// The watched rate changed sign across a chart switch (a corner of the curve): the event
    /// is the switch point itself.
    AtSwitch,
}

/// Which event was located: one of the problem's, a coordinate bound, or a caller's watch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EventSource<C, I> {
    /// An event of [`Problem::events`](super::Problem::events).
    Problem {
        /// What was watched.
        kind: EventKind<I>,
        /// What the engine did.
        action: EventAction<C>,
    },
    /// A [`CoordinateBound`](super::CoordinateBound) of the settings (it ends the branch).
    Bound {
        /// The bound's index in [`Settings::bounds`](super::Settings::bounds).
        index: usize,
    },
    /// A [`Watch`](super::Watch) of the settings.
    Watch {
        /// The watch's index in [`Settings::watches`](super::Settings::watches).
        index: usize,
        /// What was watched.
        kind: WatchKind,
    },
}

/// A located event or fold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocatedEvent<C, I, const N: usize> {
    /// The event's name.
    pub name: &'static str,
    /// Which event it is.
    pub source: EventSource<C, I>,
    /// The chart it lies on.
    pub chart: C,
    /// Scaled arclength from the start.
    pub arclength: f64,
    /// The point (problem units).
    pub x: SVector<f64, N>,
    /// dx/ds there (problem units per scaled arclength).
    pub tangent: SVector<f64, N>,
    /// How well it is located.
    pub status: EventStatus,
}

impl<C: Chart, I, const N: usize> LocatedEvent<C, I, N> {
    /// The event as a path point.
    pub(crate) fn point(&self) -> PathPoint<C, N> {
        PathPoint {
            arclength: self.arclength,
            chart: self.chart,
            x: self.x,
            tangent: self.tangent,
        }
    }
}

/// Why a branch ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Termination {
    /// A terminal event was located (its name).
    Event(&'static str),
    /// `max_steps` accepted steps were taken.
    MaxSteps,
    /// `max_arclength` was reached.
    MaxArclength,
    /// The caller stopped it (an observer).
    Stopped,
    /// The run failed after the last stored point (see
    /// `continuation_partial`).
    Failed,
}

/// A traced branch.
#[derive(Clone, Debug, PartialEq)]
pub struct Branch<C, I, const N: usize> {
    /// The start point, corrected onto the curve (kept even when points are not).
    pub start: PathPoint<C, N>,
    /// Accepted points and located events in arclength order (empty with
    /// [`Record::EventsOnly`](super::Record::EventsOnly)).
    pub points: Vec<PathPoint<C, N>>,
    /// The located events, in arclength order.
    pub events: Vec<LocatedEvent<C, I, N>>,
    /// Why it ended.
    pub termination: Termination,
    /// Work counters.
    pub stats: Stats,
}

impl<C: Chart, I, const N: usize> Branch<C, I, N> {
    /// The located events called `name`, in order.
    pub fn events_named<'a>(
        &'a self,
        name: &'a str,
    ) -> impl Iterator<Item = &'a LocatedEvent<C, I, N>> + 'a {
        self.events.iter().filter(move |e| e.name == name)
    }
}

/// The cubic Hermite interpolant of two points of one chart at arclength `s` between them
/// (dense output not corrected onto the curve; see [`point_between`](super::point_between)).
pub(crate) fn hermite_point<C: Chart, const N: usize>(
    a: &PathPoint<C, N>,
    b: &PathPoint<C, N>,
    s: f64,
) -> PathPoint<C, N> {
    let h = b.arclength - a.arclength;
    if h <= 0.0 {
        return *a;
    }
    let t = (s - a.arclength) / h;
    let (t2, t3) = (t * t, t * t * t);
    let x = a.x * (2.0 * t3 - 3.0 * t2 + 1.0)
        + a.tangent * (h * (t3 - 2.0 * t2 + t))
        + b.x * (-2.0 * t3 + 3.0 * t2)
        + b.tangent * (h * (t3 - t2));
    let tangent = (a.x - b.x) * ((6.0 * t2 - 6.0 * t) / h)
        + a.tangent * (3.0 * t2 - 4.0 * t + 1.0)
        + b.tangent * (3.0 * t2 - 2.0 * t);
    PathPoint {
        arclength: s,
        chart: a.chart,
        x,
        tangent,
    }
}
