//! Scenes: JSON in, validated studies out. Every bad field is reported with its JSON path, its
//! value and what is allowed, before anything runs or is written.

pub(crate) mod curve_fit;
mod families;
pub mod file;
pub(crate) mod fit;
mod json;
pub mod limits;
mod run;
mod validate;

pub use self::{
    families::{family, Family, FAMILIES},
    run::{run_each, FitRun, ProfileRun, RunData, RunRecord},
    validate::{
        check_conditions, check_stiffness, check_trigger_force, default_path_settings, parse_model,
    },
};
pub(crate) use run::{execute, run_count, runs_per_model};

use std::path::Path;

use thiserror::Error;

use crate::continuation::Settings;
use crate::models::{Conditions, InputError, ModelRef, Sweep};
use file::*;

/// A scene that cannot be used.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum SceneError {
    /// The file cannot be read.
    #[error("cannot read scene file {file}: {message}")]
    Io {
        /// The scene file's path, as given.
        file: String,
        /// Why it cannot be read: the I/O error, too large, or not UTF-8.
        message: String,
    },
    /// The JSON does not fit the scene format.
    #[error("invalid scene: {path}: {message}")]
    Parse {
        /// The JSON path of the bad part.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A value out of its range: the library's [`InputError`], its field the JSON path of the
    /// value in the scene (the one error shape of "field, value, allowed" that scenes, the
    /// library and the Python package share).
    #[error("invalid scene: {} = {}: allowed {}", .0.field, .0.value, .0.allowed)]
    Invalid(InputError),
}

impl From<InputError> for SceneError {
    /// A library input error as a scene error, its value shown as messages show values.
    fn from(e: InputError) -> Self {
        SceneError::Invalid(InputError {
            value: shown(e.value),
            ..e
        })
    }
}

fn invalid(
    path: impl Into<String>,
    value: impl ToString,
    allowed: impl Into<String>,
) -> SceneError {
    InputError::new(path, value, allowed).into()
}

/// The longest offending value a message quotes whole (characters).
const MAX_SHOWN: usize = 120;

/// An offending value as a message shows it: a number in its shortest form (`1e-300`, not the
/// 301 digits of f64's Display), a long value cut with its length said.
fn shown(value: String) -> String {
    if value.len() > 24 && !value.contains(['e', 'E']) {
        if let Ok(v) = value.parse::<f64>() {
            return format!("{v:?}");
        }
    }
    let count = value.chars().count();
    if count > MAX_SHOWN {
        let head: String = value.chars().take(MAX_SHOWN).collect();
        return format!("{head}… ({count} characters)");
    }
    value
}

/// What a study computes.
#[derive(Clone, Debug, PartialEq)]
pub enum Study {
    /// The whole path of each model at each humidity.
    Path {
        /// The load at the start (N).
        start_force: f64,
        /// Stiffnesses of the springs (N/m).
        stiffness: Vec<f64>,
    },
    /// The pull-offs only.
    Pulloff {
        /// The load at the start (N).
        start_force: f64,
        /// Stiffnesses of the springs (N/m).
        stiffness: Vec<f64>,
    },
    /// The gap profile at a load.
    Profile {
        /// The load (N).
        force: f64,
        /// The largest radius (m); by default from the equilibria.
        r_max: Option<f64>,
        /// Points along r.
        points: usize,
    },
    /// The force-curve cycle under each spring.
    ForceCurve {
        /// Stiffnesses of the springs (N/m).
        stiffness: Vec<f64>,
        /// Where loading stops (N); `None`: twice each model's fixed-load pull-off tension.
        trigger_force: Option<f64>,
    },
    /// Pull-offs against a parameter, by fold continuation where possible.
    PulloffLocus {
        /// The parameter swept.
        sweep: Sweep,
        /// Its values (SI; θ in degrees, RH a fraction): the scene's humidities for RH.
        values: Vec<f64>,
    },
    /// Every model fitted to measured values.
    Fit(fit::FitStudy),
}

