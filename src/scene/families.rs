//! How a scene names a model and gives its options: the model families pulloff knows
//! ([`FAMILIES`]), each with its kind, a one-line summary and the options of its scene object,
//! read with serde and described by schemars for `pulloff schema`. The models themselves, and
//! the range checks of their options, are `crate::models`' (which knows nothing of JSON): a
//! family parses its options and hands them to the model's checked constructor.

use std::sync::Arc;

use schemars::{JsonSchema, Schema, SchemaGenerator};
use serde::de::DeserializeOwned;
use serde::Deserialize;
use serde_json::Value;

use crate::models::bradley::BradleyModel;
use crate::models::dmt::DmtModel;
use crate::models::grobelny::GrobelnyModel;
use crate::models::jkr::JkrModel;
use crate::models::lennard_jones::LennardJonesModel;
use crate::models::maugis_dugdale::MaugisDugdaleModel;
use crate::models::meniscus::{self, MeniscusModel};
use crate::models::{InputError, Model, ModelRef};

/// Every model family pulloff knows, in registration order: adding a model is its module in
/// `crate::models`, its options and `ModelFamily` impl here, and one line in this list.
pub const FAMILIES: &[&Family] = &[
    &Family::of::<MeniscusModel>(),
    &Family::of::<JkrModel>(),
    &Family::of::<DmtModel>(),
    &Family::of::<BradleyModel>(),
    &Family::of::<MaugisDugdaleModel>(),
    &Family::of::<GrobelnyModel>(),
    &Family::of::<LennardJonesModel>(),
];

/// The registered family called `kind`.
///
/// ```
/// use pulloff::models::{Conditions, PathRequest};
/// use pulloff::scene::family;
///
/// // A model as a scene names it, with its options.
/// let options = serde_json::json!({"kind": "meniscus", "geometry": "paraboloid"});
/// let model = family("meniscus").unwrap().parse(options.as_object().unwrap(), "model").unwrap();
/// let run = model.pulloff(&Conditions::paper_sphere(0.05), &PathRequest::default()).unwrap();
/// assert!((run.pulloffs.fixed_load.unwrap().force + 5.932149e-8).abs() < 1e-13);
/// ```
pub fn family(kind: &str) -> Option<&'static Family> {
    FAMILIES.iter().copied().find(|f| f.kind == kind)
}

/// A model family as scenes see it: its name, a one-line summary, the type of its options (the
/// fields of its scene object besides `kind`, with their JSON schema) and how the configured
/// [`Model`] is made from them.
pub(crate) trait ModelFamily: Model + Sized + 'static {
    /// The name in scenes and outputs (`"kind": "meniscus"`): the model's own `KIND`.
    const KIND: &'static str;
    /// One line for `pulloff schema` and error messages.
    const SUMMARY: &'static str;
    /// The options of the scene object (unknown fields should be denied).
    type Options: DeserializeOwned + JsonSchema;
    /// The configured model, by its checked constructor: an option out of range is an
    /// [`InputError`] whose field is the option's name (the caller prefixes the JSON path of the
    /// model object).
    fn build(options: Self::Options) -> Result<Self, InputError>;
}

/// A registered model family (see `ModelFamily`), made by `Family::of`.
#[derive(Clone, Copy)]
pub struct Family {
    /// The name in scenes.
    pub kind: &'static str,
    /// One line about it.
    pub summary: &'static str,
    parse: fn(&serde_json::Map<String, Value>, &str) -> Result<ModelRef, InputError>,
    schema: fn(&mut SchemaGenerator) -> Schema,
}

impl std::fmt::Debug for Family {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Family").field("kind", &self.kind).finish()
    }
}

