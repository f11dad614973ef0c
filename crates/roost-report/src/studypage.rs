//! The study section of the report: a [`Survey`] drawn by what the study
//! varies (one axis: lines with intervals and box plots; two: heat maps
//! with the run count per cell; more: one panel per value of the others),
//! with the cell table, the main effect of each axis and the contrast
//! between each axis's first and last value, each as CSV too.

use std::path::{Path, PathBuf};

use crate::equivalence::share_difference;
use crate::html::{Block, FigureRef};
use crate::markup::Table;
use crate::plots::{self, BoxGroup, Frame, HeatCell, HeatPanel, ShareLine, LINES};
use crate::stats::{Proportion, Z95};
use crate::study::Study;
use crate::survey::{Layout, Share, Survey};
use crate::ReportError;

/// Picks the shares one figure draws.
type SharePick = Box<dyn Fn(&Share) -> bool>;

/// What the study section wrote.
pub struct StudySection {
    /// Headings, figures and tables for the page.
    pub blocks: Vec<Block>,
    /// Every file written.
    pub files: Vec<PathBuf>,
    /// Its tables as aligned text.
    pub text: String,
}

fn pct3(p: &Proportion) -> [String; 3] {
    match (p.estimate(), p.wilson()) {
        (Some(e), Some((lo, hi))) => [
            format!("{:.1}", 100.0 * e),
            format!("{:.1}", 100.0 * lo),
            format!("{:.1}", 100.0 * hi),
        ],
        _ => [String::new(), String::new(), String::new()],
    }
}

/// The plan's name, from its canonical TOML.
fn plan_name(study: &Study) -> Option<String> {
    let toml = &study.info.as_ref()?.plan_toml;
    let table: toml::Table = toml::from_str(toml).ok()?;
    table.get("name")?.as_str().map(str::to_string)
}

/// The table of every cell: axis values, runs, each share with its
/// interval, the time to consensus (the median of the runs that reach it,
/// and the restricted mean over the run, censored runs included) and the
/// median Φ of each kind.
pub fn cell_table(s: &Survey) -> Table {
    let mut columns: Vec<String> = s.axes.iter().map(|a| a.key.clone()).collect();
    columns.extend(["runs".to_string(), "planned".to_string()]);
    for sh in &s.shares {
        let l = sh.label();
        columns.extend([format!("{l} (%)"), "CI lo".into(), "CI hi".into()]);
    }
    columns.extend([
        "> 90 % reached".to_string(),
        "median time to > 90 % of those reaching it (s)".to_string(),
        "restricted mean time to > 90 % (s, ± 95 %)".to_string(),
    ]);
    columns.extend(s.kinds.iter().map(|(k, _)| format!("median Φ_{k}")));
    let mut t = Table {
        title: "Study: outcomes per cell".into(),
        columns,
        rows: Vec::new(),
    };
    for c in &s.cells {
        let mut row = c.values.clone();
        row.push(c.runs.to_string());
        row.push(c.planned.map_or_else(|| "?".into(), |p| p.to_string()));
        for p in &c.shares {
            row.extend(pct3(p));
        }
        row.push(format!("{}/{}", c.times.len(), c.runs));
        row.push(
            c.median_time()
                .map_or_else(String::new, |t| format!("{t:.0}")),
        );
        row.push(c.describe_mean_time());
        for k in 0..s.kinds.len() {
            row.push(
                c.phi_box(k)
                    .map_or_else(String::new, |b| format!("{:.3}", b.median)),
            );
        }
        t.rows.push(row);
    }
    t
}

