//! Keyword arguments into a command's spec: each spec part takes the keywords that are its
//! fields (serde, as the command line's config files are read), and what is left is a
//! keyword no part has.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

/// A command's keyword arguments, as JSON values, being taken by its spec's parts.
pub(super) struct Options {
    function: &'static str,
    left: Map<String, Value>,
}

impl Options {
    /// `options` as values; the keywords in `lists` may be one value or a list of them.
    pub(super) fn new(
        function: &'static str,
        options: Option<&Bound<'_, PyDict>>,
        lists: &[&str],
    ) -> PyResult<Options> {
        let mut left = Map::new();
        for (key, value) in options.into_iter().flatten() {
            let key: String = key.extract()?;
            let value = if key == "set" {
                assignments(&value)?
            } else {
                json(&value)
                    .map_err(|e| PyValueError::new_err(format!("{function}(): {key}: {e}")))?
            };
            let value = match value {
                Value::Array(_) | Value::Null => value,
                one if lists.contains(&key.as_str()) => Value::Array(vec![one]),
                one => one,
            };
            // None is the default, as in the command line's absent flag.
            if !value.is_null() {
                left.insert(key, value);
            }
        }
        Ok(Options { function, left })
    }

    /// The spec part `T` from the keywords that are its fields.
    pub(super) fn take<T: Serialize + DeserializeOwned + Default>(&mut self) -> PyResult<T> {
        let names = match serde_json::to_value(T::default()) {
            Ok(Value::Object(fields)) => fields.into_iter().map(|(k, _)| k).collect::<Vec<_>>(),
            _ => Vec::new(),
        };
        let mine: Map<String, Value> =
            names.iter().filter_map(|n| self.left.remove_entry(n)).collect();
        serde_json::from_value(Value::Object(mine.clone())).map_err(|e| {
            // Which keyword: the first that alone is refused.
            let culprit = mine.iter().find(|(k, v)| {
                let alone = Map::from_iter([((*k).clone(), (*v).clone())]);
                serde_json::from_value::<T>(Value::Object(alone)).is_err()
            });
            let what = culprit.map_or(String::new(), |(k, v)| format!("{k}={v}: "));
            let message = format!("{}(): {what}{e}", self.function);
            if e.to_string().starts_with("invalid type") {
                PyTypeError::new_err(message)
            } else {
                PyValueError::new_err(message)
            }
        })
    }

    /// Refuses a keyword no part took, as Python refuses an unexpected keyword.
    pub(super) fn done(self) -> PyResult<()> {
        match self.left.keys().next() {
            None => Ok(()),
            Some(key) => Err(PyTypeError::new_err(format!(
                "{}() got an unexpected keyword argument '{key}'",
                self.function
            ))),
        }
    }
}

/// A Python value as JSON: None, bool, int, a finite float, str, a path, a list or tuple.
fn json(value: &Bound<'_, PyAny>) -> Result<Value, String> {
    if value.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = value.extract::<bool>() {
        return Ok(Value::Bool(b));
    }
    if let Ok(i) = value.extract::<i64>() {
        return Ok(Value::from(i));
    }
    if let Ok(f) = value.extract::<f64>() {
        return serde_json::Number::from_f64(f)
            .map(Value::Number)
            .ok_or_else(|| format!("{f} is not a finite number"));
    }
    if let Ok(s) = value.extract::<String>() {
        return Ok(Value::String(s));
    }
    if let Ok(path) = value.extract::<std::path::PathBuf>() {
        return Ok(Value::String(path.to_string_lossy().into_owned()));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = value.extract().map_err(|e: PyErr| e.to_string())?;
        return items.iter().map(json).collect::<Result<Vec<_>, _>>().map(Value::Array);
    }
    let kind = value.get_type().name().map_or("?".into(), |n| n.to_string());
    Err(format!("a {kind} is not a setting (expected a number, text, a path or a list)"))
}

/// `set=`: a dict of `experiment.`/`profile.`/`evolution.` keys, or `KEY=VALUE` texts, as
/// the command line's `--set KEY=VALUE`.
fn assignments(value: &Bound<'_, PyAny>) -> PyResult<Value> {
    let texts: Vec<String> = match value.cast::<PyDict>() {
        Ok(dict) => dict
            .iter()
            .map(|(k, v)| {
                let setting = match v.extract::<String>() {
                    Ok(s) => s,
                    Err(_) => crate::learners::toml_text(&v)?,
                };
                Ok(format!("{}={setting}", k.extract::<String>()?))
            })
            .collect::<PyResult<_>>()?,
        Err(_) => value.extract().map_err(|_| {
            PyTypeError::new_err(
                "set: expected a dict {key: value} or a list of \"KEY=VALUE\" texts",
            )
        })?,
    };
    Ok(Value::Array(texts.into_iter().map(Value::String).collect()))
}
