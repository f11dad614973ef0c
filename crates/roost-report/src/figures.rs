//! Drawing the report's figures with plotters, each as SVG and PNG from the
//! same drawing code: figure 1 (histogram of the largest aggregate at
//! rho_I = 0), figure 2 (box plots of Phi_b and Phi_w against rho_I) and
//! figure 3 (time course of Phi_b). Paper conventions: Phi_b in black,
//! Phi_w in grey, one panel per N, Tukey box plots.

use std::path::{Path, PathBuf};

use roost_core::Experiment;
use roost_plot::plotters::coord::Shift;
use roost_plot::plotters::prelude::*;
use roost_plot::FONT_FAMILY;

use crate::analysis::{BoxPanel, Course, HistPanel, HIST_BINS};
use crate::stats::BoxStats;
use crate::study::fmt_rho;
use crate::ReportError;

pub(crate) type DrawResult = Result<(), String>;

pub(crate) fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Pixel size of the three-panel figures (1 and 2).
pub const PANELS_SIZE: (u32, u32) = (1500, 520);
/// Pixel size of the time-course figure.
pub const COURSE_SIZE: (u32, u32) = (1000, 600);

/// The light grey of Phi_w (white sites drawn white would vanish on paper).
pub(crate) const GREY: RGBColor = RGBColor(175, 175, 175);
/// Colour-blind-safe colours (Okabe–Ito) for the time-course curves.
pub(crate) const CURVES: [RGBColor; 4] = [
    RGBColor(230, 159, 0),
    RGBColor(0, 114, 178),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
];

pub(crate) fn font(size: u32) -> TextStyle<'static> {
    (FONT_FAMILY, size).into_font().into()
}

/// Draws one figure to `stem.svg` and `stem.png`; returns both paths.
pub(crate) fn both<F, G>(
    stem: &Path,
    size: (u32, u32),
    f_svg: F,
    f_png: G,
) -> Result<[PathBuf; 2], ReportError>
where
    F: Fn(&DrawingArea<SVGBackend, Shift>) -> DrawResult,
    G: Fn(&DrawingArea<BitMapBackend, Shift>) -> DrawResult,
{
    roost_plot::init();
    // Appended, not `with_extension`: a stem may hold a dot ("a_1.0").
    let with = |ext: &str| {
        let mut p = stem.as_os_str().to_owned();
        p.push(ext);
        PathBuf::from(p)
    };
    let (svg, png) = (with(".svg"), with(".png"));
    let plot_err = |path: &Path, msg: String| ReportError::Plot {
        path: path.to_path_buf(),
        msg,
    };
    // Each file through the output guard: drawn to a temporary file beside
    // it, renamed into place when complete.
    let svg_out = roost_io::OutputFile::create(&svg)?.by_path();
    {
        let root = SVGBackend::new(svg_out.temp_path(), size).into_drawing_area();
        f_svg(&root)
            .and_then(|_| root.present().map_err(err))
            .map_err(|m| plot_err(&svg, m))?;
    }
    let png_out = roost_io::OutputFile::create(&png)?.by_path();
    {
        let root = BitMapBackend::new(png_out.temp_path(), size).into_drawing_area();
        f_png(&root)
            .and_then(|_| root.present().map_err(err))
            .map_err(|m| plot_err(&png, m))?;
    }
    svg_out.commit()?;
    png_out.commit()?;
    Ok([svg, png])
}

fn empty_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str) -> DrawResult {
    let (w, h) = area.dim_in_pixel();
    area.draw(&Text::new(title.to_string(), (20, 10), font(20)))
        .map_err(err)?;
    area.draw(&Text::new(
        "no runs in this cell".to_string(),
        (w as i32 / 2 - 90, h as i32 / 2),
        font(18).color(&RED),
    ))
    .map_err(err)
}