impl Study {
    /// Its kind as in scenes.
    pub(crate) fn name(&self) -> &'static str {
        match self {
            Study::Path { .. } => "path",
            Study::Pulloff { .. } => "pulloff",
            Study::ForceCurve { .. } => "force_curve",
            Study::Profile { .. } => "profile",
            Study::PulloffLocus { .. } => "pulloff_locus",
            Study::Fit(_) => "fit",
        }
    }
}

/// A quantity of a state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// The applied load F, compressive positive (plotted in nN).
    Force,
    /// The contact radius a (plotted in nm).
    ContactRadius,
    /// The approach δ (plotted in nm).
    Approach,
    /// The meniscus radius a₁ (plotted in nm).
    MeniscusRadius,
}

/// A plot asked for by the scene.
#[derive(Clone, Debug, PartialEq)]
pub enum Plot {
    /// Paths of the path study.
    Path {
        /// The x quantity.
        x: Quantity,
        /// The y quantity.
        y: Quantity,
        /// Output file name.
        file: String,
        /// The figure's title (empty when the scene gives none).
        title: String,
        /// Draw the fixed-load pull-off locus.
        fixed_load_locus: bool,
        /// Draw the fixed-grips pull-off locus.
        fixed_grips_locus: bool,
        /// Humidities on each locus.
        locus_points: usize,
        /// Visible x range (SI).
        x_range: Option<[f64; 2]>,
        /// Visible y range (SI).
        y_range: Option<[f64; 2]>,
        /// Draw the main model dashed where it is unstable under this control (`None`: solid).
        unstable: Option<crate::models::Control>,
    },
    /// The force curves an AFM records under springs (approach and retract), one panel per
    /// stiffness.
    ForceCurve {
        /// Output file name.
        file: String,
        /// The figure's title (empty when the scene gives none).
        title: String,
        /// The springs (N/m), each listed by a force_curve study.
        stiffness: Vec<f64>,
        /// The humidity of the curves.
        relative_humidity: f64,
    },
    /// Pull-offs against the swept parameter.
    Pulloff {
        /// Output file name.
        file: String,
        /// The figure's title (empty when the scene gives none).
        title: String,
        /// Panels, top to bottom.
        panels: Vec<PanelFile>,
        /// Draw the main model dashed where z* is below this film thickness (m).
        film_threshold: Option<f64>,
        /// The parameter on the x axis (`None`: a locus's if any, else the humidity).
        parameter: Option<Sweep>,
    },
    /// A fit's data, fitted curves and residuals.
    Fit {
        /// Output file name.
        file: String,
        /// The figure's title (empty when the scene gives none).
        title: String,
        /// Index of the fit study.
        study: usize,
        /// Logarithmic x axis.
        log_x: bool,
    },
    /// Gap profiles.
    Profile {
        /// Output file name.
        file: String,
        /// The figure's title (empty when the scene gives none).
        title: String,
        /// A horizontal line at this gap (m).
        film_line: Option<f64>,
        /// Visible y range (SI).
        y_range: Option<[f64; 2]>,
    },
}

impl Plot {
    /// Its file name.
    pub fn file(&self) -> &str {
        match self {
            Plot::Path { file, .. }
            | Plot::Pulloff { file, .. }
            | Plot::Profile { file, .. }
            | Plot::Fit { file, .. }
            | Plot::ForceCurve { file, .. } => file,
        }
    }
}

/// A validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Its name (the default output folder).
    pub name: String,
    /// Free text.
    pub description: Option<String>,
    /// Assumptions stated with the results.
    pub notes: Vec<String>,
    /// Sphere, liquid and temperature; its relative humidity is a placeholder.
    pub conditions: Conditions,
    /// The liquid is the default water (its runs are warned outside water's liquid range).
    pub water: bool,
    /// The relative humidities the studies run at (0 < RH < 1).
    pub humidities: Vec<f64>,
    /// The main model first, then the comparisons.
    pub models: Vec<ModelRef>,
    /// The studies, in order.
    pub studies: Vec<Study>,
    /// The plots to draw, in the scene's order.
    pub plots: Vec<Plot>,
    /// Engine settings of pull-off, profile and locus studies.
    pub settings: Settings,
    /// The settings of `path` studies: as `settings`, but with points spaced for smooth curves
    /// by the turning of the tangent (max_angle ≤ 0.15 rad, so about 4° a step where the path
    /// bends, and the straight parts not oversampled) unless the scene sets max_angle or ds_max
    /// itself.
    pub path_settings: Settings,
}

