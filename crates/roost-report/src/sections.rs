//! The report as a list of sections. Each [`Section`] adds its headings,
//! text, tables (with their CSV) and figures (drawn later, in parallel) to
//! one [`Page`], and may add checks of the published claims;
//! [`crate::build_report`] is the list of sections of a study, and
//! [`Page::finish`] draws the figures and writes `tables.txt` and
//! `index.html` (answer first: the summary; provenance and the decision
//! rules last).
//!
//! To add a page or section: implement [`Section`] and put it in the list in
//! `build_report`.

use std::path::{Path, PathBuf};

use roost_core::Experiment;

use crate::html::{self, Block, FigureRef};
use crate::markup::Table;
use crate::study::Study;
use crate::validate::Check;
use crate::{
    analysis, figures, file_tag, io, studypage, tables, validate, OdeSection, ReportError,
    ReportOptions, ReportSummary,
};

/// A figure to draw once every section has been laid out; returns its SVG
/// and PNG paths.
pub type Draw = Box<dyn FnOnce() -> Result<[PathBuf; 2], ReportError> + Send>;

/// The report being built: its folder, what it has written, its blocks,
/// its text tables, the figures still to draw and the checks so far.
pub struct Page {
    out: PathBuf,
    files: Vec<PathBuf>,
    blocks: Vec<Block>,
    text: String,
    draws: Vec<Draw>,
    checks: Vec<Check>,
}

impl Page {
    /// A page in `out` (its `figures/` and `data/` folders created).
    pub fn new(out: &Path) -> Result<Page, ReportError> {
        for d in [out.to_path_buf(), out.join("figures"), out.join("data")] {
            roost_io::check_folder(&d)?;
            std::fs::create_dir_all(&d).map_err(io(&d))?;
        }
        Ok(Page {
            out: out.to_path_buf(),
            files: Vec::new(),
            blocks: Vec::new(),
            text: String::new(),
            draws: Vec::new(),
            checks: Vec::new(),
        })
    }

    /// The report's folder.
    pub fn out(&self) -> &Path {
        &self.out
    }

    /// The folder of the figures.
    pub fn figures(&self) -> PathBuf {
        self.out.join("figures")
    }

    /// A heading.
    pub fn heading(&mut self, h: impl Into<String>) {
        self.blocks.push(Block::Heading(h.into()));
    }

    /// A paragraph.
    pub fn text(&mut self, t: impl Into<String>) {
        self.blocks.push(Block::Text(t.into()));
    }

    /// Writes `body` to `rel` (relative to the report's folder).
    pub fn write(&mut self, rel: &str, body: &str) -> Result<(), ReportError> {
        let path = self.out.join(rel);
        roost_io::write(&path, body)?;
        self.files.push(path);
        Ok(())
    }

    /// A table: its CSV at `data/<name>.csv`, its text in tables.txt, and
    /// on the page.
    pub fn table(&mut self, t: Table, name: &str) -> Result<(), ReportError> {
        let csv = format!("data/{name}.csv");
        self.write(&csv, &t.to_csv())?;
        self.text_table(&t);
        self.blocks.push(Block::Table(t, Some(csv)));
        Ok(())
    }

    /// A table in tables.txt only (its CSV at `data/<name>.csv`).
    pub fn text_only(&mut self, t: &Table, name: &str) -> Result<(), ReportError> {
        self.write(&format!("data/{name}.csv"), &t.to_csv())?;
        self.text_table(t);
        Ok(())
    }

    fn text_table(&mut self, t: &Table) {
        self.text.push_str(&t.to_text());
        self.text.push('\n');
    }

    /// A figure on the page, drawn by `draw` after every section.
    pub fn figure(&mut self, f: FigureRef, draw: Draw) {
        self.blocks.push(Block::Figure(f));
        self.draws.push(draw);
    }

    /// A figure drawn elsewhere (the ODE pages): its files copied into
    /// the report as `ode-<name>`.
    pub fn copied_figure(
        &mut self,
        mut f: FigureRef,
        svg: &Path,
        png: &Path,
        csv: Option<&Path>,
    ) -> Result<(), ReportError> {
        f.svg = format!("figures/{}", self.copy(svg, "figures")?);
        f.png = format!("figures/{}", self.copy(png, "figures")?);
        f.csv = match csv {
            Some(c) => Some(format!("data/{}", self.copy(c, "data")?)),
            None => None,
        };
        self.blocks.push(Block::Figure(f));
        Ok(())
    }

    fn copy(&mut self, src: &Path, dir: &str) -> Result<String, ReportError> {
        let name = src
            .file_name()
            .map(|n| format!("ode-{}", n.to_string_lossy()))
            .unwrap_or_else(|| "ode-figure".into());
        let dst = self.out.join(dir).join(&name);
        copy_file(src, &dst)?;
        self.files.push(dst);
        Ok(name)
    }

    /// Checks of the published claims.
    pub fn checks(&mut self, checks: impl IntoIterator<Item = Check>) {
        self.checks.extend(checks);
    }

