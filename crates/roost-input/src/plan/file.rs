//! The plan file: TOML read into typed settings (unknown keys refused, with
//! line and column), then `[base]` and `[axes]`, whose keys include any
//! model parameter by dotted path, checked key by key. Every error names
//! the key, the value, what was expected and where in the file.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use roost_core::Profile;

use crate::scenario::ArenaPreset;

use super::{Axis, Base, Combine, PlanError, DEFAULT_MASTER_SEED, PLAN_VERSION, STRUCTURAL};

/// The top level of a plan file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlanFile {
    version: Option<i64>,
    name: Option<String>,
    master_seed: Option<i64>,
    replicates: Option<i64>,
    combine: Option<CombineName>,
    base: Option<toml::Table>,
    axes: Option<toml::Table>,
    quick: Option<QuickFile>,
}

/// A plan's `[quick]` section: what `--quick` changes.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct QuickFile {
    replicates: Option<i64>,
    ticks: Option<i64>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum CombineName {
    Product,
    Zip,
}

/// Most values one axis may list or a range may expand to.
pub const MAX_AXIS_VALUES: u64 = 1_000_000;

/// Most runs a plan may have.
pub const MAX_RUNS: u64 = 100_000_000;

/// Most cells a plan may have (axis values combined): each cell holds a
/// resolved scenario (about a kilobyte), so this bounds the memory of an
/// expanded plan to some 100 MB, whatever a short plan file asks for.
pub const MAX_CELLS: u64 = 100_000;

/// What the top level of a plan says, checked.
pub(super) struct Parsed {
    pub name: Option<String>,
    pub master_seed: u64,
    pub replicates: u32,
    pub combine: Combine,
    pub base: Base,
    pub axes: Vec<Axis>,
    pub quick: Option<super::Quick>,
}

/// Reads a plan's text (`base.scenario` relative to `dir`).
pub(super) fn parse(text: &str, dir: &Path) -> Result<Parsed, PlanError> {
    let file: PlanFile =
        toml::from_str(text).map_err(|e| PlanError::Parse(e.to_string().trim_end().into()))?;
    check(file, dir, &|key| locate(text, key))
}

/// Reads a plan given as a TOML value, in the layout of a plan file: how a
/// program builds a plan (calibration, the Python package's dicts) without
/// writing text.
pub(super) fn parse_table(table: toml::Table, dir: &Path) -> Result<Parsed, PlanError> {
    let file: PlanFile = toml::Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| PlanError::Parse(e.to_string().trim_end().into()))?;
    check(file, dir, &|_| None)
}

