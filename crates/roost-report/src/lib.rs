//! The last stage of the pipeline: results store → statistics → figures,
//! tables, CSV and one HTML page, plus the validation of the published
//! claims (docs/MODEL.md §6).
//!
//! Data flow: [`load()`] reads a store into a [`Study`] (runs, provenance,
//! planned cells, the time courses figure 3 needs) → [`analysis`] and
//! [`tables`] compute what each figure and table shows, with [`stats`] →
//! [`figures`] draws SVG and PNG → [`validate`] decides each claim →
//! [`html`] writes the page. [`build_report`] runs it all.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod analysis;
pub mod calibrate;
pub mod compare;
pub mod confront;
pub mod drawn;
pub mod equivalence;
pub mod existence;
pub mod figures;
pub mod flock_compare;
pub mod html;
pub mod load;
pub mod markup;
pub mod plots;
pub mod reference;
pub mod sections;
pub mod stats;
pub mod stochastic;
pub mod study;
pub mod studypage;
pub mod survey;
pub mod synthetic;
pub mod tables;
pub mod validate;

use std::path::{Path, PathBuf};

use roost_core::Experiment;

pub use load::load;
pub use markup::Table;
pub use study::{CellKey, RunRecord, Study, StudyInfo};
pub use validate::{Check, Verdict};

/// Errors of the report.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file or folder could not be written or read.
    // `cause`, not `source`: the message carries it, and a source would make
    // the binary print it twice in the error chain.
    #[error("{}: {cause}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        cause: std::io::Error,
    },
    /// plotters failed to draw a figure.
    #[error("drawing {}: {msg}", path.display())]
    Plot {
        /// The figure file.
        path: PathBuf,
        /// The plotters message.
        msg: String,
    },
    /// The store lacks what an analysis needs (bad input).
    #[error("{}: {why}", path.display())]
    NoData {
        /// The store.
        path: PathBuf,
        /// What is missing.
        why: String,
    },
    /// The ODE analysis failed (a fit that did not converge, a figure).
    #[error("{context}: {cause}")]
    Ode {
        /// What was being done (the condition).
        context: String,
        /// The library's error.
        cause: roost_ode::OdeError,
    },
    /// A file could not be written through the output guard (refused, or
    /// the operating system failed).
    #[error(transparent)]
    Output(#[from] roost_io::IoError),
    /// The results store could not be read. The store's own message names
    /// the file.
    #[error("reading {cause}")]
    Store {
        /// The store.
        path: PathBuf,
        /// The store's error.
        cause: Box<roost_store::StoreError>,
    },
}

impl roost_core::Classify for ReportError {
    fn class(&self) -> roost_core::ErrorClass {
        use roost_core::ErrorClass;
        match self {
            ReportError::Io { cause, .. } => roost_core::Classify::class(cause),
            ReportError::Plot { .. } => ErrorClass::Runtime,
            ReportError::Output(e) => roost_core::Classify::class(e),
            ReportError::NoData { .. } => ErrorClass::Input,
            ReportError::Ode { cause, .. } => roost_core::Classify::class(cause),
            ReportError::Store { cause, .. } => roost_core::Classify::class(&**cause),
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            ReportError::Io { cause, .. } => roost_core::Classify::io_error(cause),
            ReportError::Output(e) => roost_core::Classify::io_error(e),
            ReportError::Ode { cause, .. } => roost_core::Classify::io_error(cause),
            ReportError::Store { cause, .. } => roost_core::Classify::io_error(&**cause),
            _ => None,
        }
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
    move |cause| ReportError::Io {
        path: path.to_path_buf(),
        cause,
    }
}

/// A variant name as part of a file name: letters, digits, `.` and `-`
/// kept, anything else `_`.
pub fn file_tag(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The ODE bifurcation diagrams to embed (drawn by `roost paper`).
#[derive(Clone, Debug)]
pub struct OdeSection {
    /// The figure's SVG (copied into the report).
    pub svg: PathBuf,
    /// The figure's PNG (copied into the report).
    pub png: PathBuf,
    /// The saddle-node table.
    pub folds: Table,
}

/// What to put in the report besides the study.
#[derive(Clone, Debug)]
pub struct ReportOptions {
    /// Arena of the time-course figure (the paper: I).
    pub time_course_arena: Experiment,
    /// Swarm size of the time-course figure (the paper: 100).
    pub time_course_robots: u32,
    /// rho_I values of the time-course figure (the paper: 0.1, 0.3, 0.6).
    pub time_course_rhos: Vec<f64>,
    /// The exact command that builds this report (printed in it).
    pub command: String,
    /// ODE diagrams to embed, if any.
    pub ode: Option<OdeSection>,
    /// The ODE models confronted with the simulation (arena I), if any:
    /// its figures and CSV are copied into the report.
    pub confront: Option<confront::ConfrontSection>,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            time_course_arena: Experiment::I,
            time_course_robots: 100,
            time_course_rhos: vec![0.1, 0.3, 0.6],
            command: String::new(),
            ode: None,
            confront: None,
        }
    }
}

