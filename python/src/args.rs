//! Python arguments → the library's option types. Range errors say
//! `field = value: expected ...`, as the libraries' own errors do.

use std::path::PathBuf;

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use roost_core::Profile;
use roost_input::run::{RunOptions, ScenarioSource};
use roost_input::scenario::ArenaPreset;

/// `field = value: expected expected` as a ValueError.
pub fn value_error(field: &str, value: impl std::fmt::Display, expected: &str) -> PyErr {
    PyValueError::new_err(format!("{field} = {value}: expected {expected}"))
}

/// An integer argument in `lo..=hi` (a ValueError outside, a TypeError
/// for anything but an int).
pub fn int_in(
    name: &str,
    obj: &Bound<'_, PyAny>,
    lo: i128,
    hi: i128,
    expected: &str,
) -> PyResult<i128> {
    if obj.is_instance_of::<PyBool>() || !obj.is_instance_of::<PyInt>() {
        // numpy integers are not PyInt; accept anything with __index__.
        if obj.hasattr("__index__")? && !obj.is_instance_of::<PyBool>() {
            let v = obj.call_method0("__index__")?;
            return int_in(name, &v, lo, hi, expected);
        }
        return Err(PyTypeError::new_err(format!(
            "{name}: expected an int, got {}",
            obj.get_type().name()?
        )));
    }
    match obj.extract::<i128>() {
        Ok(v) if (lo..=hi).contains(&v) => Ok(v),
        _ => Err(value_error(name, obj.str()?, expected)),
    }
}

/// An optional unsigned 32-bit argument.
pub fn opt_u32(
    name: &str,
    obj: Option<&Bound<'_, PyAny>>,
    expected: &str,
) -> PyResult<Option<u32>> {
    obj.filter(|o| !o.is_none())
        .map(|o| int_in(name, o, 0, u32::MAX.into(), expected).map(|v| v as u32))
        .transpose()
}

/// An optional unsigned 64-bit argument.
pub fn opt_u64(
    name: &str,
    obj: Option<&Bound<'_, PyAny>>,
    expected: &str,
) -> PyResult<Option<u64>> {
    obj.filter(|o| !o.is_none())
        .map(|o| int_in(name, o, 0, u64::MAX.into(), expected).map(|v| v as u64))
        .transpose()
}

/// A seed: any integer in 0..2^64.
pub fn seed(obj: &Bound<'_, PyAny>) -> PyResult<u64> {
    int_in(
        "seed",
        obj,
        0,
        u64::MAX.into(),
        "an integer in 0..=18446744073709551615",
    )
    .map(|v| v as u64)
}

/// A profile by name.
pub fn profile(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Profile>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let name: String = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!("profile: expected a str, got {}", type_name(obj)))
    })?;
    Profile::from_name(&name).map(Some).ok_or_else(|| {
        value_error(
            "profile",
            format!("{name:?}"),
            "\"paper\" or \"argos-2018\"",
        )
    })
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map_or_else(|_| "?".into(), |n| n.to_string())
}

/// The arena: a preset as `roost run --arena` and plans read it: 1, 2, 3
/// or "I", "II", "III", "best-of-n", "flocking", "conflict-θ".
pub fn arena(field: &str, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<ArenaPreset>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let expected = ArenaPreset::EXPECTED;
    if let Ok(s) = obj.cast::<PyString>() {
        let s = s.to_cow()?;
        return ArenaPreset::from_name(&s)
            .map(Some)
            .ok_or_else(|| value_error(field, format!("{s:?}"), expected));
    }
    let v = int_in(field, obj, i128::MIN, i128::MAX, expected)?;
    i64::try_from(v)
        .ok()
        .and_then(|v| ArenaPreset::parse(&toml::Value::Integer(v)))
        .map(Some)
        .ok_or_else(|| value_error(field, v, expected))
}

/// A path argument: str or os.PathLike.
pub fn path(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<PathBuf> {
    obj.extract::<PathBuf>().map_err(|_| {
        PyTypeError::new_err(format!(
            "{name}: expected a str or os.PathLike path, got {}",
            type_name(obj)
        ))
    })
}

/// A Python value as a TOML value (for scenario and plan dicts and
/// parameter overrides). `what` names it in errors.
pub fn to_toml(what: &str, obj: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return obj.extract::<i64>().map(toml::Value::Integer).map_err(|_| {
            value_error(
                what,
                obj.str().map_or_else(|_| "?".into(), |s| s.to_string()),
                "an integer that fits 64 bits",
            )
        });
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return Ok(toml::Value::Table(table(what, d)?));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (k, item) in obj.try_iter()?.enumerate() {
            out.push(to_toml(&format!("{what}[{k}]"), &item?)?);
        }
        return Ok(toml::Value::Array(out));
    }
    // numpy scalars and other numbers.
    if obj.hasattr("__index__")? {
        return to_toml(what, &obj.call_method0("__index__")?);
    }
    if obj.hasattr("__float__")? {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    Err(PyTypeError::new_err(format!(
        "{what}: expected a number, str, bool, list or dict, got {}",
        type_name(obj)
    )))
}

/// A dict with str keys as a TOML table.
pub fn table(what: &str, d: &Bound<'_, PyDict>) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!("{what}: keys must be str, got {}", type_name(&k)))
        })?;
        let value = to_toml(&format!("{what}[{key:?}]"), &v)?;
        t.insert(key, value);
    }
    Ok(t)
}

/// A dict in the layout of a scenario or plan file as its TOML text
/// (`version = 1` added when absent).
pub fn dict_to_toml(what: &str, d: &Bound<'_, PyDict>) -> PyResult<String> {
    let mut t = table(what, d)?;
    t.entry("version").or_insert(toml::Value::Integer(1));
    toml::to_string(&t).map_err(|e| PyValueError::new_err(format!("{what}: {e}")))
}

/// The scenario options of `roost.run` and `roost.World`, as the command
/// line's flags would give them.
#[allow(clippy::too_many_arguments)]
pub fn run_options(
    arena_obj: Option<&Bound<'_, PyAny>>,
    robots: Option<&Bound<'_, PyAny>>,
    informed: Option<f64>,
    profile_obj: Option<&Bound<'_, PyAny>>,
    scenario: Option<&Bound<'_, PyAny>>,
    ticks: Option<&Bound<'_, PyAny>>,
    sample_every: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyAny>>,
) -> PyResult<RunOptions> {
    let scenario = match scenario.filter(|o| !o.is_none()) {
        None => None,
        Some(s) => Some(match s.cast::<PyDict>() {
            Ok(d) => ScenarioSource::Toml(dict_to_toml("scenario", d)?),
            Err(_) => ScenarioSource::File(path("scenario", s)?),
        }),
    };
    let mut overrides = Vec::new();
    if let Some(p) = params.filter(|o| !o.is_none()) {
        let d = p.cast::<PyDict>().map_err(|_| {
            PyTypeError::new_err(format!(
                "params: expected a dict such as {{\"controller.a\": 2.0}}, got {}",
                type_name(p)
            ))
        })?;
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("params: keys must be str, got {}", type_name(&k)))
            })?;
            let value = to_toml(&key, &v)?;
            overrides.push((key, value));
        }
    }
    Ok(RunOptions {
        arena: arena("arena", arena_obj)?,
        scenario,
        robots: opt_u32("robots", robots, "an integer in 1..=4294967295")?,
        informed,
        profile: profile(profile_obj)?,
        ticks: opt_u64("ticks", ticks, "an integer ≥ 1")?,
        sample_every: opt_u64("sample_every", sample_every, "an integer ≥ 1")?,
        overrides,
    })
}
