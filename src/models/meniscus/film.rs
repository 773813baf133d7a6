//! The meniscus model with the Laplace pressure excluded where the gap is below the molecular
//! film, z < h_m (docs/physics.md (36)–(38)): coordinates (P, A, Δ, u, u_m), u_m the width to the
//! dry inner edge of the meniscus (z = h_m). Charts: contact; bridge with a dry core
//! (r² < 2R(h_m + δ)); bridge.

use std::f64::consts::PI;

use nalgebra::{matrix, vector, SMatrix, SVector};

use crate::continuation::{
    Chart, ChartEntry, Direction, Event, EventAction, Heading, Problem, Start,
};
use crate::models::path::{stable_root, LandmarkSpec, PathModel, Roles};
use crate::models::{Derived, ModelError, State};

use super::params::Params;
use super::plain::{meniscus_state, Slope, LANDMARKS};
use super::{Geometry, APPROACH, FORCE, RADIUS, WIDTH};

/// The width to the dry inner edge of the meniscus.
const FILM_WIDTH: usize = 4;

/// The three charts of the film-excluded model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FilmChart {
    /// In contact.
    Contact,
    /// Out of contact, the bridge with a dry core where the gap is below h_m.
    DryCore,
    /// Out of contact, the dry core closed (δ < −h_m).
    Bridge,
}

impl Chart for FilmChart {
    fn name(self) -> &'static str {
        match self {
            FilmChart::Contact => "contact",
            FilmChart::DryCore => "bridge with dry core",
            FilmChart::Bridge => "bridge",
        }
    }
}

/// The film-excluded meniscus model (see the module documentation).
#[derive(Clone, Copy, Debug)]
pub struct MeniscusWithFilm {
    p: Params,
    /// h_m / z* < 1.
    film_level: f64,
    scales: SVector<f64, 5>,
}

const CONTACT_EVENTS: [Event<FilmChart, Slope>; 3] = [
    // With the dry core the force can turn twice before D: a minimum (C, the fixed-load
    // pull-off) and then a maximum (C').
    Event::indicator("C", Slope::Load, EventAction::Report).crossing_only(Direction::Falling),
    Event::indicator("C'", Slope::Load, EventAction::Report).crossing_only(Direction::Rising),
    Event::crossing(
        "D",
        RADIUS,
        0.0,
        EventAction::SwitchChart(FilmChart::DryCore),
    ),
];
const CORE_EVENTS: [Event<FilmChart, Slope>; 1] = [Event::fold(
    "core closes",
    APPROACH,
    EventAction::SwitchChart(FilmChart::Bridge),
)];
const BRIDGE_EVENTS: [Event<FilmChart, Slope>; 1] =
    [Event::fold("H", APPROACH, EventAction::Terminate)];

const FILM_LANDMARKS: [LandmarkSpec; 4] = [
    LANDMARKS[0],
    LandmarkSpec {
        event: "C'",
        label: "C'",
        roles: Roles::None,
        description: "a maximum of the force between C and D, from the dry core of the film",
    },
    LANDMARKS[1],
    LANDMARKS[2],
];

impl MeniscusWithFilm {
    /// The model at `derived` for a film of thickness `thickness` (m); `None` when z* ≤ h_m: no
    /// meniscus, no adhesion (the caller reports that).
    pub fn new(
        derived: &Derived,
        geometry: Geometry,
        thickness: f64,
    ) -> Result<Option<Self>, ModelError> {
        let level = thickness / derived.meniscus_height;
        if !(level < 1.0) {
            return Ok(None);
        }
        if geometry == Geometry::Sphere && !(derived.meniscus_height < derived.radius) {
            return Err(ModelError::Unsupported(format!(
                "the exact-sphere geometry needs the meniscus height below the radius: z* = \
                 {:.4e} m >= R = {:.4e} m",
                derived.meniscus_height, derived.radius
            )));
        }
        let p = Params::new(derived, geometry);
        let model = |a0: f64, u0: f64| {
            let u_d = (2.0 * p.zbar).sqrt();
            Self {
                p,
                film_level: level,
                scales: vector![2.0, a0, (a0 * a0).max(p.zbar), u0.max(u_d), u0.max(u_d)],
            }
        };
        let probe = model(1.0, 1.0);
        let a0 = stable_root(0.0, |a| probe.contact_state(a).map(|s| s.0), 1.0)
            .map_err(|source| ModelError::Branch { force: 0.0, source })?;
        let (_, u0, _) = probe.contact_state(a0).ok_or_else(|| ModelError::Start {
            force: 0.0,
            reason: "no contact state at zero load".into(),
        })?;
        Ok(Some(model(a0, u0)))
    }

    /// (P, u, u_m) at contact radius A.
    pub fn contact_state(&self, a: f64) -> Option<(f64, f64, f64)> {
        let u = self.p.edge(a, 1.0)?;
        let um = self.p.edge(a, self.film_level)?;
        Some((
            a * a * a - 0.5 * PI * self.p.lambda * (u * u - um * um),
            u,
            um,
        ))
    }
}

