//! The records of results.json (SI units). Pull-offs that do not exist are `null`, with a warning
//! saying why; no number in a record is ever NaN or infinite (the runner checks).

use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;

use crate::continuation::Stats;
use crate::models::{Derived, SiLandmark, SiState, SpringPulloff};

/// A state (SI).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct StateJson {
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

impl StateJson {}

/// The two pull-offs, and the jump under each spring of the study.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct PulloffJson {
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
pub(crate) struct LandingJson {
    /// "free" (F = 0 at δ = Z) or "path" (a later part of the path stable under the spring).
    pub on: &'static str,
    /// The landing state.
    #[serde(flatten)]
    pub state: StateJson,
}

/// The pull-off under one spring (SI): the state just before the jump and where it lands.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct SpringJson {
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
            at: s.at.map(|a| a.to_string()),
            converged: s.converged,
            landing: match (s.landing, s.landing_on) {
                (Some(l), Some(on)) => Some(LandingJson {
                    on: on.name(),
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

impl SpringJson {}

/// Where a force curve's jump lands.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct CycleLandingJson {
    /// "contact", "bridge" or "free".
    pub on: &'static str,
    /// F (N).
    pub force: f64,
    /// δ (m).
    pub approach: f64,
    /// a (m).
    pub contact_radius: f64,
    /// a₁ (m), where the model has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub meniscus_radius: Option<f64>,
}

/// A jump of a force curve (snap-in or snap-off) at fixed Z.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct CycleJumpJson {
    /// Z (m).
    pub piezo: f64,
    /// F just before the jump (N).
    pub force: f64,
    /// δ there (m).
    pub approach: f64,
    /// a there (m).
    pub contact_radius: f64,
    /// a₁ there (m), where the model has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub meniscus_radius: Option<f64>,
    /// Where it lies: a landmark ("H", "D", "O") or a segment ("C-D").
    pub at: String,
    /// Where it lands.
    pub landing: CycleLandingJson,
    /// The energy it dissipates (J).
    pub energy_dissipated: f64,
}

impl From<&crate::models::cycle::SiCycleJump> for CycleJumpJson {
    fn from(j: &crate::models::cycle::SiCycleJump) -> Self {
        Self {
            piezo: j.piezo,
            force: j.state.force,
            approach: j.state.approach,
            contact_radius: j.state.contact_radius,
            meniscus_radius: j.state.meniscus_radius,
            at: j.at.to_string(),
            landing: CycleLandingJson {
                on: j.landing_on.name(),
                force: j.landing.force,
                approach: j.landing.approach,
                contact_radius: j.landing.contact_radius,
                meniscus_radius: j.landing.meniscus_radius,
            },
            energy_dissipated: j.energy_dissipated,
        }
    }
}

/// The force-curve cycle under one spring (SI); its points are in its CSV.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct ForceCurveJson {
    /// k (N/m).
    pub stiffness: f64,
    /// Where loading stopped (N, compressive).
    pub trigger_force: f64,
    /// The snap-in on the approach; `null`: none (the approach is stable all the way).
    pub approach_jump: Option<CycleJumpJson>,
    /// The snap-off on the retract; `null`: none (the sphere never separates).
    pub retract_jump: Option<CycleJumpJson>,
    /// The most tensile force on the retract (N): what an AFM reads as the adhesion.
    pub adhesion_force: f64,
    /// The loop area ∮ F dZ (J), the energy one cycle dissipates; `null` where the cycle does
    /// not close (the model has no force-free state out of reach).
    pub hysteresis_energy: Option<f64>,
    /// The CSV of its points.
    pub csv: Option<String>,
}

impl From<&crate::models::ForceCurve> for ForceCurveJson {
    fn from(f: &crate::models::ForceCurve) -> Self {
        Self {
            stiffness: f.stiffness,
            trigger_force: f.trigger_force,
            approach_jump: f.approach_jump.as_ref().map(Into::into),
            retract_jump: f.retract_jump.as_ref().map(Into::into),
            adhesion_force: f.adhesion_force,
            hysteresis_energy: f.hysteresis_energy,
            csv: None,
        }
    }
}

