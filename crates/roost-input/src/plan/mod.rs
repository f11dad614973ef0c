//! Sweep plans: what to run. A plan is a base scenario, axes over any
//! parameter (lists or `{ from, to, step }` ranges) combined as a Cartesian
//! product or zipped, a number of replicates per cell and a master seed. The
//! plan expands into cells (one resolved [`Scenario`] each) and runs (cell ×
//! replicate), each with a stable identity and a seed derived from it.
//!
//! Plan file (TOML, versioned):
//!
//! ```toml
//! version = 1
//! name = "my-sweep"          # optional label
//! master_seed = 1            # default 1
//! replicates = 20            # runs per cell, >= 1
//! combine = "product"        # or "zip" (all axes the same length)
//! [base]                     # every key optional
//! arena = "I"                # paper arena I, II, III (or 1, 2, 3), or "best-of-n" ...
//! # scenario = "custom.toml" # ... or a scenario file (path relative to the plan)
//! robots = 20
//! informed = 0.0
//! profile = "paper"          # paper | argos-2018
//! ticks = 100000
//! sample_every = 100
//! "controller.a" = 2.6       # any parameter override, by dotted path
//! groups = [{ name = "A", accepts = ["black"] }]   # informed groups
//! [axes]
//! arena = ["I", "II", "III"]
//! robots = [20, 50, 100]
//! informed = { from = 0.0, to = 1.0, step = 0.1 }
//! "rab.range" = [0.5, 1.0]
//! "group.A" = [0.0, 0.1]     # a group's proportion
//! [quick]                    # what --quick changes (optional)
//! replicates = 5
//! ticks = 20000
//! ```
//!
//! Axes are ordered arena, profile, robots, informed, then the others by
//! name; the first is outermost. Run ids count cells in that order with the
//! replicate innermost: `run_id = cell_index × replicates + replicate`.
//! A run's key is `<cell key>;rep=<replicate>` where the cell key lists the
//! axis values (`arena=I;robots=20;informed=0.1`, or `base` with no axes);
//! its seed is [`crate::seed::run_seed`]`(master_seed, key)`.

mod expand;
mod file;

use std::path::Path;

use roost_core::{Profile, Scenario, ScenarioError};

pub use crate::scenario::ArenaPreset;

use crate::seed;
pub use file::{locate, MAX_AXIS_VALUES, MAX_CELLS, MAX_RUNS};

/// The largest plan file read: 64 MiB (a million axis values fit).
pub const MAX_PLAN_FILE_BYTES: u64 = 64 << 20;

/// The plan file format version this build reads and writes.
pub const PLAN_VERSION: i64 = 1;

/// The master seed of the presets and the default of plan files.
pub const DEFAULT_MASTER_SEED: u64 = 1;

/// Axes with a structural meaning (they choose the preset to build from),
/// in their canonical order; any other axis is a parameter override.
const STRUCTURAL: [&str; 4] = ["arena", "profile", "robots", "informed"];

/// What can be wrong with a plan. Messages name the key, the value and the
/// file, so that the binary prints them as they are.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// `--preset` names no preset.
    #[error("unknown preset `{0}`: expected paper or quick")]
    UnknownPreset(String),
    /// The plan file could not be read.
    #[error("cannot read plan file {path}: {cause}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating system's error.
        cause: std::io::Error,
    },
    /// Not valid TOML (the message carries line and column).
    #[error("{0}")]
    Parse(String),
    /// A key has a wrong value, or keys contradict each other.
    #[error("{}{key} = {value}: expected {expected}", at.map_or(String::new(), |(l, c)| format!("line {l}, column {c}: ")))]
    Invalid {
        /// The offending key, dotted (`axes.informed.step`).
        key: String,
        /// Its value as written.
        value: String,
        /// What is accepted.
        expected: String,
        /// Line and column in the plan file, when known.
        at: Option<(usize, usize)>,
    },
    /// A cell's scenario is invalid (e.g. an axis value out of range).
    #[error("{}cell {cell}: {cause}", at.map_or(String::new(), |(l, c)| format!("line {l}, column {c}: ")))]
    Cell {
        /// The cell key (axis values).
        cell: String,
        /// What the scenario check said.
        cause: ScenarioError,
        /// Line and column in the plan file of the key it came from, when known.
        at: Option<(usize, usize)>,
    },
    /// Any of the above, in a file.
    #[error("{path}: {inner}")]
    InFile {
        /// The plan file.
        path: String,
        /// The error.
        inner: Box<PlanError>,
    },
}