    /// Draws the figures (on scoped threads: they are independent and
    /// dominate the report's time), writes tables.txt and index.html.
    pub fn finish(
        mut self,
        study: &Study,
        opts: &ReportOptions,
    ) -> Result<ReportSummary, ReportError> {
        let vt = validate::checks_table(&self.checks);
        self.write("data/validation.csv", &vt.to_csv())?;
        self.text.push_str(&vt.to_text());
        let text = std::mem::take(&mut self.text);
        self.write("tables.txt", &text)?;
        let draws = std::mem::take(&mut self.draws);
        let drawn: Vec<Result<[PathBuf; 2], ReportError>> = std::thread::scope(|s| {
            let handles: Vec<_> = draws.into_iter().map(|d| s.spawn(d)).collect();
            handles
                .into_iter()
                .map(|h| match h.join() {
                    Ok(r) => r,
                    Err(p) => std::panic::resume_unwind(p),
                })
                .collect()
        });
        for d in drawn {
            self.files.extend(d?);
        }
        let page = html::Page {
            report_command: opts.command.clone(),
            report_version: env!("CARGO_PKG_VERSION").to_string(),
            checks: &self.checks,
            blocks: self.blocks,
        };
        let index = self.out.join("index.html");
        roost_io::write(&index, html::render(study, &page))?;
        self.files.push(index.clone());
        Ok(ReportSummary {
            index,
            files: self.files,
            runs: study.runs.len(),
            missing_cells: study.missing(),
            checks: self.checks,
        })
    }
}

/// Copies a file made elsewhere into the report, through the output guard.
fn copy_file(src: &Path, dst: &Path) -> Result<(), ReportError> {
    let bytes = std::fs::read(src).map_err(io(src))?;
    roost_io::write(dst, bytes)?;
    Ok(())
}

/// One section of the report.
pub trait Section {
    /// Adds the section to `page`.
    fn build(&self, study: &Study, page: &mut Page) -> Result<(), ReportError>;
}

/// The study page of a study beyond the paper's grid: drawn by what the
/// plan varies ([`studypage`]).
pub struct StudyPage {
    /// Whether the paper's per-arena figures follow (else a note says why
    /// they are left out).
    pub paper_follows: bool,
}

impl Section for StudyPage {
    fn build(&self, study: &Study, page: &mut Page) -> Result<(), ReportError> {
        let section = studypage::study_section(study, page.out())?;
        page.files.extend(section.files);
        page.text.push_str(&section.text);
        page.blocks.extend(section.blocks);
        if !self.paper_follows {
            let paper_runs = study.runs.iter().any(|r| r.arena.is_some());
            page.text(format!(
                "{}: the per-arena paper figures and the checks of the published claims are left out; the study section above draws every cell.",
                if paper_runs {
                    format!("The study has {} variants (cells differing in more than arena, N and ρ_I)", study.variants.len())
                } else {
                    "The study's arenas are not the paper's".to_string()
                }
            ));
        }
        Ok(())
    }
}

/// The paper's figures 1–3, tables and checks of one variant of the study.
pub struct PaperGrid<'a> {
    /// The variant's own study (its runs only).
    pub part: &'a Study,
    /// Its name in titles and file names when there are several.
    pub label: Option<String>,
    /// The time-course figure's arena, N and rho_I values.
    pub time_course: (Experiment, u32, &'a [f64]),
}

