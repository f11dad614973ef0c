//! Reference runs from another simulator (ARGoS running the authors' code,
//! written by `scripts/argos/harness.py`): one JSON Lines file per
//! condition, whose first line is `{"setup": {...}}` (the exact set-up)
//! and every further line one run.
//!
//! ```text
//! {"setup": {"simulator": "ARGoS 3.0.0-beta48", "robots": 20, "informed": 0.0,
//!            "informed_count": 0, "sites": [{"colour": "black", "x": -1.5,
//!            "y": 0.0, "radius": 0.9}, ...], "wall_radius": 4.17,
//!            "start_half_side": 2.0, "ticks": 100000, "sample_every": 100, ...}}
//! {"seed": 1, "phi_b": 0.0, "phi_w": 1.0, "first_tick_over_90": 36000,
//!  "final_counts": [0, 20], "samples": 1000, "wall_seconds": 95.2}
//! ```
//!
//! `wall_radius` is where the centres of the loop functions' 50 wall boxes
//! lie; the boxes are [`WALL_BOX_THICKNESS`] thick, so the wall's inner
//! face is half of that closer. Site counts are in the order of `sites`.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use roost_core::Colour;

/// Thickness of the authors' wall boxes, m.
pub const WALL_BOX_THICKNESS: f64 = 0.05;

/// A site of the reference set-up.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSite {
    /// Its colour.
    pub colour: Colour,
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Radius, m.
    pub radius: f64,
}

/// The set-up every run of a reference file shares. Fields roost does not
/// compare (versions, controller parameters) are kept as they are.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct ReferenceSetup {
    /// Simulator and version, for the report.
    #[serde(default)]
    pub simulator: String,
    /// Swarm size.
    pub robots: u32,
    /// rho_I.
    pub informed: f64,
    /// Informed robots.
    pub informed_count: u32,
    /// The sites.
    pub sites: Vec<ReferenceSite>,
    /// Radius of the wall boxes' centres, m.
    pub wall_radius: f64,
    /// Half side of the start square, m.
    pub start_half_side: f64,
    /// Run length, ticks.
    pub ticks: u64,
    /// Logging period, ticks.
    pub sample_every: u64,
    /// Everything else the file says about its set-up.
    #[serde(flatten)]
    pub other: serde_json::Map<String, serde_json::Value>,
}

impl ReferenceSetup {
    /// The inner face of the wall, m.
    pub fn wall_inner_radius(&self) -> f64 {
        self.wall_radius - WALL_BOX_THICKNESS / 2.0
    }
}

/// One reference run.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceRun {
    /// Its seed (in the other simulator).
    pub seed: u64,
    /// Phi_b at the last tick.
    pub phi_b: f64,
    /// Phi_w at the last tick.
    pub phi_w: f64,
    /// First logged tick with a > 90 % aggregate.
    pub first_tick_over_90: Option<u64>,
    /// Per-site counts at the last tick.
    pub final_counts: Vec<u32>,
    /// Logged samples.
    #[serde(default)]
    pub samples: Option<u64>,
    /// Wall time of the run, s.
    #[serde(default)]
    pub wall_seconds: Option<f64>,
}

/// A reference file: its set-up and its runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// The file.
    pub path: PathBuf,
    /// The condition's name: the file name without `.jsonl`.
    pub name: String,
    /// The set-up.
    pub setup: ReferenceSetup,
    /// The runs, in file order.
    pub runs: Vec<ReferenceRun>,
}

/// A malformed reference file; the message names the line and the field.
#[derive(Debug, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct ReferenceError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong, and where.
    pub message: String,
}

impl Reference {
    /// Reads and checks a reference file.
    pub fn read(path: &Path) -> Result<Reference, ReferenceError> {
        let text = roost_io::read_text(path).map_err(|e| ReferenceError {
            path: path.to_path_buf(),
            message: format!("cannot read: {e}"),
        })?;
        Reference::parse(&text, path)
    }

    /// Parses and checks the text of a reference file; `path` names it
    /// (and gives the condition's name).
    pub fn parse(text: &str, path: &Path) -> Result<Reference, ReferenceError> {
        let (setup, runs) = parse_lines(text, path, check_setup, check_run, |r: &ReferenceRun| {
            r.seed
        })?;
        Ok(Reference {
            path: path.to_path_buf(),
            name: condition_name(path),
            setup,
            runs,
        })
    }
}

