//! SVG line charts (plotters) for indicator histories.

use plotters::prelude::*;

/// One line of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Legend label.
    pub label: String,
    /// `(x, y)` points.
    pub points: Vec<(f64, f64)>,
}

/// A chart with lines and vertical markers (e.g. fault onsets).
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// The lines.
    pub lines: Vec<Line>,
    /// x positions of dashed vertical markers.
    pub markers: Vec<f64>,
}

/// Errors writing a chart.
#[derive(Debug, thiserror::Error)]
#[error("chart `{path}`: {message}")]
pub struct PlotError {
    /// The file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

/// Appends a Markdown list item showing the figure at `path` (by file name,
/// for a report in the same folder).
pub(crate) fn figure_link(md: &mut String, path: &std::path::Path) {
    let name = path
        .file_name()
        .map(|f| f.to_string_lossy().to_string())
        .unwrap_or_default();
    md.push_str(&format!("- ![]({name})\n"));
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];

/// Writes `charts` one above the other as one SVG file, each 900 × 420
/// pixels.
pub fn write_stacked_svg(charts: &[Chart], path: &std::path::Path) -> Result<(), PlotError> {
    let err = |e: String| PlotError {
        path: path.display().to_string(),
        message: e,
    };
    if charts.is_empty() {
        return Err(err("no chart to draw".into()));
    }
    let root = SVGBackend::new(path, (900, 420 * charts.len() as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    for (chart, area) in charts.iter().zip(root.split_evenly((charts.len(), 1))) {
        chart.draw_on(&area).map_err(err)?;
    }
    root.present().map_err(|e| err(e.to_string()))
}

impl Chart {
    /// Writes the chart as an SVG file of 900 × 420 pixels.
    pub fn write_svg(&self, path: &std::path::Path) -> Result<(), PlotError> {
        write_stacked_svg(std::slice::from_ref(self), path)
    }

    fn draw_on<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String> {
        let err = |e: String| e;
        let pts = self.lines.iter().flat_map(|l| l.points.iter());
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for (x, y) in pts.filter(|(x, y)| x.is_finite() && y.is_finite()) {
            x0 = x0.min(*x);
            x1 = x1.max(*x);
            y0 = y0.min(*y);
            y1 = y1.max(*y);
        }
        if x0 > x1 {
            return Err(err("no finite points".into()));
        }
        let pad = ((y1 - y0) * 0.08).max(1e-9);
        let (y0, y1) = (y0 - pad, y1 + pad);
        let x1 = if x1 > x0 { x1 } else { x0 + 1.0 };
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .draw()
            .map_err(|e| err(e.to_string()))?;
        for m in &self.markers {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(*m, y0), (*m, y1)],
                    4,
                    4,
                    BLACK.mix(0.4).stroke_width(1),
                ))
                .map_err(|e| err(e.to_string()))?;
        }
        for (i, line) in self.lines.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            // about 400 points per line: running indicators vary slowly over
            // a window, so the picture is the same and the file stays small
            let step = (line.points.len() / 400).max(1);
            let last = line.points.last().copied().filter(|_| step > 1);
            let pts = line.points.iter().copied().step_by(step).chain(last);
            chart
                .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                .map_err(|e| err(e.to_string()))?
                .label(line.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(e.to_string()))?;
        Ok(())
    }
}