/// What [`build_report`] wrote.
#[derive(Clone, Debug)]
pub struct ReportSummary {
    /// The HTML page.
    pub index: PathBuf,
    /// Every file written (figures, CSV, text tables, the page).
    pub files: Vec<PathBuf>,
    /// Runs in the study.
    pub runs: usize,
    /// Planned cells with missing runs.
    pub missing_cells: Vec<(CellKey, u32, u32)>,
    /// The validation checks.
    pub checks: Vec<Check>,
}

/// Above this many variants the report leaves out the per-variant paper
/// figures (the study section has every cell).
pub const MAX_PAPER_VARIANTS: usize = 8;

/// Whether a study goes beyond the paper's grid: arenas other than the
/// paper's, or cells that vary more than arena, N and ρ_I. Its report then
/// opens with the study section ([`studypage`]), drawn by what it varies;
/// the paper grid's report is unchanged.
pub fn beyond_paper(study: &Study) -> bool {
    study.variants.len() > 1
        || study.runs.iter().any(|r| r.arena.is_none())
        || study.runs.iter().any(|r| {
            r.kinds
                .iter()
                .any(|k| k.name != "black" && k.name != "white")
        })
}

/// Builds the whole report into `out` (created if needed): `index.html`,
/// `figures/`, `data/` (CSV of every figure and table) and `tables.txt`
/// (every table as aligned text). The report is a list of
/// [`sections::Section`]s: the study page (a study beyond the paper's
/// grid), the paper's figures per variant, the ODE diagrams and the ODE
/// models against the runs (when given), and the completeness table.
pub fn build_report(
    study: &Study,
    out: &Path,
    opts: &ReportOptions,
) -> Result<ReportSummary, ReportError> {
    use sections::{Completeness, OdeConfront, OdeDiagrams, PaperGrid, Section, StudyPage};
    // Cells that differ in anything but arena, N and rho_I (a profile or a
    // parameter axis) are never pooled: each variant gets its own figures,
    // tables and checks.
    let beyond = beyond_paper(study);
    let paper_runs = study.runs.iter().any(|r| r.arena.is_some());
    let parts = if beyond && (!paper_runs || study.variants.len() > MAX_PAPER_VARIANTS) {
        // A study outside the paper's arenas, or of many variants: its
        // study section draws it; a set of paper figures per variant would
        // bury it.
        Vec::new()
    } else {
        study.split()
    };
    let several = parts.len() > 1;
    let grids: Vec<PaperGrid> = parts
        .iter()
        .map(|part| PaperGrid {
            part,
            label: several.then(|| part.single_variant().unwrap_or_default().to_string()),
            time_course: (
                opts.time_course_arena,
                opts.time_course_robots,
                &opts.time_course_rhos,
            ),
        })
        .collect();
    let study_page = StudyPage {
        paper_follows: !parts.is_empty(),
    };
    let diagrams = opts.ode.as_ref().map(OdeDiagrams);
    let confront = opts.confront.as_ref().map(OdeConfront);
    let mut list: Vec<&dyn Section> = Vec::new();
    if beyond {
        list.push(&study_page);
    }
    list.extend(grids.iter().map(|g| g as &dyn Section));
    if let Some(d) = &diagrams {
        list.push(d);
    }
    if let Some(c) = &confront {
        list.push(c);
    }
    list.push(&Completeness);
    let mut page = sections::Page::new(out)?;
    for section in list {
        section.build(study, &mut page)?;
    }
    page.finish(study, opts)
}