use file::invalid;

/// A cell's scenario error placed at the key it names: an override in
/// `[base]` or an axis (the field `params.controller.a` is the plan key
/// `controller.a`).
fn locate_cell_error(text: &str, e: PlanError) -> PlanError {
    let PlanError::Cell {
        cause: ScenarioError::Invalid { field, .. },
        ..
    } = &e
    else {
        return e;
    };
    let key = field.trim_start_matches("params.");
    let at = file::locate(text, &format!("axes.{key}"))
        .filter(|_| !key.is_empty())
        .or_else(|| file::locate(text, &format!("base.{key}")));
    e.at(at)
}

impl PlanError {
    /// This error, at line and column `at` of the plan file (an error that
    /// has its place keeps it).
    fn at(self, at: Option<(usize, usize)>) -> PlanError {
        match self {
            PlanError::Invalid {
                key,
                value,
                expected,
                at: None,
            } => PlanError::Invalid {
                key,
                value,
                expected,
                at,
            },
            PlanError::Cell {
                cell,
                cause,
                at: None,
            } => PlanError::Cell { cell, cause, at },
            other => other,
        }
    }
}

/// Where a sweep's plan comes from: a named preset, a plan file, or the
/// text of one (the Python package passes a dict as TOML). The command
/// line's `--preset`/`--plan` and Python's `roost.sweep` both load through
/// [`PlanSource::load`].
#[derive(Clone, Debug, PartialEq)]
pub enum PlanSource {
    /// `paper` or `quick` (see [`Plan::preset`]).
    Preset(String),
    /// A plan file; `base.scenario` is relative to it.
    File(std::path::PathBuf),
    /// A plan's TOML text; `base.scenario` is relative to the current directory.
    Toml(String),
}

impl PlanSource {
    /// The validated plan: its quick variant if `quick` (see
    /// [`Plan::quick`]; refused for a preset and for a plan without a
    /// `[quick]` section), with `profile` as its base profile if given
    /// (refused for plans with a profile axis or a scenario-file base).
    pub fn load(&self, profile: Option<Profile>, quick: bool) -> Result<Plan, PlanError> {
        let plan = match self {
            PlanSource::Preset(name) if quick => return Err(invalid(
                "--quick",
                name,
                "a plan file or text with a [quick] section, not a preset (use the quick preset)",
            )),
            PlanSource::Preset(name) => {
                return Plan::preset(name, profile.unwrap_or(Profile::Paper))
            }
            PlanSource::File(path) => Plan::from_file(path)?,
            PlanSource::Toml(text) => Plan::from_toml_str(text)?,
        };
        let plan = if quick { plan.quick()? } else { plan };
        match profile {
            Some(p) => plan.with_profile(p),
            None => Ok(plan),
        }
    }
}

/// How axes combine into cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Combine {
    /// Every combination of axis values.
    Product,
    /// The i-th values of all axes together (all axes the same length).
    Zip,
}

impl Combine {
    fn name(self) -> &'static str {
        match self {
            Combine::Product => "product",
            Combine::Zip => "zip",
        }
    }
}

/// One axis: a parameter key and its values (ranges already expanded).
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// `arena`, `profile`, `robots`, `informed`, `ticks`, `sample_every` or
    /// a dotted parameter path (`controller.a`).
    pub key: String,
    /// The values, in order (arena as "I"/"II"/"III", profile by name).
    pub values: Vec<toml::Value>,
}

/// How [`Plan::identity_text`] writes a custom base scenario.
#[derive(Clone, Copy)]
enum BaseText {
    /// Its resolved values, one canonical line per parameter.
    Resolved,
    /// Its TOML text as given (stores made before the canonical hash).
    Verbatim,
}

/// The base scenario every cell starts from.
#[derive(Clone, Debug, PartialEq)]
pub struct Base {
    /// Preset arena, unless `scenario_toml` gives a custom one.
    pub arena: ArenaPreset,
    /// Swarm size.
    pub robots: u32,
    /// Proportion of informed robots rho_I.
    pub informed: f64,
    /// Parameter profile.
    pub profile: Profile,
    /// Run length, ticks.
    pub ticks: u64,
    /// Sampling period, ticks.
    pub sample_every: u64,
    /// Parameter overrides by dotted path, in key order.
    pub overrides: Vec<(String, toml::Value)>,
    /// A custom scenario (the resolved TOML of a scenario file), replacing
    /// the preset arena; `robots`, `informed`, `ticks`, `sample_every` and
    /// the profile are then taken from it unless set in `[base]`.
    pub scenario_toml: Option<String>,
}