/// The flocking metrics per cell (docs/MODEL.md §10.4), if the study's
/// runs have them: the share whose centroid reached a light, the median
/// time of those that did, the median final distance to light 0, mean
/// polarisation and cohesion, the share ending split, the median bearing.
pub fn flock_table(study: &Study, s: &Survey) -> Option<Table> {
    if !study.runs.iter().any(|r| r.flock.is_some()) {
        return None;
    }
    let mut columns: Vec<String> = s.axes.iter().map(|a| a.key.clone()).collect();
    for c in [
        "runs",
        "reached a light (%)",
        "CI lo",
        "CI hi",
        "median time to reach, of those reaching (s)",
        "median final distance to light 0 (m)",
        "mean polarisation",
        "mean cohesion (m)",
        "split at the end (%)",
        "CI lo",
        "CI hi",
        "median bearing (°)",
    ] {
        columns.push(c.to_string());
    }
    let mut t = Table {
        title: "Study: flocking per cell".into(),
        columns,
        rows: Vec::new(),
    };
    let median = |mut v: Vec<f64>| -> String {
        if v.is_empty() {
            return String::new();
        }
        v.sort_by(f64::total_cmp);
        let m = v.len() / 2;
        let x = if v.len() % 2 == 1 {
            v[m]
        } else {
            (v[m - 1] + v[m]) / 2.0
        };
        format!("{x:.2}")
    };
    for c in &s.cells {
        let runs: Vec<crate::study::FlockRecord> = study
            .runs
            .iter()
            .filter(|r| r.cell == c.key)
            .filter_map(|r| r.flock)
            .collect();
        let n = runs.len() as u64;
        let mean = |f: fn(&crate::study::FlockRecord) -> f64| {
            if n == 0 {
                String::new()
            } else {
                format!("{:.3}", runs.iter().map(f).sum::<f64>() / n as f64)
            }
        };
        let reached = Proportion::new(
            runs.iter().filter(|r| r.reach_tick.is_some()).count() as u64,
            n,
        );
        let split = Proportion::new(runs.iter().filter(|r| r.groups > 1).count() as u64, n);
        let mut row = c.values.clone();
        row.push(n.to_string());
        row.extend(pct3(&reached));
        row.push(median(
            runs.iter()
                .filter_map(|r| r.reach_tick)
                .map(|t| t as f64 / 10.0)
                .collect(),
        ));
        row.push(median(runs.iter().map(|r| r.light_distance).collect()));
        row.push(mean(|r| r.polarisation));
        row.push(mean(|r| r.cohesion));
        row.extend(pct3(&split));
        row.push(median(runs.iter().filter_map(|r| r.bearing).collect()));
        t.rows.push(row);
    }
    Some(t)
}

/// Each share pooled by the value of each varying axis (its main effect).
pub fn effects_table(s: &Survey) -> Table {
    let mut columns = vec!["axis".to_string(), "value".to_string(), "runs".to_string()];
    for sh in &s.shares {
        let l = sh.label();
        columns.extend([format!("{l} (%)"), "CI lo".into(), "CI hi".into()]);
    }
    let mut t = Table {
        title: "Study: each share pooled over the other axes, by axis value".into(),
        columns,
        rows: Vec::new(),
    };
    for a in s.varying() {
        for v in &s.axes[a].values {
            let mut row = vec![s.axes[a].key.clone(), v.clone()];
            let runs = s.pooled(0, a, v).n;
            row.push(runs.to_string());
            for k in 0..s.shares.len() {
                row.extend(pct3(&s.pooled(k, a, v)));
            }
            t.rows.push(row);
        }
    }
    t
}

/// For each varying axis and share: the pooled share at the axis's last
/// value minus that at its first, with Newcombe's 95 % interval.
pub fn contrasts_table(s: &Survey) -> Table {
    let mut t = Table::new(
        "Study: last minus first value of each axis, pooled over the other axes",
        &[
            "axis",
            "from",
            "to",
            "share",
            "from (%)",
            "to (%)",
            "difference (points)",
            "CI lo",
            "CI hi",
        ],
    );
    for a in s.varying() {
        let values = &s.axes[a].values;
        let (first, last) = (&values[0], &values[values.len() - 1]);
        for (k, sh) in s.shares.iter().enumerate() {
            let (p0, p1) = (s.pooled(k, a, first), s.pooled(k, a, last));
            let Some(diff) = share_difference(p1.k, p1.n, p0.k, p0.n, Z95) else {
                continue;
            };
            let (d, lo, hi) = (diff.estimate, diff.lo, diff.hi);
            let f = |p: &Proportion| {
                p.estimate()
                    .map_or_else(String::new, |e| format!("{:.1}", 100.0 * e))
            };
            t.rows.push(vec![
                s.axes[a].key.clone(),
                first.clone(),
                last.clone(),
                sh.label(),
                f(&p0),
                f(&p1),
                format!("{:+.1}", 100.0 * d),
                format!("{:+.1}", 100.0 * lo),
                format!("{:+.1}", 100.0 * hi),
            ]);
        }
    }
    t
}