fn parse_with<F: ModelFamily>(
    object: &serde_json::Map<String, Value>,
    path: &str,
) -> Result<ModelRef, InputError> {
    let mut options = object.clone();
    options.remove("kind");
    let options: F::Options =
        serde_path_to_error::deserialize(Value::Object(options)).map_err(|e| {
            let inner = e.path().to_string();
            let field = if inner == "." {
                path.to_string()
            } else {
                format!("{path}.{inner}")
            };
            // serde's own message says what is wrong ("missing field `mode`", "unknown field
            // `x`, expected one of …"); the value is the option object as written.
            let value = match object.get(inner.split('.').next().unwrap_or("")) {
                Some(v) if inner != "." => v.to_string(),
                _ => Value::Object(object.clone()).to_string(),
            };
            let why = e.into_inner().to_string();
            // Said as what is allowed: "allowed an object with its field `mode` (missing)".
            let allowed = match why.strip_prefix("missing field ") {
                Some(name) => format!("an object with its field {name} (missing)"),
                None => format!("what `pulloff schema` describes ({why})"),
            };
            InputError::new(field, value, allowed)
        })?;
    match F::build(options) {
        Ok(model) => Ok(Arc::new(model)),
        Err(e) => Err(InputError {
            field: format!("{path}.{}", e.field),
            ..e
        }),
    }
}

fn schema_with<F: ModelFamily>(generator: &mut SchemaGenerator) -> Schema {
    let mut schema = F::Options::json_schema(generator);
    if let Some(object) = schema.as_object_mut() {
        let kind = serde_json::json!({"const": F::KIND, "description": F::SUMMARY});
        match object.get_mut("properties").and_then(Value::as_object_mut) {
            Some(properties) => {
                properties.insert("kind".into(), kind);
            }
            None => {
                object.insert("properties".into(), serde_json::json!({ "kind": kind }));
            }
        }
        match object.get_mut("required").and_then(Value::as_array_mut) {
            Some(required) => required.push("kind".into()),
            None => {
                object.insert("required".into(), serde_json::json!(["kind"]));
            }
        }
        object.insert("title".into(), Value::String(F::KIND.into()));
    }
    schema
}

impl Family {
    /// The registration of the family `F`.
    pub(crate) const fn of<F: ModelFamily>() -> Self {
        Self {
            kind: F::KIND,
            summary: F::SUMMARY,
            parse: parse_with::<F>,
            schema: schema_with::<F>,
        }
    }

    /// The configured model of a scene object `{"kind": …, options…}` at JSON path `path`.
    pub fn parse(
        &self,
        object: &serde_json::Map<String, Value>,
        path: &str,
    ) -> Result<ModelRef, InputError> {
        (self.parse)(object, path)
    }

    /// The JSON schema of its scene object.
    pub(crate) fn schema(&self, generator: &mut SchemaGenerator) -> Schema {
        (self.schema)(generator)
    }
}

// The options' own types spell the model's ([`meniscus::Geometry`], [`meniscus::FilmMode`],
// [`meniscus::MolecularFilm`]) as scenes write them; their documentation is the schema's.

/// Undeformed shape outside the contact.
#[derive(Clone, Copy, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
enum Geometry {
    /// r²/2R: exact Hertz.
    Paraboloid,
    /// R − √(R² − r²) in the undeformed part of the gap.
    Sphere,
}

/// The model's shape: `geometry` as written, "paraboloid" where it is not.
fn shape(geometry: Option<Geometry>) -> meniscus::Geometry {
    match geometry {
        None | Some(Geometry::Paraboloid) => meniscus::Geometry::Paraboloid,
        Some(Geometry::Sphere) => meniscus::Geometry::Sphere,
    }
}

/// What a molecular water film of thickness h_m does.
#[derive(Clone, Copy, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
enum FilmMode {
    /// Only flag z* < h_m (no meniscus can form there: the paper's dashed curve).
    Validity,
    /// The Laplace pressure acts only where h_m ≤ z ≤ z*.
    Exclude,
}

/// A molecular water film.
#[derive(Clone, Copy, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct MolecularFilm {
    /// h_m (m), > 0 (the paper: 8.4e-10, two hydrogen-bonded water molecules).
    thickness: f64,
    /// "validity": flag z* < h_m only; "exclude": no Laplace pressure where z < h_m.
    mode: FilmMode,
}

/// The meniscus model's options in a scene.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct MeniscusOptions {
    /// A molecular water film of thickness h_m.
    #[serde(default)]
    molecular_film: Option<MolecularFilm>,
    /// The undeformed shape; "paraboloid" by default.
    #[serde(default)]
    geometry: Option<Geometry>,
}