/// One cell of the plan: a resolved scenario and its axis values.
#[derive(Clone, Debug)]
pub struct CellSpec {
    /// Position in the plan's cell order.
    pub index: usize,
    /// Canonical key, e.g. `arena=I;robots=20;informed=0.1`.
    pub key: String,
    /// "I", "II", "III", "best-of-n", or `None` for a custom arena.
    pub arena: Option<String>,
    /// Swarm size N.
    pub robots: u32,
    /// rho_I.
    pub informed: f64,
    /// round(rho_I N).
    pub informed_count: u32,
    /// Profile name.
    pub profile: String,
    /// Runs expected in this cell (the plan's replicates).
    pub replicates: u32,
    /// The axis values of this cell, as a JSON object.
    pub params: serde_json::Value,
    /// The validated scenario of every run of this cell.
    pub scenario: Scenario,
}

/// One run of the plan.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunSpec {
    /// `cell × replicates + replicate`: the run's position in the plan.
    pub run_id: u64,
    /// Index into [`Plan::cells`].
    pub cell: usize,
    /// Replicate number within the cell, from 0.
    pub replicate: u32,
    /// Canonical run key, `<cell key>;rep=<replicate>`.
    pub key: String,
    /// Seed: [`seed::run_seed`]`(master_seed, key)`.
    pub seed: u64,
}

/// What a plan's `[quick]` section changes under `--quick`: fewer runs
/// per cell (the first replicates, with the same seeds), shorter runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Quick {
    /// Runs per cell.
    pub replicates: Option<u32>,
    /// Run length, ticks.
    pub ticks: Option<u64>,
}

/// A validated, expanded sweep plan.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Optional label (the preset's name for presets).
    pub name: Option<String>,
    /// Master seed.
    pub master_seed: u64,
    /// Runs per cell.
    pub replicates: u32,
    /// How axes combine.
    pub combine: Combine,
    /// The base scenario.
    pub base: Base,
    /// The axes in canonical order.
    pub axes: Vec<Axis>,
    /// The `[quick]` section, if any (not part of the plan's identity:
    /// [`Plan::quick`] makes the quick plan, which has its own).
    pub quick_section: Option<Quick>,
    cells: Vec<CellSpec>,
}

impl Plan {
    /// A named preset: `paper` (docs/MODEL.md §6: arenas I–III × N ∈ {20, 50, 100} ×
    /// rho_I ∈ {0.0, 0.1, …, 1.0} × 200 runs × 100,000 ticks = 19,800 runs)
    /// or `quick` (the same grid with 20 runs per cell).
    pub fn preset(name: &str, profile: Profile) -> Result<Plan, PlanError> {
        let replicates = match name {
            "paper" => 200,
            "quick" => 20,
            other => return Err(PlanError::UnknownPreset(other.to_string())),
        };
        let text = format!(
            "version = 1\nname = \"{name}\"\nmaster_seed = {DEFAULT_MASTER_SEED}\nreplicates = {replicates}\n\
             [base]\nprofile = \"{}\"\nticks = 100000\nsample_every = 100\n\
             [axes]\narena = [\"I\", \"II\", \"III\"]\nrobots = [20, 50, 100]\n\
             informed = {{ from = 0.0, to = 1.0, step = 0.1 }}\n",
            profile.name()
        );
        Plan::from_toml_str(&text)
    }

    /// Reads a plan file (at most [`MAX_PLAN_FILE_BYTES`]); a
    /// `base.scenario` path is relative to the file.
    pub fn from_file(path: &Path) -> Result<Plan, PlanError> {
        let text =
            crate::read_bounded(path, MAX_PLAN_FILE_BYTES).map_err(|cause| PlanError::Io {
                path: path.display().to_string(),
                cause,
            })?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Plan::parse(&text, &dir).map_err(|inner| PlanError::InFile {
            path: path.display().to_string(),
            inner: Box::new(inner),
        })
    }

    /// Parses a plan from TOML text (`base.scenario` relative to the
    /// current directory).
    pub fn from_toml_str(text: &str) -> Result<Plan, PlanError> {
        Plan::parse(text, Path::new(""))
    }

    /// A plan given as a TOML value in the layout of a plan file, checked
    /// as a file is: how a program builds a plan as a value (calibration's
    /// stages) instead of writing and editing text. `base.scenario` is
    /// relative to the current directory.
    pub fn from_table(table: toml::Table) -> Result<Plan, PlanError> {
        let p = file::parse_table(table, Path::new(""))?;
        Plan::expanded(p, |e| e)
    }