/// Checks a plan file's settings; `locate` gives a key's line and column
/// in the text, where there is one.
fn check(
    file: PlanFile,
    dir: &Path,
    locate: &dyn Fn(&str) -> Option<(usize, usize)>,
) -> Result<Parsed, PlanError> {
    let at = |key: &str, e: PlanError| e.at(locate(key));
    match file.version {
        Some(PLAN_VERSION) => {}
        Some(v) => {
            return Err(at(
                "version",
                invalid("version", v, "1 (the plan format this build reads)"),
            ))
        }
        None => {
            return Err(invalid(
                "version",
                "(missing)",
                "version = 1 at the top of the plan",
            ))
        }
    }
    let replicates = match file.replicates {
        Some(i) if (1..=i64::from(u32::MAX)).contains(&i) => i as u32,
        Some(v) => {
            return Err(at(
                "replicates",
                invalid("replicates", v, "an integer >= 1"),
            ))
        }
        None => {
            return Err(invalid(
                "replicates",
                "(missing)",
                "replicates = <runs per cell>",
            ))
        }
    };
    // TOML integers are i64: a master seed holds the u64's bit pattern.
    let master_seed = file.master_seed.map_or(DEFAULT_MASTER_SEED, |s| s as u64);
    let combine = match file.combine {
        None | Some(CombineName::Product) => Combine::Product,
        Some(CombineName::Zip) => Combine::Zip,
    };
    let base = parse_base(file.base.unwrap_or_default(), dir).map_err(|b| at(&b.0, b.1))?;
    let axes = parse_axes(file.axes.unwrap_or_default(), combine).map_err(|b| at(&b.0, b.1))?;
    if base.scenario_toml.is_some() {
        if let Some(a) = axes.iter().find(|a| a.key == "arena" || a.key == "profile") {
            let key = format!("axes.{}", a.key);
            return Err(at(
                &key,
                invalid(
                    &key,
                    toml::Value::Array(a.values.clone()),
                    "no arena or profile axis when [base] names a scenario file (its arena and profile are fixed)",
                ),
            ));
        }
    }
    check_size(&axes, combine, replicates).map_err(|b| at(&b.0, b.1))?;
    let quick = match file.quick {
        None => None,
        Some(q) => {
            let replicates = match q.replicates {
                None => None,
                Some(i) if (1..=i64::from(u32::MAX)).contains(&i) => Some(i as u32),
                Some(v) => {
                    return Err(at(
                        "quick.replicates",
                        invalid("quick.replicates", v, "an integer >= 1"),
                    ))
                }
            };
            let ticks = match q.ticks {
                None => None,
                Some(i) if i >= 1 => Some(i as u64),
                Some(v) => {
                    return Err(at(
                        "quick.ticks",
                        invalid("quick.ticks", v, "an integer >= 1"),
                    ))
                }
            };
            Some(super::Quick { replicates, ticks })
        }
    };
    Ok(Parsed {
        name: file.name,
        master_seed,
        replicates,
        combine,
        base,
        axes,
        quick,
    })
}

pub(super) fn invalid(key: &str, value: impl std::fmt::Display, expected: &str) -> PlanError {
    PlanError::Invalid {
        key: key.to_string(),
        value: value.to_string(),
        expected: expected.to_string(),
        at: None,
    }
}

/// An error with the key to locate it by.
type Located = Box<(String, PlanError)>;

fn keyed(key: &str, value: impl std::fmt::Display, expected: &str) -> Located {
    Box::new((key.to_string(), invalid(key, value, expected)))
}

/// The number of cells and runs, from the axis lengths alone: checked
/// before any cell is built, so that a plan of 10^12 cells is refused at
/// once rather than after filling the memory.
fn check_size(axes: &[Axis], combine: Combine, replicates: u32) -> Result<(), Located> {
    if combine == Combine::Zip {
        if let Some(first) = axes.first() {
            if let Some(a) = axes.iter().find(|a| a.values.len() != first.values.len()) {
                return Err(keyed(
                    &format!("axes.{}", a.key),
                    format!("{} values", a.values.len()),
                    &format!(
                        "as many values as axes.{} ({}) with combine = \"zip\"",
                        first.key,
                        first.values.len()
                    ),
                ));
            }
        }
    }
    let cells: u128 = match combine {
        Combine::Zip => axes.first().map_or(1, |a| a.values.len() as u128),
        Combine::Product => axes.iter().map(|a| a.values.len() as u128).product(),
    };
    let runs = cells.saturating_mul(u128::from(replicates));
    if runs > u128::from(MAX_RUNS) {
        return Err(keyed(
            "replicates",
            format!("{replicates} × {cells} cells = {runs} runs"),
            &format!("a plan of at most {MAX_RUNS} runs"),
        ));
    }
    if cells > u128::from(MAX_CELLS) {
        let key = axes
            .first()
            .map_or("axes".to_string(), |a| format!("axes.{}", a.key));
        return Err(keyed(
            &key,
            format!("{cells} cells"),
            &format!("a plan of at most {MAX_CELLS} cells (the axes' values combined)"),
        ));
    }
    Ok(())
}

/// Flattens nested tables into dotted keys, stopping at non-tables, at
/// range tables (`{ from, to, step }`) and at tables that name a `kind`:
/// those are one value of a table-valued parameter
/// (`"controller.law" = { kind = "campo", … }`), set whole.
fn flatten(prefix: &str, table: toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) if !t.contains_key("from") && !t.contains_key("kind") => {
                flatten(&key, t, out)
            }
            other => out.push((key, other)),
        }
    }
}

