//! The HTML page: one self-contained file (inline CSS, no scripts, no
//! network) that references its figures by relative path under `figures/`
//! and its data under `data/`, so the folder can be copied or opened offline.

use std::fmt::Write;

use crate::markup::{escape, Table};
use crate::study::{fmt_rho, Study};
use crate::validate::{checks_table, Check, Tally, RULES};

const CSS: &str = "body{font-family:'DejaVu Sans',Verdana,sans-serif;max-width:1560px;margin:1em auto;padding:0 1em;color:#111}
h1{font-size:1.6em}h2{border-bottom:1px solid #999;margin-top:2em}
table{border-collapse:collapse;margin:1em 0;font-size:.9em}caption{text-align:left;font-weight:bold;padding:.3em 0}
th,td{border:1px solid #bbb;padding:.2em .5em;text-align:right}th{background:#eee}
td:nth-child(2),td:nth-child(4){text-align:left}
img{max-width:100%;border:1px solid #ddd}pre{background:#f6f6f6;padding:.6em;overflow-x:auto;font-size:.85em}
.ok{background:#d9f2d9}.bad{background:#f7d4d4}.none{background:#eee}.warn{background:#fff3cd;padding:.5em;border:1px solid #e0c060}
dt{font-weight:bold}dd{margin:0 0 .4em 1.5em}";

/// One figure of the page: title, caption, and the two files (relative paths).
pub struct FigureRef {
    /// Heading.
    pub title: String,
    /// What it shows.
    pub caption: String,
    /// PNG path relative to the page.
    pub png: String,
    /// SVG path relative to the page.
    pub svg: String,
    /// CSV path relative to the page, if the figure has data.
    pub csv: Option<String>,
}

/// A section of per-arena or other content.
pub enum Block {
    /// A heading.
    Heading(String),
    /// A paragraph of plain text.
    Text(String),
    /// A figure.
    Figure(FigureRef),
    /// A table with the path of its CSV.
    Table(Table, Option<String>),
}

/// Everything the page shows besides the study itself.
pub struct Page<'a> {
    /// The command that built this report.
    pub report_command: String,
    /// roost version of the report.
    pub report_version: String,
    /// The validation checks.
    pub checks: &'a [Check],
    /// Figures and tables in order.
    pub blocks: Vec<Block>,
}

fn figure(s: &mut String, f: &FigureRef) {
    let _ = write!(
        s,
        "<figure>\n<a href=\"{svg}\"><img src=\"{png}\" alt=\"{alt}\"/></a>\n<figcaption>{cap} Files: <a href=\"{svg}\">SVG</a>, <a href=\"{png}\">PNG</a>",
        svg = escape(&f.svg),
        png = escape(&f.png),
        alt = escape(&f.title),
        cap = escape(&f.caption)
    );
    if let Some(c) = &f.csv {
        let _ = write!(s, ", <a href=\"{}\">data (CSV)</a>", escape(c));
    }
    s.push_str(".</figcaption>\n</figure>\n");
}

fn verdict_cells(html: String) -> String {
    // Colour the verdict cells; the table renderer is generic, so patch here.
    let mut html = html;
    for (cls, v) in [
        ("ok", "reproduced"),
        ("bad", "not reproduced"),
        ("none", "no data"),
    ] {
        html = html.replace(
            &format!("<td>{v}</td>"),
            &format!("<td class=\"{cls}\">{v}</td>"),
        );
    }
    html
}

fn block(s: &mut String, b: &Block) {
    match b {
        Block::Heading(h) => {
            let _ = writeln!(s, "<h2>{}</h2>", escape(h));
        }
        Block::Text(t) => {
            let _ = writeln!(s, "<p>{}</p>", escape(t));
        }
        Block::Figure(f) => {
            let _ = writeln!(s, "<h3>{}</h3>", escape(&f.title));
            figure(s, f);
        }
        Block::Table(t, csv) => {
            s.push_str(&t.to_html());
            if let Some(c) = csv {
                let _ = writeln!(s, "<p>Data: <a href=\"{0}\">{0}</a>.</p>", escape(c));
            }
        }
    }
}

/// Renders the page: the answer first (the summary: the claims and the
/// headline figure), then completeness, every section, the validation in
/// full, and last the decision rules and the provenance.
pub fn render(study: &Study, page: &Page) -> String {
    let mut s = String::new();
    s.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n");
    s.push_str("<title>roost report: aggregation with informed robots</title>\n");
    let _ = writeln!(s, "<style>{CSS}</style>\n</head>\n<body>");
    s.push_str("<h1>Self-organised aggregation with informed robots: study report</h1>\n");
    s.push_str("<p>Reproduction of Firat, Ferrante, Gillet, Tuci, “On self-organised aggregation dynamics in swarms of robots with informed robots”. Φ_b (Φ_w): fraction of the swarm in the largest aggregate on a black (white) site at the end of the run; ρ_I: proportion of informed robots.</p>\n");

    // Summary.
    let missing = study.missing();
    s.push_str("<h2 id=\"summary\">Summary</h2>\n");
    let tally = Tally::both_readings(page.checks);
    let profiles = study.info.as_ref().map_or_else(String::new, |i| {
        format!(", profile {}", i.profiles.join(", "))
    });
    let completeness = if study.expected.is_empty() {
        String::new()
    } else if missing.is_empty() {
        format!("; all {} planned cells complete", study.expected.len())
    } else {
        format!(
            "; {} of {} planned cells incomplete (below)",
            missing.len(),
            study.expected.len()
        )
    };
    let _ = writeln!(
        s,
        "<p><b>{} runs{profiles}{completeness}.</b> The checks of the published claims, under the decision rules at the end of this page: {}.</p>",
        study.runs.len(),
        escape(&tally)
    );
    if !page.checks.is_empty() {
        let brief = Table {
            title: "The published claims".into(),
            columns: ["check", "claim", "verdict"]
                .iter()
                .map(|c| c.to_string())
                .collect(),
            rows: page
                .checks
                .iter()
                .map(|c| vec![c.id.clone(), c.claim.clone(), c.verdict.name().to_string()])
                .collect(),
        };
        s.push_str(&verdict_cells(brief.to_html()));
    }
    // The headline figure: Φ_b and Φ_w against ρ_I in the first arena, the
    // study's answer at a glance (else the first figure).
    let figures: Vec<&FigureRef> = page
        .blocks
        .iter()
        .filter_map(|b| match b {
            Block::Figure(f) => Some(f),
            _ => None,
        })
        .collect();
    if let Some(f) = figures
        .iter()
        .find(|f| f.title.contains("figure 2"))
        .or(figures.first())
    {
        let _ = writeln!(s, "<h3>{}</h3>", escape(&f.title));
        figure(&mut s, f);
    }

    // Completeness.
    if study.runs.is_empty() {
        s.push_str("<p class=\"warn\">The store holds no finished runs: every figure and table below is empty.</p>\n");
    }
    if study.expected.is_empty() {
        s.push_str(
            "<p class=\"warn\">The plan is unknown, so missing cells cannot be listed.</p>\n",
        );
    } else if !missing.is_empty() {
        s.push_str("<h2 id=\"completeness\">Completeness</h2>\n");
        let _ = writeln!(
            s,
            "<p class=\"warn\">{} of {} planned cells are incomplete; their statistics use the runs present and claims that need them say “no data”.</p>",
            missing.len(),
            study.expected.len()
        );
        let list: Vec<String> = missing
            .iter()
            .map(|(k, have, want)| format!("{} ({have}/{want} runs)", k.label()))
            .collect();
        let _ = writeln!(s, "<p>Missing: {}.</p>", escape(&list.join("; ")));
        s.push_str(&crate::tables::missing_table(study).to_html());
    }
    if study.runs.iter().any(|r| r.arena.is_none()) {
        s.push_str(
            "<p>Runs of custom scenarios (no arena) are left out of the per-arena figures.</p>\n",
        );
    }

    for b in &page.blocks {
        block(&mut s, b);
    }

    s.push_str("<h2 id=\"validation\">Validation against the published claims</h2>\n");
    let _ = writeln!(
        s,
        "<p>{}. Each claim with the paper's value, ours, our interval and the verdict; a check ending in “-drawn” reads its claim as the paper's figure shows it.</p>",
        escape(&tally)
    );
    s.push_str(&verdict_cells(checks_table(page.checks).to_html()));
    s.push_str("<p>Data: <a href=\"data/validation.csv\">validation.csv</a>.</p>\n");
    s.push_str("<h3 id=\"rules\">Decision rules</h3>\n<ul>\n");
    for (id, rule) in RULES {
        let _ = writeln!(s, "<li><b>{}</b>: {}</li>", escape(id), escape(rule));
    }
    s.push_str("</ul>\n");

    s.push_str("<h2 id=\"provenance\">Provenance</h2>\n<dl>\n");
    let mut dd = |k: &str, v: &str| {
        let _ = writeln!(
            s,
            "<dt>{}</dt><dd><code>{}</code></dd>",
            escape(k),
            escape(v)
        );
    };
    match &study.info {
        Some(i) => {
            dd("sweep command", &i.command);
            dd("roost version (sweep)", &i.roost_version);
            dd(
                "git commit (sweep)",
                i.git_commit.as_deref().unwrap_or("unknown"),
            );
            dd("profile(s)", &i.profiles.join(", "));
            dd("master seed", &i.master_seed.to_string());
            dd("plan hash", &i.plan_hash);
            dd("store created", &i.created_at);
            dd("runs planned", &i.total_runs.to_string());
        }
        None => dd("sweep", "no sweep information in the store"),
    }
    dd("report command", &page.report_command);
    dd("roost version (report)", &page.report_version);
    dd("runs found", &study.runs.len().to_string());
    s.push_str("</dl>\n");
    s.push_str("<h3 id=\"parameters\">Profile and parameters (the sweep plan)</h3>\n");
    match &study.info {
        Some(i) if !i.plan_toml.is_empty() => {
            let _ = writeln!(s, "<pre>{}</pre>", escape(&i.plan_toml));
        }
        _ => s.push_str("<p>No plan stored.</p>\n"),
    }
    let rhos: Vec<String> = {
        let mut v: Vec<u32> = study.expected.keys().map(|k| k.rho_milli).collect();
        v.sort_unstable();
        v.dedup();
        v.into_iter().map(fmt_rho).collect()
    };
    if !rhos.is_empty() {
        let _ = writeln!(s, "<p>Planned ρ_I values: {}.</p>", rhos.join(", "));
    }
    s.push_str("</body>\n</html>\n");
    s
}