/// "ρ_I = 0.1, N = 20" for the values of the panel axes.
fn panel_title(s: &Survey, values: &[(usize, String)]) -> String {
    if values.is_empty() {
        return String::new();
    }
    values
        .iter()
        .map(|(a, v)| format!("{} = {v}", s.axes[*a].label()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The heat-map panels of one measure: `cell` gives the colour value and
/// text of a cell of the survey.
fn heat_panels(
    s: &Survey,
    layout: &Layout,
    cell: impl Fn(&crate::survey::CellStats) -> HeatCell,
) -> Vec<HeatPanel> {
    let (x, y) = (layout.x.unwrap_or(0), layout.y.unwrap_or(0));
    s.panel_values(layout)
        .iter()
        .map(|pv| {
            let cells = s.axes[y]
                .values
                .iter()
                .map(|vy| {
                    s.axes[x]
                        .values
                        .iter()
                        .map(|vx| {
                            let mut which: Vec<(usize, &str)> =
                                pv.iter().map(|(a, v)| (*a, v.as_str())).collect();
                            which.push((x, vx));
                            which.push((y, vy));
                            s.find(&which).filter(|c| c.runs > 0).map(&cell)
                        })
                        .collect()
                })
                .collect();
            HeatPanel {
                title: panel_title(s, pv),
                cells,
            }
        })
        .collect()
}

/// Builds the study section into `out` (`figures/` and `data/` below it,
/// which must exist).
pub fn study_section(study: &Study, out: &Path) -> Result<StudySection, ReportError> {
    let s = Survey::new(study);
    let mut files = Vec::new();
    let mut blocks = Vec::new();
    let mut text = String::new();
    let put = |files: &mut Vec<PathBuf>, rel: &str, body: &str| -> Result<(), ReportError> {
        let path = out.join(rel);
        roost_io::write(&path, body)?;
        files.push(path);
        Ok(())
    };
    let name = plan_name(study);
    blocks.push(Block::Heading(match &name {
        Some(n) => format!("Study: {n}"),
        None => "Study".into(),
    }));
    let varying = s.varying();
    let describe = |a: usize| {
        let ax = &s.axes[a];
        format!("{} ({})", ax.key, ax.values.join(", "))
    };
    let fixed: Vec<String> = (0..s.axes.len())
        .filter(|a| !varying.contains(a))
        .map(|a| format!("{} = {}", s.axes[a].key, s.axes[a].values[0]))
        .collect();
    let kinds: Vec<String> = s
        .kinds
        .iter()
        .map(|(k, r)| format!("{k} (reading {r})"))
        .collect();
    blocks.push(Block::Text(format!(
        "{} runs in {} cells. Varied: {}. Fixed by the cell keys: {}. Kinds: {}. A kind wins a run that ends with its largest aggregate, over 90 % of the swarm, on a site of that kind; no consensus: no such aggregate at the end. Intervals: Wilson 95 %.",
        study.runs.len(),
        s.cells.len(),
        if varying.is_empty() {
            "nothing".to_string()
        } else {
            varying.iter().map(|&a| describe(a)).collect::<Vec<_>>().join("; ")
        },
        if fixed.is_empty() { "nothing".to_string() } else { fixed.join(", ") },
        kinds.join(", ")
    )));
    let layout = s.layout();
    let fig = |stem: &str, title: String, caption: String| FigureRef {
        title,
        caption,
        png: format!("figures/{stem}.png"),
        svg: format!("figures/{stem}.svg"),
        csv: Some(format!("data/{stem}.csv")),
    };
    let fig_path = |stem: &str| out.join("figures").join(stem);
    if let (Some(x), None) = (layout.x, layout.y) {
        // One varying axis: lines with intervals, box plots.
        let ax = &s.axes[x];
        let x_label = ax.label();
        let cells: Vec<Option<&crate::survey::CellStats>> = ax
            .values
            .iter()
            .map(|v| s.find(&[(x, v.as_str())]).filter(|c| c.runs > 0))
            .collect();
        let groups: [(&str, SharePick); 2] = [
            ("outcomes", Box::new(|sh| !matches!(sh, Share::Split(_)))),
            ("splits", Box::new(|sh| matches!(sh, Share::Split(_)))),
        ];
        for (tag, pick) in groups {
            let lines: Vec<ShareLine> = s
                .shares
                .iter()
                .enumerate()
                .filter(|(_, sh)| pick(sh))
                .enumerate()
                .map(|(j, (k, sh))| ShareLine {
                    label: sh.label(),
                    colour: if matches!(sh, Share::NoConsensus) {
                        plotters_red()
                    } else {
                        LINES[j % LINES.len()]
                    },
                    dashed: matches!(sh, Share::NoConsensus),
                    points: cells.iter().map(|c| c.map(|c| c.shares[k])).collect(),
                })
                .collect();
            if lines.is_empty() {
                continue;
            }
            let stem = format!("study-{tag}");
            let title = format!("Shares of runs against {x_label}");
            let mut csv = Table::new(
                "",
                &[&ax.key, "share", "runs", "k", "estimate", "CI lo", "CI hi"],
            );
            for l in &lines {
                for (v, p) in ax.values.iter().zip(&l.points) {
                    if let Some(p) = p {
                        let (lo, hi) = p.wilson().unwrap_or((f64::NAN, f64::NAN));
                        csv.rows.push(vec![
                            v.clone(),
                            l.label.clone(),
                            p.n.to_string(),
                            p.k.to_string(),
                            format!("{:.4}", p.estimate().unwrap_or(f64::NAN)),
                            format!("{lo:.4}"),
                            format!("{hi:.4}"),
                        ]);
                    }
                }
            }
            put(&mut files, &format!("data/{stem}.csv"), &csv.to_csv())?;
            files.extend(plots::share_figure(
                &Frame {
                    title: &title,
                    x_label: &x_label,
                    x_values: &ax.values,
                },
                "share of runs",
                &lines,
                &fig_path(&stem),
            )?);
            blocks.push(Block::Figure(fig(
                &stem,
                title,
                format!("Each point: the share of a cell's runs; bars: Wilson 95 % intervals; {}.", if tag == "splits" { "split: at least two aggregates of the kind, each of at least 10 % of N, at the end" } else { "dashed: no > 90 % aggregate at the end" }),
            )));
        }
        // Box plots of Φ per kind, and of the time to consensus.
        let phi_groups: Vec<BoxGroup> = s
            .kinds
            .iter()
            .enumerate()
            .map(|(k, (name, reading))| BoxGroup {
                label: format!("Φ_{name}"),
                fill: plots::kind_fill(*reading),
                boxes: cells.iter().map(|c| c.and_then(|c| c.phi_box(k))).collect(),
            })
            .collect();
        let mut csv = Table::new(
            "",
            &[
                &ax.key,
                "measure",
                "n",
                "q1",
                "median",
                "q3",
                "whisker lo",
                "whisker hi",
            ],
        );
        let add = |csv: &mut Table, g: &BoxGroup| {
            for (v, b) in ax.values.iter().zip(&g.boxes) {
                if let Some(b) = b {
                    csv.rows.push(vec![
                        v.clone(),
                        g.label.clone(),
                        b.n.to_string(),
                        format!("{:.4}", b.q1),
                        format!("{:.4}", b.median),
                        format!("{:.4}", b.q3),
                        format!("{:.4}", b.whisker_lo),
                        format!("{:.4}", b.whisker_hi),
                    ]);
                }
            }
        };
        for g in &phi_groups {
            add(&mut csv, g);
        }
        put(&mut files, "data/study-phi.csv", &csv.to_csv())?;
        let title = format!("Φ per kind at the end of the runs, against {x_label}");
        files.extend(plots::box_figure(
            &Frame {
                title: &title,
                x_label: &x_label,
                x_values: &ax.values,
            },
            "Φ (largest aggregate of the kind, fraction of N)",
            1.0,
            &phi_groups,
            &fig_path("study-phi"),
        )?);
        blocks.push(Block::Figure(fig(
            "study-phi",
            title,
            "Tukey box plots over the runs of each cell, one box per kind, filled with the kind's ground reading as a grey level.".into(),
        )));
        let times = BoxGroup {
            label: "time to > 90 %".into(),
            fill: LINES[2],
            boxes: cells.iter().map(|c| c.and_then(|c| c.time_box())).collect(),
        };
        let t_max = cells
            .iter()
            .flatten()
            .flat_map(|c| c.times.iter().copied())
            .fold(1.0, f64::max);
        let mut csv = Table::new(
            "",
            &[
                &ax.key,
                "measure",
                "n",
                "q1",
                "median",
                "q3",
                "whisker lo",
                "whisker hi",
            ],
        );
        add(&mut csv, &times);
        put(&mut files, "data/study-time.csv", &csv.to_csv())?;
        let title = format!("Time to the first > 90 % aggregate, against {x_label}");
        files.extend(plots::box_figure(
            &Frame {
                title: &title,
                x_label: &x_label,
                x_values: &ax.values,
            },
            "time (s)",
            t_max,
            &[times],
            &fig_path("study-time"),
        )?);
        blocks.push(Block::Figure(fig(
            "study-time",
            title,
            "Tukey box plots over the runs of each cell that formed a > 90 % aggregate (a description conditional on reaching one); the cell table gives how many did and the restricted mean time, which counts the others as censored.".into(),
        )));
    } else if let (Some(x), Some(y)) = (layout.x, layout.y) {
        let (xa, ya) = (&s.axes[x], &s.axes[y]);
        let (xl, yl) = (xa.label(), ya.label());
        let panels_note = if layout.panels.is_empty() {
            String::new()
        } else {
            format!(
                " One panel per value of {}.",
                layout
                    .panels
                    .iter()
                    .map(|&a| s.axes[a].label())
                    .collect::<Vec<_>>()
                    .join(" × ")
            )
        };
        for (k, sh) in s.shares.iter().enumerate() {
            let stem = format!("study-{}", sh.tag());
            let panels = heat_panels(&s, &layout, |c| {
                let p = c.shares[k];
                HeatCell {
                    value: p.estimate(),
                    text: vec![
                        p.estimate().map_or_else(String::new, |e| format!("{e:.2}")),
                        format!("n={}", p.n),
                    ],
                }
            });
            let mut csv = Table::new(
                "",
                &[
                    "panel", &xa.key, &ya.key, "runs", "k", "estimate", "CI lo", "CI hi",
                ],
            );
            for c in &s.cells {
                let p = c.shares[k];
                let (lo, hi) = p.wilson().unwrap_or((f64::NAN, f64::NAN));
                let pv: Vec<(usize, String)> = layout
                    .panels
                    .iter()
                    .map(|&a| (a, c.values[a].clone()))
                    .collect();
                csv.rows.push(vec![
                    panel_title(&s, &pv),
                    c.values[x].clone(),
                    c.values[y].clone(),
                    p.n.to_string(),
                    p.k.to_string(),
                    format!("{:.4}", p.estimate().unwrap_or(f64::NAN)),
                    format!("{lo:.4}"),
                    format!("{hi:.4}"),
                ]);
            }
            put(&mut files, &format!("data/{stem}.csv"), &csv.to_csv())?;
            let title = format!("{} over ({xl}, {yl})", sh.label());
            files.extend(plots::heat_figure(
                &title,
                (&xl, &xa.values),
                (&yl, &ya.values),
                &panels,
                (0.0, 1.0),
                "share",
                &fig_path(&stem),
            )?);
            blocks.push(Block::Figure(fig(
                &stem,
                title,
                format!("Each cell: the share of its runs (colour and upper number) and its number of runs (n); grey: no runs.{panels_note} Intervals are in the CSV and the cell table."),
            )));
        }
        let t_max = s
            .cells
            .iter()
            .filter_map(|c| c.mean_time())
            .fold(1.0, f64::max);
        let panels = heat_panels(&s, &layout, |c| HeatCell {
            value: c.mean_time(),
            text: vec![
                c.mean_time()
                    .map_or_else(|| "–".into(), |t| format!("{t:.0}")),
                format!("{}/{}", c.times.len(), c.runs),
            ],
        });
        let mut csv = Table::new(
            "",
            &[
                "panel",
                &xa.key,
                &ya.key,
                "runs",
                "reached",
                "median time of those reaching it (s)",
                "restricted mean time (s)",
                "standard error (s)",
            ],
        );
        for c in &s.cells {
            let pv: Vec<(usize, String)> = layout
                .panels
                .iter()
                .map(|&a| (a, c.values[a].clone()))
                .collect();
            csv.rows.push(vec![
                panel_title(&s, &pv),
                c.values[x].clone(),
                c.values[y].clone(),
                c.runs.to_string(),
                c.times.len().to_string(),
                c.median_time()
                    .map_or_else(String::new, |t| format!("{t:.1}")),
                c.restricted_mean
                    .map_or_else(String::new, |(m, _)| format!("{m:.1}")),
                c.restricted_mean
                    .map_or_else(String::new, |(_, se)| format!("{se:.1}")),
            ]);
        }
        put(&mut files, "data/study-time.csv", &csv.to_csv())?;
        let title = format!("Restricted mean time to the first > 90 % aggregate over ({xl}, {yl})");
        files.extend(plots::heat_figure(
            &title,
            (&xl, &xa.values),
            (&yl, &ya.values),
            &panels,
            (0.0, t_max),
            "time (s)",
            &fig_path("study-time"),
        )?);
        blocks.push(Block::Figure(fig(
            "study-time",
            title,
            format!("Each cell: the mean time to a > 90 % aggregate over the run (s; Kaplan–Meier, a run that never forms one counted as censored at its end), and how many of its runs formed one.{panels_note} The CSV also gives the median of the runs that did."),
        )));
    }
    let cells = cell_table(&s);
    put(&mut files, "data/study-cells.csv", &cells.to_csv())?;
    text.push_str(&cells.to_text());
    text.push('\n');
    if varying.len() >= 2 {
        let effects = effects_table(&s);
        put(&mut files, "data/study-effects.csv", &effects.to_csv())?;
        text.push_str(&effects.to_text());
        text.push('\n');
        blocks.push(Block::Table(effects, Some("data/study-effects.csv".into())));
    }
    if !varying.is_empty() {
        let contrasts = contrasts_table(&s);
        put(&mut files, "data/study-contrasts.csv", &contrasts.to_csv())?;
        text.push_str(&contrasts.to_text());
        text.push('\n');
        blocks.push(Block::Table(
            contrasts,
            Some("data/study-contrasts.csv".into()),
        ));
    }
    blocks.push(Block::Table(cells, Some("data/study-cells.csv".into())));
    if let Some(flock) = flock_table(study, &s) {
        put(&mut files, "data/study-flocking.csv", &flock.to_csv())?;
        text.push_str(&flock.to_text());
        text.push('\n');
        blocks.push(Block::Table(flock, Some("data/study-flocking.csv".into())));
    }
    Ok(StudySection {
        blocks,
        files,
        text,
    })
}

fn plotters_red() -> roost_plot::plotters::style::RGBColor {
    roost_plot::plotters::style::RGBColor(200, 30, 30)
}
