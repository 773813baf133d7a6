//! Bradley's rigid sphere with a meniscus (PHYSICS.md): no deformation, a = 0. In contact
//! (δ = 0) any load above −4πRγ cos θ is carried; past it the sphere leaves on the water bridge
//! of (10), identical to the meniscus model's bridge branch. Coordinates (P, A, Δ, u).

use std::f64::consts::PI;

use nalgebra::{matrix, vector, SMatrix, SVector};

use crate::continuation::{ChartEntry, ChartId, Event, EventAction, Heading, Problem, Start};

use super::meniscus::{Geometry, Params};
use super::{Derived, LandmarkSpec, Model, ModelError, ModelKind, Roles, State};

#[derive(Clone, Debug)]
pub struct Bradley {
    p: Params,
    /// Bridge width at the point contact, u_D = A₁(D).
    u_contact: f64,
    /// P at which the contact lets go: −(πλ/2) u_D².
    contact_force: f64,
    scales: SVector<f64, 4>,
    events: [Vec<Event>; 2],
}

impl Bradley {
    pub fn new(derived: &Derived, geometry: Geometry) -> Self {
        let p = Params::new(derived, geometry);
        let u_contact = p.bridge_width(0.0, 1.0);
        let contact_force = -0.5 * PI * p.lambda * u_contact * u_contact;
        Self {
            p,
            u_contact,
            contact_force,
            scales: vector![2.0, 1.0, p.zbar, u_contact],
            events: [
                vec![Event::crossing(
                    "D",
                    0,
                    contact_force,
                    EventAction::SwitchChart(1),
                )],
                vec![Event::fold("H", 2, EventAction::Terminate)],
            ],
        }
    }
}

const LANDMARKS: [LandmarkSpec; 2] = [
    LandmarkSpec {
        event: "D",
        label: "D",
        roles: Roles::FIXED_LOAD,
        description: "Bradley fixed-load pull-off: F = -4 pi R gamma cos(theta) at delta = 0",
    },
    LandmarkSpec {
        event: "H",
        label: "H",
        roles: Roles::FIXED_GRIPS,
        description: "fixed-grips pull-off: the bridge ruptures, a1 = 0, delta = -z*",
    },
];

impl Problem<3, 4> for Bradley {
    fn coordinate_names(&self) -> [&'static str; 4] {
        ["force", "contact_radius", "approach", "meniscus_radius"]
    }
    fn chart_names(&self) -> &[&'static str] {
        &["rigid contact", "bridge"]
    }
    fn residual(&self, chart: ChartId, x: &SVector<f64, 4>) -> SVector<f64, 3> {
        if chart == 0 {
            vector![x[1], x[2], x[3] - self.u_contact]
        } else {
            self.p.bridge_residual(x)
        }
    }
    fn jacobian(&self, chart: ChartId, x: &SVector<f64, 4>) -> SMatrix<f64, 3, 4> {
        if chart == 0 {
            matrix![
                0.0, 1.0, 0.0, 0.0;
                0.0, 0.0, 1.0, 0.0;
                0.0, 0.0, 0.0, 1.0
            ]
        } else {
            self.p.bridge_jacobian(x)
        }
    }
    fn scales(&self) -> SVector<f64, 4> {
        self.scales
    }
    fn events(&self, chart: ChartId) -> &[Event] {
        &self.events[chart.min(1)]
    }
    fn enter_chart(&self, _: ChartId, _: ChartId, x: &SVector<f64, 4>) -> ChartEntry<4> {
        ChartEntry {
            point: vector![self.contact_force, 0.0, 0.0, x[3]],
            heading: Some(Heading::decreasing(2)),
        }
    }
}

impl Model<3, 4> for Bradley {
    fn kind(&self) -> ModelKind {
        ModelKind::Bradley
    }

    fn start(&self, force: f64) -> Result<Start<4>, ModelError> {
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
            chart: 0,
            point: vector![force, 0.0, 0.0, self.u_contact],
            fixed: 0,
            heading: Heading::decreasing(0),
        })
    }

    fn state(&self, _: ChartId, x: &SVector<f64, 4>) -> State {
        State {
            force: x[0],
            contact_radius: 0.0,
            approach: x[2],
            meniscus_radius: Some(x[3]),
        }
    }

    fn landmarks(&self) -> &[LandmarkSpec] {
        &LANDMARKS
    }
}
