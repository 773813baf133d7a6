//! DMT in Maugis' version (docs/physics.md, (45)–(46)): P = A³ − 2, Δ = A² in contact; out of
//! contact the force stays −2 (−2πwR) for every Δ ≤ 0 (infinite range). Coordinates (P, A, Δ);
//! charts contact and bridge, joined at the point contact D, which is the pull-off under either
//! control.

use nalgebra::{matrix, vector, SMatrix, SVector};

use crate::continuation::{
    Chart, ChartEntry, Event, EventAction, Heading, NoIndicator, Problem, Record, Start, Stats,
};

use super::gap::Shape;
use super::path::{
    direct_trace, path_run, LandmarkSpec, PathModel, PathRequest, Roles, Run, Trace, APPROACH,
};
use super::spring;
use super::{Conditions, Model, ModelError, Profile, State};
use super::{Derived, Locus, Pulloffs, SiState, Sweep, Warning};
use crate::continuation::Settings;

/// DMT's two charts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DmtChart {
    /// In contact, A > 0.
    Contact,
    /// Out of contact, at constant force.
    Bridge,
}

impl Chart for DmtChart {
    fn name(self) -> &'static str {
        match self {
            DmtChart::Contact => "contact",
            DmtChart::Bridge => "bridge",
        }
    }
}

const RADIUS: usize = 1;

/// The DMT path problem.
#[derive(Clone, Copy, Debug)]
pub struct Dmt {
    contact_events: [Event<DmtChart, NoIndicator>; 1],
    bridge_events: [Event<DmtChart, NoIndicator>; 1],
    scales: SVector<f64, 3>,
}

impl Dmt {
    /// `bridge_extent`: how far (in Δ, Maugis units, > 0) to draw the constant-force branch;
    /// its range is infinite, so this only bounds the plotted path.
    pub fn new(bridge_extent: f64) -> Self {
        Self {
            // The bridge is drawn over Δ ∈ [−extent, 0]: weigh it as one unit of arclength.
            scales: vector![2.0, 1.0, bridge_extent.abs().max(1.0)],
            contact_events: [Event::crossing(
                "D",
                RADIUS,
                0.0,
                EventAction::SwitchChart(DmtChart::Bridge),
            )],
            bridge_events: [Event::crossing(
                "end",
                APPROACH,
                -bridge_extent.abs(),
                EventAction::Terminate,
            )],
        }
    }
}

impl Dmt {
    /// The landmarks without the path, from their closed forms (docs/physics.md (46)): the start
    /// at `start_force` (Maugis units, above −2) on the contact branch, A³ = P + 2, Δ = A², and
    /// the pull-off D at A = 0, Δ = 0, P = −2 under either control.
    pub(crate) fn direct_landmarks(&self, start_force: f64) -> Result<Trace, ModelError> {
        let start = self.start(start_force)?;
        let d = vector![-2.0, 0.0, 0.0];
        let stats = Stats {
            residual_evaluations: 2,
            ..Stats::default()
        };
        Ok(direct_trace(
            self,
            self.state(DmtChart::Contact, &start.point),
            &[("D", self.state(DmtChart::Contact, &d))],
            stats,
        ))
    }
}

const LANDMARKS: [LandmarkSpec; 1] = [LandmarkSpec {
    event: "D",
    label: "D",
    roles: Roles::Both,
    description: "DMT pull-off at a = 0: F = -2 pi w R under fixed load; under fixed grips the \
                  force stays there for every delta <= 0",
}];

impl Problem<2, 3> for Dmt {
    type Chart = DmtChart;
    type Indicator = NoIndicator;
    fn coordinate_names(&self) -> [&'static str; 3] {
        ["force", "contact_radius", "approach"]
    }
    fn residual(&self, chart: DmtChart, x: &SVector<f64, 3>) -> SVector<f64, 2> {
        let a = x[RADIUS];
        match chart {
            DmtChart::Contact => vector![x[0] - a * a * a + 2.0, x[2] - a * a],
            DmtChart::Bridge => vector![a, x[0] + 2.0],
        }
    }
    fn jacobian(&self, chart: DmtChart, x: &SVector<f64, 3>) -> SMatrix<f64, 2, 3> {
        let a = x[RADIUS];
        match chart {
            DmtChart::Contact => matrix![1.0, -3.0 * a * a, 0.0; 0.0, -2.0 * a, 1.0],
            DmtChart::Bridge => matrix![0.0, 1.0, 0.0; 1.0, 0.0, 0.0],
        }
    }
    fn scales(&self) -> SVector<f64, 3> {
        self.scales
    }
    fn events(&self, chart: DmtChart) -> &[Event<DmtChart, NoIndicator>] {
        match chart {
            DmtChart::Contact => &self.contact_events,
            DmtChart::Bridge => &self.bridge_events,
        }
    }
    fn enter_chart(&self, _: DmtChart, _: DmtChart, x: &SVector<f64, 3>) -> ChartEntry<3> {
        ChartEntry {
            point: vector![x[0], 0.0, 0.0],
            heading: Some(Heading::decreasing(APPROACH)),
        }
    }
}

