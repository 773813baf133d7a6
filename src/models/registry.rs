//! The list of models pulloff knows, and how a scene names one and gives its options.

use schemars::{JsonSchema, Schema, SchemaGenerator};
use serde::de::DeserializeOwned;
use serde_json::Value;

use super::{InputError, ModelRef};

/// A model family as scenes see it: its name, a one-line summary, the type of its options (the
/// fields of its scene object besides `kind`, with their JSON schema) and how a configured
/// [`Model`](super::Model) is made from them.
pub trait ModelFamily {
    /// The name in scenes and outputs (`"kind": "meniscus"`).
    const KIND: &'static str;
    /// One line for `pulloff schema` and error messages.
    const SUMMARY: &'static str;
    /// The options of the scene object (unknown fields should be denied).
    type Options: DeserializeOwned + JsonSchema;
    /// The configured model; an option out of range is an [`InputError`] whose field is the
    /// option's name (the caller prefixes the JSON path of the model object).
    fn build(options: Self::Options) -> Result<ModelRef, InputError>;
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
    F::build(options).map_err(|e| InputError {
        field: format!("{path}.{}", e.field),
        ..e
    })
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

/// Declares each model's module and registers its `FAMILY`, in order: adding a model is its
/// module plus one name in this list.
macro_rules! registry {
    ($($name:ident),* $(,)?) => {
        $(pub mod $name;)*

        /// Every model family pulloff knows, in registration order.
        pub const FAMILIES: &[&Family] = &[$(&$name::FAMILY),*];
    };
}

/// The registered family called `kind`.
pub fn family(kind: &str) -> Option<&'static Family> {
    super::FAMILIES.iter().copied().find(|f| f.kind == kind)
}