impl ModelFamily for MeniscusModel {
    const KIND: &'static str = MeniscusModel::KIND;
    const SUMMARY: &'static str =
        "Sun, Mueftue, Gu & Wan (2018): Hertz contact pulled by the Laplace pressure of a meniscus";
    type Options = MeniscusOptions;
    fn build(options: MeniscusOptions) -> Result<Self, InputError> {
        let film = options.molecular_film.map(|f| meniscus::MolecularFilm {
            thickness: f.thickness,
            mode: match f.mode {
                FilmMode::Validity => meniscus::FilmMode::Validity,
                FilmMode::Exclude => meniscus::FilmMode::Exclude,
            },
        });
        MeniscusModel::new(shape(options.geometry), film)
    }
}

/// JKR has no options.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct JkrOptions {}

impl ModelFamily for JkrModel {
    const KIND: &'static str = JkrModel::KIND;
    const SUMMARY: &'static str = "Johnson-Kendall-Roberts, work of adhesion 2 gamma cos(theta)";
    type Options = JkrOptions;
    fn build(_: JkrOptions) -> Result<Self, InputError> {
        Ok(JkrModel)
    }
}

/// DMT has no options.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct DmtOptions {}

impl ModelFamily for DmtModel {
    const KIND: &'static str = DmtModel::KIND;
    const SUMMARY: &'static str =
        "Derjaguin-Muller-Toporov (Maugis' version): constant force -2 pi w R outside contact";
    type Options = DmtOptions;
    fn build(_: DmtOptions) -> Result<Self, InputError> {
        Ok(DmtModel)
    }
}

/// Bradley's options in a scene.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct BradleyOptions {
    /// The sphere's shape; "paraboloid" by default.
    #[serde(default)]
    geometry: Option<Geometry>,
}

impl ModelFamily for BradleyModel {
    const KIND: &'static str = BradleyModel::KIND;
    const SUMMARY: &'static str = "Bradley: a rigid sphere held by the meniscus, then its bridge";
    type Options = BradleyOptions;
    fn build(options: BradleyOptions) -> Result<Self, InputError> {
        Ok(BradleyModel {
            geometry: shape(options.geometry),
        })
    }
}

/// Maugis–Dugdale has no options (its λ comes from the conditions: σ₀ = p*, h₀ = z*).
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct MaugisDugdaleOptions {}

impl ModelFamily for MaugisDugdaleModel {
    const KIND: &'static str = MaugisDugdaleModel::KIND;
    const SUMMARY: &'static str =
        "Maugis-Dugdale with the meniscus as the Dugdale zone (sigma0 = p*, h0 = z*)";
    type Options = MaugisDugdaleOptions;
    fn build(_: MaugisDugdaleOptions) -> Result<Self, InputError> {
        Ok(MaugisDugdaleModel)
    }
}

/// Grobelny's options in a scene.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct GrobelnyOptions {
    /// The sphere's shape; "paraboloid" by default.
    #[serde(default)]
    geometry: Option<Geometry>,
}

impl ModelFamily for GrobelnyModel {
    const KIND: &'static str = GrobelnyModel::KIND;
    const SUMMARY: &'static str =
        "Grobelny et al.: the meniscus force at zero load taken as the pull-off (a value only)";
    type Options = GrobelnyOptions;
    fn build(options: GrobelnyOptions) -> Result<Self, InputError> {
        Ok(GrobelnyModel {
            geometry: shape(options.geometry),
        })
    }
}

/// The rigid Lennard-Jones sphere's options in a scene.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct LennardJonesOptions {
    /// z₀ (m), the equilibrium spacing of the two surfaces; 3e-10 by default.
    #[serde(default)]
    equilibrium_separation: Option<f64>,
}

impl ModelFamily for LennardJonesModel {
    const KIND: &'static str = LennardJonesModel::KIND;
    const SUMMARY: &'static str =
        "a rigid sphere with a Lennard-Jones surface interaction (Derjaguin approximation)";
    type Options = LennardJonesOptions;
    fn build(options: LennardJonesOptions) -> Result<Self, InputError> {
        match options.equilibrium_separation {
            Some(z0) => LennardJonesModel::new(z0),
            None => Ok(LennardJonesModel::default()),
        }
    }
}