impl Problem<4, 5> for MeniscusWithFilm {
    type Chart = FilmChart;
    type Indicator = Slope;
    fn coordinate_names(&self) -> [&'static str; 5] {
        [
            "force",
            "contact_radius",
            "approach",
            "meniscus_width",
            "film_edge_width",
        ]
    }
    fn scales(&self) -> SVector<f64, 5> {
        self.scales
    }
    fn events(&self, chart: FilmChart) -> &[Event<FilmChart, Slope>] {
        match chart {
            FilmChart::Contact => &CONTACT_EVENTS,
            FilmChart::DryCore => &CORE_EVENTS,
            FilmChart::Bridge => &BRIDGE_EVENTS,
        }
    }

    fn residual(&self, chart: FilmChart, x: &SVector<f64, 5>) -> SVector<f64, 4> {
        let (pf, a, d, u, um) = (x[FORCE], x[RADIUS], x[APPROACH], x[WIDTH], x[FILM_WIDTH]);
        let half = 0.5 * PI * self.p.lambda;
        match chart {
            FilmChart::Contact => {
                let (edge, _) = self.p.edge_rows(a, u);
                let inner =
                    self.p.lambda * self.p.shape.contact_gap(a, um).value - 2.0 * self.film_level;
                vector![
                    edge,
                    pf - a * a * a + half * (u * u - um * um),
                    d - a * a,
                    inner
                ]
            }
            FilmChart::DryCore => {
                let (h, _) = self.p.shape.height(u * u);
                let (hm, _) = self.p.shape.height(um * um);
                let w = self.p.bridge_row_scale();
                vector![
                    a,
                    (h - d - self.p.zbar) / w,
                    pf + half * (u * u - um * um),
                    (hm - d - self.film_level * self.p.zbar) / w
                ]
            }
            FilmChart::Bridge => {
                let (h, _) = self.p.shape.height(u * u);
                let w = self.p.bridge_row_scale();
                vector![a, (h - d - self.p.zbar) / w, pf + half * u * u, um]
            }
        }
    }

    fn jacobian(&self, chart: FilmChart, x: &SVector<f64, 5>) -> SMatrix<f64, 4, 5> {
        let (a, u, um) = (x[RADIUS], x[WIDTH], x[FILM_WIDTH]);
        let pl = PI * self.p.lambda;
        match chart {
            FilmChart::Contact => {
                let (_, [ea, eu]) = self.p.edge_rows(a, u);
                let g = self.p.shape.contact_gap(a, um);
                let l = self.p.lambda;
                matrix![
                    0.0, ea, 0.0, eu, 0.0;
                    1.0, -3.0 * a * a, 0.0, pl * u, -pl * um;
                    0.0, -2.0 * a, 1.0, 0.0, 0.0;
                    0.0, l * g.d_a, 0.0, 0.0, l * g.d_u
                ]
            }
            FilmChart::DryCore => {
                let (_, dh) = self.p.shape.height(u * u);
                let (_, dhm) = self.p.shape.height(um * um);
                let w = self.p.bridge_row_scale();
                matrix![
                    0.0, 1.0, 0.0, 0.0, 0.0;
                    0.0, 0.0, -1.0 / w, 2.0 * u * dh / w, 0.0;
                    1.0, 0.0, 0.0, pl * u, -pl * um;
                    0.0, 0.0, -1.0 / w, 0.0, 2.0 * um * dhm / w
                ]
            }
            FilmChart::Bridge => {
                let (_, dh) = self.p.shape.height(u * u);
                let w = self.p.bridge_row_scale();
                matrix![
                    0.0, 1.0, 0.0, 0.0, 0.0;
                    0.0, 0.0, -1.0 / w, 2.0 * u * dh / w, 0.0;
                    1.0, 0.0, 0.0, pl * u, 0.0;
                    0.0, 0.0, 0.0, 0.0, 1.0
                ]
            }
        }
    }

    fn indicator(&self, _: FilmChart, _: Slope, x: &SVector<f64, 5>) -> f64 {
        self.p
            .fold_indicator(x[RADIUS], &[(x[WIDTH], 1.0), (x[FILM_WIDTH], -1.0)])
    }

    fn enter_chart(&self, _from: FilmChart, to: FilmChart, x: &SVector<f64, 5>) -> ChartEntry<5> {
        let mut point = *x;
        point[RADIUS] = 0.0;
        if to == FilmChart::DryCore {
            point[APPROACH] = 0.0;
        } else {
            point[FILM_WIDTH] = 0.0;
        }
        ChartEntry {
            point,
            heading: Some(Heading::decreasing(APPROACH)),
        }
    }
}

impl PathModel<4, 5> for MeniscusWithFilm {
    fn start(&self, force: f64) -> Result<Start<FilmChart, 5>, ModelError> {
        let a = stable_root(
            force,
            |a| self.contact_state(a).map(|s| s.0),
            self.scales[RADIUS],
        )
        .map_err(|source| ModelError::Branch { force, source })?;
        let (pf, u, um) = self.contact_state(a).ok_or_else(|| ModelError::Start {
            force,
            reason: format!("no meniscus edge at A = {a:?}"),
        })?;
        Ok(Start {
            chart: FilmChart::Contact,
            point: vector![pf, a, a * a, u, um],
            fixed: RADIUS,
            heading: Heading::decreasing(RADIUS),
        })
    }

    fn state(&self, chart: FilmChart, x: &SVector<f64, 5>) -> State {
        meniscus_state(chart == FilmChart::Contact, x)
    }

    fn landmarks(&self) -> &[LandmarkSpec] {
        &FILM_LANDMARKS
    }
}