impl Section for PaperGrid<'_> {
    fn build(&self, _: &Study, page: &mut Page) -> Result<(), ReportError> {
        let part = self.part;
        let (tag, title) = match &self.label {
            Some(name) => (format!("-{}", file_tag(name)), format!(" [{name}]")),
            None => (String::new(), String::new()),
        };
        if let Some(name) = &self.label {
            page.heading(format!("Cells with {name}"));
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
            page.write(
                &format!("data/{stem}-histogram.csv"),
                &analysis::histograms_csv(arena, &hist),
            )?;
            page.write(
                &format!("data/{stem}-boxplot.csv"),
                &analysis::boxplots_csv(arena, &boxes),
            )?;
            let mut cons = tables::consensus_table(part, arena, &sizes);
            let mut acc = tables::accuracy_table(part, arena, &sizes, &rhos);
            cons.title.push_str(&title);
            acc.title.push_str(&title);
            page.heading(format!("Arena {r}{title}"));
            let fig = page.figures();
            let (stem_h, stem_b) = (
                fig.join(format!("{stem}-histogram")),
                fig.join(format!("{stem}-boxplot")),
            );
            page.figure(
                FigureRef {
                    title: format!("Arena {r}, figure 1: largest aggregate at ρ_I = 0{title}"),
                    caption: "Histogram of max(Φ_b, Φ_w) at the end of each run without informed robots, one panel per N; bins 0.05 wide, [a, b), the last also holding 1; bars stacked by the colour of the largest aggregate; red line: the 90 % threshold.".to_string(),
                    png: format!("figures/{stem}-histogram.png"),
                    svg: format!("figures/{stem}-histogram.svg"),
                    csv: Some(format!("data/{stem}-histogram.csv")),
                },
                Box::new(move || figures::histogram_figure(arena, &hist, &stem_h)),
            );
            page.table(cons, &format!("{stem}-consensus"))?;
            page.figure(
                FigureRef {
                    title: format!("Arena {r}, figure 2: Φ_b and Φ_w against ρ_I{title}"),
                    caption: "Box plots over the runs of each cell: Φ_b black, Φ_w grey; box = first to third quartile (R type 7), line = median, whiskers = most extreme values within 1.5 IQR of the box, circles = outliers.".into(),
                    png: format!("figures/{stem}-boxplot.png"),
                    svg: format!("figures/{stem}-boxplot.svg"),
                    csv: Some(format!("data/{stem}-boxplot.csv")),
                },
                Box::new(move || figures::boxplot_figure(arena, &boxes, &stem_b)),
            );
            page.table(acc, &format!("{stem}-accuracy"))?;
        }

        let (tc_arena, tc_n, rhos) = self.time_course;
        let courses = analysis::time_courses(part, tc_arena, tc_n, rhos);
        let tc_stem = format!("time-course-arena-{}-N{tc_n}{tag}", tc_arena.roman());
        page.write(
            &format!("data/{tc_stem}.csv"),
            &analysis::time_courses_csv(tc_arena, tc_n, &courses),
        )?;
        page.heading(format!("Time evolution{title}"));
        let without: usize = courses.iter().map(|c| c.runs_without_series).sum();
        let stem_t = page.figures().join(&tc_stem);
        page.figure(
            FigureRef {
                title: format!("Figure 3: Φ_b over time, arena {}, N = {tc_n}{title}", tc_arena.roman()),
                caption: format!(
                    "Median of Φ_b over the runs of each cell (line) and its first to third quartile (band), sampled every {} ticks; 1 tick = 0.1 s.{}",
                    part.runs.first().map_or(100, |r| r.sample_every),
                    if without > 0 { format!(" {without} runs without a stored time course are left out.") } else { String::new() }
                ),
                png: format!("figures/{tc_stem}.png"),
                svg: format!("figures/{tc_stem}.svg"),
                csv: Some(format!("data/{tc_stem}.csv")),
            },
            Box::new(move || figures::time_course_figure(tc_arena, tc_n, &courses, &stem_t)),
        );
        let label = self.label.clone();
        page.checks(validate::validate(part).into_iter().map(|mut c| {
            if let Some(name) = &label {
                c.id = format!("{} [{name}]", c.id);
            }
            c
        }));
        Ok(())
    }
}

/// The ODE model's bifurcation diagrams (`roost paper`).
pub struct OdeDiagrams<'a>(pub &'a OdeSection);

impl Section for OdeDiagrams<'_> {
    fn build(&self, _: &Study, page: &mut Page) -> Result<(), ReportError> {
        let ode = self.0;
        page.heading("ODE model: bifurcation diagrams");
        let fig = page.figures();
        for (src, name) in [
            (&ode.svg, "ode-bifurcation.svg"),
            (&ode.png, "ode-bifurcation.png"),
        ] {
            let dst = fig.join(name);
            copy_file(src, &dst)?;
            page.files.push(dst);
        }
        page.blocks.push(Block::Figure(FigureRef {
            title: "Bifurcation diagrams of Φ_b against ρ_I (docs/MODEL.md §7)".into(),
            caption: "The paper's six (μ, γ) panels, ε = 0.01 1/s, σ = 2: stable branches solid, unstable dashed, saddle-node points marked.".into(),
            png: "figures/ode-bifurcation.png".into(),
            svg: "figures/ode-bifurcation.svg".into(),
            csv: None,
        }));
        page.table(ode.folds.clone(), "ode-folds")
    }
}

/// The ODE models against the simulation of arena I (the store's ODE page).
pub struct OdeConfront<'a>(pub &'a crate::confront::ConfrontSection);

impl Section for OdeConfront<'_> {
    fn build(&self, _: &Study, page: &mut Page) -> Result<(), ReportError> {
        let sec = self.0;
        page.heading("ODE models against the simulation (arena I)");
        for n in &sec.notes {
            page.text(n.clone());
        }
        for f in &sec.figures {
            let r = FigureRef {
                title: f.title.clone(),
                caption: f.caption.clone(),
                png: String::new(),
                svg: String::new(),
                csv: None,
            };
            page.copied_figure(r, &f.svg, &f.png, f.csv.as_deref())?;
        }
        for t in &sec.tables {
            let name = format!("ode-{}", file_tag(&t.title.to_lowercase()));
            page.table(t.clone(), &name)?;
        }
        Ok(())
    }
}

/// The planned cells with runs missing (tables.txt and its CSV; the page
/// states completeness at its top).
pub struct Completeness;

impl Section for Completeness {
    fn build(&self, study: &Study, page: &mut Page) -> Result<(), ReportError> {
        page.text_only(&tables::missing_table(study), "missing-cells")
    }
}
