//! Settings of the predictor–corrector, named as a BifurcationKit (`ContinuationPar`) or AUTO user
//! expects. Step sizes and tolerances are in scaled coordinates (x / scale).

use super::error::ContinuationError;
use super::problem::{Direction, Linear};

/// A box constraint on one coordinate (problem units): the branch ends, located, where it
/// leaves [min, max] (BifurcationKit's `p_min`/`p_max`, for any coordinate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoordinateBound {
    /// The coordinate's index.
    pub coordinate: usize,
    /// Lower end (problem units).
    pub min: f64,
    /// Upper end (problem units).
    pub max: f64,
}

/// What a watch looks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WatchKind {
    /// A turning point of a linear combination of coordinates (say the piezo position
    /// Z = δ + F/k of a spring-loaded sphere), located on a chart or at the switch between two
    /// charts where its rate changes sign across the corner.
    Fold(Linear),
    /// A coordinate crossing a value (problem units).
    Crossing {
        /// The coordinate's index.
        coordinate: usize,
        /// The value it crosses (problem units).
        value: f64,
    },
}

/// An event the caller adds to every chart of a run (the problem's own events come from
/// [`Problem::events`](super::Problem::events)); reported as a located event whose `watch` is
/// this watch's index in [`Settings::watches`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Watch {
    /// Its name in located events.
    pub name: &'static str,
    /// What is watched.
    pub kind: WatchKind,
    /// Whether the branch ends there.
    pub terminate: bool,
    /// Which sign changes count.
    pub direction: Direction,
}

/// What a run keeps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Record {
    /// Every accepted point, with the located events in arclength order (a path).
    #[default]
    Points,
    /// The start and the located events only (pull-off values: no point is stored).
    EventsOnly,
}

/// Settings of one continuation run: what a user sets (the step sizes, Newton's tolerances and
/// iterations, the largest angle, the event tolerance, the largest number of steps and
/// arclength, what is recorded, bounds and watches), with the engine's internal heuristics apart
/// in [`tuning`](Settings::tuning).
///
/// The fields outside `tuning` are the knobs of BifurcationKit's `ContinuationPar`, and a
/// scene's `continuation` object sets the numeric ones by the same names.
///
/// ```
/// use pulloff::continuation::{Record, Settings};
///
/// let settings = Settings { ds_max: 0.05, record: Record::EventsOnly, ..Settings::default() };
/// assert!(settings.validate().is_ok());
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// First step size (scaled arclength; BifurcationKit's `ds`).
    pub ds: f64,
    /// Smallest step before the run gives up (`dsmin`).
    pub ds_min: f64,
    /// Largest step (`dsmax`).
    pub ds_max: f64,
    /// Largest number of accepted steps (`max_steps`); the branch ends there, flagged.
    pub max_steps: usize,
    /// Newton converges when the max-norm of the residual is at most this (`tol`)...
    pub newton_tolerance: f64,
    /// ...and the last Newton update (scaled, max-norm) is at most this.
    pub newton_step_tolerance: f64,
    /// Newton iterations before a step is rejected and halved (`max_iterations`).
    pub max_newton_iterations: usize,
    /// Largest angle (radians) between successive tangents; a larger one rejects the step.
    pub max_angle: f64,
    /// Events and folds are bracketed to this scaled arclength before their Newton refinement.
    pub event_tolerance: f64,
    /// Largest scaled arclength of a branch (the run ends exactly there).
    pub max_arclength: f64,
    /// Points and events, or events only.
    pub record: Record,
    /// Coordinates the branch must stay within.
    pub bounds: Vec<CoordinateBound>,
    /// Events added to every chart.
    pub watches: Vec<Watch>,
    /// The engine's internal heuristics (safeguards of the corrector, details of locating
    /// events), which a user rarely needs to change.
    pub tuning: Tuning,
}

