//! JSON objects read as maps that refuse a key given twice: serde's maps keep the last value of
//! a repeated key, and a file that names a joint twice is a mistake to report, not to guess at.

use serde::de::{Deserialize, Deserializer, MapAccess, Visitor};
use std::collections::BTreeMap;
use std::fmt;
use std::marker::PhantomData;

/// A serde_json error as `line L, column C: what`, the place said once (serde's own message
/// ends with it again).
pub fn placed(e: &serde_json::Error) -> String {
    format!("line {}, column {}: {}", e.line(), e.column(), unplaced(e))
}

/// A serde_json error's message without the place it ends with, for a caller that names the
/// place apart.
pub fn unplaced(e: &serde_json::Error) -> String {
    let text = e.to_string();
    text.strip_suffix(&format!(" at line {} column {}", e.line(), e.column())).unwrap_or(&text).to_string()
}

/// A JSON object whose keys are all different, in key order.
#[derive(Clone, Debug, PartialEq)]
pub struct UniqueMap<V>(pub BTreeMap<String, V>);

impl<'de, V: Deserialize<'de>> Deserialize<'de> for UniqueMap<V> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Unique<V>(PhantomData<V>);
        impl<'de, V: Deserialize<'de>> Visitor<'de> for Unique<V> {
            type Value = UniqueMap<V>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a JSON object")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut access: A) -> Result<Self::Value, A::Error> {
                let mut map = BTreeMap::new();
                while let Some((key, value)) = access.next_entry::<String, V>()? {
                    if map.contains_key(&key) {
                        return Err(serde::de::Error::custom(format!("key {key:?} is given twice")));
                    }
                    map.insert(key, value);
                }
                Ok(UniqueMap(map))
            }
        }
        deserializer.deserialize_map(Unique(PhantomData))
    }
}

/// Any JSON value whose objects, at every depth, have no key given twice.
#[derive(Clone, Debug, PartialEq)]
pub struct UniqueValue(pub serde_json::Value);

impl<'de> Deserialize<'de> for UniqueValue {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        use serde::de::{Error, SeqAccess};
        use serde_json::{Map, Number, Value};
        struct Any;
        impl<'de> Visitor<'de> for Any {
            type Value = UniqueValue;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a JSON value")
            }
            fn visit_bool<E: Error>(self, v: bool) -> Result<UniqueValue, E> {
                Ok(UniqueValue(Value::Bool(v)))
            }
            fn visit_i64<E: Error>(self, v: i64) -> Result<UniqueValue, E> {
                Ok(UniqueValue(Value::Number(v.into())))
            }
            fn visit_u64<E: Error>(self, v: u64) -> Result<UniqueValue, E> {
                Ok(UniqueValue(Value::Number(v.into())))
            }
            fn visit_f64<E: Error>(self, v: f64) -> Result<UniqueValue, E> {
                Number::from_f64(v)
                    .map(|n| UniqueValue(Value::Number(n)))
                    .ok_or_else(|| E::custom("a non-finite number"))
            }
            fn visit_str<E: Error>(self, v: &str) -> Result<UniqueValue, E> {
                Ok(UniqueValue(Value::String(v.to_owned())))
            }
            fn visit_string<E: Error>(self, v: String) -> Result<UniqueValue, E> {
                Ok(UniqueValue(Value::String(v)))
            }
            fn visit_unit<E: Error>(self) -> Result<UniqueValue, E> {
                Ok(UniqueValue(Value::Null))
            }
            fn visit_none<E: Error>(self) -> Result<UniqueValue, E> {
                Ok(UniqueValue(Value::Null))
            }
            fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<UniqueValue, D::Error> {
                UniqueValue::deserialize(d)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut access: A) -> Result<UniqueValue, A::Error> {
                let mut items = Vec::new();
                while let Some(UniqueValue(item)) = access.next_element()? {
                    items.push(item);
                }
                Ok(UniqueValue(Value::Array(items)))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut access: A) -> Result<UniqueValue, A::Error> {
                let mut map = Map::new();
                while let Some((key, UniqueValue(value))) = access.next_entry::<String, UniqueValue>()? {
                    if map.contains_key(&key) {
                        return Err(A::Error::custom(format!("key {key:?} is given twice")));
                    }
                    map.insert(key, value);
                }
                Ok(UniqueValue(Value::Object(map)))
            }
        }
        deserializer.deserialize_any(Any)
    }
}

#[cfg(test)]
mod tests {
    use super::{placed, UniqueMap, UniqueValue};

    #[test]
    fn a_repeated_key_at_any_depth_is_refused() {
        let text = r#"{"people": [{"id": 1, "k": [1.5, -2, null, true, "x"]}], "n": 18446744073709551615}"#;
        let UniqueValue(value) = serde_json::from_str(text).unwrap();
        assert_eq!(value, serde_json::from_str::<serde_json::Value>(text).unwrap());
        let nested = r#"{"people": [{"id": 1,
            "id": 2}]}"#;
        let err = serde_json::from_str::<UniqueValue>(nested).unwrap_err();
        assert!(err.to_string().contains("\"id\" is given twice") && err.line() == 2, "{err}");
        assert!(serde_json::from_str::<UniqueValue>(r#"{"people": [], "people": []}"#).is_err());
    }

    #[test]
    fn a_repeated_key_is_refused_with_its_line() {
        let map: UniqueMap<u32> = serde_json::from_str(r#"{"b": 2, "a": 1}"#).unwrap();
        assert_eq!(map.0.into_iter().collect::<Vec<_>>(), [("a".to_string(), 1), ("b".to_string(), 2)]);
        let err = serde_json::from_str::<UniqueMap<u32>>("{\"a\": 1,\n\"a\": 2}").unwrap_err();
        assert!(err.to_string().contains("\"a\" is given twice"), "{err}");
        assert_eq!(err.line(), 2);
    }

    #[test]
    fn a_parse_error_names_its_place_once() {
        let e = serde_json::from_str::<Vec<u8>>("[1,\n 2, x]").unwrap_err();
        assert_eq!(placed(&e), "line 2, column 5: expected value");
        // The end of the input has no place to strip but the one serde gives.
        let e = serde_json::from_str::<Vec<u8>>("").unwrap_err();
        assert_eq!(placed(&e), "line 1, column 0: EOF while parsing a value");
    }
}
