//! The checks of scene text that serde's derived structs do not make, in one linear pass before
//! the scene is read: no key twice in one object (serde_json keeps the last of a map's
//! duplicates silently, and `relative_humidity`, `model` and `compare` are read as maps), and no
//! more than [`MAX_JSON_VALUES`] values. Trailing content is refused by the caller
//! (`Deserializer::end`).

use std::collections::HashSet;
use std::fmt;

use serde::de::{self, DeserializeSeed, MapAccess, SeqAccess, Visitor};

use super::limits::MAX_JSON_VALUES;

/// A step of a JSON path.
enum Step {
    Key(String),
    Index(usize),
}

/// The walk's state: where it is and how many values it has seen.
struct Walk {
    path: Vec<Step>,
    values: usize,
}

impl Walk {
    fn path(&self) -> String {
        let mut out = String::new();
        for s in &self.path {
            match s {
                Step::Key(k) if out.is_empty() => out.push_str(k),
                Step::Key(k) => {
                    out.push('.');
                    out.push_str(k);
                }
                Step::Index(i) => out.push_str(&format!("[{i}]")),
            }
        }
        if out.is_empty() {
            "(top level)".into()
        } else {
            out
        }
    }

    fn count<E: de::Error>(&mut self) -> Result<(), E> {
        self.values += 1;
        if self.values > MAX_JSON_VALUES {
            return Err(E::custom(format!(
                "the scene has more than {MAX_JSON_VALUES} values (at {})",
                self.path()
            )));
        }
        Ok(())
    }
}

struct Check<'a>(&'a mut Walk);

impl<'de> DeserializeSeed<'de> for Check<'_> {
    type Value = ();
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Check<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E: de::Error>(self, _: bool) -> Result<(), E> {
        self.0.count()
    }
    fn visit_i64<E: de::Error>(self, _: i64) -> Result<(), E> {
        self.0.count()
    }
    fn visit_u64<E: de::Error>(self, _: u64) -> Result<(), E> {
        self.0.count()
    }
    fn visit_f64<E: de::Error>(self, _: f64) -> Result<(), E> {
        self.0.count()
    }
    fn visit_str<E: de::Error>(self, _: &str) -> Result<(), E> {
        self.0.count()
    }
    fn visit_unit<E: de::Error>(self) -> Result<(), E> {
        self.0.count()
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        self.0.count()?;
        let mut i = 0;
        loop {
            self.0.path.push(Step::Index(i));
            let more = seq.next_element_seed(Check(self.0))?;
            self.0.path.pop();
            if more.is_none() {
                return Ok(());
            }
            i += 1;
        }
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        self.0.count()?;
        let mut keys = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if keys.contains(&key) {
                let at = self.0.path();
                return Err(de::Error::custom(format!(
                    "duplicate key {key:?} in {at}: each key may appear once"
                )));
            }
            self.0.path.push(Step::Key(key.clone()));
            map.next_value_seed(Check(self.0))?;
            self.0.path.pop();
            keys.insert(key);
        }
        Ok(())
    }
}

/// Checks `text` for duplicate keys, too many values, and anything after the one JSON value;
/// `Err` is serde_json's message with line and column.
pub(crate) fn check(text: &str) -> Result<(), serde_json::Error> {
    let mut de = serde_json::Deserializer::from_str(text);
    let mut walk = Walk {
        path: Vec::new(),
        values: 0,
    };
    Check(&mut walk).deserialize(&mut de)?;
    de.end()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicates_are_found_at_any_depth() {
        assert!(check(r#"{"a": 1, "b": {"c": [1, {"d": 2}]}}"#).is_ok());
        let e = check(r#"{"a": {"from": 0.1, "to": 0.5, "from": 0.2}}"#).unwrap_err();
        assert!(e.to_string().contains("duplicate key \"from\" in a"), "{e}");
        let e = check(r#"{"s": [{"k": 1}, {"k": 1, "k": 2}]}"#).unwrap_err();
        assert!(e.to_string().contains("in s[1]"), "{e}");
        // The same key in two objects is fine.
        assert!(check(r#"[{"k": 1}, {"k": 2}]"#).is_ok());
    }

    #[test]
    fn trailing_content_is_refused() {
        for text in [r#"{"a": 1} xyz"#, r#"{"a": 1}}}]"#, r#"{"a": 1}{"a": 1}"#] {
            let e = check(text).unwrap_err();
            assert!(e.to_string().contains("trailing"), "{text}: {e}");
        }
        assert!(check("{\"a\": 1}\n  \n").is_ok());
    }

    #[test]
    fn too_many_values_are_refused_in_linear_time() {
        let text = format!("[{}0]", "0,".repeat(MAX_JSON_VALUES));
        let e = check(&text).unwrap_err();
        assert!(e.to_string().contains("more than"), "{e}");
    }
}
