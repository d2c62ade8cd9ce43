//! The paper's figures 4–9 for an inverse run, as SVG (plotters): joint displacements flexible
//! vs rigid (figs. 4, 7), joint forces flexible vs rigid and their difference (figs. 5, 8), the
//! tip's flexural displacement and slope (figs. 6, 9).

use crate::inverse::InverseRow;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// A figure could not be written.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[error("cannot write plot {file}: {message}")]
pub struct PlotError {
    /// The file.
    pub file: String,
    /// Why.
    pub message: String,
}

/// A series: its legend name, its points (t, value), its colour.
type Series<'a> = (&'a str, Vec<(f64, f64)>, RGBColor);

/// The series' x range and y range (widened by 1 on each side where it is flat), or an error
/// where there is no finite y.
fn ranges(series: &[Series]) -> Result<([f64; 2], [f64; 2]), String> {
    let xs = series.iter().flat_map(|s| s.1.iter().map(|p| p.0));
    let ys = series.iter().flat_map(|s| s.1.iter().map(|p| p.1));
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let (mut y0, mut y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    if !(y0.is_finite() && y1.is_finite()) {
        return Err("no finite data".into());
    }
    if y1 - y0 < 1e-12 * (1.0 + y0.abs()) {
        y0 -= 1.0;
        y1 += 1.0;
    }
    Ok(([x0, x1], [y0, y1]))
}

/// Draws one panel of `series` on `area`, the windows outside `tracked` \[s\] shaded.
fn panel(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    title: &str,
    ylabel: &str,
    series: &[Series],
    tracked: Option<[f64; 2]>,
) -> Result<(), String> {
    let ([x0, x1], [y0, y1]) = ranges(series)?;
    let pad = 0.05 * (y1 - y0);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1.max(x0 + 1e-9), (y0 - pad)..(y1 + pad))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(ylabel)
        .draw()
        .map_err(|e| e.to_string())?;
    // The pre- and post-actuation windows, shaded: the rows before the path's t = 0 and
    // after its T.
    if let Some([a, b]) = tracked {
        let shade = RGBColor(200, 200, 200).mix(0.4).filled();
        let (lo, hi) = (y0 - pad, y1 + pad);
        for (from, to) in [(x0, a.min(x1)), (b.max(x0), x1)] {
            if to > from {
                chart
                    .draw_series([Rectangle::new([(from, lo), (to, hi)], shade)])
                    .map_err(|e| e.to_string())?;
            }
        }
    }
    for (name, pts, color) in series {
        let c = *color;
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// The files [`inverse_figures`] writes into its directory.
pub const FIGURES: [&str; 3] = ["joints.svg", "forces.svg", "tip.svg"];

/// The output paths to check before a run that writes its figures into `dir`: the
/// [`FIGURES`] in it where it exists (an existing file that is not a directory then fails the
/// check: no directory there), else `dir` itself (created by [`inverse_figures`], so it must
/// be a new name in an existing directory).
pub fn figure_paths(dir: &Path) -> Vec<PathBuf> {
    if dir.exists() {
        FIGURES.iter().map(|f| dir.join(f)).collect()
    } else {
        vec![dir.to_path_buf()]
    }
}

/// Writes [`FIGURES`] into `dir` (created if missing) for the run's `rows` on `model`: the
/// paper's figures 4–6 (C_PR) or 7–9 (C_RP) — joint displacements, joint forces, tip
/// deflection and slope; each file whole ([`crate::output::file::write_atomic`]). Rows
/// outside `duration`'s \[0, T\] (the stable inverse's windows) are drawn on a shaded ground.
pub fn inverse_figures(
    rows: &[InverseRow],
    model: &crate::model::Model,
    duration: f64,
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let outside = rows.iter().any(|r| !crate::inverse::on_path(r.t, duration));
    let tracked = outside.then_some([0.0, duration]);
    let figs = figures(rows, model);
    std::fs::create_dir_all(dir).map_err(|e| PlotError {
        file: dir.display().to_string(),
        message: e.to_string(),
    })?;
    let mut written = vec![];
    for (name, panels) in &figs {
        let path = dir.join(name);
        write_figure(&path, panels, tracked)?;
        written.push(path);
    }
    Ok(written)
}

/// A panel: its title, its y label and its series.
type Panel = (String, String, Vec<Series<'static>>);

/// A figure: its file name and its two panels, one above the other.
type Fig = (&'static str, [Panel; 2]);

/// The series' colours: the rigid model, the flexible model, their difference.
const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const GREEN: RGBColor = RGBColor(44, 160, 44);

/// The figures of [`FIGURES`] from the run's `rows`, the axes named for `model`'s joints.
fn figures(rows: &[InverseRow], model: &crate::model::Model) -> Vec<Fig> {
    let joint = |k: usize| {
        if model.is_revolute(k) {
            format!("θ{} (rad)", k + 1)
        } else {
            format!("d{} (m)", k + 1)
        }
    };
    let force = |k: usize| {
        if model.is_revolute(k) {
            format!("τ{} (N·m)", k + 1)
        } else {
            format!("F{} (N)", k + 1)
        }
    };
    let tip = |title: &str, ylabel: &str, name: &'static str, f: fn(&InverseRow) -> f64| {
        let pts = rows.iter().map(|r| (r.t, f(r))).collect();
        (
            title.to_string(),
            ylabel.to_string(),
            vec![(name, pts, ORANGE)],
        )
    };
    let displacement = [joint(0), joint(1)];
    let forces = [force(0), force(1)];
    vec![
        (
            "joints.svg",
            joint_panels(
                rows,
                "displacement",
                displacement,
                |r| [r.q_rigid, r.q],
                "deviation",
            ),
        ),
        (
            "forces.svg",
            joint_panels(rows, "force", forces, |r| [r.f_rigid, r.f], "difference"),
        ),
        (
            "tip.svg",
            [
                tip(
                    "(a) tip flexural displacement",
                    "w_tip (m)",
                    "u_{2n+1}",
                    |r| r.w_tip,
                ),
                tip("(b) tip slope", "slope (rad)", "u_{2n+2}", |r| r.slope_tip),
            ],
        ),
    ]
}

/// The panels "(a) joint 1 `what`" and "(b) joint 2 `what`" ([`versus`]), their y axes
/// `ylabels`, of the rows' rigid and flexible values `[rigid, flexible]` per joint.
fn joint_panels(
    rows: &[InverseRow],
    what: &str,
    ylabels: [String; 2],
    values: fn(&InverseRow) -> [[f64; 2]; 2],
    gap: &'static str,
) -> [Panel; 2] {
    [0, 1].map(|k| {
        let col = |m: usize| rows.iter().map(|r| (r.t, values(r)[m][k])).collect();
        let title = format!("({}) joint {} {what}", ["a", "b"][k], k + 1);
        versus(&title, ylabels[k].clone(), col(0), col(1), gap)
    })
}

/// A panel of the rigid model's values against the flexible model's, and their difference
/// (flexible − rigid) named `gap`.
fn versus(
    title: &str,
    ylabel: String,
    rigid: Vec<(f64, f64)>,
    flexible: Vec<(f64, f64)>,
    gap: &'static str,
) -> Panel {
    let difference = flexible
        .iter()
        .zip(&rigid)
        .map(|(a, b)| (a.0, a.1 - b.1))
        .collect();
    (
        title.to_string(),
        ylabel,
        vec![
            ("rigid model", rigid, BLUE),
            ("flexible model", flexible, ORANGE),
            (gap, difference, GREEN),
        ],
    )
}

/// Writes one figure's `panels` to `path` whole, the windows outside `tracked` shaded.
fn write_figure(
    path: &Path,
    panels: &[Panel; 2],
    tracked: Option<[f64; 2]>,
) -> Result<(), PlotError> {
    let err = |message: String| PlotError {
        file: path.display().to_string(),
        message,
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let areas = root.split_evenly((2, 1));
        for (area, (title, ylabel, series)) in areas.iter().zip(panels) {
            panel(area, title, ylabel, series, tracked).map_err(err)?;
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    crate::output::file::write_atomic(path, svg.as_bytes()).map_err(|e| err(e.to_string()))
}