pub(super) fn parse_arena(key: &str, v: &toml::Value) -> Result<ArenaPreset, PlanError> {
    ArenaPreset::parse(v).ok_or_else(|| invalid(key, v, ArenaPreset::EXPECTED))
}

fn parse_profile(key: &str, v: &toml::Value) -> Result<Profile, PlanError> {
    v.as_str()
        .and_then(Profile::from_name)
        .ok_or_else(|| invalid(key, v, "a profile \"paper\" or \"argos-2018\""))
}

fn as_u64(key: &str, v: &toml::Value) -> Result<u64, PlanError> {
    match v {
        toml::Value::Integer(i) if *i >= 1 => Ok(*i as u64),
        _ => Err(invalid(key, v, "an integer >= 1")),
    }
}

/// A count on a plan axis, checked in its field's own range (never cast):
/// robots in 1..=MAX_ROBOTS, ticks and sample_every in 1..=MAX_TICKS.
fn count(field: &str, key: &str, v: &toml::Value) -> Result<i64, PlanError> {
    let (hi, what) = match field {
        "robots" => (u64::from(roost_core::scenario::MAX_ROBOTS), "robots"),
        _ => (roost_core::scenario::MAX_TICKS, "ticks"),
    };
    match v {
        toml::Value::Integer(i) if *i >= 1 && (*i as u64) <= hi => Ok(*i),
        toml::Value::Integer(_) => {
            Err(invalid(key, v, &format!("an integer in 1..={hi} ({what})")))
        }
        toml::Value::Float(f) if f.fract() != 0.0 || !f.is_finite() => Err(invalid(
            key,
            crate::canonical::float(*f),
            &format!(
                "a whole number of {what} (a range's from, to and step must all be integers here)"
            ),
        )),
        _ => Err(invalid(key, v, &format!("an integer in 1..={hi} ({what})"))),
    }
}

fn as_f64(key: &str, v: &toml::Value) -> Result<f64, PlanError> {
    match v {
        toml::Value::Float(f) => Ok(*f),
        toml::Value::Integer(i) => Ok(*i as f64),
        _ => Err(invalid(key, v, "a number")),
    }
}

fn parse_base(table: toml::Table, dir: &Path) -> Result<Base, Located> {
    let mut flat = Vec::new();
    flatten("", table, &mut flat);
    let mut arena = None;
    let mut robots = None;
    let mut informed = None;
    let mut profile = None;
    let mut ticks = None;
    let mut sample_every = None;
    let mut scenario_toml = None;
    let mut overrides = Vec::new();
    for (k, v) in flat {
        let key = format!("base.{k}");
        let with_key = |e: PlanError| Box::new((key.clone(), e));
        match k.as_str() {
            "arena" => arena = Some(parse_arena(&key, &v).map_err(with_key)?),
            "profile" => profile = Some(parse_profile(&key, &v).map_err(with_key)?),
            "robots" => robots = Some(as_u64(&key, &v).map_err(with_key)?),
            "informed" => informed = Some(as_f64(&key, &v).map_err(with_key)?),
            "ticks" => ticks = Some(as_u64(&key, &v).map_err(with_key)?),
            "sample_every" => sample_every = Some(as_u64(&key, &v).map_err(with_key)?),
            "scenario" => {
                let p = v
                    .as_str()
                    .ok_or_else(|| keyed(&key, &v, "a path to a scenario file"))?;
                let path: PathBuf = dir.join(p);
                let s = crate::scenario::read_scenario(&path)
                    .map_err(|e| keyed(&key, &v, &format!("a valid scenario file ({e})")))?;
                scenario_toml = Some(crate::scenario::scenario_to_toml(&s));
            }
            "scenario_toml" => {
                let s = v
                    .as_str()
                    .ok_or_else(|| keyed(&key, &v, "scenario TOML text"))?;
                crate::scenario::parse_scenario(s)
                    .map_err(|e| keyed(&key, "(text)", &format!("a valid scenario ({e})")))?;
                scenario_toml = Some(s.to_string());
            }
            _ => overrides.push((k, v)),
        }
    }
    if scenario_toml.is_some() && (arena.is_some() || profile.is_some()) {
        return Err(keyed(
            "base.scenario",
            "(a scenario file)",
            "either base.scenario or base.arena/base.profile, not both",
        ));
    }
    // Defaults come from the custom scenario when there is one.
    let custom = scenario_toml
        .as_deref()
        .map(|s| crate::scenario::parse_scenario(s).expect("checked above"));
    let robots = robots.unwrap_or(custom.as_ref().map_or(20, |s| u64::from(s.robots)));
    let robots =
        u32::try_from(robots).map_err(|_| keyed("base.robots", robots, "at most 4294967295"))?;
    Ok(Base {
        arena: arena.unwrap_or(ArenaPreset::Paper(roost_core::Experiment::I)),
        robots,
        informed: informed.unwrap_or(custom.as_ref().map_or(0.0, |s| s.informed)),
        profile: profile.unwrap_or(custom.as_ref().map_or(Profile::Paper, |s| s.profile)),
        ticks: ticks.unwrap_or(custom.as_ref().map_or(100_000, |s| s.ticks)),
        sample_every: sample_every.unwrap_or(custom.as_ref().map_or(100, |s| s.sample_every)),
        overrides,
        scenario_toml,
    })
}

