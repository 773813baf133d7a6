//! The JSON scene format, as read (serde) and documented (`pulloff schema`, schemars). Every
//! struct denies unknown fields; ranges are checked in `validate`.

use schemars::JsonSchema;
use serde::Deserialize;

/// A pulloff scene: one sphere, a set of humidities, a model (plus models to compare with), the
/// studies to run and the plots to draw. SI units throughout.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Name of the scene; the default output folder is `output/<name>/`. Letters, digits, `-`,
    /// `_` and `.`.
    pub name: String,
    /// Free text, echoed into results.json.
    #[serde(default)]
    pub description: Option<String>,
    /// Assumptions worth stating with the results (echoed into results.json).
    #[serde(default)]
    pub notes: Vec<String>,
    /// The elastic sphere (the substrate is rigid).
    pub sphere: SphereFile,
    /// The condensing liquid; water by default.
    #[serde(default)]
    pub liquid: LiquidFile,
    /// Temperature (K); 300 by default.
    #[serde(default)]
    pub temperature: Option<f64>,
    /// Relative humidity, 0 < RH < 1: a number, a list, or {"from", "to", "points", "spacing"}.
    #[schemars(with = "HumidityFile")]
    pub relative_humidity: serde_json::Value,
    /// The model the studies are about: `{"kind": …}` and that model's options.
    #[schemars(schema_with = "model_schema")]
    pub model: serde_json::Value,
    /// Models to run beside it, for comparison (each gets the same studies).
    #[serde(default)]
    #[schemars(schema_with = "models_schema")]
    pub compare: Vec<serde_json::Value>,
    /// What to compute, in order.
    pub studies: Vec<StudyFile>,
    #[serde(default)]
    /// The SVG plots to draw.
    pub plots: Vec<PlotFile>,
    /// Overrides of the continuation engine's settings.
    #[serde(default)]
    pub continuation: Option<ContinuationFile>,
}

#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
/// The elastic sphere.
pub struct SphereFile {
    /// R (m), > 0.
    pub radius: f64,
    /// E (Pa), > 0.
    pub youngs_modulus: f64,
    /// ν, −1 < ν ≤ 0.5.
    pub poisson_ratio: f64,
}

#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
/// The condensing liquid.
pub struct LiquidFile {
    /// γ (N/m); 0.072 by default.
    #[serde(default)]
    pub surface_tension: Option<f64>,
    /// v_m (m³); 3.0e-29 by default.
    #[serde(default)]
    pub molecular_volume: Option<f64>,
    /// θ (degrees), 0 ≤ θ < 90; 0 by default.
    #[serde(default)]
    pub contact_angle_deg: Option<f64>,
}

/// How relative humidities may be given (documentation of the `relative_humidity` field).
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(untagged)]
#[allow(dead_code)]
pub(crate) enum HumidityFile {
    /// One humidity.
    One(f64),
    /// A list of humidities, each once.
    List(Vec<f64>),
    /// Evenly spaced humidities.
    Range(HumidityRange),
}

#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
/// Evenly spaced humidities from `from` to `to`.
pub(crate) struct HumidityRange {
    /// The first (0 < RH < 1).
    pub from: f64,
    /// The last (0 < RH < 1).
    pub to: f64,
    /// Number of values, ≥ 1 (from and to included when ≥ 2).
    pub points: u64,
    /// "linear" (default) or "log".
    #[serde(default)]
    pub spacing: Option<Spacing>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
/// How values are spaced.
pub enum Spacing {
    /// Equal differences.
    Linear,
    /// Equal ratios.
    Log,
}

/// The schema of a model object: one of the registered families'.
fn model_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
    let one_of: Vec<serde_json::Value> = super::FAMILIES
        .iter()
        .map(|f| f.schema(generator).to_value())
        .collect();
    schemars::json_schema!({ "oneOf": one_of })
}

fn models_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
    let item = model_schema(generator).to_value();
    schemars::json_schema!({ "type": "array", "items": item })
}