/// Figure 1: stacked histogram of max(Phi_b, Phi_w) at rho_I = 0 per N.
pub fn histogram_figure(
    arena: Experiment,
    panels: &[HistPanel],
    stem: &Path,
) -> Result<[PathBuf; 2], ReportError> {
    fn draw<DB: DrawingBackend>(
        root: &DrawingArea<DB, Shift>,
        arena: Experiment,
        panels: &[HistPanel],
    ) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(
                &format!(
                    "Arena {}: size of the largest aggregate without informed robots (ρ_I = 0)",
                    arena.roman()
                ),
                font(24),
            )
            .map_err(err)?;
        let n = panels.len().max(1);
        for (area, p) in root.split_evenly((1, n)).iter().zip(panels) {
            let title = format!("N = {} ({} runs)", p.robots, p.runs);
            if p.runs == 0 {
                empty_panel(area, &title)?;
                continue;
            }
            let pct = |c: u64| 100.0 * c as f64 / p.runs as f64;
            let height = |b: usize| pct(p.black[b] + p.white[b] + p.tie[b]);
            let top = (0..HIST_BINS).map(height).fold(0.0, f64::max);
            // The key takes the top third of one half: on the side whose
            // bars stay below it, else above the highest bar.
            let half = HIST_BINS / 2;
            let left = (0..half).map(height).fold(0.0, f64::max);
            let right = (half..HIST_BINS).map(height).fold(0.0, f64::max);
            let mut ymax = ((top / 10.0).ceil() * 10.0).clamp(10.0, 100.0);
            let free = |h: f64, ymax: f64| h <= 0.62 * ymax;
            let corner = if free(left, ymax) {
                SeriesLabelPosition::UpperLeft
            } else if free(right, ymax) {
                SeriesLabelPosition::UpperRight
            } else {
                ymax = ((left.min(right) / 0.62 / 10.0).ceil() * 10.0).max(ymax);
                if left <= right {
                    SeriesLabelPosition::UpperLeft
                } else {
                    SeriesLabelPosition::UpperRight
                }
            };
            let mut chart = ChartBuilder::on(area)
                .caption(title, font(20))
                .margin(12)
                .x_label_area_size(50)
                .y_label_area_size(60)
                .build_cartesian_2d(0f64..1f64, 0f64..ymax)
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_desc("max(Φ_b, Φ_w): largest aggregate (fraction of N)")
                .y_desc("runs (%)")
                .y_label_formatter(&|y| {
                    if *y > 100.0 + 1e-9 {
                        String::new()
                    } else {
                        format!("{y:.0}")
                    }
                })
                .light_line_style(WHITE)
                .label_style(font(15))
                .axis_desc_style(font(16))
                .draw()
                .map_err(err)?;
            let w = 1.0 / HIST_BINS as f64;
            let stack = |b: usize| {
                let k = pct(p.black[b]);
                let wh = k + pct(p.white[b]);
                (k, wh, wh + pct(p.tie[b]))
            };
            let bar = |b: usize, y0: f64, y1: f64, style: ShapeStyle| {
                let x0 = b as f64 * w;
                Rectangle::new([(x0 + 0.1 * w, y0), (x0 + 0.9 * w, y1)], style)
            };
            chart
                .draw_series((0..HIST_BINS).map(|b| bar(b, 0.0, stack(b).0, BLACK.filled())))
                .map_err(err)?
                .label("largest aggregate on black")
                .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], BLACK.filled()));
            chart
                .draw_series((0..HIST_BINS).map(|b| {
                    let (k, wh, _) = stack(b);
                    bar(b, k, wh, GREY.filled())
                }))
                .map_err(err)?
                .label("largest aggregate on white")
                .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], GREY.filled()));
            if p.tie.iter().any(|&t| t > 0) {
                chart
                    .draw_series((0..HIST_BINS).map(|b| {
                        let (_, wh, all) = stack(b);
                        bar(b, wh, all, RED.mix(0.5).filled())
                    }))
                    .map_err(err)?
                    .label("tie (Φ_b = Φ_w)")
                    .legend(|(x, y)| {
                        Rectangle::new([(x, y - 6), (x + 14, y + 6)], RED.mix(0.5).filled())
                    });
            }
            // The paper's threshold: everything right of it is a > 90 % aggregate.
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(0.9, 0.0), (0.9, ymax)],
                    RED.stroke_width(1),
                )))
                .map_err(err)?
                .label("90 % of N: a > 90 % aggregate lies right of it")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x + 7, y - 7), (x + 7, y + 7)], RED.stroke_width(1))
                });
            chart
                .configure_series_labels()
                .position(corner)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(font(15))
                .draw()
                .map_err(err)?;
        }
        Ok(())
    }
    both(
        stem,
        PANELS_SIZE,
        |r| draw(r, arena, panels),
        |r| draw(r, arena, panels),
    )
}