    /// The same plan with another base profile (`--profile`); refused when
    /// the plan has a profile axis or a custom scenario.
    pub fn with_profile(mut self, profile: Profile) -> Result<Plan, PlanError> {
        if self.axes.iter().any(|a| a.key == "profile") {
            return Err(invalid(
                "--profile",
                profile.name(),
                "no --profile with a plan that has a profile axis",
            ));
        }
        if self.base.scenario_toml.is_some() {
            return Err(invalid(
                "--profile",
                profile.name(),
                "no --profile with a plan whose base is a scenario file (set profile there)",
            ));
        }
        self.base.profile = profile;
        self.cells = expand::expand(&self.base, &self.axes, self.combine, self.replicates)?;
        Ok(self)
    }

    /// A trial of this plan: `replicates` runs per cell (the first
    /// replicates, with the seeds of the full plan) and runs of `ticks`
    /// ticks, where given; `-trial` is appended to its name. How a user
    /// checks a long study's whole pipeline in seconds (`roost paper --runs 2
    /// --ticks 2000`).
    pub fn trial(mut self, replicates: Option<u32>, ticks: Option<u64>) -> Result<Plan, PlanError> {
        if let Some(r) = replicates {
            if r == 0 {
                return Err(invalid("runs", 0, "at least 1 run per cell"));
            }
            self.replicates = r;
        }
        if let Some(t) = ticks {
            if t == 0 {
                return Err(invalid("ticks", 0, "at least 1 tick"));
            }
            self.base.ticks = t;
        }
        let runs = self.cells.len() as u128 * u128::from(self.replicates);
        if runs > u128::from(file::MAX_RUNS) {
            return Err(invalid(
                "runs",
                self.replicates,
                &format!(
                    "at most {} runs in the plan ({} cells × {} runs is {runs})",
                    file::MAX_RUNS,
                    self.cells.len(),
                    self.replicates
                ),
            ));
        }
        self.name = Some(format!("{}-trial", self.name.as_deref().unwrap_or("plan")));
        self.cells = expand::expand(&self.base, &self.axes, self.combine, self.replicates)?;
        Ok(self)
    }

    /// The quick variant of this plan (`--quick`): its `[quick]` section's
    /// replicates and ticks, and `-quick` appended to its name. Refused for
    /// a plan without a `[quick]` section.
    pub fn quick(mut self) -> Result<Plan, PlanError> {
        let Some(q) = self.quick_section else {
            return Err(invalid(
                "--quick",
                self.name.as_deref().unwrap_or("(this plan)"),
                "a plan with a [quick] section (replicates, ticks)",
            ));
        };
        if let Some(r) = q.replicates {
            self.replicates = r;
        }
        if let Some(t) = q.ticks {
            self.base.ticks = t;
        }
        self.name = Some(format!("{}-quick", self.name.as_deref().unwrap_or("plan")));
        self.quick_section = None;
        self.cells = expand::expand(&self.base, &self.axes, self.combine, self.replicates)?;
        Ok(self)
    }

    /// The canonical plan TOML: ranges expanded, defaults written out, a
    /// scenario file inlined. Reading it back gives the same plan.
    pub fn to_toml(&self) -> String {
        let mut top = toml::Table::new();
        top.insert("version".into(), toml::Value::Integer(PLAN_VERSION));
        if let Some(name) = &self.name {
            top.insert("name".into(), toml::Value::String(name.clone()));
        }
        // TOML integers are i64: store the seed's bit pattern (documented).
        top.insert(
            "master_seed".into(),
            toml::Value::Integer(self.master_seed as i64),
        );
        top.insert(
            "replicates".into(),
            toml::Value::Integer(i64::from(self.replicates)),
        );
        top.insert(
            "combine".into(),
            toml::Value::String(self.combine.name().into()),
        );
        let b = &self.base;
        let mut base = toml::Table::new();
        match &b.scenario_toml {
            Some(s) => {
                base.insert("scenario_toml".into(), toml::Value::String(s.clone()));
            }
            None => {
                base.insert("arena".into(), toml::Value::String(b.arena.name()));
                base.insert(
                    "profile".into(),
                    toml::Value::String(b.profile.name().into()),
                );
            }
        }
        base.insert("robots".into(), toml::Value::Integer(i64::from(b.robots)));
        base.insert("informed".into(), toml::Value::Float(b.informed));
        base.insert("ticks".into(), toml::Value::Integer(b.ticks as i64));
        base.insert(
            "sample_every".into(),
            toml::Value::Integer(b.sample_every as i64),
        );
        for (k, v) in &b.overrides {
            base.insert(k.clone(), v.clone());
        }
        top.insert("base".into(), toml::Value::Table(base));
        let mut axes = toml::Table::new();
        for a in &self.axes {
            axes.insert(a.key.clone(), toml::Value::Array(a.values.clone()));
        }
        top.insert("axes".into(), toml::Value::Table(axes));
        toml::to_string(&top).expect("a plan always serialises to TOML")
    }

