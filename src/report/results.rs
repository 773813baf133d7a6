//! The records of results.json (SI units). Pull-offs that do not exist are `null`, with a warning
//! saying why; no number in a record is ever NaN or infinite (the runner checks).

use serde::Serialize;

use crate::continuation::Stats;
use crate::models::{Derived, SiLandmark, SiState, SpringPulloff};

/// A state (SI).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StateJson {
    /// F (N).
    pub force: f64,
    /// a (m).
    pub contact_radius: f64,
    /// δ (m).
    pub approach: f64,
    /// a₁ (m), where the model has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub meniscus_radius: Option<f64>,
}

impl From<&SiState> for StateJson {
    fn from(s: &SiState) -> Self {
        Self {
            force: s.force,
            contact_radius: s.contact_radius,
            approach: s.approach,
            meniscus_radius: s.meniscus_radius,
        }
    }
}

impl StateJson {
    /// Every number finite?
    pub fn is_finite(&self) -> bool {
        [self.force, self.contact_radius, self.approach]
            .iter()
            .chain(self.meniscus_radius.iter())
            .all(|v| v.is_finite())
    }
}

/// The two pull-offs, and the jump under each spring of the study.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PulloffJson {
    /// Under fixed load.
    pub fixed_load: Option<StateJson>,
    /// Under fixed grips.
    pub fixed_grips: Option<StateJson>,
    /// Under each spring, in the order of the study's `stiffness`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub spring: Vec<SpringJson>,
}

/// Where a jump under a spring lands.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LandingJson {
    /// "free" (F = 0 at δ = Z) or "path" (a later part of the path stable under the spring).
    pub on: &'static str,
    /// The landing state.
    #[serde(flatten)]
    pub state: StateJson,
}

/// The pull-off under one spring (SI): the state just before the jump and where it lands.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpringJson {
    /// k (N/m).
    pub stiffness: f64,
    /// F just before the jump (N); `null` if the sphere never jumps.
    pub force: Option<f64>,
    /// a there (m).
    pub contact_radius: Option<f64>,
    /// δ there (m).
    pub approach: Option<f64>,
    /// a₁ there (m), where the model has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub meniscus_radius: Option<f64>,
    /// Z = δ + F/k at the jump (m).
    pub piezo: Option<f64>,
    /// Where the jump lies: a landmark ("D", "H") or a segment ("C-D", "bridge").
    pub at: Option<String>,
    /// Located to rounding level.
    pub converged: bool,
    /// Where it lands.
    pub landing: Option<LandingJson>,
    /// F(landing) − F(jump) (N).
    pub force_drop: Option<f64>,
    /// δ(jump) − δ(landing) (m).
    pub jump_distance: Option<f64>,
    /// The energy the jump dissipates (J): the area between the path and the spring line.
    pub energy_dissipated: Option<f64>,
    /// The most tensile force on the part of the path stable under this spring (N).
    pub min_force: Option<f64>,
}

impl From<&SpringPulloff> for SpringJson {
    fn from(s: &SpringPulloff) -> Self {
        Self {
            stiffness: s.stiffness,
            force: s.jump.map(|j| j.force),
            contact_radius: s.jump.map(|j| j.contact_radius),
            approach: s.jump.map(|j| j.approach),
            meniscus_radius: s.jump.and_then(|j| j.meniscus_radius),
            piezo: s.piezo,
            at: s.at.clone(),
            converged: s.converged,
            landing: match (s.landing, s.landing_on) {
                (Some(l), Some(on)) => Some(LandingJson {
                    on,
                    state: (&l).into(),
                }),
                _ => None,
            },
            force_drop: s.force_drop,
            jump_distance: s.jump_distance,
            energy_dissipated: s.energy_dissipated,
            min_force: s.min_force,
        }
    }
}

impl SpringJson {
    /// Every number finite?
    pub fn is_finite(&self) -> bool {
        [
            Some(self.stiffness),
            self.force,
            self.contact_radius,
            self.approach,
            self.meniscus_radius,
            self.piezo,
            self.force_drop,
            self.jump_distance,
            self.energy_dissipated,
            self.min_force,
        ]
        .iter()
        .flatten()
        .all(|v| v.is_finite())
            && self.landing.iter().all(|l| l.state.is_finite())
    }
}

