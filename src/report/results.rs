//! The records of results.json (SI units). Pull-offs that do not exist are `null`, with a warning
//! saying why; no number in a record is ever NaN or infinite (the runner checks).

use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;

use crate::continuation::Stats;
use crate::models::{Derived, SiLandmark, SiState};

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

/// The two pull-offs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PulloffJson {
    /// Under fixed load.
    pub fixed_load: Option<StateJson>,
    /// Under fixed grips.
    pub fixed_grips: Option<StateJson>,
}

/// A landmark: its name, description and state in one object (`{"name", "description",
/// "force", …}`).
#[derive(Clone, Debug, PartialEq)]
pub struct LandmarkJson {
    /// Its label.
    pub name: String,
    /// What it is.
    pub description: String,
    /// Its state.
    pub state: StateJson,
}

/// The fields of a state, written into an open map (instead of `#[serde(flatten)]`, which goes
/// through a buffering serializer at several times the cost).
fn state_entries<M: SerializeMap>(map: &mut M, s: &StateJson) -> Result<(), M::Error> {
    map.serialize_entry("force", &s.force)?;
    map.serialize_entry("contact_radius", &s.contact_radius)?;
    map.serialize_entry("approach", &s.approach)?;
    if let Some(m) = s.meniscus_radius {
        map.serialize_entry("meniscus_radius", &m)?;
    }
    Ok(())
}

impl Serialize for LandmarkJson {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(None)?;
        map.serialize_entry("name", &self.name)?;
        map.serialize_entry("description", &self.description)?;
        state_entries(&mut map, &self.state)?;
        map.end()
    }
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
#[derive(Clone, Debug, PartialEq)]
pub struct LocusEntryJson {
    /// The parameter's value, keyed by its name (written as fields of the entry).
    pub parameter: std::collections::BTreeMap<&'static str, f64>,
    /// Under fixed load.
    pub fixed_load: Option<StateJson>,
    /// Under fixed grips.
    pub fixed_grips: Option<StateJson>,
    /// "requested" (a value of the scene) or "continuation" (where the fold curve landed).
    pub source: &'static str,
}

impl Serialize for LocusEntryJson {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(None)?;
        for (k, v) in &self.parameter {
            map.serialize_entry(k, v)?;
        }
        map.serialize_entry("fixed_load", &self.fixed_load)?;
        map.serialize_entry("fixed_grips", &self.fixed_grips)?;
        map.serialize_entry("source", self.source)?;
        map.end()
    }
}

/// An event on a fold curve (a cusp, or the fold leaving the model's domain).
#[derive(Clone, Debug, PartialEq)]
pub struct LocusEventJson {
    /// The event.
    pub name: &'static str,
    /// Which pull-off's curve.
    pub pulloff: &'static str,
    /// The parameter (and λ) there (written as fields of the event).
    pub parameter: std::collections::BTreeMap<&'static str, f64>,
    /// The state.
    pub state: StateJson,
}

impl Serialize for LocusEventJson {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(None)?;
        map.serialize_entry("name", self.name)?;
        map.serialize_entry("pulloff", self.pulloff)?;
        for (k, v) in &self.parameter {
            map.serialize_entry(k, v)?;
        }
        map.serialize_entry("state", &self.state)?;
        map.end()
    }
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
            && self.landmarks.iter().all(|l| l.state.is_finite())
            && self.derived.iter().all(DerivedJson::is_finite)
            && self.stats.seconds.is_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_written_records_match_what_flatten_wrote() {
        let state = StateJson {
            force: -1.5e-8,
            contact_radius: 2e-9,
            approach: 1e-10,
            meniscus_radius: Some(3e-9),
        };
        let l = LandmarkJson {
            name: "C".into(),
            description: "fold".into(),
            state: state.clone(),
        };
        assert_eq!(
            serde_json::to_string(&l).unwrap(),
            r#"{"name":"C","description":"fold","force":-1.5e-8,"contact_radius":2e-9,"approach":1e-10,"meniscus_radius":3e-9}"#
        );
        let e = LocusEntryJson {
            parameter: std::collections::BTreeMap::from([("radius", 5e-8)]),
            fixed_load: Some(state.clone()),
            fixed_grips: None,
            source: "requested",
        };
        let v: serde_json::Value = serde_json::to_value(&e).unwrap();
        assert_eq!(v["radius"], 5e-8);
        assert!(v["fixed_grips"].is_null());
        assert_eq!(v["source"], "requested");
        let ev = LocusEventJson {
            name: "cusp",
            pulloff: "fixed_load",
            parameter: std::collections::BTreeMap::from([("lambda", 0.9), ("radius", 1e-7)]),
            state,
        };
        let v: serde_json::Value = serde_json::to_value(&ev).unwrap();
        assert_eq!(v["lambda"], 0.9);
        assert_eq!(v["state"]["force"], -1.5e-8);
    }
}