    /// The plan's identity as canonical text (see [`crate::canonical`]):
    /// its settings, the resolved base scenario, then every cell's key and
    /// fully resolved scenario. Only values enter it, never the text a user
    /// wrote: a comment, another layout or another TOML serialiser gives
    /// the same text.
    pub fn canonical_text(&self) -> String {
        self.identity_text(BaseText::Resolved)
    }

    /// The canonical text as roost 0.1 wrote it before the plan hash became
    /// canonical: the base scenario entered as its TOML text. Only stores
    /// made then carry digests of it ([`Plan::legacy_hash`]).
    fn legacy_canonical_text(&self) -> String {
        self.identity_text(BaseText::Verbatim)
    }

    fn identity_text(&self, base_text: BaseText) -> String {
        use crate::canonical::{quoted, scenario, value};
        let mut t = format!(
            "version = {PLAN_VERSION}\nname = {}\nmaster_seed = {}\nreplicates = {}\ncombine = {}\n",
            self.name.as_deref().map_or("none".to_string(), quoted),
            self.master_seed,
            self.replicates,
            quoted(self.combine.name()),
        );
        let b = &self.base;
        match &b.scenario_toml {
            Some(s) => match (base_text, crate::scenario::parse_scenario(s)) {
                (BaseText::Resolved, Ok(resolved)) => {
                    t.push_str("#base scenario\n");
                    t.push_str(&scenario(&resolved));
                }
                // A loaded plan's base scenario always parses (it was
                // validated when the plan was read).
                _ => t.push_str(&format!("base.scenario_toml = {}\n", quoted(s))),
            },
            None => t.push_str(&format!(
                "base.arena = {}\nbase.profile = {}\n",
                quoted(&b.arena.name()),
                quoted(b.profile.name())
            )),
        }
        t.push_str(&format!(
            "base.robots = {}\nbase.informed = {}\nbase.ticks = {}\nbase.sample_every = {}\n",
            b.robots,
            crate::canonical::float(b.informed),
            b.ticks,
            b.sample_every
        ));
        for (k, v) in &b.overrides {
            t.push_str(&format!("base.{} = {}\n", quoted(k), value(v)));
        }
        for a in &self.axes {
            let values: Vec<String> = a.values.iter().map(value).collect();
            t.push_str(&format!(
                "axes.{} = [{}]\n",
                quoted(&a.key),
                values.join(", ")
            ));
        }
        for c in &self.cells {
            t.push_str(&format!("\n#cell {}\n", c.key));
            t.push_str(&scenario(&c.scenario));
        }
        t
    }

    /// A digest of [`Plan::canonical_text`], so that a store is refused if
    /// the plan or any cell's resolved scenario changed.
    pub fn hash(&self) -> String {
        seed::digest(&self.canonical_text())
    }

    /// The hash a store made before the hash became canonical carries for
    /// this plan, when it differs from [`Plan::hash`] (only plans with a
    /// scenario file or inline scenario): such a store is still this
    /// plan's, and is migrated to [`Plan::hash`] when a sweep opens it.
    pub fn legacy_hash(&self) -> Option<String> {
        self.base.scenario_toml.as_ref()?;
        let old = seed::digest(&self.legacy_canonical_text());
        (old != self.hash()).then_some(old)
    }

    /// The cells, in plan order.
    pub fn cells(&self) -> Vec<CellSpec> {
        self.cells.clone()
    }

    /// The cells, borrowed.
    pub fn cell_specs(&self) -> &[CellSpec] {
        &self.cells
    }

    /// Number of runs: cells × replicates.
    pub fn total_runs(&self) -> u64 {
        self.cells.len() as u64 * u64::from(self.replicates)
    }