/// What to compute for each model and humidity.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum StudyFile {
    /// Trace the whole detachment path and keep its points (one CSV per path).
    Path {
        /// Load at the start of the path (N); 0 (the paper's point A) by default.
        #[serde(default)]
        start_force: Option<f64>,
        /// Springs the sphere is pulled through (N/m, 1e-12 <= k <= 1e12): a number or a list; each
        /// gets its jump, landing and dissipated energy, and a stability column in the CSV.
        #[serde(default)]
        stiffness: Option<StiffnessFile>,
    },
    /// Landmarks and pull-off values only: no points are kept and no CSV is written.
    Pulloff {
        /// Load at the start of the path (N); 0 by default.
        #[serde(default)]
        start_force: Option<f64>,
        /// Springs the sphere is pulled through (N/m, 1e-12 <= k <= 1e12): a number or a list.
        #[serde(default)]
        stiffness: Option<StiffnessFile>,
    },
    /// The whole force curve an AFM records under each spring: approach from out of reach,
    /// snap-in, loading to the trigger force, retract, snap-off (one CSV per run and spring).
    ForceCurve {
        /// Springs (N/m, finite and > 0): a number or a list.
        stiffness: StiffnessFile,
        /// Where loading stops (N, compressive, 0 <= F < 4E*R²/3); by default twice the
        /// tension of each model's fixed-load pull-off.
        #[serde(default)]
        trigger_force: Option<f64>,
    },
    /// Pull-off values as a function of one parameter, by continuing the folds themselves in
    /// that parameter (one run per model); over the scene's humidities by default.
    PulloffLocus {
        /// "relative_humidity" (over the scene's humidities), or "youngs_modulus", "radius",
        /// "contact_angle_deg", "stiffness" (N/m) over from..to at the scene's first humidity.
        #[serde(default)]
        parameter: Option<SweepFile>,
        #[serde(default)]
        /// First value of the parameter (SI; degrees for the contact angle).
        from: Option<f64>,
        #[serde(default)]
        /// Last value of the parameter.
        to: Option<f64>,
        /// Values reported, ≥ 2 (besides the points where the continuation landed).
        #[serde(default)]
        points: Option<u64>,
        #[serde(default)]
        /// "linear" (default) or "log".
        spacing: Option<Spacing>,
    },
    /// Fit every model of the scene to measured values (one fit per model): the parameters with
    /// standard errors and correlations, χ², AIC and BIC, and the residuals.
    Fit(super::fit::FitFile),
    /// The deformed gap z(r) at a given load (the paper's Fig. 4).
    Profile {
        /// Load (N); 0 by default.
        #[serde(default)]
        force: Option<f64>,
        /// Largest radius (m); by default 2.5 × the largest zone or contact radius.
        #[serde(default)]
        r_max: Option<f64>,
        /// Points along r, ≥ 2; 400 by default.
        #[serde(default)]
        points: Option<u64>,
    },
}

/// Spring stiffnesses: one or a list (N/m).
#[derive(Debug, Clone, JsonSchema)]
#[serde(untagged)]
pub enum StiffnessFile {
    /// One spring.
    One(f64),
    /// Several, in the order their results are reported.
    List(Vec<f64>),
}

// By hand, for a message that names the field and says what is allowed (an untagged enum's says
// only that nothing matched, naming the Rust type, and a study's fields lose their JSON path
// inside the tagged study).
impl<'de> Deserialize<'de> for StiffnessFile {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = serde_json::Value::deserialize(d)?;
        let bad = || {
            let shown = super::cut(&v.to_string(), 60);
            serde::de::Error::custom(format!(
                "stiffness = {shown}: allowed a stiffness in N/m (a number) or a non-empty list of them"
            ))
        };
        match &v {
            serde_json::Value::Number(n) => n.as_f64().map(StiffnessFile::One).ok_or_else(bad),
            serde_json::Value::Array(items) => items
                .iter()
                .map(|x| x.as_f64().ok_or_else(bad))
                .collect::<Result<Vec<f64>, _>>()
                .map(StiffnessFile::List),
            _ => Err(bad()),
        }
    }
}

/// A parameter a pull-off locus runs over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SweepFile {
    /// Relative humidity (over the scene's humidities).
    RelativeHumidity,
    /// Young's modulus E (Pa).
    YoungsModulus,
    /// Sphere radius R (m).
    Radius,
    /// Contact angle θ (degrees).
    ContactAngleDeg,
    /// Stiffness k of the spring the sphere is pulled through (N/m): the jump against k.
    Stiffness,
}

/// A physical quantity of a state along a path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum QuantityFile {
    /// F (N).
    Force,
    /// a (m).
    ContactRadius,
    /// δ (m).
    Approach,
    /// a₁ (m).
    MeniscusRadius,
}

/// A panel of a pull-off plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PanelFile {
    /// −F of the fixed-load pull-off (tension, N).
    Force,
    /// a† (m).
    ContactRadius,
    /// δ† (fixed load) and δ†† (fixed grips) (m).
    Approach,
    /// δ† alone (m).
    FixedLoadApproach,
    /// −δ†† (m), on a log axis where it spans decades.
    RuptureDistance,
    /// −F just before the jump under each spring of the `pulloff` study (N), beside the
    /// fixed-load and fixed-grips pull-offs.
    SpringForce,
}

/// A pull-off locus drawn over a path plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum LocusFile {
    /// The fixed-load pull-off (C).
    FixedLoad,
    /// The fixed-grips pull-off (H).
    FixedGrips,
}

