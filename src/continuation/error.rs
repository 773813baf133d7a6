//! Typed failures of the engine: what failed, where on the curve, and why.

use thiserror::Error;

/// Why one Newton correction failed.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum CorrectorFailure {
    /// Too many iterations.
    #[error("Newton did not converge in {iterations} iterations (residual {residual:.3e})")]
    MaxIterations {
        /// Iterations made.
        iterations: usize,
        /// The residual's max-norm at the end.
        residual: f64,
    },
    /// The residual grew by more than `tuning.divergence_factor`.
    #[error(
        "Newton diverged at iteration {iteration} (residual grew from {from:.3e} to {to:.3e})"
    )]
    Diverged {
        /// The Newton iteration at which the residual grew.
        iteration: usize,
        /// The first residual.
        from: f64,
        /// The residual it grew to.
        to: f64,
    },
    /// A zero or non-finite pivot.
    #[error("the bordered system is singular at iteration {iteration}")]
    SingularSystem {
        /// The Newton iteration whose bordered system had a zero or non-finite pivot.
        iteration: usize,
    },
    /// The problem returned NaN or an infinity.
    #[error("non-finite residual or Jacobian at iteration {iteration}")]
    NonFinite {
        /// The Newton iteration at which G or dG/dx was not finite.
        iteration: usize,
    },
}

/// Why a step was rejected (the last reason is reported when the step size collapses).
#[derive(Clone, Debug, Error, PartialEq)]
pub enum StepFailure {
    /// The corrector failed.
    #[error("{0}")]
    Corrector(#[from] CorrectorFailure),
    /// The corrector landed far from its predictor: on another part of the curve.
    #[error(
        "the corrector moved {moved:.3e} from the predictor, more than max_corrector_drift x the \
         step {step:.3e} (a jump to another part of the curve)"
    )]
    Drift {
        /// How far it moved (scaled).
        moved: f64,
        /// The step (scaled arclength).
        step: f64,
    },
    /// The problem, which solves its chart on a hyperplane itself
    /// ([`Shortcuts::hyperplane_complete`](super::Shortcuts::hyperplane_complete)), has no point on
    /// the step's.
    #[error("no point of the chart on the step's hyperplane")]
    NoPoint,
    /// No tangent at the corrected point.
    #[error("singular bordered system for the tangent")]
    NoTangent,
    /// The tangent turned too far.
    #[error("tangent turned {angle:.3} rad > max_angle")]
    Angle {
        /// The angle (radians).
        angle: f64,
    },
    /// An event inside the step could not be located.
    #[error("locating event '{event}' failed: {failure}")]
    Event {
        /// The event's name.
        event: &'static str,
        /// Why the corrector could not converge onto the event's zero.
        failure: CorrectorFailure,
    },
    /// An event's value looks like it crossed zero twice inside the step.
    #[error("event '{event}' may change sign twice inside the step")]
    TwoRoots {
        /// The event's name.
        event: &'static str,
    },
}

/// Where on the curve something happened: chart, scaled arclength and the last good point.
#[derive(Clone, Debug, PartialEq)]
pub struct Location {
    /// The chart's name.
    pub chart: &'static str,
    /// Scaled arclength from the start.
    pub arclength: f64,
    /// Coordinates (problem units), each with its name.
    pub point: Vec<(&'static str, f64)>,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "chart '{}', arclength {:.6e}, at (",
            self.chart, self.arclength
        )?;
        for (i, (name, value)) in self.point.iter().enumerate() {
            if i > 0 {
                write!(f, ", ")?;
            }
            write!(f, "{name} = {value:.9e}")?;
        }
        write!(f, ")")
    }
}

/// A failed continuation run.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ContinuationError {
    /// A setting (or the problem's scales, or a bound) is out of range.
    #[error("invalid continuation setting {field} = {value}: allowed {allowed}")]
    InvalidSetting {
        /// The setting's name (`ds_min`, `bounds`, `start.fixed`, …).
        field: &'static str,
        /// Its value as given, formatted for the message.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// The start could not be corrected onto the curve.
    #[error("the start point did not converge onto the curve: {failure}; {location}")]
    StartFailed {
        /// Why Newton from the start guess failed.
        failure: CorrectorFailure,
        /// The uncorrected start guess: its chart, arclength and coordinates.
        location: Location,
    },
    /// Newton on a fold's system [G; φ] = 0 at a fixed parameter did not converge.
    #[error("the fold system did not converge: {failure}; {location}")]
    FoldFailed {
        /// Why Newton on the fold system failed.
        failure: CorrectorFailure,
        /// Where: the last iterate, with the parameter as the last coordinate.
        location: Location,
    },
    /// The Jacobian is rank-deficient at a point where a tangent is needed.
    #[error("no tangent at {location}: the Jacobian is rank-deficient there (a branch point?)")]
    NoTangent {
        /// The corrected point whose Jacobian has no null vector.
        location: Location,
    },
    /// Steps were halved below `ds_min`.
    #[error(
        "step size collapsed below ds_min = {ds_min:.3e} after {halvings} halvings; last good point: {location}; last failure: {failure}"
    )]
    StepCollapsed {
        /// The `ds_min` setting (scaled arclength) the step fell below.
        ds_min: f64,
        /// Halvings in a row.
        halvings: usize,
        /// The last reason for a rejection.
        failure: StepFailure,
        /// The last good point.
        location: Location,
    },
    /// A chart switch could not be oriented.
    #[error(
        "chart switch at event '{event}' is ambiguous: the new chart's tangent is orthogonal to the old one and no heading was given; {location}"
    )]
    AmbiguousSwitch {
        /// The switching event.
        event: &'static str,
        /// The corrected point on the new chart where the tangent could not be oriented.
        location: Location,
    },
}