/// A landmark.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LandmarkJson {
    /// Its label.
    pub name: String,
    /// What it is.
    pub description: String,
    /// Its state.
    #[serde(flatten)]
    pub state: StateJson,
}

impl From<&SiLandmark> for LandmarkJson {
    fn from(l: &SiLandmark) -> Self {
        Self {
            name: l.label.to_string(),
            description: l.description.to_string(),
            state: (&l.state).into(),
        }
    }
}

/// The quantities derived from the inputs at this humidity.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DerivedJson {
    /// λ.
    pub lambda: f64,
    /// r_k (m).
    pub kelvin_radius: f64,
    /// p* (Pa).
    pub laplace_pressure: f64,
    /// z* (m).
    pub meniscus_height: f64,
    /// w (J/m²).
    pub work_of_adhesion: f64,
    /// E* (Pa).
    pub reduced_modulus: f64,
    /// ℓ = (π w R² / K)^(1/3), the Maugis length unit.
    pub maugis_length: f64,
    /// 4πRγ cos θ.
    pub point_contact_force: f64,
}

impl From<&Derived> for DerivedJson {
    fn from(d: &Derived) -> Self {
        Self {
            lambda: d.lambda,
            kelvin_radius: d.kelvin_radius,
            laplace_pressure: d.laplace_pressure,
            meniscus_height: d.meniscus_height,
            work_of_adhesion: d.work_of_adhesion,
            reduced_modulus: d.reduced_modulus,
            maugis_length: d.units.length,
            point_contact_force: d.point_contact_force(),
        }
    }
}

impl DerivedJson {
    /// Every number finite?
    pub fn is_finite(&self) -> bool {
        [
            self.lambda,
            self.kelvin_radius,
            self.laplace_pressure,
            self.meniscus_height,
            self.work_of_adhesion,
            self.reduced_modulus,
            self.maugis_length,
            self.point_contact_force,
        ]
        .iter()
        .all(|v| v.is_finite())
    }
}

/// Work counters of a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct StatsJson {
    /// Accepted continuation steps.
    pub steps: usize,
    /// Rejected (halved) steps.
    pub rejected_steps: usize,
    /// Evaluations of G.
    pub residual_evaluations: usize,
    /// Evaluations of dG/dx.
    pub jacobian_evaluations: usize,
    /// Newton updates.
    pub newton_iterations: usize,
    /// "traced" (landmarks located on the path) or "direct" (each solved for on its own).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub method: Option<&'static str>,
    /// Wall time of the run.
    pub seconds: f64,
}

impl StatsJson {
    /// From the engine's counters.
    pub fn new(s: &Stats, seconds: f64) -> Self {
        Self {
            steps: s.accepted_steps,
            rejected_steps: s.rejected_steps,
            residual_evaluations: s.residual_evaluations,
            jacobian_evaluations: s.jacobian_evaluations,
            newton_iterations: s.newton_iterations,
            method: None,
            seconds,
        }
    }
}

/// A gap profile's summary (the points are in its CSV).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProfileJson {
    /// The load (N).
    pub force: f64,
    /// a (m).
    pub contact_radius: f64,
    /// Outer edge of the meniscus or Dugdale zone, where the model has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zone_radius: Option<f64>,
    /// Samples in the CSV.
    pub points: usize,
}

/// A point of a pull-off locus: the parameter's value (keyed by its name), both pull-offs, and
/// whether the continuation landed there or the scene asked for it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LocusEntryJson {
    /// The parameter's value, keyed by its name.
    #[serde(flatten)]
    pub parameter: std::collections::BTreeMap<&'static str, f64>,
    /// Under fixed load.
    pub fixed_load: Option<StateJson>,
    /// Under fixed grips.
    pub fixed_grips: Option<StateJson>,
    /// A locus over the stiffness: the jump under the spring.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spring: Option<SpringJson>,
    /// "requested" (a value of the scene) or "continuation" (where the fold curve landed).
    pub source: &'static str,
}