/// The engine's internal heuristics: safeguards of the corrector and details of how events are
/// located. Their defaults serve every problem the crate ships; a user rarely needs to change
/// them, and a scene cannot (its `continuation` object sets only [`Settings`]' own fields).
/// [`Settings::validate`] checks them too.
#[derive(Clone, Debug, PartialEq)]
pub struct Tuning {
    /// Newton diverges when the residual grows past this factor of its first value (and past
    /// 1e-6): the step is rejected.
    pub divergence_factor: f64,
    /// A corrector that lands farther than this fraction of the step from its predictor has
    /// jumped to another part of the curve crossing the same hyperplane (seen near the point
    /// contact of dry, soft spheres): the step is rejected and halved.
    pub max_corrector_drift: f64,
    /// Smallest |cos| between the old tangent and the new chart's null vector for the old tangent
    /// to orient it; below, the chart's entry must give a heading.
    pub orientation_tolerance: f64,
    /// A Jacobian whose row-normalised maximal minors all fall below this has no tangent
    /// (rank-deficient: a branch point).
    pub rank_tolerance: f64,
    /// On the first step of a chart, an event whose value at the start lies within this many
    /// [`event_tolerance`](Settings::event_tolerance)s of zero is the event the chart was entered
    /// at, not a new one.
    pub chart_start_margin: f64,
    /// A refined event may lie this fraction of the step outside the step and still be accepted.
    pub event_slack: f64,
    /// A report event within this (scaled, max-norm) distance of the chart's end event is the
    /// end itself touching zero, not a separate event.
    pub event_merge_distance: f64,
    /// Events are first bracketed to this fraction of the step, then refined by Newton.
    pub event_bracket_fraction: f64,
    /// Iterations of the Newton refinement of a located event.
    pub refine_iterations: usize,
    /// Extra Newton iterations (past [`max_newton_iterations`](Settings::max_newton_iterations))
    /// of a fold solve at fixed parameter.
    pub fold_extra_iterations: usize,
    /// Reject a step over which an event's value keeps its sign at both ends while a parabola
    /// through its last three values dips through zero in between (two roots in one step, which
    /// would cancel).
    pub double_root_guard: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            ds: 0.05,
            ds_min: 1e-10,
            ds_max: 0.2,
            max_steps: 10_000,
            newton_tolerance: 1e-12,
            newton_step_tolerance: 1e-4,
            max_newton_iterations: 8,
            max_angle: 0.5,
            event_tolerance: 1e-13,
            max_arclength: f64::INFINITY,
            record: Record::Points,
            bounds: Vec::new(),
            watches: Vec::new(),
            tuning: Tuning::default(),
        }
    }
}

impl Default for Tuning {
    fn default() -> Self {
        Self {
            divergence_factor: 1e4,
            max_corrector_drift: 0.6,
            orientation_tolerance: 1e-8,
            rank_tolerance: 1e-13,
            chart_start_margin: 1e3,
            event_slack: 1e-6,
            event_merge_distance: 1e-12,
            event_bracket_fraction: 1e-3,
            refine_iterations: 8,
            fold_extra_iterations: 4,
            double_root_guard: true,
        }
    }
}

/// The error for setting `field`, whose `value` is outside `allowed`.
fn bad(
    field: &'static str,
    value: impl std::fmt::Debug,
    allowed: &'static str,
) -> ContinuationError {
    ContinuationError::InvalidSetting {
        field,
        value: format!("{value:?}"),
        allowed: allowed.into(),
    }
}

impl Settings {
    /// Checks every field, [`tuning`](Settings::tuning)'s too, against its allowed range (messages
    /// are formatted only on failure; a tuning field is named `tuning.<field>`).
    pub fn validate(&self) -> Result<(), ContinuationError> {
        self.check_steps_and_tolerances()?;
        self.tuning.check_safeguards()?;
        self.tuning.check_events()?;
        self.check_bounds_and_watches()?;
        for (field, value) in [
            ("max_newton_iterations", self.max_newton_iterations),
            ("max_steps", self.max_steps),
            ("tuning.refine_iterations", self.tuning.refine_iterations),
        ] {
            if value < 1 {
                return Err(bad(field, value, ">= 1"));
            }
        }
        Ok(())
    }

    /// The step sizes, Newton's tolerances, the largest angle, the event tolerance and the
    /// largest arclength, in that order.
    fn check_steps_and_tolerances(&self) -> Result<(), ContinuationError> {
        // One test per field; a message is formatted only for a field that fails.
        if !(positive(self.ds_min)) {
            return Err(bad("ds_min", self.ds_min, "finite, > 0"));
        }
        if !(positive(self.ds_max) && self.ds_max >= self.ds_min) {
            return Err(bad("ds_max", self.ds_max, "finite, >= ds_min"));
        }
        if !(positive(self.ds) && self.ds >= self.ds_min && self.ds <= self.ds_max) {
            return Err(bad("ds", self.ds, "ds_min <= ds <= ds_max"));
        }
        tolerance("newton_tolerance", self.newton_tolerance)?;
        tolerance("newton_step_tolerance", self.newton_step_tolerance)?;
        if !(positive(self.max_angle) && self.max_angle < std::f64::consts::FRAC_PI_2) {
            return Err(bad("max_angle", self.max_angle, "0 < max_angle < pi/2"));
        }
        tolerance("event_tolerance", self.event_tolerance)?;
        if !(self.max_arclength > 0.0) {
            return Err(bad(
                "max_arclength",
                self.max_arclength,
                "> 0 (may be infinite)",
            ));
        }
        Ok(())
    }