impl Scene {
    /// The conditions at one humidity.
    pub(crate) fn at(&self, relative_humidity: f64) -> Conditions {
        Conditions {
            relative_humidity,
            ..self.conditions
        }
    }
}

/// Reads and validates a scene file.
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    use std::io::Read;
    let io = |message: String| SceneError::Io {
        file: path.display().to_string(),
        message,
    };
    let file = std::fs::File::open(path).map_err(|e| io(e.to_string()))?;
    // Read at most one byte more than allowed: a larger file (or an endless one, a pipe or
    // /dev/zero) is refused without being read whole.
    let mut bytes = Vec::new();
    file.take(limits::MAX_SCENE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| io(e.to_string()))?;
    if bytes.len() as u64 > limits::MAX_SCENE_BYTES {
        return Err(io(format!(
            "larger than {} bytes (the largest scene file allowed)",
            limits::MAX_SCENE_BYTES
        )));
    }
    let text = String::from_utf8(bytes).map_err(|e| io(format!("not UTF-8 text: {e}")))?;
    parse_in(&text, path.parent())
}

/// Parses and validates scene JSON.
///
/// ```
/// let scene = pulloff::scene::parse(r#"{
///     "name": "dry",
///     "sphere": {"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
///     "relative_humidity": {"from": 0.05, "to": 0.25, "points": 3},
///     "model": {"kind": "meniscus"},
///     "compare": [{"kind": "jkr"}],
///     "studies": [{"kind": "pulloff"}]
/// }"#).unwrap();
/// assert_eq!(scene.humidities.len(), 3);
/// assert_eq!(scene.humidities[2], 0.25);
/// assert_eq!(scene.models[1].name(), "JKR");
/// // Errors name the field, its value and what is allowed.
/// let bad = pulloff::scene::parse(r#"{"name": "x", "sphere": {"radius": -1, "youngs_modulus": 1e9,
///     "poisson_ratio": 0.3}, "relative_humidity": 0.5, "model": {"kind": "meniscus"},
///     "studies": [{"kind": "pulloff"}]}"#).unwrap_err();
/// assert!(bad.to_string().contains("sphere.radius = -1"));
/// ```
pub fn parse(text: &str) -> Result<Scene, SceneError> {
    parse_in(text, None)
}

/// The number literal a "number out of range" error of serde_json stopped at (1e400: JSON has
/// no limit, a double has), read back from `text` at the error's line and column (serde_json's
/// column counts bytes), cut to 24 characters with "…".
fn out_of_range(text: &str, e: &serde_json::Error) -> Option<String> {
    if !e.to_string().starts_with("number out of range") {
        return None;
    }
    let line = text.lines().nth(e.line().checked_sub(1)?)?;
    let mut end = e.column().min(line.len());
    while !line.is_char_boundary(end) {
        end -= 1;
    }
    let number = |c: char| c.is_ascii_digit() || "+-.eE".contains(c);
    // The line up to the error, less what follows the number, then the number's own run.
    let head = line[..end].trim_end_matches(|c: char| !number(c));
    let start = head
        .char_indices()
        .rev()
        .find(|&(_, c)| !number(c))
        .map_or(0, |(i, c)| i + c.len_utf8());
    let literal = &head[start..];
    (!literal.is_empty()).then(|| cut(literal, 24))
}

