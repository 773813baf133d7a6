//! A continuation engine that knows nothing about adhesion: it follows a one-dimensional solution
//! curve of G(x) = 0, G: R^(n+1) → R^n, by pseudo-arclength predictor–corrector, and locates folds
//! (turning points of any coordinate) and events (a coordinate crossing a value) on it.

mod brent;
mod corrector;
mod error;
mod fold;
mod linalg;
mod palc;
mod problem;
mod settings;

pub use brent::brent_root;
pub use corrector::Stats;
pub use error::{ContinuationError, CorrectorFailure, Location};
pub use fold::{solve_at, FoldCondition, FoldCurve, Parametric};
pub use palc::{
    continuation, continuation_partial, Branch, LocatedEvent, PathPoint, Start, Termination,
};
pub use problem::{
    finite_difference_jacobian, ChartEntry, ChartId, Direction, Event, EventAction, EventKind,
    Heading, Problem,
};
pub use settings::{CoordinateBound, Settings};
