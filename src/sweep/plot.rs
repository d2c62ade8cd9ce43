//! The log–log plot of a sweep: error over wall time (`wall_s` \[s\]), one colour per method.
//! The error \[m\] is, for a forward method, its tip against the converged reference
//! (`max_tip_error`); for an inverse solver, its replayed tip against the desired path
//! (`path_max_error`, the exact inverse solution's tip being on the path); the rows that have
//! no such column fall back to `max_tip_error`. The method's main refinement (`vary = steps`,
//! or `rtol` for Dormand–Prince) is joined by a line in order of cost, the other rows are
//! marks only. Rows with a zero or non-finite error or time cannot sit on a log axis and are
//! left out.

use crate::output::plots::PlotError;
use plotters::prelude::*;
use std::path::Path;

/// One point of the plot.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// The `method` column.
    pub method: String,
    /// The `vary` column.
    pub vary: String,
    /// Wall time \[s\].
    pub wall: f64,
    /// Error \[m\].
    pub error: f64,
}

/// The points of a sweep's records: wall time against the inverse rows' error along the path
/// (where replayed), else the error against the reference; only positive, finite pairs.
pub fn points(rows: &[super::SweepRecord]) -> Vec<Point> {
    rows.iter()
        .filter_map(|r| {
            // An inverse row is one with a max_delta.
            let error = match (r.max_delta, r.path_max_error) {
                (Some(_), Some(p)) => p,
                _ => r.max_tip_error,
            };
            let wall = r.wall_s;
            (wall > 0.0 && error > 0.0 && wall.is_finite() && error.is_finite()).then(|| Point {
                method: r.method.clone(),
                vary: r.vary.clone(),
                wall,
                error,
            })
        })
        .collect()
}

/// Writes the plot of `pts` to `file` (SVG).
pub fn write(pts: &[Point], title: &str, file: &Path) -> Result<(), PlotError> {
    let err = |message: String| PlotError {
        file: file.display().to_string(),
        message,
    };
    if pts.is_empty() {
        return Err(err("no point with a positive error and time".into()));
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for p in pts {
        x0 = x0.min(p.wall);
        x1 = x1.max(p.wall);
        y0 = y0.min(p.error);
        y1 = y1.max(p.error);
    }
    let (x0, x1, y0, y1) = (x0 / 2.0, x1 * 2.0, y0 / 3.0, y1 * 3.0);
    let mut methods: Vec<&str> = vec![];
    for p in pts {
        if !methods.contains(&p.method.as_str()) {
            methods.push(&p.method);
        }
    }
    let colors = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
    ];
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(75)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("wall time of the run (s)")
            .y_desc("max tip error (m): forward vs reference, inverse vs path")
            .y_label_formatter(&|y| format!("{y:.0e}"))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        for (i, m) in methods.iter().enumerate() {
            let c = colors[i % colors.len()];
            let mut line: Vec<(f64, f64)> = pts
                .iter()
                .filter(|p| p.method == *m && (p.vary == "steps" || p.vary == "rtol"))
                .map(|p| (p.wall, p.error))
                .collect();
            line.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(line, c.stroke_width(2)))
                .map_err(|e| err(e.to_string()))?
                .label(*m)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
            chart
                .draw_series(
                    pts.iter()
                        .filter(|p| p.method == *m)
                        .map(|p| Circle::new((p.wall, p.error), 4, c.filled())),
                )
                .map_err(|e| err(e.to_string()))?;
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        root.present().map_err(|e| err(e.to_string()))?;
    }
    crate::output::file::write_atomic(file, svg.as_bytes()).map_err(|e| err(e.to_string()))
}