    /// Every coordinate bound (min < max) and every watch (finite weights and values).
    fn check_bounds_and_watches(&self) -> Result<(), ContinuationError> {
        for b in &self.bounds {
            if !(b.min < b.max) {
                return Err(ContinuationError::InvalidSetting {
                    field: "bounds",
                    value: format!("[{}, {}] on coordinate {}", b.min, b.max, b.coordinate),
                    allowed: "min < max".into(),
                });
            }
        }
        for w in &self.watches {
            let ok = match w.kind {
                WatchKind::Fold(l) => l.weights.iter().all(|v| v.is_finite()),
                WatchKind::Crossing { value, .. } => value.is_finite(),
            };
            if !ok {
                return Err(ContinuationError::InvalidSetting {
                    field: "watches",
                    value: format!("{:?}", w.kind),
                    allowed: "finite weights and values".into(),
                });
            }
        }
        Ok(())
    }
}

impl Tuning {
    /// The corrector's safeguards: the divergence factor, the drift, and the orientation and
    /// rank tolerances, in that order.
    fn check_safeguards(&self) -> Result<(), ContinuationError> {
        if !(positive(self.divergence_factor) && self.divergence_factor > 1.0) {
            return Err(bad(
                "tuning.divergence_factor",
                self.divergence_factor,
                "finite, > 1",
            ));
        }
        if !(positive(self.max_corrector_drift)) {
            return Err(bad(
                "tuning.max_corrector_drift",
                self.max_corrector_drift,
                "finite, > 0",
            ));
        }
        tolerance("tuning.orientation_tolerance", self.orientation_tolerance)?;
        tolerance("tuning.rank_tolerance", self.rank_tolerance)
    }

    /// The event location's slack, bracket fraction, chart start margin and merge distance, in
    /// that order.
    fn check_events(&self) -> Result<(), ContinuationError> {
        if !(self.event_slack >= 0.0 && self.event_slack < 1.0) {
            return Err(bad(
                "tuning.event_slack",
                self.event_slack,
                "0 <= slack < 1",
            ));
        }
        if !(unit(self.event_bracket_fraction)) {
            return Err(bad(
                "tuning.event_bracket_fraction",
                self.event_bracket_fraction,
                "0 < fraction < 1",
            ));
        }
        if !(self.chart_start_margin >= 0.0 && self.chart_start_margin.is_finite()) {
            return Err(bad(
                "tuning.chart_start_margin",
                self.chart_start_margin,
                "finite, >= 0",
            ));
        }
        if !(self.event_merge_distance >= 0.0 && self.event_merge_distance.is_finite()) {
            return Err(bad(
                "tuning.event_merge_distance",
                self.event_merge_distance,
                "finite, >= 0",
            ));
        }
        Ok(())
    }
}

/// Whether `v` is finite and > 0.
fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// Whether `v` is finite, > 0 and < 1.
fn unit(v: f64) -> bool {
    positive(v) && v < 1.0
}

/// A tolerance field checked: 0 < `value` < 1.
fn tolerance(field: &'static str, value: f64) -> Result<(), ContinuationError> {
    if unit(value) {
        Ok(())
    } else {
        Err(bad(field, value, "0 < tolerance < 1"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        Settings::default().validate().unwrap();
    }

    #[test]
    fn bad_values_name_the_field() {
        let s = Settings {
            ds: 1.0,
            ..Settings::default()
        };
        let msg = s.validate().unwrap_err().to_string();
        assert!(msg.contains("ds") && msg.contains('1'), "{msg}");
        let s = Settings {
            max_angle: f64::NAN,
            ..Settings::default()
        };
        assert!(s.validate().unwrap_err().to_string().contains("max_angle"));
    }

    #[test]
    fn a_bad_tuning_value_names_its_path() {
        let mut s = Settings::default();
        s.tuning.event_slack = 1.0;
        let msg = s.validate().unwrap_err().to_string();
        assert!(msg.contains("tuning.event_slack"), "{msg}");
        s.tuning.event_slack = Tuning::default().event_slack;
        s.tuning.refine_iterations = 0;
        let msg = s.validate().unwrap_err().to_string();
        assert!(msg.contains("tuning.refine_iterations"), "{msg}");
    }
}
