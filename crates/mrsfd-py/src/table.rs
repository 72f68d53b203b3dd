//! A core type from its Python table through the core's serde form (pythonize, a maintained
//! serde format for PyO3 objects), and a refusal in the binding's words: `invalid <path>:
//! <value> (allowed: <what is>)`, the path from serde_path_to_error (`current.time_s[2]`),
//! the wording from serde's and pythonize's messages, whose forms are few and stable.
//!
//! No hand-written fast path: measured against the hand-written readers this replaced, the
//! article's model dict takes 3.0 μs instead of 2.1 μs, a 50-point current table 14 μs instead
//! of 11 μs, a 10-element shaft 27 μs instead of 24 μs, while the shortest run takes ~70 ms.

use crate::errors::{given, invalid};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use pythonize::{Depythonizer, PythonizeError};
use serde::de::DeserializeOwned;
use serde_path_to_error::Segment;

/// `T` from its table `obj`, the fields named `prefix.key` (the whole: `name`).
pub(crate) fn from_table<T: DeserializeOwned>(
    obj: &Bound<'_, PyAny>,
    prefix: &str,
    name: &str,
) -> PyResult<T> {
    serde_path_to_error::deserialize(&mut Depythonizer::from_object(obj))
        .map_err(|e| refused(obj, prefix, name, e))
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// The names between backticks in a serde message.
fn ticked(message: &str) -> Vec<&str> {
    message.split('`').skip(1).step_by(2).collect()
}

/// A deserialization error in today's words: `invalid <path>: <what> (allowed: <what is>)`.
fn refused(
    obj: &Bound<'_, PyAny>,
    prefix: &str,
    name: &str,
    e: serde_path_to_error::Error<PythonizeError>,
) -> PyErr {
    // Walk to the value at the error, for its repr (and its table's, for a tagged one's kind).
    let (mut field, mut value, mut parent) = (prefix.to_string(), Some(obj.clone()), None);
    for segment in e.path().iter() {
        parent = value.clone();
        match segment {
            Segment::Map { key } => {
                field = join(&field, key);
                value = value.and_then(|v| v.get_item(key).ok());
            }
            Segment::Seq { index } => {
                field = format!("{field}[{index}]");
                value = value.and_then(|v| v.get_item(*index).ok());
            }
            Segment::Enum { .. } | Segment::Unknown => {}
        }
    }
    let at = |f: String| if f.is_empty() { name.to_string() } else { f };
    let message = e.into_inner().to_string();
    if let Some(key) = message.strip_prefix("missing field `") {
        let key = key.trim_end_matches('`');
        return invalid(&at(join(&field, key)), "missing (required)");
    }
    if message.starts_with("unknown field `") {
        // The path ends at the unknown key; a tagged table's fields leave out its `kind`.
        let names = ticked(&message);
        let tagged = parent.is_some_and(|p| p.get_item(mrsfd_core::tagged::TAG).is_ok());
        let mut allowed = if tagged { vec!["kind"] } else { Vec::new() };
        allowed.extend(&names[1..]);
        return invalid(
            &at(field),
            &format!("unknown key (allowed: {})", allowed.join(", ")),
        );
    }
    if message.starts_with("unknown variant `") {
        let names = ticked(&message);
        let quoted: Vec<String> = names[1..].iter().map(|n| format!("\"{n}\"")).collect();
        return invalid(
            &at(field),
            &format!("\"{}\" (allowed: one of {})", names[0], quoted.join(", ")),
        );
    }
    // The core's own conversions (a material, a phase in degrees, an entry before a `kind`)
    // say `invalid <field relative to the table>: ...`; serde's own say `invalid type: ...`.
    if let Some(rest) = message.strip_prefix("invalid ") {
        if let Some((relative, what)) = rest.split_once(": ") {
            if !["type", "value", "length"].contains(&relative) {
                let field = if field.ends_with(relative) {
                    field
                } else {
                    join(&field, relative)
                };
                return invalid(&at(field), what);
            }
        }
    }
    let allowed = allowed_of(&message, value.as_ref());
    match value {
        Some(v) => invalid(&at(field), &given(&v, &allowed)),
        None => invalid(&at(field), &allowed),
    }
}

/// What a value of the wrong type should have been, from pythonize's or serde's message.
fn allowed_of(message: &str, value: Option<&Bound<'_, PyAny>>) -> String {
    let is_dict = value.is_some_and(|v| v.is_instance_of::<PyDict>());
    if let Some((_, expected)) = message.split_once(", expected ") {
        // serde's wording: "invalid type: integer `1`, expected true or false".
        match expected {
            "f64" => "a number",
            "usize" => "an integer ≥ 0",
            other => other,
        }
        .into()
    } else if message.contains("real number") {
        "a number".into()
    } else if message.contains("as an integer") || message.contains("negative int") {
        "an integer ≥ 0".into()
    } else if let Some(n) = message.strip_prefix("expected sequence of length ") {
        format!("a list of {} numbers", n.split(',').next().unwrap_or(n))
    } else if message.contains("'Sequence'") {
        "a list".into()
    } else if message.contains("'Mapping'") {
        "a table (dict)".into()
    } else if message.contains("keys must have type str") && is_dict {
        "string keys".into()
    } else if message.contains("'str'")
        || message.contains("keys must have type str")
        || message.contains("a str or dict for enum")
    {
        "a string".into()
    } else {
        message.into()
    }
}