/// Expands `{ from, to, step }`: integers, exactly, if all three are
/// integers; else floats rounded to 12 decimals so that 0.1 steps give 0.3,
/// not 0.30000000000000004. The number of values is known before any is
/// made.
fn expand_range(key: &str, t: &toml::Table) -> Result<Vec<toml::Value>, PlanError> {
    if let Some(k) = t
        .keys()
        .find(|k| !matches!(k.as_str(), "from" | "to" | "step"))
    {
        return Err(invalid(
            &format!("{key}.{k}"),
            &t[k],
            "only from, to, step in a range",
        ));
    }
    let get = |k: &str| {
        t.get(k).ok_or_else(|| {
            invalid(
                &format!("{key}.{k}"),
                "(missing)",
                "a range { from, to, step }",
            )
        })
    };
    let (from, to, step) = (get("from")?, get("to")?, get("step")?);
    // A count axis ranges over integers only: name the part that is not one.
    if matches!(key, "axes.robots" | "axes.ticks" | "axes.sample_every") {
        for (name, v) in [("from", from), ("to", to), ("step", step)] {
            if !matches!(v, toml::Value::Integer(_)) {
                return Err(invalid(
                    &format!("{key}.{name}"),
                    v,
                    "an integer (this axis counts robots or ticks)",
                ));
            }
        }
    }
    let too_many = |n: String| {
        invalid(
            &format!("{key}.step"),
            crate::canonical::value(step),
            &format!("a step giving at most {MAX_AXIS_VALUES} values (this one gives {n})"),
        )
    };
    if let (Some(f), Some(t_), Some(s)) = (from.as_integer(), to.as_integer(), step.as_integer()) {
        if s <= 0 {
            return Err(invalid(
                &format!("{key}.step"),
                crate::canonical::value(step),
                "an integer > 0",
            ));
        }
        if t_ < f {
            return Err(invalid(
                &format!("{key}.to"),
                crate::canonical::value(to),
                &format!("an integer >= from ({f})"),
            ));
        }
        let n = (i128::from(t_) - i128::from(f)) / i128::from(s) + 1;
        if n > i128::from(MAX_AXIS_VALUES) {
            return Err(too_many(n.to_string()));
        }
        return Ok((0..n)
            .map(|i| toml::Value::Integer((i128::from(f) + i * i128::from(s)) as i64))
            .collect());
    }
    let f = as_f64(&format!("{key}.from"), from)?;
    let t_ = as_f64(&format!("{key}.to"), to)?;
    let s = as_f64(&format!("{key}.step"), step)?;
    for (name, v, raw) in [("from", f, from), ("to", t_, to), ("step", s, step)] {
        if !v.is_finite() {
            return Err(invalid(
                &format!("{key}.{name}"),
                crate::canonical::value(raw),
                "a finite number (a range has finitely many values)",
            ));
        }
    }
    if s <= 0.0 {
        return Err(invalid(
            &format!("{key}.step"),
            crate::canonical::value(step),
            "a number > 0",
        ));
    }
    if t_ < f {
        return Err(invalid(
            &format!("{key}.to"),
            crate::canonical::value(to),
            &format!("a number >= from ({from})"),
        ));
    }
    let n = ((t_ - f) / s + 1e-9).floor() + 1.0;
    if n > MAX_AXIS_VALUES as f64 {
        // Far beyond the bound, a count of 10^300 values is best read in
        // scientific notation.
        return Err(too_many(if n < 1e15 {
            format!("{n:.0}")
        } else {
            format!("{n:.3e}")
        }));
    }
    Ok((0..n as u64)
        .map(|i| {
            let v = f + i as f64 * s;
            toml::Value::Float((v * 1e12).round() / 1e12)
        })
        .collect())
}