impl ForceCurveJson {}

/// A landmark: its name and state in one object (`{"name", "force", …}`). What each landmark
/// of a model is, is said once for the whole file (results.json's `landmark_descriptions`),
/// not in each of a million runs.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct LandmarkJson {
    /// The landmark's letter ("A", "C", "H", "D", …).
    pub name: String,
    /// The state at the landmark (SI).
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
        state_entries(&mut map, &self.state)?;
        map.end()
    }
}

impl From<&SiLandmark> for LandmarkJson {
    fn from(l: &SiLandmark) -> Self {
        Self {
            name: l.label.to_string(),
            state: (&l.state).into(),
        }
    }
}

/// The quantities derived from the inputs at this humidity.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct DerivedJson {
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

impl DerivedJson {}

/// Work counters of a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub(crate) struct StatsJson {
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
    pub(crate) fn new(s: &Stats, seconds: f64) -> Self {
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
pub(crate) struct ProfileJson {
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
pub(crate) struct LocusEntryJson {
    /// The parameter's value, keyed by its name (written as fields of the entry).
    pub parameter: std::collections::BTreeMap<&'static str, f64>,
    /// Under fixed load.
    pub fixed_load: Option<StateJson>,
    /// Under fixed grips.
    pub fixed_grips: Option<StateJson>,
    /// A locus over the stiffness: the jump under the spring (absent otherwise).
    pub spring: Option<SpringJson>,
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
        if let Some(spring) = &self.spring {
            map.serialize_entry("spring", spring)?;
        }
        map.serialize_entry("source", self.source)?;
        map.end()
    }
}

/// An event on a fold curve (a cusp, or the fold leaving the model's domain).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct LocusEventJson {
    /// The event's name: a cusp, or the fold leaving the model's domain.
    pub name: &'static str,
    /// Which pull-off's curve.
    pub pulloff: &'static str,
    /// The parameter (and λ) there (written as fields of the event).
    pub parameter: std::collections::BTreeMap<&'static str, f64>,
    /// The state at the event (SI).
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
pub(crate) struct RunJson {
    /// The study's kind.
    pub study: &'static str,
    /// The model, with its options ("meniscus-film-exclude-8.4e-10").
    pub model: String,
    /// The run's relative humidity (0 < RH < 1); absent for a locus.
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
    /// The fixed-load and fixed-grips pull-offs, and the jump under each spring.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pulloff: Option<PulloffJson>,
    /// A force-curve run: the cycle under each spring.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_curve: Option<Vec<ForceCurveJson>>,
    /// The landmarks (A first).
    pub landmarks: Vec<LandmarkJson>,
    /// A profile's summary.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile: Option<ProfileJson>,
    /// A fit: parameters, standard errors, correlations, χ², AIC, BIC.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fit: Option<super::fit::FitJson>,
    /// A fit of force curves: the shared parameters, each curve's offsets and adhesion.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub curve_fit: Option<super::curve_fit::CurveFitJson>,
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
    pub(crate) fn new(study: &'static str, model: String, relative_humidity: Option<f64>) -> Self {
        Self {
            study,
            model,
            relative_humidity,
            parameter: None,
            locus: None,
            locus_events: None,
            pulloff: None,
            force_curve: None,
            landmarks: Vec::new(),
            profile: None,
            fit: None,
            curve_fit: None,
            csv: None,
            warnings: Vec::new(),
            error: None,
            derived: None,
            stats: StatsJson::default(),
        }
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
            state: state.clone(),
        };
        assert_eq!(
            serde_json::to_string(&l).unwrap(),
            r#"{"name":"C","force":-1.5e-8,"contact_radius":2e-9,"approach":1e-10,"meniscus_radius":3e-9}"#
        );
        let e = LocusEntryJson {
            parameter: std::collections::BTreeMap::from([("radius", 5e-8)]),
            fixed_load: Some(state.clone()),
            fixed_grips: None,
            spring: None,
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

/// JSON written by hand for the records of results.json, a run at a time: byte for byte what
/// serde_json writes for them (compact), at a third of the cost (no key escaping, no
/// serializer plumbing per field). A test checks the two agree on a record with every field set;
/// a field added to a record must be added to its `write_json` too (that test's struct literals
/// stop compiling until it is).
pub(crate) mod fast {
    use super::*;

    /// Whether any of the 8 bytes of `x` is below 0x20, a quote or a backslash (the bytes JSON
    /// escapes), by word arithmetic instead of a test per byte.
    #[inline]
    fn needs_escape(x: u64) -> bool {
        const ONES: u64 = 0x0101_0101_0101_0101;
        const HIGH: u64 = 0x8080_8080_8080_8080;
        let below = |v: u64, n: u64| v.wrapping_sub(ONES * n) & !v & HIGH;
        let zero = |v: u64| below(v, 1);
        (below(x, 0x20) | zero(x ^ (ONES * b'"' as u64)) | zero(x ^ (ONES * b'\\' as u64))) != 0
    }

    /// A JSON string, escaped as serde_json escapes it.
    #[inline]
    pub(crate) fn string(out: &mut Vec<u8>, s: &str) {
        out.push(b'"');
        let bytes = s.as_bytes();
        // The common case: whole words with nothing to escape are copied as they are.
        let mut clean = 0;
        while clean + 8 <= bytes.len() {
            let mut word = [0u8; 8];
            word.copy_from_slice(&bytes[clean..clean + 8]);
            if needs_escape(u64::from_le_bytes(word)) {
                break;
            }
            clean += 8;
        }
        out.extend_from_slice(&bytes[..clean]);
        let mut start = clean;
        for (i, &b) in bytes.iter().enumerate().skip(clean) {
            let escape: &[u8] = match b {
                b'"' => b"\\\"",
                b'\\' => b"\\\\",
                0x08 => b"\\b",
                0x0c => b"\\f",
                b'\n' => b"\\n",
                b'\r' => b"\\r",
                b'\t' => b"\\t",
                0x00..=0x1f => b"",
                _ => continue,
            };
            out.extend_from_slice(&bytes[start..i]);
            if escape.is_empty() {
                const HEX: &[u8; 16] = b"0123456789abcdef";
                out.extend_from_slice(b"\\u00");
                out.push(HEX[(b >> 4) as usize]);
                out.push(HEX[(b & 0xf) as usize]);
            } else {
                out.extend_from_slice(escape);
            }
            start = i + 1;
        }
        out.extend_from_slice(&bytes[start..]);
        out.push(b'"');
    }

    /// A number: the shortest decimal that reads back (zmij, as serde_json), `null` if not
    /// finite.
    #[inline]
    pub(crate) fn number(out: &mut Vec<u8>, v: f64) {
        if v.is_finite() {
            out.extend_from_slice(zmij::Buffer::new().format_finite(v).as_bytes());
        } else {
            out.extend_from_slice(b"null");
        }
    }

    /// An unsigned integer.
    #[inline]
    pub(crate) fn integer(out: &mut Vec<u8>, mut n: usize) {
        let mut digits = [0u8; 20];
        let mut i = digits.len();
        loop {
            i -= 1;
            digits[i] = b'0' + (n % 10) as u8;
            n /= 10;
            if n == 0 {
                break;
            }
        }
        out.extend_from_slice(&digits[i..]);
    }

    /// An object being written: [`Object::key`] puts the comma and the key.
    pub(crate) struct Object<'a> {
        out: &'a mut Vec<u8>,
        first: bool,
    }

    impl<'a> Object<'a> {
        /// Opens `{`.
        #[inline]
        pub(crate) fn new(out: &'a mut Vec<u8>) -> Self {
            out.push(b'{');
            Self { out, first: true }
        }
        /// `"key":` (keys are the program's own names: nothing to escape), and the output for
        /// its value.
        #[inline]
        pub(crate) fn key(&mut self, key: &str) -> &mut Vec<u8> {
            if !self.first {
                self.out.push(b',');
            }
            self.first = false;
            self.out.push(b'"');
            self.out.extend_from_slice(key.as_bytes());
            self.out.extend_from_slice(b"\":");
            self.out
        }
        /// A number field.
        #[inline]
        pub(crate) fn number(&mut self, key: &str, v: f64) {
            number(self.key(key), v);
        }
        /// A string field.
        #[inline]
        pub(crate) fn string(&mut self, key: &str, s: &str) {
            string(self.key(key), s);
        }
        /// An integer field.
        #[inline]
        pub(crate) fn integer(&mut self, key: &str, n: usize) {
            integer(self.key(key), n);
        }
        /// Closes `}`.
        #[inline]
        pub(crate) fn end(self) {
            self.out.push(b'}');
        }
    }

    /// `[item, …]`.
    pub(crate) fn list<T>(out: &mut Vec<u8>, items: &[T], mut each: impl FnMut(&mut Vec<u8>, &T)) {
        out.push(b'[');
        for (i, item) in items.iter().enumerate() {
            if i > 0 {
                out.push(b',');
            }
            each(out, item);
        }
        out.push(b']');
    }

    #[inline]
    fn state_fields(o: &mut Object<'_>, s: &StateJson) {
        o.number("force", s.force);
        o.number("contact_radius", s.contact_radius);
        o.number("approach", s.approach);
        if let Some(m) = s.meniscus_radius {
            o.number("meniscus_radius", m);
        }
    }

    fn state(out: &mut Vec<u8>, s: &StateJson) {
        let mut o = Object::new(out);
        state_fields(&mut o, s);
        o.end();
    }

    #[inline]
    fn optional_state(out: &mut Vec<u8>, s: &Option<StateJson>) {
        match s {
            Some(s) => state(out, s),
            None => out.extend_from_slice(b"null"),
        }
    }

    /// The record of a path or pull-off run (what `RunJson::write_json` writes for
    /// [`crate::report::run_json`] of it), written straight from the run: no record is built,
    /// so no string is copied (a test checks the two agree).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn trace_record(
        out: &mut Vec<u8>,
        study: &str,
        model: &str,
        relative_humidity: Option<f64>,
        run: &crate::models::Run,
        csv: Option<&str>,
        seconds: f64,
    ) {
        out.reserve(4096);
        let mut o = Object::new(out);
        o.string("study", study);
        o.string("model", model);
        if let Some(rh) = relative_humidity {
            o.number("relative_humidity", rh);
        }
        let si = |s: &Option<crate::models::SiState>| s.as_ref().map(StateJson::from);
        let mut po = Object::new(o.key("pulloff"));
        optional_state(po.key("fixed_load"), &si(&run.pulloffs.fixed_load));
        optional_state(po.key("fixed_grips"), &si(&run.pulloffs.fixed_grips));
        if !run.springs.is_empty() {
            let springs: Vec<SpringJson> = run.springs.iter().map(SpringJson::from).collect();
            serialized(po.key("spring"), &springs);
        }
        po.end();
        list(o.key("landmarks"), &run.landmarks, |out, l| {
            let mut o = Object::new(out);
            o.string("name", l.label);
            state_fields(&mut o, &(&l.state).into());
            o.end();
        });
        if let Some(csv) = csv {
            o.string("csv", csv);
        }
        list(o.key("warnings"), &run.warnings, |out, w| string(out, w));
        derived(o.key("derived"), &(&run.derived).into());
        let mut stats = StatsJson::new(&run.stats, seconds);
        stats.method = Some(run.method.name());
        write_stats(o.key("stats"), &stats);
        o.end();
    }

    /// A part written by serde_json itself: the rarer records (springs, fits), where writing
    /// by hand would buy nothing.
    fn serialized<T: Serialize + ?Sized>(out: &mut Vec<u8>, v: &T) {
        // Writing into a Vec cannot fail, and every number here is finite (checked).
        let _ = serde_json::to_writer(&mut *out, v);
    }

    fn derived(out: &mut Vec<u8>, d: &DerivedJson) {
        let mut d_o = Object::new(out);
        d_o.number("lambda", d.lambda);
        d_o.number("kelvin_radius", d.kelvin_radius);
        d_o.number("laplace_pressure", d.laplace_pressure);
        d_o.number("meniscus_height", d.meniscus_height);
        d_o.number("work_of_adhesion", d.work_of_adhesion);
        d_o.number("reduced_modulus", d.reduced_modulus);
        d_o.number("maugis_length", d.maugis_length);
        d_o.number("point_contact_force", d.point_contact_force);
        d_o.end();
    }

    fn write_stats(out: &mut Vec<u8>, s: &StatsJson) {
        let mut so = Object::new(out);
        so.integer("steps", s.steps);
        so.integer("rejected_steps", s.rejected_steps);
        so.integer("residual_evaluations", s.residual_evaluations);
        so.integer("jacobian_evaluations", s.jacobian_evaluations);
        so.integer("newton_iterations", s.newton_iterations);
        if let Some(m) = s.method {
            so.string("method", m);
        }
        so.number("seconds", s.seconds);
        so.end();
    }

    impl RunJson {
        /// This record as compact JSON, appended to `out` (what `serde_json::to_writer`
        /// writes).
        pub(crate) fn write_json(&self, out: &mut Vec<u8>) {
            // Room for a typical record, so that the pushes below rarely grow the buffer.
            out.reserve(4096);
            let mut o = Object::new(out);
            o.string("study", self.study);
            o.string("model", &self.model);
            if let Some(rh) = self.relative_humidity {
                o.number("relative_humidity", rh);
            }
            if let Some(p) = self.parameter {
                o.string("parameter", p);
            }
            if let Some(locus) = &self.locus {
                list(o.key("locus"), locus, |out, e| {
                    let mut o = Object::new(out);
                    for (k, v) in &e.parameter {
                        o.number(k, *v);
                    }
                    optional_state(o.key("fixed_load"), &e.fixed_load);
                    optional_state(o.key("fixed_grips"), &e.fixed_grips);
                    if let Some(spring) = &e.spring {
                        serialized(o.key("spring"), spring);
                    }
                    o.string("source", e.source);
                    o.end();
                });
            }
            if let Some(events) = &self.locus_events {
                list(o.key("locus_events"), events, |out, e| {
                    let mut o = Object::new(out);
                    o.string("name", e.name);
                    o.string("pulloff", e.pulloff);
                    for (k, v) in &e.parameter {
                        o.number(k, *v);
                    }
                    state(o.key("state"), &e.state);
                    o.end();
                });
            }
            if let Some(p) = &self.pulloff {
                let mut po = Object::new(o.key("pulloff"));
                optional_state(po.key("fixed_load"), &p.fixed_load);
                optional_state(po.key("fixed_grips"), &p.fixed_grips);
                if !p.spring.is_empty() {
                    serialized(po.key("spring"), &p.spring);
                }
                po.end();
            }
            if let Some(f) = &self.force_curve {
                serialized(o.key("force_curve"), f);
            }
            list(o.key("landmarks"), &self.landmarks, |out, l| {
                let mut o = Object::new(out);
                o.string("name", &l.name);
                state_fields(&mut o, &l.state);
                o.end();
            });
            if let Some(p) = &self.profile {
                let mut po = Object::new(o.key("profile"));
                po.number("force", p.force);
                po.number("contact_radius", p.contact_radius);
                if let Some(z) = p.zone_radius {
                    po.number("zone_radius", z);
                }
                po.integer("points", p.points);
                po.end();
            }
            if let Some(f) = &self.fit {
                serialized(o.key("fit"), f);
            }
            if let Some(f) = &self.curve_fit {
                serialized(o.key("curve_fit"), f);
            }
            if let Some(csv) = &self.csv {
                o.string("csv", csv);
            }
            list(o.key("warnings"), &self.warnings, |out, w| string(out, w));
            if let Some(e) = &self.error {
                o.string("error", e);
            }
            if let Some(d) = &self.derived {
                derived(o.key("derived"), d);
            }
            write_stats(o.key("stats"), &self.stats);
            o.end();
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;
        use std::collections::BTreeMap;

        fn state(k: f64) -> StateJson {
            StateJson {
                force: -1.5e-8 * k,
                contact_radius: 2e-9 * k,
                approach: 0.1 + 0.2 * k,
                meniscus_radius: (k > 1.0).then_some(3e-300 * k),
            }
        }

        /// A spring's record with every field set (and a meniscus radius where `k` > 1).
        fn spring(k: f64) -> SpringJson {
            SpringJson {
                stiffness: k,
                force: Some(-1e-8 * k),
                contact_radius: Some(1e-9),
                approach: Some(-2e-10),
                meniscus_radius: (k > 1.0).then_some(3e-9),
                piezo: Some(-1e-9),
                at: Some("C-D".into()),
                converged: true,
                landing: Some(LandingJson {
                    on: "free",
                    state: state(k),
                }),
                force_drop: Some(1e-8),
                jump_distance: Some(1e-9),
                energy_dissipated: Some(1e-18),
                min_force: None,
            }
        }

        /// A curve fit's record with every field set.
        fn curve_fit_record() -> crate::report::curve_fit::CurveFitJson {
            crate::report::curve_fit::CurveFitJson {
                observable: "spring k = 1 N/m: force_curve".into(),
                data: "inline".into(),
                points: 40,
                weighted: false,
                parameters: crate::report::fit::Parameters(Vec::new()),
                order: vec!["z_offset".into()],
                correlation: vec![vec![Some(1.0)]],
                chi_square: 1e-20,
                reduced_chi_square: None,
                degrees_of_freedom: 39,
                aic: -1.5,
                bic: -1.25,
                converged: false,
                iterations: 3,
                evaluations: 9,
                curves: vec![crate::report::curve_fit::FittedCurveJson {
                    relative_humidity: 0.5,
                    points: 40,
                    z_offset: crate::report::curve_fit::OffsetJson {
                        value: 3e-9,
                        fitted: true,
                        standard_error: Some(1e-12),
                        min: Some(-1e-7),
                        max: Some(1e-7),
                    },
                    force_offset: crate::report::curve_fit::OffsetJson {
                        value: 0.0,
                        fitted: false,
                        standard_error: None,
                        min: None,
                        max: None,
                    },
                    baseline_slope: crate::report::curve_fit::OffsetJson {
                        value: 0.0,
                        fitted: false,
                        standard_error: None,
                        min: None,
                        max: None,
                    },
                    adhesion_force: -2.9e-8,
                    maugis_parameter: Some(0.75),
                    regime: Some("Maugis-Dugdale"),
                    trigger_force: 3.2e-8,
                    rms_residual: 1e-19,
                }],
                warnings: vec!["v".into()],
            }
        }

        /// A record with every field set (struct literals, so that a new field must be added
        /// here, and to `write_json`).
        fn full() -> RunJson {
            RunJson {
                study: "pulloff_locus",
                model: "meniscus-film-exclude-8.4e-10".into(),
                relative_humidity: Some(0.30000000000000004),
                parameter: Some("radius"),
                locus: Some(vec![LocusEntryJson {
                    parameter: BTreeMap::from([("radius", 5e-8)]),
                    fixed_load: Some(state(1.0)),
                    fixed_grips: None,
                    spring: Some(spring(40.0)),
                    source: "requested",
                }]),
                locus_events: Some(vec![LocusEventJson {
                    name: "cusp",
                    pulloff: "fixed_grips",
                    parameter: BTreeMap::from([("lambda", 0.937947), ("radius", 1e-7)]),
                    state: state(2.0),
                }]),
                pulloff: Some(PulloffJson {
                    fixed_load: Some(state(3.0)),
                    fixed_grips: None,
                    spring: vec![spring(0.1), spring(1e3)],
                }),
                force_curve: Some(vec![ForceCurveJson {
                    stiffness: 10.0,
                    trigger_force: 2e-8,
                    approach_jump: Some(CycleJumpJson {
                        piezo: -3e-10,
                        force: 0.0,
                        approach: -3e-10,
                        contact_radius: 0.0,
                        meniscus_radius: Some(0.0),
                        at: "H".into(),
                        landing: CycleLandingJson {
                            on: "contact",
                            force: -3e-8,
                            approach: 3e-9,
                            contact_radius: 1e-8,
                            meniscus_radius: None,
                        },
                        energy_dissipated: 1e-16,
                    }),
                    retract_jump: None,
                    adhesion_force: -5.9e-8,
                    hysteresis_energy: Some(2.4e-16),
                    csv: Some("force_curve_meniscus_rh0.05_k10.csv".into()),
                }]),
                landmarks: vec![LandmarkJson {
                    name: "quote \" backslash \\ tab \t nl \n bell \u{7} del \u{7f} é".into(),
                    state: state(4.0),
                }],
                profile: Some(ProfileJson {
                    force: 1e21,
                    contact_radius: 1e-5,
                    zone_radius: Some(123456.0),
                    points: 400,
                }),
                fit: Some(crate::report::fit::FitJson {
                    observable: "fixed_load".into(),
                    sweep: "relative_humidity",
                    data: "data/x.csv".into(),
                    points: 3,
                    weighted: true,
                    parameters: crate::report::fit::Parameters(vec![(
                        "radius",
                        crate::report::fit::FittedJson {
                            value: 5e-8,
                            standard_error: None,
                            initial: 4e-8,
                            min: 1e-9,
                            max: 1e-6,
                        },
                    )]),
                    order: vec!["radius"],
                    correlation: vec![vec![None]],
                    chi_square: 2.5,
                    reduced_chi_square: Some(1.25),
                    degrees_of_freedom: 2,
                    aic: 4.5,
                    bic: 3.6,
                    converged: true,
                    iterations: 7,
                    evaluations: 21,
                    residuals: vec![0.1, -1.5, 1.0],
                    warnings: vec!["w".into()],
                }),
                curve_fit: Some(curve_fit_record()),
                csv: Some("path_meniscus_rh0.3.csv".into()),
                warnings: vec!["w1".into(), "ü \u{1f}".into()],
                error: Some("run failed".into()),
                derived: Some(DerivedJson {
                    lambda: 3.077,
                    kelvin_radius: 1.741e-10,
                    laplace_pressure: 4.1e8,
                    meniscus_height: 3.48e-10,
                    work_of_adhesion: 0.144,
                    reduced_modulus: 1.0989e9,
                    maugis_length: 9.1e-9,
                    point_contact_force: 4.5e-8,
                }),
                stats: StatsJson {
                    steps: 94,
                    rejected_steps: 0,
                    residual_evaluations: usize::MAX,
                    jacobian_evaluations: 10,
                    newton_iterations: 250,
                    method: Some("traced"),
                    seconds: 1.3e-4,
                },
            }
        }

        #[test]
        fn strings_are_escaped_wherever_the_byte_is() {
            let mut text = String::from("0123456789abcdefghij");
            for special in ['"', '\\', '\n', '\u{1}', '\u{1f}', ' ', '\u{7f}', 'é'] {
                for at in 0..text.len() {
                    let mut t = text.clone();
                    if !t.is_char_boundary(at) {
                        continue;
                    }
                    t.insert(at, special);
                    let mut out = Vec::new();
                    string(&mut out, &t);
                    assert_eq!(
                        String::from_utf8(out).unwrap(),
                        serde_json::to_string(&t).unwrap(),
                        "{t:?}"
                    );
                }
            }
            text.clear();
            let mut out = Vec::new();
            string(&mut out, &text);
            assert_eq!(out, b"\"\"");
        }

        #[test]
        fn hand_written_json_is_serde_json_byte_for_byte() {
            let mut records = vec![full(), RunJson::new("path", "jkr".into(), None)];
            let mut nan = full();
            nan.stats.seconds = f64::NAN;
            records.push(nan);
            for r in records {
                let mut out = Vec::new();
                r.write_json(&mut out);
                assert_eq!(
                    String::from_utf8(out).unwrap(),
                    serde_json::to_string(&r).unwrap()
                );
            }
        }
    }
}
