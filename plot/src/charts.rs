//! The charts, drawn from plain series onto any plotters backend (PNG and
//! SVG share the code through [`crate::plot_both`]).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{FAMILY, color};

/// What a draw function returns.
pub type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A named line.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Legend label.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
}

/// Range of the values, widened a little (and to a unit when flat).
fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    (lo - pad, hi + pad)
}

fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<
        'a,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
) -> DrawResult<DB> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .label_font((FAMILY, 13))
        .draw()
}

/// Loss per epoch, one line per sequence, log y.
pub fn curve<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_desc: &str,
    lines: &[Line],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let all = || lines.iter().flat_map(|l| l.points.iter());
    let (x0, x1) = span(all().map(|p| p.0));
    let lo = all()
        .map(|p| p.1)
        .filter(|v| *v > 0.0)
        .fold(f64::INFINITY, f64::min);
    let hi = all().map(|p| p.1).fold(0.0f64, f64::max);
    let (lo, hi) = if lo.is_finite() && hi > lo {
        (lo * 0.8, hi * 1.25)
    } else {
        (1e-4, 1.0)
    };
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FAMILY, 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, (lo..hi).log_scale())?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc("loss (MSE, model units, log scale)")
        .label_style((FAMILY, 13))
        .axis_desc_style((FAMILY, 15))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()?;
    for (i, l) in lines.iter().enumerate() {
        let c = color(i);
        let pts = l.points.iter().map(|&(x, y)| (x, y.max(lo)));
        chart
            .draw_series(LineSeries::new(pts, c.stroke_width(2)))?
            .label(l.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .label_font((FAMILY, 13))
        .draw()?;
    Ok(())
}

/// One panel of lines over time.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// Y axis description.
    pub y_desc: String,
    /// Lines drawn thin and solid.
    pub lines: Vec<Line>,
    /// Lines drawn thick and light under them, same colour order (the
    /// recording, when `lines` are predictions).
    pub under: Vec<Line>,
}

/// Panels in a grid of `cols` columns, with a common title.
pub fn panels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_desc: &str,
    panels: &[Panel],
    cols: usize,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let root = root.titled(title, (FAMILY, 22))?;
    let cols = cols.max(1).min(panels.len().max(1));
    let rows = panels.len().div_ceil(cols).max(1);
    let areas = root.split_evenly((rows, cols));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let all = || {
            panel
                .lines
                .iter()
                .chain(&panel.under)
                .flat_map(|l| l.points.iter())
        };
        let (x0, x1) = span(all().map(|p| p.0));
        let (y0, y1) = span(all().map(|p| p.1));
        let mut chart = ChartBuilder::on(area)
            .caption(panel.title.as_str(), (FAMILY, 16))
            .margin(8)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(panel.y_desc.as_str())
            .label_style((FAMILY, 11))
            .axis_desc_style((FAMILY, 12))
            .max_light_lines(2)
            .draw()?;
        for (i, l) in panel.under.iter().enumerate() {
            let c = color(i);
            chart.draw_series(LineSeries::new(
                l.points.iter().copied(),
                c.mix(0.35).stroke_width(5),
            ))?;
        }
        // A legend is only readable for a handful of lines.
        let labelled = panel.lines.len() <= 8;
        for (i, l) in panel.lines.iter().enumerate() {
            let c = color(i);
            let s =
                chart.draw_series(LineSeries::new(l.points.iter().copied(), c.stroke_width(1)))?;
            if labelled {
                s.label(l.label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2))
                });
            }
        }
        if labelled && !panel.lines.is_empty() {
            legend(&mut chart)?;
        }
    }
    Ok(())
}

/// One point of a scatter.
#[derive(Debug, Clone, PartialEq)]
pub struct Marked {
    /// Text beside the point.
    pub label: String,
    /// Position.
    pub at: (f64, f64),
    /// Colour class (the verb), index into the legend's classes.
    pub colour: usize,
    /// Marker class (the noun).
    pub marker: usize,
}

/// Points coloured by one class and shaped by another, each labelled; the
/// legend lists both classes. Also draws `paths` (e.g. Cs trajectories)
/// under the points, one colour each, starting at a ring.
#[allow(clippy::too_many_arguments)]
pub fn scatter<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    axes: (&str, &str),
    points: &[Marked],
    colours: &[String],
    markers: &[String],
    paths: &[Line],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let all_x = points
        .iter()
        .map(|p| p.at.0)
        .chain(paths.iter().flat_map(|l| l.points.iter().map(|p| p.0)));
    let all_y = points
        .iter()
        .map(|p| p.at.1)
        .chain(paths.iter().flat_map(|l| l.points.iter().map(|p| p.1)));
    let (x0, x1) = span(all_x);
    let (y0, y1) = span(all_y);
    let (dx, dy) = ((x1 - x0) * 0.1, (y1 - y0) * 0.1);
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FAMILY, 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((x0 - dx)..(x1 + dx), (y0 - dy)..(y1 + dy))?;
    chart
        .configure_mesh()
        .x_desc(axes.0)
        .y_desc(axes.1)
        .label_style((FAMILY, 13))
        .axis_desc_style((FAMILY, 15))
        .draw()?;
    for (i, l) in paths.iter().enumerate() {
        let c = color(i);
        chart
            .draw_series(LineSeries::new(l.points.iter().copied(), c.stroke_width(2)))?
            .label(l.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        if let Some(&start) = l.points.first() {
            chart.draw_series(std::iter::once(Circle::new(start, 7, c.stroke_width(2))))?;
        }
    }
    for (k, name) in colours.iter().enumerate() {
        let c = color(k);
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(format!("verb: {name}"))
            .legend(move |(x, y)| Circle::new((x + 8, y), 5, c.filled()));
    }
    for (k, name) in markers.iter().enumerate() {
        let grey = BLACK.mix(0.7);
        let s = chart.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?;
        let s = s.label(format!("noun: {name}"));
        match k % 3 {
            0 => s.legend(move |(x, y)| Circle::new((x + 8, y), 5, grey.stroke_width(2))),
            1 => s.legend(move |(x, y)| TriangleMarker::new((x + 8, y), 6, grey.stroke_width(2))),
            _ => s.legend(move |(x, y)| Cross::new((x + 8, y), 5, grey.stroke_width(2))),
        };
    }
    for p in points {
        let c = color(p.colour);
        let style = if (p.marker / 3) % 2 == 0 {
            c.filled()
        } else {
            c.stroke_width(2)
        };
        match p.marker % 3 {
            0 => chart.draw_series(std::iter::once(Circle::new(p.at, 7, style)))?,
            1 => chart.draw_series(std::iter::once(TriangleMarker::new(p.at, 9, style)))?,
            _ => chart.draw_series(std::iter::once(Cross::new(p.at, 7, c.stroke_width(3))))?,
        };
        chart.draw_series(std::iter::once(Text::new(
            p.label.clone(),
            p.at,
            (FAMILY, 12).into_font().color(&BLACK.mix(0.8)),
        )))?;
    }
    if !colours.is_empty() || !markers.is_empty() || !paths.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.5))
            .label_font((FAMILY, 13))
            .draw()?;
    }
    Ok(())
}