#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
/// A plot to draw.
pub enum PlotFile {
    /// Paths of the `path` study: y against x, landmarks labelled.
    Path {
        /// The quantity on the x axis.
        x: QuantityFile,
        /// The quantity on the y axis.
        y: QuantityFile,
        /// Output file name (.svg); by default from the axes.
        #[serde(default)]
        file: Option<String>,
        #[serde(default)]
        /// Title above the plot.
        title: Option<String>,
        /// Pull-off loci of the main model across the scene's humidity range.
        #[serde(default)]
        loci: Vec<LocusFile>,
        /// Humidities on each locus, ≥ 2; 60 by default.
        #[serde(default)]
        locus_points: Option<u64>,
        /// Draw the main model's unstable parts dashed: "fixed_load" (default), "fixed_grips" or
        /// "none".
        #[serde(default)]
        unstable: Option<UnstableFile>,
        /// Visible x range [min, max] (SI).
        #[serde(default)]
        x_range: Option<[f64; 2]>,
        #[serde(default)]
        /// Visible y range [min, max] (SI).
        y_range: Option<[f64; 2]>,
    },
    /// Pull-off values of the `pulloff` study against relative humidity, one panel each.
    Pulloff {
        #[serde(default)]
        /// Output file name (.svg).
        file: Option<String>,
        #[serde(default)]
        /// Title above the plot.
        title: Option<String>,
        /// Panels, top to bottom; ["force"] by default.
        #[serde(default)]
        panels: Vec<PanelFile>,
        /// Draw the main model dashed where z* is below this film thickness (m).
        #[serde(default)]
        film_threshold: Option<f64>,
        /// The x axis: "relative_humidity" (the `pulloff` study's runs, or a humidity locus) or
        /// the parameter of a `pulloff_locus` study; by default a locus's parameter if the scene
        /// has one, else the humidity.
        #[serde(default)]
        parameter: Option<SweepFile>,
    },
    /// Gap profiles of the `profile` study.
    Profile {
        /// Output file name (.svg).
        #[serde(default)]
        file: Option<String>,
        /// Title above the plot.
        #[serde(default)]
        title: Option<String>,
        /// A horizontal line at this gap (m), e.g. the 8.4e-10 water film.
        #[serde(default)]
        film_line: Option<f64>,
        #[serde(default)]
        /// Visible y range [min, max] (SI).
        y_range: Option<[f64; 2]>,
    },
    /// The data of a `fit` study with error bars, each model's fitted curve, and the weighted
    /// residuals (y − f)/σ in a panel below.
    Fit {
        /// Index of the fit study among the scene's studies; the first fit study by default.
        #[serde(default)]
        study: Option<u64>,
        /// Output file name (.svg); "fit.svg" by default.
        #[serde(default)]
        file: Option<String>,
        /// Title above the plot.
        #[serde(default)]
        title: Option<String>,
        /// A logarithmic x axis (e.g. for a modulus or a radius); linear by default.
        #[serde(default)]
        log_x: Option<bool>,
    },
    /// The force curves an AFM records: F against the piezo position Z = δ + F/k under a spring
    /// of stiffness k, approach and retract, the snap-in and snap-off drawn as vertical jumps at
    /// fixed Z and the loop's energy in the legend; one panel per stiffness, each model of the
    /// `force_curve` study (which must list the stiffness).
    ForceCurve {
        /// The spring (N/m): a number or a list (one panel each).
        stiffness: StiffnessFile,
        /// The humidity of the curves (one of the scene's); the first by default.
        #[serde(default)]
        relative_humidity: Option<f64>,
        /// Output file name (.svg); "force_curve.svg" by default.
        #[serde(default)]
        file: Option<String>,
        /// Title above the plot.
        #[serde(default)]
        title: Option<String>,
    },
}

/// Under which control a path plot draws its unstable parts dashed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum UnstableFile {
    /// Dashed where unstable under fixed load (the classical JKR and Maugis figures).
    FixedLoad,
    /// Dashed where unstable under fixed grips.
    FixedGrips,
    /// Every path solid.
    None,
}

/// Engine settings, named as in BifurcationKit (all optional).
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ContinuationFile {
    /// First step size (scaled arclength).
    pub ds: Option<f64>,
    /// Smallest step before a run gives up.
    pub ds_min: Option<f64>,
    /// Largest step.
    pub ds_max: Option<f64>,
    /// Largest number of accepted steps.
    pub max_steps: Option<u64>,
    /// Newton converges when the residual's max-norm is at most this.
    pub newton_tolerance: Option<f64>,
    /// ...and its last update (scaled) at most this.
    pub newton_step_tolerance: Option<f64>,
    /// Newton iterations before a step is halved.
    pub max_newton_iterations: Option<u64>,
    /// Largest angle (radians) between successive tangents.
    pub max_angle: Option<f64>,
    /// Events are bracketed to this scaled arclength.
    pub event_tolerance: Option<f64>,
    /// Largest scaled arclength of a path.
    pub max_arclength: Option<f64>,
}