#[cfg(test)]
pub(super) fn expand_range_for_tests(
    key: &str,
    t: &toml::Table,
) -> Result<Vec<toml::Value>, PlanError> {
    expand_range(key, t)
}

/// The canonical text of a value for duplicate detection: numbers as
/// floats when the axis mixes integers and floats (`[2, 2.0]` is one value
/// twice).
fn dedup_text(v: &toml::Value, numeric: bool) -> String {
    match (v, numeric) {
        (toml::Value::Integer(i), true) => crate::canonical::float(*i as f64),
        _ => crate::canonical::value(v),
    }
}

fn parse_axes(table: toml::Table, combine: Combine) -> Result<Vec<Axis>, Located> {
    let mut flat = Vec::new();
    flatten("", table, &mut flat);
    let mut axes = Vec::new();
    for (k, v) in flat {
        let key = format!("axes.{k}");
        let with_key = |e: PlanError| Box::new((key.clone(), e));
        let raw = match &v {
            toml::Value::Array(a) => {
                if a.len() as u64 > MAX_AXIS_VALUES {
                    return Err(keyed(
                        &key,
                        format!("{} values", a.len()),
                        &format!("at most {MAX_AXIS_VALUES} values"),
                    ));
                }
                a.clone()
            }
            toml::Value::Table(t) => expand_range(&key, t).map_err(with_key)?,
            _ => {
                return Err(keyed(
                    &key,
                    &v,
                    "a list of values or a range { from, to, step }",
                ))
            }
        };
        if raw.is_empty() {
            return Err(keyed(&key, &v, "at least one value"));
        }
        // Normalise values so that equal values give equal keys and seeds.
        let mut values = Vec::with_capacity(raw.len());
        for x in raw {
            values.push(match k.as_str() {
                "arena" => toml::Value::String(parse_arena(&key, &x).map_err(with_key)?.name()),
                "profile" => {
                    toml::Value::String(parse_profile(&key, &x).map_err(with_key)?.name().into())
                }
                "robots" | "ticks" | "sample_every" => {
                    toml::Value::Integer(count(k.as_str(), &key, &x).map_err(with_key)?)
                }
                "informed" => toml::Value::Float(as_f64(&key, &x).map_err(with_key)?),
                "scenario" | "scenario_toml" => {
                    return Err(keyed(
                        &key,
                        &v,
                        "no scenario axis (use one plan per scenario file)",
                    ))
                }
                _ => x,
            });
            // −0.0 and 0.0 are one value: one key, one cell, one seed.
            if let Some(toml::Value::Float(f)) = values.last_mut() {
                if *f == 0.0 {
                    *f = 0.0;
                }
            }
        }
        // Zipped axes may repeat a value; their tuples must differ (checked
        // on the cells). Sorting finds repeats in n log n.
        if combine == Combine::Product {
            let numeric = values.iter().any(|x| x.is_float());
            let mut texts: Vec<(String, usize)> = values
                .iter()
                .enumerate()
                .map(|(i, x)| (dedup_text(x, numeric), i))
                .collect();
            texts.sort();
            if let Some(w) = texts.windows(2).find(|w| w[0].0 == w[1].0) {
                return Err(keyed(
                    &key,
                    &values[w[1].1],
                    "distinct values (this one is listed twice)",
                ));
            }
        }
        axes.push(Axis { key: k, values });
    }
    axes.sort_by_key(|a| {
        let rank = STRUCTURAL
            .iter()
            .position(|s| *s == a.key)
            .unwrap_or(STRUCTURAL.len());
        (rank, a.key.clone())
    });
    Ok(axes)
}

