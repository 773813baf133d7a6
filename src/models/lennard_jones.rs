//! A rigid sphere attracted by a Lennard-Jones surface interaction in the Derjaguin
//! approximation (Bradley's 1932 model with the forces of two surfaces at equilibrium spacing
//! z₀ instead of a meniscus).
//!
//! Between two flats at separation h the 9-3 Lennard-Jones energy per unit area whose minimum,
//! at h = z₀, is −w (w = 2γ cos θ, the meniscus model's work of adhesion, so that the models
//! compare on the same footing) is
//!
//!   W(h) = −(4w/3)(z₀/h)² + (w/3)(z₀/h)⁸,
//!
//! and Derjaguin's approximation gives the force on a sphere of radius R as F(h) = 2πR W(h)
//! (compressive positive). With ζ = z₀/h, in Maugis units (P = F/(πwR), Δ = δR/ℓ², the approach
//! δ = z₀ − h measured from the equilibrium spacing, z̄₀ = z₀R/ℓ²):
//!
//!   P = −(8/3)ζ² + (2/3)ζ⁸,   Δ = z̄₀ (1 − 1/ζ).
//!
//! P has its minimum −2 (F = −2πwR, the DMT value) at ζ = 1, δ = 0: the fixed-load pull-off.
//! At zero load ζ⁶ = 4, δ₀ = z₀(1 − 4^(−1/6)). Under fixed grips the force returns to zero
//! continuously as h grows: Δ has no fold and there is no fixed-grips jump. Coordinates
//! (P, ζ, Δ); the path ends at h = 20 z₀.

use nalgebra::{matrix, vector, SMatrix, SVector};

use crate::continuation::{
    brent_root, Event, EventAction, Heading, NoIndicator, OneChart, Problem,
};
use crate::continuation::{Record, Start, Stats};

use super::path::{
    direct_trace, path_run, LandmarkSpec, PathModel, PathRequest, Roles, Run, Trace, APPROACH,
    FORCE,
};
use super::spring;
use super::{Conditions, InputError, Model, ModelError, Profile, State};
use super::{Derived, Locus, Sweep, Warning, Which};
use crate::continuation::Settings;

/// ζ = z₀/h.
const SPACING: usize = 1;
/// The path ends at h = 20 z₀.
const FAR: f64 = 0.05;

/// The rigid Lennard-Jones sphere's path problem.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LennardJones {
    /// z̄₀ = z₀R/ℓ².
    spacing: f64,
}

const EVENTS: [Event<OneChart, NoIndicator>; 2] = [
    Event::fold("C", FORCE, EventAction::Report),
    Event::crossing("far", SPACING, FAR, EventAction::Terminate),
];

const LANDMARKS: [LandmarkSpec; 2] = [
    LandmarkSpec {
        event: "C",
        label: "C",
        roles: Roles::FixedLoad,
        description: "rigid Lennard-Jones sphere: fixed-load pull-off F = -2 pi w R at h = z0",
    },
    LandmarkSpec {
        event: "far",
        label: "E",
        roles: Roles::None,
        description: "end of the traced path, h = 20 z0",
    },
];

impl LennardJones {
    /// P(ζ).
    pub(crate) fn force(zeta: f64) -> f64 {
        let z2 = zeta * zeta;
        let z8 = z2 * z2 * z2 * z2;
        -8.0 / 3.0 * z2 + 2.0 / 3.0 * z8
    }

    fn approach(&self, zeta: f64) -> f64 {
        self.spacing * (1.0 - 1.0 / zeta)
    }

    /// The landmarks without the path, from their closed forms: the start at `start_force`
    /// (Maugis units, above −2), C at ζ = 1 (P = −2, δ = 0) and the end of the traced path at
    /// h = 20 z₀.
    pub(crate) fn direct_landmarks(&self, start_force: f64) -> Result<Trace, ModelError> {
        let start = self.start(start_force)?;
        let at = |zeta: f64| vector![Self::force(zeta), zeta, self.approach(zeta)];
        let stats = Stats {
            residual_evaluations: 2,
            ..Stats::default()
        };
        Ok(direct_trace(
            self,
            self.state(OneChart, &start.point),
            &[
                ("C", self.state(OneChart, &at(1.0))),
                ("far", self.state(OneChart, &at(FAR))),
            ],
            stats,
        ))
    }
}

impl Problem<2, 3> for LennardJones {
    type Chart = OneChart;
    type Indicator = NoIndicator;
    fn coordinate_names(&self) -> [&'static str; 3] {
        ["force", "spacing_ratio", "approach"]
    }
    fn residual(&self, _: OneChart, x: &SVector<f64, 3>) -> SVector<f64, 2> {
        let zeta = x[SPACING];
        vector![
            x[FORCE] - Self::force(zeta),
            x[APPROACH] - self.approach(zeta)
        ]
    }
    fn jacobian(&self, _: OneChart, x: &SVector<f64, 3>) -> SMatrix<f64, 2, 3> {
        let zeta = x[SPACING];
        let z2 = zeta * zeta;
        let z7 = z2 * z2 * z2 * zeta;
        matrix![
            1.0, 16.0 / 3.0 * zeta - 16.0 / 3.0 * z7, 0.0;
            0.0, -self.spacing / z2, 1.0
        ]
    }
    fn scales(&self) -> SVector<f64, 3> {
        vector![2.0, 1.0, self.spacing]
    }
    fn events(&self, _: OneChart) -> &[Event<OneChart, NoIndicator>] {
        &EVENTS
    }
}