fn draw_box<DB: DrawingBackend, CT>(
    chart: &mut ChartContext<'_, DB, CT>,
    x: f64,
    half: f64,
    b: &BoxStats,
    fill: RGBColor,
    median_colour: RGBColor,
) -> DrawResult
where
    CT: CoordTranslate<From = (f64, f64)>,
{
    let edge = BLACK.stroke_width(1);
    let mut shapes: Vec<DynElement<'static, DB, (f64, f64)>> = Vec::new();
    shapes.push(PathElement::new(vec![(x, b.whisker_lo), (x, b.q1)], edge).into_dyn());
    shapes.push(PathElement::new(vec![(x, b.q3), (x, b.whisker_hi)], edge).into_dyn());
    for y in [b.whisker_lo, b.whisker_hi] {
        shapes.push(
            PathElement::new(vec![(x - half / 2.0, y), (x + half / 2.0, y)], edge).into_dyn(),
        );
    }
    shapes.push(Rectangle::new([(x - half, b.q1), (x + half, b.q3)], fill.filled()).into_dyn());
    shapes.push(Rectangle::new([(x - half, b.q1), (x + half, b.q3)], edge).into_dyn());
    shapes.push(
        PathElement::new(
            vec![(x - half, b.median), (x + half, b.median)],
            median_colour.stroke_width(3),
        )
        .into_dyn(),
    );
    for &o in &b.outliers {
        shapes.push(Circle::new((x, o), 3, BLACK.stroke_width(1)).into_dyn());
    }
    chart.draw_series(shapes).map_err(err)?;
    Ok(())
}

/// Figure 2: box plots of Phi_b (black) and Phi_w (grey) against rho_I, per N.
pub fn boxplot_figure(
    arena: Experiment,
    panels: &[BoxPanel],
    stem: &Path,
) -> Result<[PathBuf; 2], ReportError> {
    fn draw<DB: DrawingBackend>(
        root: &DrawingArea<DB, Shift>,
        arena: Experiment,
        panels: &[BoxPanel],
    ) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        // One legend for the figure, in the title band, where it cannot
        // cover a box or an outlier.
        let (w, _) = root.dim_in_pixel();
        let x0 = w as i32 - 330;
        for (i, (label, colour)) in [("Φ_b (black sites)", BLACK), ("Φ_w (white sites)", GREY)]
            .into_iter()
            .enumerate()
        {
            let x = x0 + 165 * i as i32;
            root.draw(&Rectangle::new([(x, 8), (x + 16, 24)], colour.filled()))
                .map_err(err)?;
            root.draw(&Rectangle::new(
                [(x, 8), (x + 16, 24)],
                BLACK.stroke_width(1),
            ))
            .map_err(err)?;
            root.draw(&Text::new(label, (x + 22, 8), font(16)))
                .map_err(err)?;
        }
        let root = root
            .titled(
                &format!(
                    "Arena {}: Φ_b and Φ_w at the end of the runs, by ρ_I",
                    arena.roman()
                ),
                font(24),
            )
            .map_err(err)?;
        let n = panels.len().max(1);
        for (area, p) in root.split_evenly((1, n)).iter().zip(panels) {
            let runs: usize = p
                .pairs
                .iter()
                .map(|q| q.black.as_ref().map_or(0, |b| b.n))
                .sum();
            let title = format!("N = {} ({} runs)", p.robots, runs);
            if runs == 0 {
                empty_panel(area, &title)?;
                continue;
            }
            let mut chart = ChartBuilder::on(area)
                .caption(title, font(20))
                .margin(12)
                .x_label_area_size(50)
                .y_label_area_size(60)
                .build_cartesian_2d(-0.06f64..1.06f64, -0.03f64..1.03f64)
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(11)
                .x_label_formatter(&|x| format!("{x:.1}"))
                .x_desc("ρ_I: proportion of informed robots")
                .y_desc("Φ (fraction of N)")
                .light_line_style(WHITE)
                .label_style(font(15))
                .axis_desc_style(font(16))
                .draw()
                .map_err(err)?;
            // Box width and offset follow the grid spacing (0.1 in the paper).
            let step = p
                .pairs
                .windows(2)
                .map(|w| f64::from(w[1].rho_milli - w[0].rho_milli) / 1000.0)
                .fold(0.1, f64::min)
                .max(0.02);
            let half = step * 0.17;
            for q in &p.pairs {
                let x = f64::from(q.rho_milli) / 1000.0;
                if let Some(b) = &q.black {
                    draw_box(&mut chart, x - step * 0.2, half, b, BLACK, WHITE)?;
                }
                if let Some(w) = &q.white {
                    draw_box(&mut chart, x + step * 0.2, half, w, GREY, BLACK)?;
                }
            }
        }
        Ok(())
    }
    both(
        stem,
        PANELS_SIZE,
        |r| draw(r, arena, panels),
        |r| draw(r, arena, panels),
    )
}