/// The condition's name of a reference file: its name without `.jsonl`.
pub(crate) fn condition_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().trim_end_matches(".jsonl").to_string())
        .unwrap_or_default()
}

/// The lines of a reference file (aggregation's or flocking's): a
/// `{"setup": ...}` line checked by `check_setup`, then one run a line,
/// each checked by `check_run` against the set-up, no seed twice, at least
/// one run. Errors name the file, the line and the field.
pub(crate) fn parse_lines<S, R>(
    text: &str,
    path: &Path,
    check_setup: impl Fn(&S) -> Result<(), String>,
    check_run: impl Fn(&R, &S) -> Result<(), String>,
    seed: impl Fn(&R) -> u64,
) -> Result<(S, Vec<R>), ReferenceError>
where
    S: serde::de::DeserializeOwned,
    R: serde::de::DeserializeOwned,
{
    let fail = |message: String| ReferenceError {
        path: path.to_path_buf(),
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, first) = lines
        .next()
        .ok_or_else(|| fail("empty file: expected a {\"setup\": ...} line first".into()))?;
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Header<S> {
        setup: S,
    }
    let setup = serde_json::from_str::<Header<S>>(first)
        .map_err(|e| fail(format!("line 1: {e} (expected {{\"setup\": {{...}}}})")))?
        .setup;
    check_setup(&setup).map_err(|m| fail(format!("line 1: setup.{m}")))?;
    let mut runs = Vec::new();
    let mut seeds = std::collections::BTreeSet::new();
    for (k, line) in lines {
        let at = |m: String| fail(format!("line {}: {m}", k + 1));
        let run: R = serde_json::from_str(line).map_err(|e| at(e.to_string()))?;
        check_run(&run, &setup).map_err(at)?;
        if !seeds.insert(seed(&run)) {
            return Err(at(format!(
                "seed = {}: expected a seed not used before",
                seed(&run)
            )));
        }
        runs.push(run);
    }
    if runs.is_empty() {
        return Err(fail("no runs after the set-up line".into()));
    }
    Ok((setup, runs))
}

fn check_setup(s: &ReferenceSetup) -> Result<(), String> {
    let positive = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(format!("{name} = {v}: expected a number > 0"))
        }
    };
    if s.robots == 0 {
        return Err("robots = 0: expected at least 1".into());
    }
    if !(0.0..=1.0).contains(&s.informed) {
        return Err(format!(
            "informed = {}: expected a proportion in [0, 1]",
            s.informed
        ));
    }
    if s.informed_count > s.robots {
        return Err(format!(
            "informed_count = {}: expected at most robots ({})",
            s.informed_count, s.robots
        ));
    }
    // The count is ρ_I N rounded (either way at a half).
    let exact = s.informed * f64::from(s.robots);
    if (f64::from(s.informed_count) - exact).abs() > 0.5 + 1e-9 {
        return Err(format!(
            "informed_count = {}: expected informed × robots rounded ({} × {} = {exact})",
            s.informed_count, s.informed, s.robots
        ));
    }
    if s.sites.is_empty() {
        return Err("sites = []: expected at least one site".into());
    }
    for (k, site) in s.sites.iter().enumerate() {
        positive(&format!("sites[{k}].radius"), site.radius)?;
        if !(site.x.is_finite() && site.y.is_finite()) {
            return Err(format!("sites[{k}]: expected a finite centre"));
        }
    }
    positive("wall_radius", s.wall_radius)?;
    positive("start_half_side", s.start_half_side)?;
    if s.ticks == 0 || s.sample_every == 0 {
        return Err(format!(
            "ticks = {}, sample_every = {}: expected both ≥ 1",
            s.ticks, s.sample_every
        ));
    }
    Ok(())
}

