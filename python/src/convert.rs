//! Python values into what the CLI reads: JSON values (a line of `inhand track`'s JSON-lines
//! input) and command lines (`simulate(**flags)`). Nothing here judges a value: the CLI's
//! decoder and parser do, with their own messages.

use std::ffi::OsString;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Number, Value};

/// Deepest nesting [`to_json`] follows (a hostile value must not exhaust the stack).
const MAX_DEPTH: usize = 32;

/// `value` as JSON: `None`, booleans, integers, finite floats, strings, dicts with string
/// keys, lists and tuples, and numpy arrays and scalars (through their `tolist()`). `field`
/// names the value in errors.
pub(crate) fn to_json(value: &Bound<'_, PyAny>, field: &str) -> PyResult<Value> {
    to_json_at(value, field, 0)
}

fn to_json_at(value: &Bound<'_, PyAny>, field: &str, depth: usize) -> PyResult<Value> {
    if depth > MAX_DEPTH {
        return Err(PyValueError::new_err(format!(
            "{field}: nested deeper than {MAX_DEPTH} levels"
        )));
    }
    if value.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = value.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if value.is_instance_of::<PyInt>() {
        // Seeds are u64: above i64's range too. Larger integers become floats, as JSON
        // text would give them to the CLI's parser.
        if let Ok(i) = value.extract::<i64>() {
            return Ok(Value::from(i));
        }
        if let Ok(u) = value.extract::<u64>() {
            return Ok(Value::from(u));
        }
        return number(value.extract::<f64>()?, field);
    }
    if value.is_instance_of::<PyFloat>() {
        return number(value.extract::<f64>()?, field);
    }
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(dict) = value.cast::<PyDict>() {
        let mut map = Map::new();
        for (key, item) in dict.iter() {
            let Ok(key) = key.cast::<PyString>() else {
                return Err(PyValueError::new_err(format!(
                    "{field}: keys must be strings, got {}",
                    type_name(&key)
                )));
            };
            let key = key.to_cow()?.into_owned();
            let item = to_json_at(&item, &format!("{field}.{key}"), depth + 1)?;
            map.insert(key, item);
        }
        return Ok(Value::Object(map));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, item) in value.try_iter()?.enumerate() {
            items.push(to_json_at(&item?, &format!("{field}[{i}]"), depth + 1)?);
        }
        return Ok(Value::Array(items));
    }
    if value.hasattr("tolist")? && value.hasattr("dtype")? {
        // A numpy array or scalar: its Python equivalent (lists of floats, a float, ...).
        let plain = value.call_method0("tolist")?;
        if !plain.hasattr("dtype")? {
            return to_json_at(&plain, field, depth + 1);
        }
    }
    Err(PyValueError::new_err(format!(
        "{field}: expected a number, a boolean, a string, a list or a dict, got {}",
        type_name(value)
    )))
}

/// A finite float as a JSON number (JSON has no NaN or infinity).
fn number(x: f64, field: &str) -> PyResult<Value> {
    Number::from_f64(x)
        .map(Value::Number)
        .ok_or_else(|| PyValueError::new_err(format!("{field}: {x} is not a finite number")))
}

/// The Python type name of `value`, for messages.
pub(crate) fn type_name(value: &Bound<'_, PyAny>) -> String {
    value
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".to_owned())
}

/// The command line of `program` with `flags` (`particles=50` -> `--particles=50`,
/// underscores -> hyphens, `True` -> a switch, `None` / `False` -> left out, lists and tuples
/// -> comma-separated, paths -> `os.fspath`, anything else -> `str()`). `json` is always on
/// (the caller reads the `--json` object), so it is not passed again.
pub(crate) fn command_line(
    program: &str,
    flags: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<OsString>> {
    let mut argv = vec![OsString::from(program)];
    let Some(flags) = flags else {
        argv.push("--json".into());
        return Ok(argv);
    };
    for (key, value) in flags.iter() {
        let key: String = key.extract()?;
        if key == "json" {
            continue;
        }
        let name = format!("--{}", key.replace('_', "-"));
        if value.is_none() {
            continue;
        }
        if let Ok(b) = value.cast::<PyBool>() {
            if b.is_true() {
                argv.push(name.into());
            }
            continue;
        }
        let text = if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
            let items: Vec<String> = value
                .try_iter()?
                .map(|item| flag_value(&item?))
                .collect::<PyResult<_>>()?;
            items.join(",")
        } else {
            flag_value(&value)?
        };
        argv.push(format!("{name}={text}").into());
    }
    argv.push("--json".into());
    Ok(argv)
}

/// One flag value as text: a path through `os.fspath`, anything else through `str()`.
fn flag_value(value: &Bound<'_, PyAny>) -> PyResult<String> {
    if value.hasattr("__fspath__")? {
        let os = value.py().import("os")?;
        return os.call_method1("fspath", (value,))?.str()?.extract();
    }
    value.str()?.extract()
}
