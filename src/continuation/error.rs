//! Typed failures of the engine: what failed, where on the curve, and why.

use thiserror::Error;

/// Why one Newton correction failed.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum CorrectorFailure {
    #[error("Newton did not converge in {iterations} iterations (residual {residual:.3e})")]
    MaxIterations { iterations: usize, residual: f64 },
    #[error(
        "Newton diverged at iteration {iteration} (residual grew from {from:.3e} to {to:.3e})"
    )]
    Diverged {
        iteration: usize,
        from: f64,
        to: f64,
    },
    #[error("the bordered system is singular at iteration {iteration}")]
    SingularSystem { iteration: usize },
    #[error("non-finite residual or Jacobian at iteration {iteration}")]
    NonFinite { iteration: usize },
}

/// Where on the curve something happened: chart, scaled arclength and the last good point.
#[derive(Clone, Debug, PartialEq)]
pub struct Location {
    pub chart: &'static str,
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
    #[error("invalid continuation setting {field} = {value}: allowed {allowed}")]
    InvalidSetting {
        field: &'static str,
        value: String,
        allowed: String,
    },
    #[error("the start point did not converge onto the curve: {failure}; {location}")]
    StartFailed {
        failure: CorrectorFailure,
        location: Location,
    },
    #[error("no tangent at {location}: the Jacobian is rank-deficient there (a branch point?)")]
    NoTangent { location: Location },
    #[error(
        "step size collapsed below ds_min = {ds_min:.3e} after {halvings} halvings; last good point: {location}; last failure: {failure}"
    )]
    StepCollapsed {
        ds_min: f64,
        halvings: usize,
        failure: String,
        location: Location,
    },
    #[error("locating event '{event}' failed: {failure}; bracket starts at {location}")]
    EventLocation {
        event: &'static str,
        failure: CorrectorFailure,
        location: Location,
    },
    #[error(
        "chart switch at event '{event}' is ambiguous: the new chart's tangent is orthogonal to the old one and no heading was given; {location}"
    )]
    AmbiguousSwitch {
        event: &'static str,
        location: Location,
    },
}
