//! A continuation engine that knows nothing about adhesion: it follows a one-dimensional solution
//! curve of G(x) = 0, G: R^(n+1) → R^n, by pseudo-arclength predictor–corrector, and locates folds
//! (turning points of any coordinate or combination of two) and events (a coordinate crossing a
//! value, an indicator changing sign) on it, on one chart or across the switches between several.
//!
//! - [`Problem`]: the residual, its Jacobian, coordinate names and scales, charts and events;
//!   [`Shortcuts`]: the optional hooks through which a problem does some of the engine's work
//!   faster (a shared evaluation, closed-form folds, its own points on a hyperplane).
//! - [`Tracer`]: the run as a value you step or iterate; [`continuation`] collects a [`Branch`].
//! - [`FoldCurve`]: a fold continued in a second parameter chosen by a [`Lens`].
//!
//! Brent's method and the small LU solves are hand-written, cheaper at these sizes than argmin's
//! Brent and nalgebra's LU (the README's "Speed against error" gives the measurements).

mod branch;
mod brent;
mod corrector;
mod error;
mod fold;
mod linalg;
mod problem;
mod settings;
mod tracer;

pub(crate) use self::{
    branch::hermite_point,
    brent::brent_root,
    fold::{combination_fold_condition, solve_at, split_parameter},
    problem::Solve,
    tracer::{continuation_partial, point_between},
};
pub use self::{
    branch::{Branch, EventSource, EventStatus, LocatedEvent, PathPoint, Start, Termination},
    corrector::Stats,
    error::{ContinuationError, CorrectorFailure, Location, StepFailure},
    fold::{lens, with_parameter, FnLens, FoldCondition, FoldCurve, Lens},
    problem::{
        finite_difference_jacobian, Chart, ChartEntry, Direction, Event, EventAction, EventKind,
        Heading, HyperplanePoint, IndicatorId, Linear, NoIndicator, OneChart, Problem, Shortcuts,
    },
    settings::{CoordinateBound, Record, Settings, Tuning, Watch, WatchKind},
    tracer::{continuation, continuation_with, Checkpoint, Tracer, Visit},
};