    /// The run with id `run_id`.
    pub fn run(&self, run_id: u64) -> Option<RunSpec> {
        if run_id >= self.total_runs() {
            return None;
        }
        let reps = u64::from(self.replicates);
        let cell = (run_id / reps) as usize;
        let replicate = (run_id % reps) as u32;
        let key = format!("{};rep={replicate}", self.cells[cell].key);
        let seed = seed::run_seed(self.master_seed, &key);
        Some(RunSpec {
            run_id,
            cell,
            replicate,
            key,
            seed,
        })
    }

    /// Every run, in run-id order.
    pub fn runs(&self) -> Vec<RunSpec> {
        (0..self.total_runs()).filter_map(|i| self.run(i)).collect()
    }

    fn parse(text: &str, dir: &Path) -> Result<Plan, PlanError> {
        let p = file::parse(text, dir)?;
        Plan::expanded(p, |e| locate_cell_error(text, e))
    }

    /// The plan of checked settings, its cells expanded; `locate` places a
    /// cell's error in the text it came from.
    fn expanded(
        p: file::Parsed,
        locate: impl Fn(PlanError) -> PlanError,
    ) -> Result<Plan, PlanError> {
        let cells = expand::expand(&p.base, &p.axes, p.combine, p.replicates).map_err(locate)?;
        file::check_distinct(&cells)?;
        Ok(Plan {
            name: p.name,
            master_seed: p.master_seed,
            replicates: p.replicates,
            combine: p.combine,
            base: p.base,
            axes: p.axes,
            quick_section: p.quick,
            cells,
        })
    }

    /// The runs of shard `index` of `count`: run ids ≡ index (mod count).
    /// Striding (rather than blocks) balances slow and fast cells.
    pub fn shard_runs(&self, index: u32, count: u32) -> Vec<RunSpec> {
        (u64::from(index)..self.total_runs())
            .step_by(count.max(1) as usize)
            .filter_map(|i| self.run(i))
            .collect()
    }
}