impl PathModel<2, 3> for LennardJones {
    fn start(&self, force: f64) -> Result<Start<OneChart, 3>, ModelError> {
        if !(force > -2.0) {
            return Err(ModelError::Start {
                force,
                reason: "the rigid Lennard-Jones sphere pulls off at P = -2; start above it".into(),
            });
        }
        // P rises monotonically from −2 at ζ = 1 on the compressed side ζ > 1.
        let mut hi = 2.0;
        while Self::force(hi) < force {
            hi *= 2.0;
        }
        let f = |z: f64| Ok::<f64, ()>(Self::force(z) - force);
        let (zeta, _) = brent_root(f, 1.0, hi, -2.0 - force, Self::force(hi) - force, 0.0, 200)
            .map_err(|_| ModelError::Start {
                force,
                reason: "no spacing with this load".into(),
            })?;
        Ok(Start {
            chart: OneChart,
            point: vector![force, zeta, self.approach(zeta)],
            fixed: SPACING,
            heading: Heading::decreasing(SPACING),
        })
    }

    fn state(&self, _: OneChart, x: &SVector<f64, 3>) -> State {
        State {
            force: x[FORCE],
            contact_radius: 0.0,
            approach: x[APPROACH],
            meniscus_radius: None,
        }
    }

    fn landmarks(&self) -> &[LandmarkSpec] {
        &LANDMARKS
    }

    fn missing_pulloff(&self, which: Which) -> Warning {
        Warning::fixed(if which == Which::FixedGrips {
            "lennard_jones: no fixed-grips pull-off: the force returns to zero continuously as \
             the sphere is pulled away (the approach has no fold)"
        } else {
            "lennard_jones: no fold of the force was found"
        })
    }
}

/// The rigid Lennard-Jones sphere as the rest of the program sees it.
#[derive(Clone, Copy, Debug)]
pub struct LennardJonesModel {
    /// z₀ (m).
    pub equilibrium_separation: f64,
}

impl Default for LennardJonesModel {
    /// z₀ = 3e-10 m.
    fn default() -> Self {
        LennardJonesModel {
            equilibrium_separation: 3e-10,
        }
    }
}

impl LennardJonesModel {
    /// Its name in scenes and outputs.
    pub(crate) const KIND: &'static str = "lennard_jones";

    /// The model at spacing `z0` (m), checked: `Err` names the option `equilibrium_separation`
    /// when `z0` is not a molecular spacing (1e-12 <= z0 < 1e-6 m).
    pub(crate) fn new(z0: f64) -> Result<Self, InputError> {
        if !(1e-12..1e-6).contains(&z0) {
            return Err(InputError::new(
                "equilibrium_separation",
                format!("{z0:?}"),
                "1e-12 <= z0 < 1e-6 m (a molecular spacing)",
            ));
        }
        Ok(LennardJonesModel {
            equilibrium_separation: z0,
        })
    }

    /// The path problem at `derived`: the spacing z₀ in Maugis units.
    fn problem(&self, derived: &Derived) -> LennardJones {
        LennardJones {
            spacing: self.equilibrium_separation / derived.units.approach,
        }
    }

    fn run(
        &self,
        conditions: &Conditions,
        request: &PathRequest,
        record: Record,
    ) -> Result<Run, ModelError> {
        let d = conditions.derive()?;
        path_run(&self.problem(&d), &d, request, record, Vec::new())
    }
}

impl Model for LennardJonesModel {
    fn kind(&self) -> &'static str {
        LennardJonesModel::KIND
    }
    fn tag(&self) -> String {
        format!("lennard_jones-z0-{:e}", self.equilibrium_separation)
    }
    fn check(&self, conditions: &Conditions) -> Result<(), InputError> {
        if self.equilibrium_separation < conditions.sphere.radius {
            Ok(())
        } else {
            Err(InputError::new(
                "equilibrium_separation",
                format!("{:?}", self.equilibrium_separation),
                format!(
                    "below the sphere's radius R = {:?} m",
                    conditions.sphere.radius
                ),
            ))
        }
    }
    fn name(&self) -> String {
        "rigid Lennard-Jones sphere".into()
    }
    fn path(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        super::checked(self, conditions, request)?;
        self.run(conditions, request, Record::Points)
    }
    /// The closed forms (`LennardJones::direct_landmarks`): no path is traced, unless springs
    /// need it (their jumps).
    fn pulloff(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        super::checked(self, conditions, request)?;
        if !request.springs.is_empty() {
            return self.run(conditions, request, Record::EventsOnly);
        }
        let d = conditions.derive()?;
        let model = self.problem(&d);
        let t = model.direct_landmarks(request.start_force / d.units.force)?;
        Ok(Run::from_trace(&d, t, Vec::new()))
    }
    fn profile(&self, conditions: &Conditions, force: f64) -> Result<Profile, ModelError> {
        let d = conditions.derive()?;
        let model = self.problem(&d);
        let p = force / d.units.force;
        let zeta = model.start(p)?.point[SPACING];
        // The rigid sphere at separation h = z₀/ζ.
        let h = model.spacing / zeta;
        Ok(Profile::new(&d, p, 0.0, None, move |rho| {
            h + 0.5 * rho * rho
        }))
    }

    fn locus(
        &self,
        base: &Conditions,
        sweep: Sweep,
        values: &[f64],
        settings: &Settings,
    ) -> Result<Locus, ModelError> {
        let problem = |d: &Derived| Ok(self.problem(d));
        spring::locus_or_point_by_point(self, base, sweep, values, settings, problem)
    }
}