/// Line and column (from 1) where the dotted key `key` (`axes.informed`,
/// `base.controller.a`) is written in a plan's text, or of its nearest
/// enclosing key or table header. Keys are matched whether written bare,
/// dotted, quoted (`"controller.a"`) or under a `[table]` header.
pub fn locate(text: &str, key: &str) -> Option<(usize, usize)> {
    let want: Vec<&str> = key.split('.').collect();
    let mut best: Option<(usize, (usize, usize))> = None;
    let mut header: Vec<String> = Vec::new();
    // Only a key on the way to `key` (a prefix of it: `axes.informed` for
    // `axes.informed.step`) can be its place; a bare `[axes]` header is not.
    let mut consider = |path: &[String], line: usize, col: usize| {
        let common = path
            .iter()
            .zip(&want)
            .take_while(|(a, b)| a.as_str() == **b)
            .count();
        let top_level = want.len() == 1;
        if common == path.len()
            && (common >= 2 || top_level && common == 1)
            && best.is_none_or(|(c, _)| common > c)
        {
            best = Some((common, (line, col)));
        }
    };
    for (n, raw) in text.lines().enumerate() {
        let line = raw.trim_start();
        let col = raw.len() - line.len() + 1;
        if line.starts_with('[') {
            let inner = line.trim_start_matches('[');
            let end = inner.find(']').unwrap_or(inner.len());
            header = split_key(&inner[..end]);
            consider(&header, n + 1, col);
            continue;
        }
        let Some(eq) = key_end(line) else { continue };
        let mut path = header.clone();
        path.extend(split_key(&line[..eq]));
        consider(&path, n + 1, col);
    }
    best.map(|(_, at)| at)
}

/// Where the key of a `key = value` line ends (the `=` outside quotes).
fn key_end(line: &str) -> Option<usize> {
    let mut quote = None;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '=') => return Some(i),
            (None, '#') => return None,
            _ => {}
        }
    }
    None
}

/// `a.b`, `"a.b"`, `a . "b.c"` → segments, dots inside quotes splitting
/// too (a quoted dotted key is a parameter path to roost).
fn split_key(k: &str) -> Vec<String> {
    k.split('.')
        .map(|s| s.trim().trim_matches(|c| c == '"' || c == '\'').to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

/// Duplicate cells: two cells whose resolved scenarios are the same would
/// be the same experiment under different seeds.
pub(super) fn check_distinct(cells: &[super::CellSpec]) -> Result<(), PlanError> {
    let mut seen: HashMap<u64, usize> = HashMap::new();
    for (i, c) in cells.iter().enumerate() {
        let text = crate::canonical::scenario(&c.scenario);
        let digest = crate::seed::fnv1a64(text.as_bytes());
        if let Some(&j) = seen.get(&digest) {
            if crate::canonical::scenario(&cells[j].scenario) == text {
                return Err(invalid(
                    "axes",
                    &c.key,
                    &format!(
                        "cells with distinct scenarios (this one is the same as {})",
                        cells[j].key
                    ),
                ));
            }
        }
        seen.insert(digest, i);
    }
    Ok(())
}
