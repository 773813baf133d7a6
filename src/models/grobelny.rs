//! Grobelny et al. (docs/physics.md (47)): the capillary force of the meniscus model at zero
//! applied load, taken alone as the pull-off (F_H dropped from (5)). A pull-off value, not a path.

use crate::continuation::{Stats, Termination};

use super::meniscus::{Geometry, Meniscus};
use super::path::{Landmark, Method, PathRequest, Pulloffs, Roles, Run, Trace};
use super::{Conditions, Model, ModelError, Profile};

/// Grobelny's pull-off as the rest of the program sees it.
#[derive(Clone, Copy, Debug, Default)]
pub struct GrobelnyModel {
    /// The sphere's shape.
    pub geometry: Geometry,
}

impl GrobelnyModel {
    /// Its name in scenes and outputs.
    pub(crate) const KIND: &'static str = "grobelny";
}

impl Model for GrobelnyModel {
    fn kind(&self) -> &'static str {
        GrobelnyModel::KIND
    }
    fn tag(&self) -> String {
        self.geometry.tag(Self::KIND)
    }
    fn name(&self) -> String {
        "Grobelny et al.".into()
    }
    fn traces_path(&self) -> bool {
        false
    }
    fn path(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        super::checked(self, conditions, request)?;
        self.pulloff(conditions, request)
    }
    fn pulloff(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        super::checked(self, conditions, request)?;
        for (i, &k) in request.springs.iter().enumerate() {
            super::spring::check_stiffness(&format!("springs[{i}]"), k)?;
        }
        let d = conditions.derive()?;
        let state = Meniscus::new(&d, self.geometry)?.grobelny_pulloff();
        let trace = Trace {
            points: Vec::new(),
            landmarks: vec![Landmark {
                label: "G",
                description: "Grobelny et al.: the capillary force at zero load taken as \
                              pull-off (F_H dropped from the force balance)",
                roles: Roles::FixedLoad,
                arclength: 0.0,
                state,
            }],
            pulloffs: Pulloffs {
                fixed_load: Some(state),
                fixed_grips: None,
            },
            warnings: vec![crate::models::Warning::fixed(
                "grobelny: a pull-off value, not a path; it has no fixed-grips value",
            )],
            stats: Stats::default(),
            termination: Termination::Event("G"),
            method: Method::Direct,
            hits: Vec::new(),
        };
        let mut run = Run::from_trace(&d, trace, Vec::new());
        // No path, so no jump under a spring: each spring is reported unknown, and said so.
        run.springs = request
            .springs
            .iter()
            .map(|&k| super::SpringPulloff::unknown(k))
            .collect();
        if !request.springs.is_empty() {
            run.warnings.push(
                "grobelny: a pull-off value, not a path: it has no jump under a spring".into(),
            );
        }
        Ok(run)
    }
    fn profile(&self, _: &Conditions, _: f64) -> Result<Profile, ModelError> {
        Err(ModelError::Unsupported(
            "grobelny is a pull-off value: it has no deformed profile".into(),
        ))
    }
}
