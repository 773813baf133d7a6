//! Bradley's rigid sphere with a meniscus (docs/physics.md, "Classical models"): no deformation,
//! a = 0. In contact (δ = 0) any load above −4πRγ cos θ is carried; past it the sphere leaves on
//! the water bridge of (10), identical to the meniscus model's bridge branch. Coordinates
//! (P, A, Δ, u).

use std::f64::consts::PI;

use nalgebra::{matrix, vector, SMatrix, SVector};

use crate::continuation::{
    Chart, ChartEntry, Event, EventAction, Heading, NoIndicator, Problem, Record, Start, Stats,
};

use super::meniscus::{Geometry, Params};
use super::path::{
    direct_trace, path_run, LandmarkSpec, PathModel, PathRequest, Roles, Run, Trace, APPROACH,
    FORCE,
};
use super::spring;
use super::{Conditions, Derived, Model, ModelError, Profile, State};
use super::{Locus, Sweep};
use crate::continuation::Settings;

/// Bradley's two charts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BradleyChart {
    /// The rigid contact at δ = 0.
    Contact,
    /// The water bridge.
    Bridge,
}

impl Chart for BradleyChart {
    fn name(self) -> &'static str {
        match self {
            BradleyChart::Contact => "rigid contact",
            BradleyChart::Bridge => "bridge",
        }
    }
}

const WIDTH: usize = 3;

/// Bradley's path problem.
#[derive(Clone, Copy, Debug)]
pub struct Bradley {
    p: Params,
    /// Bridge width at the point contact, u_D = A₁(D).
    u_contact: f64,
    /// P at which the contact lets go: −(πλ/2) u_D².
    contact_force: f64,
    scales: SVector<f64, 4>,
    contact_events: [Event<BradleyChart, NoIndicator>; 1],
}

const BRIDGE_EVENTS: [Event<BradleyChart, NoIndicator>; 1] =
    [Event::fold("H", APPROACH, EventAction::Terminate)];

impl Bradley {
    /// The model at `derived` with `geometry`.
    pub fn new(derived: &Derived, geometry: Geometry) -> Self {
        let p = Params::new(derived, geometry);
        let u_contact = p.bridge_width(0.0, 1.0);
        let contact_force = -0.5 * PI * p.lambda * u_contact * u_contact;
        Self {
            p,
            u_contact,
            contact_force,
            scales: vector![2.0, 1.0, p.zbar, u_contact],
            contact_events: [Event::crossing(
                "D",
                FORCE,
                contact_force,
                EventAction::SwitchChart(BradleyChart::Bridge),
            )],
        }
    }
}

impl Bradley {
    /// The landmarks without the path, from their closed forms: the start at `start_force`
    /// (Maugis units) on the rigid contact, D where the contact lets go at P = −(πλ/2) u_D²
    /// (−4πRγ cos θ for the paraboloid, δ = 0), and H where the bridge (10) ruptures: the fold of
    /// Δ = h(u²) − z̄* at u = 0 (h′ > 0 for either geometry), so Δ = −z̄*, P = 0.
    pub(crate) fn direct_landmarks(&self, start_force: f64) -> Result<Trace, ModelError> {
        let start = self.start(start_force)?;
        let d = vector![self.contact_force, 0.0, 0.0, self.u_contact];
        let h = vector![0.0, 0.0, -self.p.zbar, 0.0];
        let stats = Stats {
            residual_evaluations: 3,
            ..Stats::default()
        };
        Ok(direct_trace(
            self,
            self.state(BradleyChart::Contact, &start.point),
            &[
                ("D", self.state(BradleyChart::Contact, &d)),
                ("H", self.state(BradleyChart::Bridge, &h)),
            ],
            stats,
        ))
    }
}

const LANDMARKS: [LandmarkSpec; 2] = [
    LandmarkSpec {
        event: "D",
        label: "D",
        roles: Roles::FixedLoad,
        description: "Bradley fixed-load pull-off: F = -4 pi R gamma cos(theta) at delta = 0",
    },
    LandmarkSpec {
        event: "H",
        label: "H",
        roles: Roles::FixedGrips,
        description: "fixed-grips pull-off: the bridge ruptures, a1 = 0, delta = -z*",
    },
];