/// Figure 3: median of Phi_b over time with the Q1–Q3 band, one curve per rho_I.
pub fn time_course_figure(
    arena: Experiment,
    robots: u32,
    courses: &[Course],
    stem: &Path,
) -> Result<[PathBuf; 2], ReportError> {
    fn draw<DB: DrawingBackend>(
        root: &DrawingArea<DB, Shift>,
        arena: Experiment,
        robots: u32,
        courses: &[Course],
    ) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        let title = format!(
            "Arena {}, N = {robots}: Φ_b over time (median, band Q1–Q3)",
            arena.roman()
        );
        if courses.iter().all(|c| c.ticks.is_empty()) {
            return empty_panel(root, &title);
        }
        // 1 tick = 0.1 s (docs/MODEL.md: 10 ticks per simulated second).
        let t_end = courses
            .iter()
            .filter_map(|c| c.ticks.last())
            .max()
            .map_or(1.0, |&t| t as f64 / 10.0)
            .max(1.0);
        let mut chart = ChartBuilder::on(root)
            .caption(title, font(24))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(60)
            .build_cartesian_2d(0f64..t_end, 0f64..1.02f64)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .light_line_style(WHITE)
            .y_desc("Φ_b (fraction of N on black)")
            .label_style(font(15))
            .axis_desc_style(font(16))
            .draw()
            .map_err(err)?;
        for (i, c) in courses.iter().enumerate() {
            if c.ticks.is_empty() {
                continue;
            }
            let colour = CURVES[i % CURVES.len()];
            let secs: Vec<f64> = c.ticks.iter().map(|&t| t as f64 / 10.0).collect();
            let band: Vec<(f64, f64)> = secs
                .iter()
                .zip(&c.q3)
                .map(|(&t, &y)| (t, y))
                .chain(secs.iter().zip(&c.q1).rev().map(|(&t, &y)| (t, y)))
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    band,
                    colour.mix(0.25).filled(),
                )))
                .map_err(err)?;
            chart
                .draw_series(LineSeries::new(
                    secs.iter().zip(&c.median).map(|(&t, &y)| (t, y)),
                    colour.stroke_width(3),
                ))
                .map_err(err)?
                .label(format!("ρ_I = {} ({} runs)", fmt_rho(c.rho_milli), c.runs))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(font(16))
            .draw()
            .map_err(err)?;
        Ok(())
    }
    both(
        stem,
        COURSE_SIZE,
        |r| draw(r, arena, robots, courses),
        |r| draw(r, arena, robots, courses),
    )
}

/// Pixel size of an ECDF figure.
pub const ECDF_SIZE: (u32, u32) = (900, 560);

