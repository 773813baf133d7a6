//! Settings of the predictor–corrector, named as a BifurcationKit (`ContinuationPar`) or AUTO user
//! expects. Step sizes and tolerances are in scaled coordinates (x / scale).

use super::error::ContinuationError;

/// A box constraint on one coordinate (problem units): the branch ends, located, where it
/// leaves [min, max] (BifurcationKit's `p_min`/`p_max`, for any coordinate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoordinateBound {
    pub coordinate: usize,
    pub min: f64,
    pub max: f64,
}

/// Settings of one continuation run.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// First step size (scaled arclength).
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
    /// Events and folds are located to this scaled arclength.
    pub event_tolerance: f64,
    /// Largest scaled arclength of a branch (the run ends exactly there).
    pub max_arclength: f64,
    /// Keep every accepted point (a path), or only the located events (pull-off values).
    pub store_points: bool,
    /// Coordinates the branch must stay within.
    pub bounds: Vec<CoordinateBound>,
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
            store_points: true,
            bounds: Vec::new(),
        }
    }
}

fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    allowed: &str,
) -> Result<(), ContinuationError> {
    if ok && !value.is_nan() {
        Ok(())
    } else {
        Err(ContinuationError::InvalidSetting {
            field,
            value: value.to_string(),
            allowed: allowed.to_string(),
        })
    }
}

impl Settings {
    /// Checks every field against its allowed range.
    pub fn validate(&self) -> Result<(), ContinuationError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        check("ds_min", self.ds_min, pos(self.ds_min), "finite, > 0")?;
        check(
            "ds_max",
            self.ds_max,
            pos(self.ds_max) && self.ds_max >= self.ds_min,
            &format!("finite, >= ds_min = {}", self.ds_min),
        )?;
        check(
            "ds",
            self.ds,
            pos(self.ds) && self.ds >= self.ds_min && self.ds <= self.ds_max,
            &format!("ds_min = {} <= ds <= ds_max = {}", self.ds_min, self.ds_max),
        )?;
        check(
            "newton_tolerance",
            self.newton_tolerance,
            pos(self.newton_tolerance) && self.newton_tolerance < 1.0,
            "0 < tolerance < 1",
        )?;
        check(
            "newton_step_tolerance",
            self.newton_step_tolerance,
            pos(self.newton_step_tolerance) && self.newton_step_tolerance < 1.0,
            "0 < tolerance < 1",
        )?;
        check(
            "max_angle",
            self.max_angle,
            pos(self.max_angle) && self.max_angle < std::f64::consts::FRAC_PI_2,
            "0 < max_angle < pi/2",
        )?;
        check(
            "event_tolerance",
            self.event_tolerance,
            pos(self.event_tolerance) && self.event_tolerance < 1.0,
            "0 < tolerance < 1",
        )?;
        check(
            "max_arclength",
            self.max_arclength,
            self.max_arclength > 0.0,
            "> 0 (may be infinite)",
        )?;
        for b in &self.bounds {
            if !(b.min < b.max) {
                return Err(ContinuationError::InvalidSetting {
                    field: "bounds",
                    value: format!("[{}, {}] on coordinate {}", b.min, b.max, b.coordinate),
                    allowed: "min < max".into(),
                });
            }
        }
        if self.max_newton_iterations < 1 {
            return Err(ContinuationError::InvalidSetting {
                field: "max_newton_iterations",
                value: self.max_newton_iterations.to_string(),
                allowed: ">= 1".into(),
            });
        }
        if self.max_steps < 1 {
            return Err(ContinuationError::InvalidSetting {
                field: "max_steps",
                value: self.max_steps.to_string(),
                allowed: ">= 1".into(),
            });
        }
        Ok(())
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
}