impl Problem<3, 4> for Bradley {
    type Chart = BradleyChart;
    type Indicator = NoIndicator;
    fn coordinate_names(&self) -> [&'static str; 4] {
        ["force", "contact_radius", "approach", "meniscus_radius"]
    }
    fn residual(&self, chart: BradleyChart, x: &SVector<f64, 4>) -> SVector<f64, 3> {
        match chart {
            BradleyChart::Contact => vector![x[1], x[2], x[WIDTH] - self.u_contact],
            BradleyChart::Bridge => self.p.bridge_residual(x),
        }
    }
    fn jacobian(&self, chart: BradleyChart, x: &SVector<f64, 4>) -> SMatrix<f64, 3, 4> {
        match chart {
            BradleyChart::Contact => matrix![
                0.0, 1.0, 0.0, 0.0;
                0.0, 0.0, 1.0, 0.0;
                0.0, 0.0, 0.0, 1.0
            ],
            BradleyChart::Bridge => self.p.bridge_jacobian(x),
        }
    }
    fn scales(&self) -> SVector<f64, 4> {
        self.scales
    }
    fn events(&self, chart: BradleyChart) -> &[Event<BradleyChart, NoIndicator>] {
        match chart {
            BradleyChart::Contact => &self.contact_events,
            BradleyChart::Bridge => &BRIDGE_EVENTS,
        }
    }
    fn enter_chart(&self, _: BradleyChart, _: BradleyChart, x: &SVector<f64, 4>) -> ChartEntry<4> {
        ChartEntry {
            point: vector![self.contact_force, 0.0, 0.0, x[WIDTH]],
            heading: Some(Heading::decreasing(APPROACH)),
        }
    }
}

impl PathModel<3, 4> for Bradley {
    fn start(&self, force: f64) -> Result<Start<BradleyChart, 4>, ModelError> {
        if !(force > self.contact_force) {
            return Err(ModelError::Start {
                force,
                reason: format!(
                    "Bradley's sphere lets go at P = {:.6}; start above it",
                    self.contact_force
                ),
            });
        }
        Ok(Start {
            chart: BradleyChart::Contact,
            point: vector![force, 0.0, 0.0, self.u_contact],
            fixed: FORCE,
            heading: Heading::decreasing(FORCE),
        })
    }

    fn state(&self, _: BradleyChart, x: &SVector<f64, 4>) -> State {
        State {
            force: x[FORCE],
            contact_radius: 0.0,
            approach: x[APPROACH],
            meniscus_radius: Some(x[WIDTH]),
        }
    }

    fn landmarks(&self) -> &[LandmarkSpec] {
        &LANDMARKS
    }
}

/// Bradley's model as the rest of the program sees it.
#[derive(Clone, Copy, Debug, Default)]
pub struct BradleyModel {
    /// The sphere's shape.
    pub geometry: Geometry,
}

impl BradleyModel {
    /// Its name in scenes and outputs.
    pub(crate) const KIND: &'static str = "bradley";
}

impl Model for BradleyModel {
    fn kind(&self) -> &'static str {
        BradleyModel::KIND
    }
    fn tag(&self) -> String {
        self.geometry.tag(Self::KIND)
    }
    fn name(&self) -> String {
        "Bradley".into()
    }
    fn path(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        super::checked(self, conditions, request)?;
        let d = conditions.derive()?;
        path_run(
            &Bradley::new(&d, self.geometry),
            &d,
            request,
            Record::Points,
            Vec::new(),
        )
    }
    /// The closed forms (`Bradley::direct_landmarks`): no path is traced, unless springs need
    /// it (their jumps).
    fn pulloff(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        super::checked(self, conditions, request)?;
        let d = conditions.derive()?;
        let model = Bradley::new(&d, self.geometry);
        // Springs need the path; so does a bridge of no width at D (the exact sphere's meniscus
        // past its equator), which the traced route refuses, and says why.
        if !request.springs.is_empty() || !(model.u_contact > 0.0) {
            return path_run(&model, &d, request, Record::EventsOnly, Vec::new());
        }
        let t = model.direct_landmarks(request.start_force / d.units.force)?;
        Ok(Run::from_trace(&d, t, Vec::new()))
    }
    fn profile(&self, conditions: &Conditions, force: f64) -> Result<Profile, ModelError> {
        let d = conditions.derive()?;
        let shape = self.geometry.shape(&d);
        // The rigid sphere at δ = 0 whatever the load.
        Ok(Profile::new(
            &d,
            force / d.units.force,
            0.0,
            None,
            move |rho| shape.height(rho * rho).0,
        ))
    }

    fn locus(
        &self,
        base: &Conditions,
        sweep: Sweep,
        values: &[f64],
        settings: &Settings,
    ) -> Result<Locus, ModelError> {
        let problem = |d: &Derived| Ok(Bradley::new(d, self.geometry));
        spring::locus_or_point_by_point(self, base, sweep, values, settings, problem)
    }
}