/// An event on a fold curve (a cusp, or the fold leaving the model's domain).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LocusEventJson {
    /// The event.
    pub name: &'static str,
    /// Which pull-off's curve.
    pub pulloff: &'static str,
    /// The parameter (and λ) there.
    #[serde(flatten)]
    pub parameter: std::collections::BTreeMap<&'static str, f64>,
    /// The state.
    pub state: StateJson,
}

/// One run: one study, one model, one humidity (or one locus over a parameter).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunJson {
    /// The study's kind.
    pub study: &'static str,
    /// The model, with its options ("meniscus-film-exclude-8.4e-10").
    pub model: String,
    /// The humidity.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub relative_humidity: Option<f64>,
    /// The parameter a `pulloff_locus` run goes over.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub parameter: Option<&'static str>,
    /// A locus: its points.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub locus: Option<Vec<LocusEntryJson>>,
    /// A locus: events on its fold curves.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub locus_events: Option<Vec<LocusEventJson>>,
    /// The pull-offs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pulloff: Option<PulloffJson>,
    /// The landmarks (A first).
    pub landmarks: Vec<LandmarkJson>,
    /// A profile's summary.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile: Option<ProfileJson>,
    /// A fit: parameters, standard errors, correlations, χ², AIC, BIC.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fit: Option<super::fit::FitJson>,
    /// The CSV file of this run's points, where it has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub csv: Option<String>,
    /// Warnings: where the model stops applying, what does not exist and why.
    pub warnings: Vec<String>,
    /// Set when the run failed: which run, where on the path and why.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Quantities derived from the inputs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub derived: Option<DerivedJson>,
    /// Work counters.
    pub stats: StatsJson,
}

impl RunJson {
    /// A run with nothing in it yet: the other fields are filled by struct update.
    pub fn new(study: &'static str, model: String, relative_humidity: Option<f64>) -> Self {
        Self {
            study,
            model,
            relative_humidity,
            parameter: None,
            locus: None,
            locus_events: None,
            pulloff: None,
            landmarks: Vec::new(),
            profile: None,
            fit: None,
            csv: None,
            warnings: Vec::new(),
            error: None,
            derived: None,
            stats: StatsJson::default(),
        }
    }

    /// Every number finite?
    pub fn is_finite(&self) -> bool {
        let pulloff = self.pulloff.iter().all(|p| {
            p.fixed_load
                .iter()
                .chain(p.fixed_grips.iter())
                .all(StateJson::is_finite)
                && p.spring.iter().all(SpringJson::is_finite)
        });
        let profile = self.profile.iter().all(|p| {
            [p.force, p.contact_radius]
                .iter()
                .chain(p.zone_radius.iter())
                .all(|v| v.is_finite())
        });
        let locus = self.locus.iter().flatten().all(|e| {
            e.parameter.values().all(|v| v.is_finite())
                && e.fixed_load
                    .iter()
                    .chain(e.fixed_grips.iter())
                    .all(StateJson::is_finite)
                && e.spring.iter().all(SpringJson::is_finite)
        });
        let events = self
            .locus_events
            .iter()
            .flatten()
            .all(|e| e.parameter.values().all(|v| v.is_finite()) && e.state.is_finite());
        self.relative_humidity.is_none_or(f64::is_finite)
            && locus
            && events
            && pulloff
            && profile
            && self.fit.iter().all(super::fit::is_finite)
            && self.landmarks.iter().all(|l| l.state.is_finite())
            && self.derived.iter().all(DerivedJson::is_finite)
            && self.stats.seconds.is_finite()
    }
}

/// results.json.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ResultsJson {
    /// The scene's name.
    pub scene: String,
    /// Its description.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Its notes.
    pub notes: Vec<String>,
    /// The units of every number.
    pub units: &'static str,
    /// The runs, in order.
    pub runs: Vec<RunJson>,
    /// The SVG plots written.
    pub plots: Vec<String>,
    /// Runs that failed.
    pub failures: usize,
}
