//! DMT in Maugis' version (PHYSICS.md): P = A³ − 2, Δ = A² in contact; out of contact the force
//! stays −2 (−2πwR) for every Δ ≤ 0 (infinite range). Coordinates (P, A, Δ); charts contact and
//! bridge, joined at the point contact D, which is the pull-off under either control.

use nalgebra::{matrix, vector, SMatrix, SVector};

use crate::continuation::{ChartEntry, ChartId, Event, EventAction, Heading, Problem, Start};

use super::{LandmarkSpec, Model, ModelError, ModelKind, Roles, State};

#[derive(Clone, Debug)]
pub struct Dmt {
    events: [Vec<Event>; 2],
    scales: SVector<f64, 3>,
}

impl Dmt {
    /// `bridge_extent`: how far (in Δ, Maugis units, > 0) to draw the constant-force branch;
    /// its range is infinite, so this only bounds the plotted path.
    pub fn new(bridge_extent: f64) -> Self {
        Self {
            // The bridge is drawn over Δ ∈ [−extent, 0]: weigh it as one unit of arclength.
            scales: vector![2.0, 1.0, bridge_extent.abs().max(1.0)],
            events: [
                vec![Event::crossing("D", 1, 0.0, EventAction::SwitchChart(1))],
                vec![Event::crossing(
                    "end",
                    2,
                    -bridge_extent.abs(),
                    EventAction::Terminate,
                )],
            ],
        }
    }
}

const LANDMARKS: [LandmarkSpec; 1] = [LandmarkSpec {
    event: "D",
    label: "D",
    roles: Roles::BOTH,
    description: "DMT pull-off at a = 0: F = -2 pi w R under fixed load; under fixed grips the \
                  force stays there for every delta <= 0",
}];

impl Problem<2, 3> for Dmt {
    fn coordinate_names(&self) -> [&'static str; 3] {
        ["force", "contact_radius", "approach"]
    }
    fn chart_names(&self) -> &[&'static str] {
        &["contact", "bridge"]
    }
    fn residual(&self, chart: ChartId, x: &SVector<f64, 3>) -> SVector<f64, 2> {
        let a = x[1];
        if chart == 0 {
            vector![x[0] - a * a * a + 2.0, x[2] - a * a]
        } else {
            vector![a, x[0] + 2.0]
        }
    }
    fn jacobian(&self, chart: ChartId, x: &SVector<f64, 3>) -> SMatrix<f64, 2, 3> {
        let a = x[1];
        if chart == 0 {
            matrix![1.0, -3.0 * a * a, 0.0; 0.0, -2.0 * a, 1.0]
        } else {
            matrix![0.0, 1.0, 0.0; 1.0, 0.0, 0.0]
        }
    }
    fn scales(&self) -> SVector<f64, 3> {
        self.scales
    }
    fn events(&self, chart: ChartId) -> &[Event] {
        &self.events[chart.min(1)]
    }
    fn enter_chart(&self, _: ChartId, _: ChartId, x: &SVector<f64, 3>) -> ChartEntry<3> {
        ChartEntry {
            point: vector![x[0], 0.0, 0.0],
            heading: Some(Heading::decreasing(2)),
        }
    }
}

impl Model<2, 3> for Dmt {
    fn kind(&self) -> ModelKind {
        ModelKind::Dmt
    }

    fn start(&self, force: f64) -> Result<Start<3>, ModelError> {
        if !(force > -2.0) {
            return Err(ModelError::Start {
                force,
                reason: "DMT pulls off at P = -2; start above it".into(),
            });
        }
        let a = (force + 2.0).cbrt();
        Ok(Start {
            chart: 0,
            point: vector![force, a, a * a],
            fixed: 1,
            heading: Heading::decreasing(1),
        })
    }

    fn state(&self, chart: ChartId, x: &SVector<f64, 3>) -> State {
        State {
            force: x[0],
            contact_radius: if chart == 0 { x[1] } else { 0.0 },
            approach: x[2],
            meniscus_radius: None,
        }
    }

    fn landmarks(&self) -> &[LandmarkSpec] {
        &LANDMARKS
    }

    fn warnings(&self) -> Vec<String> {
        vec![
            "dmt: the constant-force branch has infinite range; the fixed-grips value is the \
              force first reached at a = 0, held for every delta <= 0 (the sphere never separates)"
                .into(),
        ]
    }
}
