//! Figures of the ODE analysis, each written as SVG and PNG: bifurcation
//! panels (stable branches solid, unstable dashed, folds marked), fold curves
//! and time courses. Drawing code is written once, generic over the
//! plotters backend.

use std::path::Path;

use roost_plot::plotters::coord::Shift;
use roost_plot::plotters::prelude::*;
use roost_plot::FONT_FAMILY;

use crate::bifurcation::{BranchPoint, Panel};
use crate::equilibria::Stability;
use crate::error::OdeError;
use crate::foldcurve::{FoldCurve, Vary};
use crate::integrate::Trajectory;
use crate::model::{Model, System};

type DrawResult = Result<(), String>;

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Splits a branch into runs of equal stability; neighbouring runs share
/// their boundary point so the curve stays connected.
fn runs(points: &[BranchPoint]) -> Vec<(Stability, Vec<(f64, f64)>)> {
    let mut out: Vec<(Stability, Vec<(f64, f64)>)> = Vec::new();
    for p in points {
        let xy = (p.rho, p.phi_b);
        match out.last_mut() {
            Some((s, v)) if *s == p.stability => v.push(xy),
            Some((_, v)) => {
                let last = *v.last().unwrap();
                out.push((p.stability, vec![last, xy]));
            }
            None => out.push((p.stability, vec![xy])),
        }
    }
    out
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> DrawResult {
    let caption = p
        .label
        .clone()
        .unwrap_or_else(|| format!("{}: mu = {}, gamma = {}", p.model, p.mu, p.gamma));
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT_FAMILY, 18))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(p.rho_min..p.rho_max, 0.0..1.0)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("rho_I")
        .y_desc("Phi_b")
        .label_style((FONT_FAMILY, 13))
        .draw()
        .map_err(err)?;
    let stable = ShapeStyle::from(&BLUE).stroke_width(2);
    let unstable = ShapeStyle::from(&RED).stroke_width(2);
    for b in &p.branches {
        for (s, pts) in runs(b) {
            match s {
                Stability::Stable => {
                    chart
                        .draw_series(LineSeries::new(pts, stable))
                        .map_err(err)?;
                }
                Stability::Unstable => {
                    chart
                        .draw_series(DashedLineSeries::new(pts, 6, 4, unstable))
                        .map_err(err)?;
                }
            }
        }
    }
    chart
        .draw_series(
            p.folds
                .iter()
                .map(|f| Circle::new((f.rho, f.phi_b), 5, BLACK.filled())),
        )
        .map_err(err)?;
    Ok(())
}

/// The bifurcation panels in one figure, three per row.
pub fn bifurcation_figure(panels: &[Panel], svg: &Path, png: &Path) -> Result<(), OdeError> {
    let cols = panels.len().clamp(1, 3);
    let rows = panels.len().div_ceil(3).max(1);
    let size = (420 * cols as u32, 360 * rows as u32);
    fn draw<DB: DrawingBackend>(
        root: &DrawingArea<DB, Shift>,
        panels: &[Panel],
        rows: usize,
        cols: usize,
    ) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        for (area, p) in root.split_evenly((rows, cols)).iter().zip(panels) {
            draw_panel(area, p)?;
        }
        Ok(())
    }
    both_generic(
        svg,
        png,
        size,
        |r| draw(r, panels, rows, cols),
        |r| draw(r, panels, rows, cols),
    )
}

/// Like [`both`] but with one closure per backend (closures cannot be
/// generic over the backend).
fn both_generic<F, G>(
    svg: &Path,
    png: &Path,
    size: (u32, u32),
    f_svg: F,
    f_png: G,
) -> Result<(), OdeError>
where
    F: Fn(&DrawingArea<SVGBackend, Shift>) -> DrawResult,
    G: Fn(&DrawingArea<BitMapBackend, Shift>) -> DrawResult,
{
    roost_plot::init();
    for path in [svg, png] {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            roost_io::check_folder(dir)?;
            std::fs::create_dir_all(dir).map_err(|cause| OdeError::Io {
                path: dir.to_path_buf(),
                cause,
            })?;
        }
    }
    // Each file through the output guard: drawn to a temporary file beside
    // it, renamed into place when complete.
    let svg_out = roost_io::OutputFile::create(svg)?.by_path();
    {
        let root = SVGBackend::new(svg_out.temp_path(), size).into_drawing_area();
        f_svg(&root)
            .and_then(|_| root.present().map_err(err))
            .map_err(|msg| OdeError::Plot {
                path: svg.to_path_buf(),
                msg,
            })?;
    }
    let png_out = roost_io::OutputFile::create(png)?.by_path();
    {
        let root = BitMapBackend::new(png_out.temp_path(), size).into_drawing_area();
        f_png(&root)
            .and_then(|_| root.present().map_err(err))
            .map_err(|msg| OdeError::Plot {
                path: png.to_path_buf(),
                msg,
            })?;
    }
    svg_out.commit()?;
    png_out.commit()?;
    Ok(())
}

