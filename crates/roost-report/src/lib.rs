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
pub mod figures;
pub mod html;
pub mod load;
pub mod markup;
pub mod plots;
pub mod reference;
pub mod stats;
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
            ReportError::NoData { .. } => ErrorClass::Input,
            ReportError::Ode { cause, .. } => roost_core::Classify::class(cause),
            ReportError::Store { cause, .. } => roost_core::Classify::class(&**cause),
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            ReportError::Io { cause, .. } => roost_core::Classify::io_error(cause),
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

/// One figure to draw, on its own thread; returns the SVG and PNG paths.
type DrawJob<'a> = Box<dyn FnOnce() -> Result<[PathBuf; 2], ReportError> + Send + 'a>;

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
/// (every table as aligned text).
pub fn build_report(
    study: &Study,
    out: &Path,
    opts: &ReportOptions,
) -> Result<ReportSummary, ReportError> {
    let fig_dir = out.join("figures");
    let data_dir = out.join("data");
    for d in [out, &fig_dir, &data_dir] {
        std::fs::create_dir_all(d).map_err(io(d))?;
    }
    let mut files = Vec::new();
    fn put(files: &mut Vec<PathBuf>, path: PathBuf, text: &str) -> Result<(), ReportError> {
        std::fs::write(&path, text).map_err(io(&path))?;
        files.push(path);
        Ok(())
    }
    let mut blocks = Vec::new();
    let mut text_tables = String::new();

    // The figure work per arena is independent; it is computed here and
    // drawn below, where the drawing dominates the time.
    struct ArenaFigs {
        arena: Experiment,
        stem: String,
        hist: Vec<analysis::HistPanel>,
        boxes: Vec<analysis::BoxPanel>,
    }
    struct CourseFigs {
        stem: String,
        courses: Vec<analysis::Course>,
    }
    let mut arena_figs = Vec::new();
    let mut course_figs = Vec::new();
    let mut checks = Vec::new();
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
    if beyond {
        let section = studypage::study_section(study, out)?;
        files.extend(section.files);
        text_tables.push_str(&section.text);
        blocks.extend(section.blocks);
        if parts.is_empty() {
            blocks.push(html::Block::Text(format!(
                "{}: the per-arena paper figures and the checks of the published claims are left out; the study section above draws every cell.",
                if paper_runs {
                    format!("The study has {} variants (cells differing in more than arena, N and ρ_I)", study.variants.len())
                } else {
                    "The study's arenas are not the paper's".to_string()
                }
            )));
        }
    }
    for part in &parts {
        let name = part.single_variant().unwrap_or_default().to_string();
        let (tag, title) = if several {
            (format!("-{}", file_tag(&name)), format!(" [{name}]"))
        } else {
            (String::new(), String::new())
        };
        if several {
            blocks.push(html::Block::Heading(format!("Cells with {name}")));
        }
        for arena in Experiment::ALL {
            let (sizes, rhos) = analysis::grid(part, arena);
            if sizes.is_empty() {
                continue;
            }
            let r = arena.roman();
            let stem = format!("arena-{r}{tag}");
            let hist = analysis::histograms(part, arena, &sizes);
            let boxes = analysis::boxplots(part, arena, &sizes, &rhos);
            put(
                &mut files,
                data_dir.join(format!("{stem}-histogram.csv")),
                &analysis::histograms_csv(arena, &hist),
            )?;
            put(
                &mut files,
                data_dir.join(format!("{stem}-boxplot.csv")),
                &analysis::boxplots_csv(arena, &boxes),
            )?;
            let mut cons = tables::consensus_table(part, arena, &sizes);
            let mut acc = tables::accuracy_table(part, arena, &sizes, &rhos);
            cons.title.push_str(&title);
            acc.title.push_str(&title);
            let cons_csv = format!("data/{stem}-consensus.csv");
            let acc_csv = format!("data/{stem}-accuracy.csv");
            put(&mut files, out.join(&cons_csv), &cons.to_csv())?;
            put(&mut files, out.join(&acc_csv), &acc.to_csv())?;
            text_tables.push_str(&cons.to_text());
            text_tables.push('\n');
            text_tables.push_str(&acc.to_text());
            text_tables.push('\n');

            blocks.push(html::Block::Heading(format!("Arena {r}{title}")));
            blocks.push(html::Block::Figure(html::FigureRef {
                title: format!("Arena {r}, figure 1: largest aggregate at ρ_I = 0{title}"),
                caption: "Histogram of max(Φ_b, Φ_w) at the end of each run without informed robots, one panel per N; bins 0.05 wide, [a, b), the last also holding 1; bars stacked by the colour of the largest aggregate; red line: the 90 % threshold.".to_string(),
                png: format!("figures/{stem}-histogram.png"),
                svg: format!("figures/{stem}-histogram.svg"),
                csv: Some(format!("data/{stem}-histogram.csv")),
            }));
            blocks.push(html::Block::Table(cons, Some(cons_csv)));
            blocks.push(html::Block::Figure(html::FigureRef {
                title: format!("Arena {r}, figure 2: Φ_b and Φ_w against ρ_I{title}"),
                caption: "Box plots over the runs of each cell: Φ_b black, Φ_w grey; box = first to third quartile (R type 7), line = median, whiskers = most extreme values within 1.5 IQR of the box, circles = outliers.".into(),
                png: format!("figures/{stem}-boxplot.png"),
                svg: format!("figures/{stem}-boxplot.svg"),
                csv: Some(format!("data/{stem}-boxplot.csv")),
            }));
            blocks.push(html::Block::Table(acc, Some(acc_csv)));
            arena_figs.push(ArenaFigs {
                arena,
                stem,
                hist,
                boxes,
            });
        }

        let tc_arena = opts.time_course_arena;
        let tc_n = opts.time_course_robots;
        let courses = analysis::time_courses(part, tc_arena, tc_n, &opts.time_course_rhos);
        let tc_stem = format!("time-course-arena-{}-N{tc_n}{tag}", tc_arena.roman());
        put(
            &mut files,
            data_dir.join(format!("{tc_stem}.csv")),
            &analysis::time_courses_csv(tc_arena, tc_n, &courses),
        )?;
        blocks.push(html::Block::Heading(format!("Time evolution{title}")));
        let without: usize = courses.iter().map(|c| c.runs_without_series).sum();
        blocks.push(html::Block::Figure(html::FigureRef {
            title: format!(
                "Figure 3: Φ_b over time, arena {}, N = {tc_n}{title}",
                tc_arena.roman()
            ),
            caption: format!(
                "Median of Φ_b over the runs of each cell (line) and its first to third quartile (band), sampled every {} ticks; 1 tick = 0.1 s.{}",
                part.runs.first().map_or(100, |r| r.sample_every),
                if without > 0 { format!(" {without} runs without a stored time course are left out.") } else { String::new() }
            ),
            png: format!("figures/{tc_stem}.png"),
            svg: format!("figures/{tc_stem}.svg"),
            csv: Some(format!("data/{tc_stem}.csv")),
        }));
        course_figs.push(CourseFigs {
            stem: tc_stem,
            courses,
        });
        for mut c in validate::validate(part) {
            if several {
                c.id = format!("{} [{name}]", c.id);
            }
            checks.push(c);
        }
    }

    if let Some(ode) = &opts.ode {
        blocks.push(html::Block::Heading(
            "ODE model: bifurcation diagrams".into(),
        ));
        for (src, name) in [
            (&ode.svg, "ode-bifurcation.svg"),
            (&ode.png, "ode-bifurcation.png"),
        ] {
            let dst = fig_dir.join(name);
            std::fs::copy(src, &dst).map_err(io(src))?;
            files.push(dst);
        }
        blocks.push(html::Block::Figure(html::FigureRef {
            title: "Bifurcation diagrams of Φ_b against ρ_I (docs/MODEL.md §7)".into(),
            caption: "The paper's six (μ, γ) panels, ε = 0.01 1/s, σ = 2: stable branches solid, unstable dashed, saddle-node points marked.".into(),
            png: "figures/ode-bifurcation.png".into(),
            svg: "figures/ode-bifurcation.svg".into(),
            csv: None,
        }));
        let csv = "data/ode-folds.csv".to_string();
        put(&mut files, out.join(&csv), &ode.folds.to_csv())?;
        text_tables.push_str(&ode.folds.to_text());
        text_tables.push('\n');
        blocks.push(html::Block::Table(ode.folds.clone(), Some(csv)));
    }

    if let Some(sec) = &opts.confront {
        blocks.push(html::Block::Heading(
            "ODE models against the simulation (arena I)".into(),
        ));
        for n in &sec.notes {
            blocks.push(html::Block::Text(n.clone()));
        }
        let copy =
            |src: &Path, dir: &Path, files: &mut Vec<PathBuf>| -> Result<String, ReportError> {
                let name = src
                    .file_name()
                    .map(|n| format!("ode-{}", n.to_string_lossy()))
                    .unwrap_or_else(|| "ode-figure".into());
                let dst = dir.join(&name);
                std::fs::copy(src, &dst).map_err(io(src))?;
                files.push(dst);
                Ok(name)
            };
        for f in &sec.figures {
            let svg = copy(&f.svg, &fig_dir, &mut files)?;
            let png = copy(&f.png, &fig_dir, &mut files)?;
            let csv = match &f.csv {
                Some(c) => Some(format!("data/{}", copy(c, &data_dir, &mut files)?)),
                None => None,
            };
            blocks.push(html::Block::Figure(html::FigureRef {
                title: f.title.clone(),
                caption: f.caption.clone(),
                png: format!("figures/{png}"),
                svg: format!("figures/{svg}"),
                csv,
            }));
        }
        for t in &sec.tables {
            let csv = format!("data/ode-{}.csv", file_tag(&t.title.to_lowercase()));
            put(&mut files, out.join(&csv), &t.to_csv())?;
            text_tables.push_str(&t.to_text());
            text_tables.push('\n');
            blocks.push(html::Block::Table(t.clone(), Some(csv)));
        }
    }

    let missing = tables::missing_table(study);
    put(
        &mut files,
        data_dir.join("missing-cells.csv"),
        &missing.to_csv(),
    )?;
    text_tables.push_str(&missing.to_text());
    text_tables.push('\n');

    let vt = validate::checks_table(&checks);
    put(&mut files, data_dir.join("validation.csv"), &vt.to_csv())?;
    text_tables.push_str(&vt.to_text());
    put(&mut files, out.join("tables.txt"), &text_tables)?;

    // Drawing dominates the report's time; the figures are independent, so
    // they are drawn on scoped threads (at most seven at once).
    let mut jobs: Vec<DrawJob<'_>> = Vec::new();
    for a in &arena_figs {
        let stem_h = fig_dir.join(format!("{}-histogram", a.stem));
        let stem_b = fig_dir.join(format!("{}-boxplot", a.stem));
        jobs.push(Box::new(move || {
            figures::histogram_figure(a.arena, &a.hist, &stem_h)
        }));
        jobs.push(Box::new(move || {
            figures::boxplot_figure(a.arena, &a.boxes, &stem_b)
        }));
    }
    let (tc_arena, tc_n) = (opts.time_course_arena, opts.time_course_robots);
    for c in &course_figs {
        let stem_t = fig_dir.join(&c.stem);
        jobs.push(Box::new(move || {
            figures::time_course_figure(tc_arena, tc_n, &c.courses, &stem_t)
        }));
    }
    let drawn: Vec<Result<[PathBuf; 2], ReportError>> = std::thread::scope(|s| {
        let handles: Vec<_> = jobs.into_iter().map(|j| s.spawn(j)).collect();
        handles
            .into_iter()
            .map(|h| match h.join() {
                Ok(r) => r,
                Err(p) => std::panic::resume_unwind(p),
            })
            .collect()
    });
    for d in drawn {
        files.extend(d?);
    }

    let page = html::Page {
        report_command: opts.command.clone(),
        report_version: env!("CARGO_PKG_VERSION").to_string(),
        checks: &checks,
        blocks,
    };
    let index = out.join("index.html");
    std::fs::write(&index, html::render(study, &page)).map_err(io(&index))?;
    files.push(index.clone());
    Ok(ReportSummary {
        index,
        files,
        runs: study.runs.len(),
        missing_cells: study.missing(),
        checks,
    })
}