/// The list and index of a path "studies[i]" or "plots[i]" (their items' own fields lose their
/// path inside the tagged item: serde reads it whole first).
fn study_path(path: &str) -> Option<(&'static str, usize)> {
    ["studies", "plots"].into_iter().find_map(|list| {
        let i = path
            .strip_prefix(list)?
            .strip_prefix('[')?
            .strip_suffix(']')?;
        Some((list, i.parse().ok()?))
    })
}

/// The field of the study or plot at `path` whose value a type error names ("invalid type:
/// string \"1e\", expected f64"), as "field = value", when exactly one of its fields has that
/// value.
fn study_field(text: &str, path: &str, message: &str) -> Option<String> {
    let found = message
        .strip_prefix("invalid type: ")?
        .split(", expected")
        .next()?;
    let (list, i) = study_path(path)?;
    let scene: serde_json::Value = serde_json::from_str(text).ok()?;
    let study = scene.get(list)?.get(i)?.as_object()?;
    // serde's words for a value of the wrong type (its `Unexpected`).
    let described = |v: &serde_json::Value| match v {
        serde_json::Value::String(s) => format!("string {s:?}"),
        serde_json::Value::Bool(b) => format!("boolean `{b}`"),
        serde_json::Value::Array(_) => "sequence".into(),
        serde_json::Value::Object(_) => "map".into(),
        serde_json::Value::Number(n) if n.is_f64() => format!("floating point `{n}`"),
        serde_json::Value::Number(n) => format!("integer `{n}`"),
        serde_json::Value::Null => "null".into(),
    };
    let mut fields = study
        .iter()
        .filter(|(k, v)| *k != "kind" && described(v) == found);
    let (name, value) = fields.next()?;
    if fields.next().is_some() {
        return None;
    }
    Some(format!("{name} = {}", cut(&value.to_string(), 60)))
}

/// `text` cut to its first `chars` characters, with "…" where something was cut.
pub(crate) fn cut(text: &str, chars: usize) -> String {
    match text.char_indices().nth(chars) {
        Some((i, _)) => format!("{}…", &text[..i]),
        None => text.to_string(),
    }
}