impl PathModel<2, 3> for Dmt {
    fn start(&self, force: f64) -> Result<Start<DmtChart, 3>, ModelError> {
        if !(force > -2.0) {
            return Err(ModelError::Start {
                force,
                reason: "DMT pulls off at P = -2; start above it".into(),
            });
        }
        let a = (force + 2.0).cbrt();
        Ok(Start {
            chart: DmtChart::Contact,
            point: vector![force, a, a * a],
            fixed: RADIUS,
            heading: Heading::decreasing(RADIUS),
        })
    }

    fn state(&self, chart: DmtChart, x: &SVector<f64, 3>) -> State {
        State {
            force: x[0],
            contact_radius: if chart == DmtChart::Contact {
                x[RADIUS]
            } else {
                0.0
            },
            approach: x[2],
            meniscus_radius: None,
        }
    }

    fn landmarks(&self) -> &[LandmarkSpec] {
        &LANDMARKS
    }
}

/// The DMT model as the rest of the program sees it (it has no options).
#[derive(Clone, Copy, Debug, Default)]
pub struct DmtModel;

const INFINITE_RANGE: &str = "dmt: the constant-force branch has infinite range; the \
     fixed-grips value is the force first reached at a = 0, held for every delta <= 0 (the \
     sphere never separates)";

impl DmtModel {
    /// Its name in scenes and outputs.
    pub(crate) const KIND: &'static str = "dmt";

    /// The path problem at `derived`: the constant-force branch drawn as far as the meniscus
    /// would reach, z*.
    fn problem(derived: &Derived) -> Dmt {
        Dmt::new(derived.meniscus_height_maugis())
    }

    fn run(
        conditions: &Conditions,
        request: &PathRequest,
        record: Record,
    ) -> Result<Run, ModelError> {
        let d = conditions.derive()?;
        path_run(
            &Self::problem(&d),
            &d,
            request,
            record,
            vec![INFINITE_RANGE.into()],
        )
    }
}

impl Model for DmtModel {
    fn kind(&self) -> &'static str {
        DmtModel::KIND
    }
    fn force_curve_warnings(&self) -> Vec<String> {
        vec![
            "dmt: the force is -2 pi w R for every delta <= 0 (infinite range), so the approach \
             carries that force from the start: there is no force-free state to approach from \
             and no snap-in; the force curve has its retract only"
                .into(),
        ]
    }
    fn name(&self) -> String {
        "DMT".into()
    }
    fn path(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        super::checked(self, conditions, request)?;
        Self::run(conditions, request, Record::Points)
    }
    /// The closed forms (`Dmt::direct_landmarks`): no path is traced, unless springs need it
    /// (their jumps).
    fn pulloff(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        super::checked(self, conditions, request)?;
        if !request.springs.is_empty() {
            return Self::run(conditions, request, Record::EventsOnly);
        }
        let d = conditions.derive()?;
        let t = Self::problem(&d).direct_landmarks(request.start_force / d.units.force)?;
        Ok(Run::from_trace(&d, t, vec![INFINITE_RANGE.into()]))
    }

    /// The closed forms' pull-offs (springs: the run's).
    fn pulloffs(
        &self,
        conditions: &Conditions,
        derived: &Derived,
        request: &PathRequest,
        warnings: &mut Vec<Warning>,
    ) -> Result<Pulloffs<SiState>, ModelError> {
        if !request.springs.is_empty() {
            return super::pulloffs_of_run(self, conditions, request, warnings);
        }
        let p0 = request.start_force / derived.units.force;
        let t = Self::problem(derived).direct_landmarks(p0)?;
        warnings.push(Warning::fixed(INFINITE_RANGE));
        Ok(t.pulloffs_si(derived, warnings))
    }
    fn profile(&self, conditions: &Conditions, force: f64) -> Result<Profile, ModelError> {
        let d = conditions.derive()?;
        let p = force / d.units.force;
        if !(p > -2.0) {
            return Err(ModelError::Start {
                force: p,
                reason: "DMT has no contact below P = -2".into(),
            });
        }
        Ok(Profile::hertz(
            &d,
            p,
            (p + 2.0).cbrt(),
            None,
            Shape::PARABOLOID,
        ))
    }

    fn locus(
        &self,
        base: &Conditions,
        sweep: Sweep,
        values: &[f64],
        settings: &Settings,
    ) -> Result<Locus, ModelError> {
        let problem = |d: &Derived| Ok(Self::problem(d));
        spring::locus_or_point_by_point(self, base, sweep, values, settings, problem)
    }
}
