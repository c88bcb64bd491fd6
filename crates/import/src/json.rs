//! Small helpers over `serde_json::Value`: parse with line and column, read number lists.

use crate::ImportError;
use pointlight_fileio::input::{self, Content};
use pointlight_skeleton::json::UniqueValue;
use serde::Deserialize;
use serde_json::value::RawValue;
use serde_json::Value;
use std::path::Path;

pub(crate) fn read_text(path: &Path, content: Content) -> Result<String, ImportError> {
    input::read_text(path, content).map_err(|e| ImportError::read(&e).at_place(path, None))
}

/// Parses JSON; syntax errors (NaN, a truncated file, a key given twice) name the line and column.
pub(crate) fn parse(text: &str, path: &Path) -> Result<Value, ImportError> {
    parse_as(text, path).map(|UniqueValue(value)| value)
}

/// Parses JSON as `T`, errors as [`parse`]'s.
pub(crate) fn parse_as<'a, T: Deserialize<'a>>(text: &'a str, path: &Path) -> Result<T, ImportError> {
    serde_json::from_str(text).map_err(|e| {
        ImportError::syntax(pointlight_skeleton::json::unplaced(&e))
            .at_place(path, Some(format!("line {}, column {}", e.line(), e.column())))
    })
}

/// An element kept as text by a shallow parse, as a value (its keys unique); `place` names it.
pub(crate) fn parse_element(raw: &RawValue, path: &Path, place: impl Fn() -> String) -> Result<Value, ImportError> {
    serde_json::from_str(raw.get())
        .map(|UniqueValue(value)| value)
        .map_err(|e| ImportError::syntax(e.to_string()).at_place(path, Some(place())))
}

/// A short rendering of a value for error messages.
pub(crate) fn show(v: &Value) -> String {
    let s = v.to_string();
    if s.chars().count() > 40 {
        s.chars().take(37).collect::<String>() + "..."
    } else {
        s
    }
}

/// `v` as a list of numbers; `what` names the field in the message.
pub(crate) fn numbers(v: &Value, what: &str) -> Result<Vec<f64>, String> {
    let list = v.as_array().ok_or_else(|| format!("{what} must be a list of numbers, got {}", show(v)))?;
    list.iter()
        .enumerate()
        .map(|(i, x)| x.as_f64().ok_or_else(|| format!("{what}[{i}] is not a number: {}", show(x))))
        .collect()
}

/// A field that must be a non-negative integer (a frame number or an id).
pub(crate) fn index(v: &Value, what: &str) -> Result<u64, String> {
    v.as_u64().ok_or_else(|| format!("{what} must be a non-negative integer, got {}", show(v)))
}