/// Critical ρ_I against the varied parameter (log axis).
pub fn fold_curve_figure(fc: &FoldCurve, svg: &Path, png: &Path) -> Result<(), OdeError> {
    fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fc: &FoldCurve) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        let (lo, hi) = (fc.from.min(fc.to), fc.from.max(fc.to));
        let xdesc = match fc.vary {
            Vary::Gamma => "gamma".to_string(),
            Vary::Mu => format!("mu (mu/eps = mu / {})", fc.base.eps),
            Vary::Sigma => "sigma = S/N".to_string(),
        };
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!(
                    "{}: critical rho_I (saddle-node) against {}",
                    fc.model,
                    fc.vary.name()
                ),
                (FONT_FAMILY, 20),
            )
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d((lo..hi).log_scale(), 0.0..1.0)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(xdesc)
            .y_desc("critical rho_I")
            // plotters' default log-axis labels overlap; few and short ones.
            .x_labels(6)
            .x_label_formatter(&|v| {
                format!("{:.3}", v)
                    .trim_end_matches('0')
                    .trim_end_matches('.')
                    .to_string()
            })
            .label_style((FONT_FAMILY, 14))
            .draw()
            .map_err(err)?;
        for c in &fc.curves {
            let pts: Vec<(f64, f64)> = c.iter().map(|p| (p.value, p.rho)).collect();
            chart
                .draw_series(LineSeries::new(
                    pts,
                    ShapeStyle::from(&BLUE).stroke_width(2),
                ))
                .map_err(err)?;
        }
        Ok(())
    }
    both_generic(svg, png, (800, 500), |r| draw(r, fc), |r| draw(r, fc))
}

/// φ_b and φ_w against time.
pub fn trajectory_figure(
    m: &Model,
    rho: f64,
    tr: &Trajectory,
    svg: &Path,
    png: &Path,
) -> Result<(), OdeError> {
    let series: Vec<(f64, f64, f64)> =
        tr.t.iter()
            .zip(&tr.u)
            .map(|(&t, u)| {
                let (b, w) = m.phi(u);
                (t, b, w)
            })
            .collect();
    let t_end = tr.t.last().copied().unwrap_or(1.0).max(1e-9);
    fn go<DB: DrawingBackend>(
        root: &DrawingArea<DB, Shift>,
        s: &[(f64, f64, f64)],
        t_end: f64,
        title: &str,
    ) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT_FAMILY, 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..t_end, 0.0..1.0)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc("fraction of N")
            .label_style((FONT_FAMILY, 14))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                s.iter().map(|p| (p.0, p.1)),
                ShapeStyle::from(&BLACK).stroke_width(2),
            ))
            .map_err(err)?
            .label("Phi_b")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        chart
            .draw_series(LineSeries::new(
                s.iter().map(|p| (p.0, p.2)),
                ShapeStyle::from(&RGBColor(150, 150, 150)).stroke_width(2),
            ))
            .map_err(err)?
            .label("Phi_w")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(150, 150, 150)));
        chart
            .configure_series_labels()
            .background_style(WHITE)
            .border_style(BLACK)
            .label_font((FONT_FAMILY, 14))
            .draw()
            .map_err(err)?;
        Ok(())
    }
    let p = m.params;
    let title = format!(
        "{}: mu = {}, eps = {}, gamma = {}, sigma = {}, rho_I = {rho}",
        m.kind.name(),
        p.mu,
        p.eps,
        p.gamma,
        p.sigma
    );
    both_generic(
        svg,
        png,
        (800, 500),
        |r| go(r, &series, t_end, &title),
        |r| go(r, &series, t_end, &title),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bifurcation::{panel, paper_params};
    use crate::model::ModelKind;

    #[test]
    fn figure_files_exist_and_the_png_is_not_blank() {
        let dir = std::env::temp_dir().join(format!("roost-ode-plot-{}", std::process::id()));
        let m = Model::new(ModelKind::Paper, paper_params()[0]).unwrap();
        let p = panel(&m, 0.0, 1.0).unwrap();
        let (svg, png) = (dir.join("b.svg"), dir.join("b.png"));
        bifurcation_figure(&[p], &svg, &png).unwrap();
        let s = std::fs::read_to_string(&svg).unwrap();
        assert!(s.contains("<svg"));
        // Many separate strokes: solid branches plus one per dash.
        assert!(s.matches("<polyline").count() + s.matches("<line").count() > 20);
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        // A blank 420x360 PNG compresses to well under 2 kB.
        assert!(bytes.len() > 10_000, "{} bytes", bytes.len());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn panel_pixels_show_both_line_styles_and_folds() {
        roost_plot::init();
        let m = Model::new(ModelKind::Paper, paper_params()[0]).unwrap();
        let p = panel(&m, 0.0, 1.0).unwrap();
        let (w, h) = (420u32, 360u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            draw_panel(&root, &p).unwrap();
            root.present().unwrap();
        }
        let px = |c: [u8; 3]| buf.chunks(3).filter(|q| q == &c).count();
        // Stable branches are blue, unstable red, folds black: all present.
        assert!(px([0, 0, 255]) > 300, "blue {}", px([0, 0, 255]));
        assert!(px([255, 0, 0]) > 100, "red {}", px([255, 0, 0]));
        assert!(px([0, 0, 0]) > 100);
    }
}