/// Overlaid empirical CDFs of times (s), one step curve per sample; values
/// beyond `t_end` ("never") leave the curve short of 1.
pub fn ecdf_figure(
    title: &str,
    samples: &[(String, Vec<f64>)],
    t_end: f64,
    stem: &Path,
) -> Result<[PathBuf; 2], ReportError> {
    fn draw<DB: DrawingBackend>(
        root: &DrawingArea<DB, Shift>,
        title: &str,
        samples: &[(String, Vec<f64>)],
        t_end: f64,
    ) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        let t_end = t_end.max(1.0);
        let mut chart = ChartBuilder::on(root)
            .caption(title, font(22))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(60)
            .build_cartesian_2d(0f64..t_end, 0f64..1.02f64)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .light_line_style(WHITE)
            .y_desc("share of runs with a > 90 % aggregate")
            .label_style(font(15))
            .axis_desc_style(font(16))
            .draw()
            .map_err(err)?;
        for (i, (label, values)) in samples.iter().enumerate() {
            if values.is_empty() {
                continue;
            }
            let colour = CURVES[(i + 1) % CURVES.len()];
            let n = values.len() as f64;
            let mut sorted: Vec<f64> = values.iter().copied().filter(|v| *v <= t_end).collect();
            sorted.sort_by(f64::total_cmp);
            let mut points = vec![(0.0, 0.0)];
            for (k, &t) in sorted.iter().enumerate() {
                points.push((t, k as f64 / n));
                points.push((t, (k + 1) as f64 / n));
            }
            points.push((t_end, sorted.len() as f64 / n));
            chart
                .draw_series(LineSeries::new(points, colour.stroke_width(3)))
                .map_err(err)?
                .label(label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(font(16))
            .draw()
            .map_err(err)?;
        Ok(())
    }
    both(
        stem,
        ECDF_SIZE,
        |r| draw(r, title, samples, t_end),
        |r| draw(r, title, samples, t_end),
    )
}

/// Main effects of the calibration factors: one panel per statistic, one
/// horizontal bar per factor (code level minus paper level), with ±2
/// standard errors where known.
pub fn effects_figure(
    statistics: &[(String, Vec<crate::calibrate::Effect>)],
    factors: &[&str],
    stem: &Path,
) -> Result<[PathBuf; 2], ReportError> {
    let cols = 4usize;
    let rows = statistics.len().div_ceil(cols).max(1);
    let size = (1700u32, 380 * rows as u32);
    fn draw<DB: DrawingBackend>(
        root: &DrawingArea<DB, Shift>,
        statistics: &[(String, Vec<crate::calibrate::Effect>)],
        factors: &[&str],
        rows: usize,
        cols: usize,
    ) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        let panels = root.split_evenly((rows, cols));
        for ((name, effects), area) in statistics.iter().zip(panels.iter()) {
            let reach = effects
                .iter()
                .map(|e| e.value.abs() + 2.0 * e.se)
                .fold(1e-9, f64::max)
                * 1.1;
            let n = factors.len();
            let mut chart = ChartBuilder::on(area)
                .caption(name.as_str(), font(17))
                .margin(8)
                .x_label_area_size(28)
                .y_label_area_size(120)
                .build_cartesian_2d(-reach..reach, 0f64..n as f64)
                .map_err(err)?;
            let decimals = if reach >= 10.0 { 0 } else { 2 };
            chart
                .configure_mesh()
                // Ticks every half unit: the factor names sit on the odd ones,
                // at the middle of their bars.
                .y_labels(2 * n + 1)
                .y_label_formatter(&|y| {
                    let half = (*y * 2.0).round() as i64;
                    if half % 2 == 0 {
                        return String::new();
                    }
                    let k = ((half - 1) / 2) as usize;
                    factors
                        .get(n.saturating_sub(1 + k))
                        .map_or(String::new(), |s| s.to_string())
                })
                .x_labels(5)
                .x_label_formatter(&|x| format!("{x:.decimals$}"))
                .light_line_style(WHITE)
                .label_style(font(12))
                .draw()
                .map_err(err)?;
            for (k, e) in effects.iter().enumerate() {
                let y = (n - 1 - k) as f64;
                let colour = if e.value >= 0.0 { CURVES[1] } else { CURVES[0] };
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(0.0, y + 0.15), (e.value, y + 0.85)],
                        colour.filled(),
                    )))
                    .map_err(err)?;
                if e.se > 0.0 {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![
                                (e.value - 2.0 * e.se, y + 0.5),
                                (e.value + 2.0 * e.se, y + 0.5),
                            ],
                            BLACK.stroke_width(2),
                        )))
                        .map_err(err)?;
                }
            }
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(0.0, 0.0), (0.0, n as f64)],
                    BLACK.stroke_width(1),
                )))
                .map_err(err)?;
        }
        Ok(())
    }
    both(
        stem,
        size,
        |r| draw(r, statistics, factors, rows, cols),
        |r| draw(r, statistics, factors, rows, cols),
    )
}