impl roost_core::Classify for PlanError {
    fn class(&self) -> roost_core::ErrorClass {
        match self {
            PlanError::Io { cause, .. } => roost_core::Classify::class(cause),
            PlanError::Cell { cause, .. } => roost_core::Classify::class(cause),
            PlanError::InFile { inner, .. } => roost_core::Classify::class(&**inner),
            _ => roost_core::ErrorClass::Input,
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            PlanError::Io { cause, .. } => roost_core::Classify::io_error(cause),
            PlanError::Cell { cause, .. } => roost_core::Classify::io_error(cause),
            PlanError::InFile { inner, .. } => roost_core::Classify::io_error(&**inner),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_preset_has_the_study_grid() {
        let p = Plan::preset("paper", Profile::Paper).unwrap();
        assert_eq!(p.cells().len(), 99);
        assert_eq!(p.total_runs(), 19_800);
        let q = Plan::preset("quick", Profile::Argos2018).unwrap();
        assert_eq!(q.total_runs(), 1_980);
        assert_eq!(q.cells()[0].profile, "argos-2018");
        let keys: Vec<String> = p.cells().iter().take(3).map(|c| c.key.clone()).collect();
        assert_eq!(
            keys,
            [
                "arena=I;robots=20;informed=0.0",
                "arena=I;robots=20;informed=0.1",
                "arena=I;robots=20;informed=0.2"
            ]
        );
        assert_eq!(p.cells()[3].informed, 0.3);
    }

    #[test]
    fn unknown_preset_is_named() {
        let e = Plan::preset("full", Profile::Paper)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`full`"), "{e}");
    }

    #[test]
    fn canonical_toml_round_trips() {
        let p = Plan::preset("quick", Profile::Paper).unwrap();
        let q = Plan::from_toml_str(&p.to_toml()).unwrap();
        assert_eq!(p.to_toml(), q.to_toml());
        assert_eq!(p.hash(), q.hash());
        assert_eq!(p.runs(), q.runs());
        assert_ne!(
            p.hash(),
            Plan::preset("quick", Profile::Argos2018).unwrap().hash()
        );
    }

    #[test]
    fn seeds_do_not_depend_on_replicate_count_or_order() {
        let p = Plan::preset("paper", Profile::Paper).unwrap();
        let q = Plan::preset("quick", Profile::Paper).unwrap();
        // Replicate r of a cell has the same key, hence seed, in both.
        let rp = p.run(200 + 7).unwrap();
        let rq = q.run(20 + 7).unwrap();
        assert_eq!((rp.key.clone(), rp.seed), (rq.key, rq.seed));
        assert_eq!(rp.key, "arena=I;robots=20;informed=0.1;rep=7");
    }

    #[test]
    fn shards_partition_the_runs() {
        let p = Plan::preset("quick", Profile::Paper).unwrap();
        let mut ids: Vec<u64> = (0..3)
            .flat_map(|i| p.shard_runs(i, 3))
            .map(|r| r.run_id)
            .collect();
        ids.sort();
        assert_eq!(ids, (0..p.total_runs()).collect::<Vec<_>>());
    }

    #[test]
    fn zip_and_overrides() {
        let p = Plan::from_toml_str(
            "version = 1\nreplicates = 2\ncombine = \"zip\"\n[base]\nticks = 500\ncontroller.a = 2.0\n\
             [axes]\nrobots = [10, 20]\n\"rab.range\" = [0.5, 1.5]\n",
        )
        .unwrap();
        let cells = p.cells();
        assert_eq!(cells.len(), 2);
        assert_eq!(cells[1].key, "robots=20;rab.range=1.5");
        assert_eq!(cells[1].scenario.params.rab.range, 1.5);
        assert_eq!(cells[0].scenario.params.controller.a, 2.0);
        assert_eq!(cells[0].scenario.ticks, 500);
    }

    #[test]
    fn a_table_valued_parameter_is_set_whole_in_the_base_as_on_an_axis() {
        let base = Plan::from_toml_str(
            "version = 1\nreplicates = 1\n[base]\n\"controller.obstacle\" = { kind = \"timed-ccw\", min_ticks = 10, max_ticks = 29 }\n\
             controller.law = { kind = \"campo\", theta = 0.01, rho = 1667.0, s = 6, integer = true }\n",
        )
        .unwrap();
        let axis = Plan::from_toml_str(
            "version = 1\nreplicates = 1\n[axes]\n\"controller.obstacle\" = [{ kind = \"timed-ccw\", min_ticks = 10, max_ticks = 29 }]\n\
             \"controller.law\" = [{ kind = \"campo\", theta = 0.01, rho = 1667.0, s = 6, integer = true }]\n",
        )
        .unwrap();
        let (b, a) = (&base.cells()[0].scenario, &axis.cells()[0].scenario);
        assert_eq!(b.params, a.params);
        assert_eq!(
            b.params.controller.law,
            roost_core::params::Law::Campo {
                theta: 0.01,
                rho: 1667.0,
                s: 6,
                integer: true
            }
        );
    }

    #[test]
    fn errors_carry_line_and_column() {
        let cases = [
            ("version = 1\nreplicates = 1\n[axes]\n\"controller.nope\" = [1]\n", "line 4, column 1: cell controller.nope=1: params.controller.nope"),
            ("version = 1\nreplicates = 1\n[base]\nrobots = 20\n  controller.bogus = 2\n", "line 5, column 3"),
            ("version = 1\nreplicates = 1\n[axes]\nrobots = [20]\ninformed = { from = 0.0, to = 1.0, step = -0.1 }\n", "line 5, column 1: axes.informed.step = -0.1"),
            ("version = 1\nreplicates = 1\n[axes.controller]\na = [1.0, 1.0]\n", "line 4, column 1: axes.controller.a = 1.0: expected distinct values"),
            ("version = 1\nreplicates = 0\n", "line 2, column 1: replicates = 0"),
            ("version = 1\nreplicates = 1\nmaster_sed = 3\n", "line 3, column 1"),
            ("version = 1\nreplicates = 1\n[base]\narena = \"IV\"\n", "line 4, column 1: base.arena"),
        ];
        for (text, needle) in cases {
            let e = Plan::from_toml_str(text).unwrap_err().to_string();
            assert!(
                e.contains(needle),
                "plan {text:?}: error {e:?} lacks {needle:?}"
            );
        }
    }

    #[test]
    fn sizes_are_checked_before_anything_is_built() {
        // Two axes of 20,000 values: 4 × 10^8 cells, refused at once.
        let t = std::time::Instant::now();
        let e = Plan::from_toml_str(
            "version = 1\nreplicates = 1\n[axes]\n\"controller.a\" = { from = 0, to = 19999, step = 1 }\n\"controller.b\" = { from = 0, to = 19999, step = 1 }\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("400000000 cells") && e.contains("at most 100000000 runs"),
            "{e}"
        );
        assert!(t.elapsed().as_secs_f64() < 5.0);
        // A range beyond the value limit says how many it would give.
        let e = Plan::from_toml_str(
            "version = 1\nreplicates = 1\n[axes]\n\"controller.a\" = { from = 0.0, to = 1.0, step = 1e-9 }\n",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("at most 1000000 values"), "{e}");
        // Two axes of 1,000 values: 10^6 cells, refused before building
        // any (each cell holds a scenario).
        let t = std::time::Instant::now();
        let e = Plan::from_toml_str(
            "version = 1\nreplicates = 1\n[axes]\n\"controller.a\" = { from = 0, to = 999, step = 1 }\n\"controller.b\" = { from = 0, to = 999, step = 1 }\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains(
                "axes.controller.a = 1000000 cells: expected a plan of at most 100000 cells"
            ),
            "{e}"
        );
        assert!(t.elapsed().as_secs_f64() < 1.0);
    }

    #[test]
    fn duplicates_are_found_fast_and_across_integer_and_float_spellings() {
        // 100,000 distinct values: the n log n check takes well under a second.
        let values: Vec<String> = (0..100_000).map(|i| format!("{}.5", i)).collect();
        let text = format!(
            "version = 1\nreplicates = 1\n[axes]\n\"rab.range\" = [{}, 3.5]\n",
            values.join(", ")
        );
        let t = std::time::Instant::now();
        let e = Plan::from_toml_str(&text).unwrap_err().to_string();
        assert!(
            e.contains("axes.rab.range = 3.5: expected distinct values"),
            "{e}"
        );
        // Quadratic checking took 18 s on this machine; sorting takes well
        // under one, with room here for a loaded machine.
        assert!(t.elapsed().as_secs_f64() < 10.0, "{:?}", t.elapsed());
        // 2 and 2.0 on a float axis are one value.
        let e = Plan::from_toml_str(
            "version = 1\nreplicates = 1\n[axes]\n\"controller.a\" = [2, 2.0]\n",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("distinct values"), "{e}");
    }

    #[test]
    fn integer_ranges_are_exact_and_infinite_bounds_refused() {
        // Above 2^53 (where f64 has gaps) and up to i64::MAX, no wrap.
        for (range, expected) in [
            (
                "r = { from = 9007199254740993, to = 9007199254740997, step = 2 }",
                vec![
                    9_007_199_254_740_993i64,
                    9_007_199_254_740_995,
                    9_007_199_254_740_997,
                ],
            ),
            (
                "r = { from = 9223372036854775805, to = 9223372036854775807, step = 1 }",
                vec![i64::MAX - 2, i64::MAX - 1, i64::MAX],
            ),
        ] {
            let t: toml::Table = toml::from_str(range).unwrap();
            let toml::Value::Table(range) = &t["r"] else {
                panic!()
            };
            let v = file::expand_range_for_tests("axes.r", range).unwrap();
            let expected: Vec<toml::Value> =
                expected.into_iter().map(toml::Value::Integer).collect();
            assert_eq!(v, expected);
        }
        let e = Plan::from_toml_str(
            "version = 1\nreplicates = 1\n[axes]\ninformed = { from = 0.0, to = inf, step = 0.1 }\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("axes.informed.to = inf: expected a finite number"),
            "{e}"
        );
    }

    #[test]
    fn errors_name_the_key() {
        let cases = [
            ("replicates = 2\n", "version"),
            ("version = 1\n", "replicates"),
            ("version = 1\nreplicates = 0\n", "replicates = 0"),
            ("version = 1\nreplicates = 1\nbogus = 3\n", "bogus"),
            ("version = 1\nreplicates = 1\n[axes]\ninformed = { from = 0.0, to = 1.0, step = 0.0 }\n", "axes.informed.step"),
            ("version = 1\nreplicates = 1\n[axes]\narena = [\"IV\"]\n", "axes.arena"),
            ("version = 1\nreplicates = 1\ncombine = \"zip\"\n[axes]\nrobots = [10, 20]\ninformed = [0.0]\n", "axes.informed"),
            ("version = 1\nreplicates = 1\n[axes]\ninformed = [0.5, 1.5]\n", "informed"),
            ("version = 1\nreplicates = 1\n[axes]\n\"controller.nope\" = [1]\n", "nope"),
            ("version = 1\nreplicates = 1\n[axes]\nrobots = []\n", "axes.robots"),
        ];
        for (text, needle) in cases {
            let e = Plan::from_toml_str(text).unwrap_err().to_string();
            assert!(
                e.contains(needle),
                "plan {text:?}: error {e:?} lacks {needle:?}"
            );
        }
    }
}