fn check_run(r: &ReferenceRun, s: &ReferenceSetup) -> Result<(), String> {
    if r.final_counts.len() != s.sites.len() {
        return Err(format!(
            "final_counts has {} entries: expected one per site ({})",
            r.final_counts.len(),
            s.sites.len()
        ));
    }
    let total: u64 = r.final_counts.iter().map(|&c| u64::from(c)).sum();
    if total > u64::from(s.robots) {
        return Err(format!(
            "final_counts sum to {total}: expected at most robots ({})",
            s.robots
        ));
    }
    let n = f64::from(s.robots);
    for (name, colour, phi) in [
        ("phi_b", Colour::Black, r.phi_b),
        ("phi_w", Colour::White, r.phi_w),
    ] {
        let largest = r
            .final_counts
            .iter()
            .zip(&s.sites)
            .filter(|(_, site)| site.colour == colour)
            .map(|(&c, _)| c)
            .max()
            .unwrap_or(0);
        if !(phi.is_finite() && (phi * n - f64::from(largest)).abs() < 1e-6) {
            return Err(format!(
                "{name} = {phi}: expected the largest {} count over N, {}",
                colour.name(),
                f64::from(largest) / n
            ));
        }
    }
    if let Some(w) = r.wall_seconds.filter(|w| !(w.is_finite() && *w >= 0.0)) {
        return Err(format!("wall_seconds = {w}: expected a time ≥ 0 s"));
    }
    if let Some(t) = r.first_tick_over_90 {
        if t == 0 || t > s.ticks || t % s.sample_every != 0 {
            return Err(format!(
                "first_tick_over_90 = {t}: expected a logged tick (a multiple of {}) in 1..={}",
                s.sample_every, s.ticks
            ));
        }
    }
    Ok(())
}

/// A reference file is the user's input.
impl roost_core::Classify for ReferenceError {
    fn class(&self) -> roost_core::ErrorClass {
        roost_core::ErrorClass::Input
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SETUP: &str = r#"{"setup": {"simulator": "ARGoS", "robots": 20, "informed": 0.0, "informed_count": 0, "sites": [{"colour": "black", "x": -1.5, "y": 0.0, "radius": 0.9}, {"colour": "white", "x": 1.5, "y": 0.0, "radius": 0.9}], "wall_radius": 4.17, "start_half_side": 2.0, "ticks": 100000, "sample_every": 100, "threads": 0}}"#;

    fn read(body: &str) -> Result<Reference, ReferenceError> {
        let dir = std::env::temp_dir().join(format!("roost-ref-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("c{}.jsonl", body.len()));
        std::fs::write(&path, body).unwrap();
        Reference::read(&path)
    }

    #[test]
    fn a_well_formed_file_reads_with_its_set_up() {
        let r = read(&format!(
            "{SETUP}\n{}\n{}\n",
            r#"{"seed": 1, "phi_b": 0.0, "phi_w": 1.0, "first_tick_over_90": 36000, "final_counts": [0, 20], "samples": 1000, "wall_seconds": 95.2}"#,
            r#"{"seed": 2, "phi_b": 0.45, "phi_w": 0.1, "first_tick_over_90": null, "final_counts": [9, 2]}"#
        ))
        .unwrap();
        assert_eq!(r.runs.len(), 2);
        assert_eq!(r.setup.other["threads"], 0);
        assert!((r.setup.wall_inner_radius() - 4.145).abs() < 1e-12);
    }

    #[test]
    fn malformed_files_name_the_line_and_the_field() {
        let run = |s: &str| format!("{SETUP}\n{s}\n");
        let cases = [
            (String::new(), "empty file"),
            ("{\"runs\": 1}".to_string(), "line 1"),
            (
                run(
                    r#"{"seed": 1, "phi_b": 0.5, "phi_w": 0.0, "first_tick_over_90": null, "final_counts": [0, 20]}"#,
                ),
                "line 2: phi_b = 0.5",
            ),
            (
                run(
                    r#"{"seed": 1, "phi_b": 0.0, "phi_w": 1.0, "first_tick_over_90": 150, "final_counts": [0, 20]}"#,
                ),
                "line 2: first_tick_over_90 = 150",
            ),
            (
                run(
                    r#"{"seed": 1, "phi_b": 0.0, "phi_w": 1.0, "first_tick_over_90": null, "final_counts": [20]}"#,
                ),
                "line 2: final_counts has 1 entries",
            ),
            (
                run(
                    r#"{"seed": 1, "phi_b": 0.0, "phi_w": 1.0, "first_tick_over_90": null, "final_counts": [0, 20], "colour": 1}"#,
                ),
                "line 2: unknown field `colour`",
            ),
            (
                SETUP.replace("\"robots\": 20", "\"robots\": 0"),
                "setup.robots = 0",
            ),
            (SETUP.to_string(), "no runs"),
        ];
        for (body, expected) in cases {
            let e = read(&body).unwrap_err().to_string();
            assert!(e.contains(expected), "{e:?} should contain {expected:?}");
        }
    }
}
