//! JSON read strictly: a key written twice in one object is refused. serde_json keeps the
//! last of them without a word, so an edited file could say two things and be believed on
//! the second (a checkpoint's `episodes` jumping back while its tables went on).

use std::collections::HashSet;
use std::fmt;

use serde::de::{self, Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};

/// Walks a JSON document and fails on the first object that holds a key twice, naming it.
pub fn check_no_duplicate_keys(bytes: &[u8]) -> Result<(), String> {
    serde_json::from_slice::<Walk>(bytes)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

struct Walk;

impl<'de> Deserialize<'de> for Walk {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Walk, D::Error> {
        d.deserialize_any(WalkVisitor)
    }
}

struct WalkVisitor;

impl<'de> Visitor<'de> for WalkVisitor {
    type Value = Walk;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any JSON value")
    }

    fn visit_bool<E>(self, _: bool) -> Result<Walk, E> {
        Ok(Walk)
    }
    fn visit_i64<E>(self, _: i64) -> Result<Walk, E> {
        Ok(Walk)
    }
    fn visit_u64<E>(self, _: u64) -> Result<Walk, E> {
        Ok(Walk)
    }
    fn visit_f64<E>(self, _: f64) -> Result<Walk, E> {
        Ok(Walk)
    }
    fn visit_str<E>(self, _: &str) -> Result<Walk, E> {
        Ok(Walk)
    }
    fn visit_unit<E>(self) -> Result<Walk, E> {
        Ok(Walk)
    }
    fn visit_none<E>(self) -> Result<Walk, E> {
        Ok(Walk)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Walk, A::Error> {
        while seq.next_element::<Walk>()?.is_some() {}
        Ok(Walk)
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Walk, A::Error> {
        let mut seen = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if !seen.insert(key.clone()) {
                return Err(de::Error::custom(format!(
                    "the key `{key}` is written twice in one object"
                )));
            }
            map.next_value::<Walk>()?;
        }
        Ok(Walk)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_written_twice_is_named_and_nesting_is_walked() {
        assert!(check_no_duplicate_keys(br#"{"a": [1, {"b": 2}], "c": null}"#).is_ok());
        let err = check_no_duplicate_keys(br#"{"a": [1, {"b": 2, "b": 3}]}"#).unwrap_err();
        assert!(err.contains("`b` is written twice"), "{err}");
        // The same key in two objects is no repeat.
        assert!(check_no_duplicate_keys(br#"[{"a": 1}, {"a": 2}]"#).is_ok());
    }
}