/// Parses and validates scene JSON whose relative file names (a fit's data) are in `dir` (the
/// current folder if `None`).
pub fn parse_in(text: &str, dir: Option<&Path>) -> Result<Scene, SceneError> {
    // A byte-order mark (some editors write one) is not JSON, and not part of the scene.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.len() as u64 > limits::MAX_SCENE_BYTES {
        return Err(SceneError::Parse {
            path: "(top level)".into(),
            message: format!("the scene is larger than {} bytes", limits::MAX_SCENE_BYTES),
        });
    }
    // Duplicate keys and the number of values, in one linear pass; a syntax error is left to
    // the reading below, which names its JSON path.
    if let Err(e) = json::check(text) {
        if e.classify() == serde_json::error::Category::Data {
            return Err(SceneError::Parse {
                path: "(text)".into(),
                message: e.to_string(),
            });
        }
    }
    let de = &mut serde_json::Deserializer::from_str(text);
    let file: SceneFile = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let message = match out_of_range(text, &inner) {
            Some(literal) => format!(
                "{literal} is beyond the range of a double (about ±1.8e308): allowed a finite \
                 number at line {} column {}",
                inner.line(),
                inner.column()
            ),
            None => {
                let message = inner.to_string();
                match study_field(text, &path, &message) {
                    Some(field) => format!("{field}: {message}"),
                    None => message,
                }
            }
        };
        SceneError::Parse {
            path: if path == "." {
                "(top level)".into()
            } else {
                path
            },
            message,
        }
    })?;
    de.end().map_err(|e| SceneError::Parse {
        path: "(text)".into(),
        message: e.to_string(),
    })?;
    validate::validate(file, dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offending_values_are_shown_short() {
        assert_eq!(shown(format!("{}", 1e-300)), "1e-300");
        assert_eq!(shown(format!("{}", 1.5e300)), "1.5e300");
        assert_eq!(shown("0.1".into()), "0.1");
        assert_eq!(shown("\"short text\"".into()), "\"short text\"");
        let long = "x".repeat(1000);
        let s = shown(long);
        assert!(
            s.ends_with("… (1000 characters)") && s.chars().count() < 150,
            "{s}"
        );
    }

    const MINIMAL: &str = r#"{
        "name": "rh05",
        "sphere": {"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
        "liquid": {"surface_tension": 0.072, "molecular_volume": 3.0e-29, "contact_angle_deg": 0.0},
        "temperature": 300.0,
        "relative_humidity": [0.05, 0.35],
        "model": {"kind": "meniscus"},
        "studies": [{"kind": "path"}, {"kind": "pulloff"}]
    }"#;

    fn with(field: &str, value: &str) -> String {
        let mut v: serde_json::Value = serde_json::from_str(MINIMAL).unwrap();
        let parts: Vec<&str> = field.split('.').collect();
        let mut target = &mut v;
        for p in &parts[..parts.len() - 1] {
            target = &mut target[*p];
        }
        target[parts[parts.len() - 1]] = serde_json::from_str(value).unwrap();
        v.to_string()
    }

    #[test]
    fn the_issue_example_is_accepted() {
        let s = parse(MINIMAL).unwrap();
        assert_eq!(s.humidities, vec![0.05, 0.35]);
        assert_eq!(s.studies.len(), 2);
        assert_eq!(s.models[0].kind(), "meniscus");
    }

    #[test]
    fn humidity_forms() {
        let s = parse(&with("relative_humidity", "0.5")).unwrap();
        assert_eq!(s.humidities, vec![0.5]);
        let s = parse(&with(
            "relative_humidity",
            r#"{"from": 0.01, "to": 0.99, "points": 3}"#,
        ))
        .unwrap();
        assert_eq!(s.humidities, vec![0.01, 0.5, 0.99]);
        let s = parse(&with(
            "relative_humidity",
            r#"{"from": 0.001, "to": 0.1, "points": 3, "spacing": "log"}"#,
        ))
        .unwrap();
        assert!((s.humidities[1] - 0.01).abs() < 1e-15);
    }

    #[test]
    fn errors_name_the_json_path() {
        let cases = [
            (with("sphere.radius", "-1"), "sphere.radius = -1"),
            (
                with("sphere.youngs_modulus", "-1"),
                "sphere.youngs_modulus = -1",
            ),
            (
                with("relative_humidity", "[0.5, 1.2]"),
                "relative_humidity[1] = 1.2",
            ),
            (with("relative_humidity", "[]"), "relative_humidity = []"),
            (
                with("sphere.poisson_ratio", "0.7"),
                "sphere.poisson_ratio = 0.7",
            ),
            (
                with("liquid.contact_angle_deg", "90"),
                "liquid.contact_angle_deg = 90",
            ),
            (with("temperature", "0"), "temperature = 0"),
            (
                with(
                    "relative_humidity",
                    r#"{"from": 0.5, "to": 0.1, "points": 4}"#,
                ),
                "relative_humidity.from = 0.5",
            ),
            (
                with(
                    "relative_humidity",
                    r#"{"from": 0.1, "to": 0.5, "points": 0}"#,
                ),
                "relative_humidity.points = 0",
            ),
            (with("sphere.colour", "1"), "sphere"),
            (with("model.kind", "\"hertz\""), "model.kind"),
            (with("sphere.radius", "\"big\""), "sphere.radius"),
        ];
        for (text, expected) in cases {
            let e = parse(&text).unwrap_err().to_string();
            assert!(e.contains(expected), "{e:?} should contain {expected:?}");
        }
        let e = parse(&with("sphere.colour", "1")).unwrap_err().to_string();
        assert!(e.contains("unknown field `colour`"), "{e}");
    }

    #[test]
    fn nan_is_not_json() {
        let text = MINIMAL.replace("5e-8", "NaN");
        let e = parse(&text).unwrap_err().to_string();
        assert!(e.contains("sphere.radius"), "{e}");
    }
}
