//! The charts, drawn from plain series onto any plotters backend (PNG and
//! SVG share the code through [`crate::plot_both`]).

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{FAMILY, color, palette};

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

/// A tick label for an axis spanning `range`: as many decimals as the tick
/// spacing needs, and never `-0`.
pub fn tick(v: f64, range: f64) -> String {
    let step = (range.abs() / 8.0).max(1e-12);
    let decimals = (-step.log10().floor()).clamp(0.0, 8.0) as usize;
    let text = format!("{v:.decimals$}");
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        return text.trim_start_matches('-').to_owned();
    }
    text
}

/// A tick label on an integer axis (steps, epochs): the integer, and
/// nothing between integers.
pub fn integer_tick(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{}", v.round() as i64)
    } else {
        String::new()
    }
}

/// Key points of a log axis from `lo` to `hi`: 1, 2 and 5 times each power
/// of ten inside it, so that every decade is labelled.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mut ticks = Vec::new();
    let mut decade = 10f64.powf(lo.log10().floor());
    while decade <= hi {
        for m in [1.0, 2.0, 5.0] {
            let v = decade * m;
            if v >= lo && v <= hi {
                ticks.push(v);
            }
        }
        decade *= 10.0;
    }
    ticks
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
        .build_cartesian_2d(
            x0..x1,
            (lo..hi).log_scale().with_key_points(log_ticks(lo, hi)),
        )?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc("loss (MSE, model units, log scale)")
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 14))
        .x_label_formatter(&|v| integer_tick(*v))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()?;
    for (i, l) in lines.iter().enumerate() {
        let c = palette(i, lines.len());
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
        .label_font((FAMILY, 12))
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
    for (panel, whole) in panels.iter().zip(areas.iter()) {
        // A legend is only readable for a handful of lines; it goes in a
        // column right of the plot, where it can cover no data.
        let labelled = panel.lines.len() <= 8 && !panel.lines.is_empty();
        let (area, key) = if labelled {
            let widest = panel.lines.iter().map(|l| l.label.chars().count()).max();
            let want = 7 * widest.unwrap_or(0) as i32 + 40;
            let w = whole.dim_in_pixel().0 as i32;
            let (left, right) = whole.split_horizontally(w - want.min(w * 2 / 5));
            (left, Some(right))
        } else {
            (whole.clone(), None)
        };
        let area = &area;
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
            .label_style((FAMILY, 12))
            .axis_desc_style((FAMILY, 12))
            .max_light_lines(2)
            .x_label_formatter(&|v| integer_tick(*v))
            .y_label_formatter(&|v| tick(*v, y1 - y0))
            .draw()?;
        let n = panel.lines.len().max(panel.under.len());
        for (i, l) in panel.under.iter().enumerate() {
            let c = palette(i, n);
            chart.draw_series(LineSeries::new(
                l.points.iter().copied(),
                c.mix(0.35).stroke_width(5),
            ))?;
        }
        for (i, l) in panel.lines.iter().enumerate() {
            let c = palette(i, n);
            chart.draw_series(LineSeries::new(l.points.iter().copied(), c.stroke_width(1)))?;
        }
        if let Some(key) = key {
            side_legend(&key, panel, n)?;
        }
    }
    Ok(())
}

/// The legend of a panel's lines in its own column `key`: a line sample and
/// the label per line, from the top, level with the plot's caption.
fn side_legend<DB: DrawingBackend>(
    key: &DrawingArea<DB, Shift>,
    panel: &Panel,
    n: usize,
) -> DrawResult<DB> {
    let left = Pos::new(HPos::Left, VPos::Center);
    for (i, l) in panel.lines.iter().enumerate() {
        let c = palette(i, n);
        let y = 40 + 16 * i as i32;
        key.draw(&PathElement::new(vec![(6, y), (22, y)], c.stroke_width(2)))?;
        key.draw(&Text::new(
            l.label.as_str(),
            (28, y),
            (FAMILY, 12).into_font().color(&BLACK).pos(left),
        ))?;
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

/// Classes of `paths`: each path's class index, and the classes' names,
/// so paths of one class share a colour and the legend lists classes.
#[derive(Debug, Clone, Copy)]
pub struct PathClasses<'a> {
    /// The class of each path.
    pub of: &'a [usize],
    /// The name of each class.
    pub names: &'a [String],
}

/// Points coloured by one class and shaped by another, each labelled where
/// its label does not overlap one already drawn; the legend lists both
/// classes, each by its name in `colours` and `markers` as given (e.g.
/// `verb: lift`). Also draws `paths` (e.g. Cs trajectories) under the points,
/// starting at a ring: a colour per class when `classes` is given (one
/// legend entry per class), else a colour per path.
#[allow(clippy::too_many_arguments)]
pub fn scatter<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    axes: (&str, &str),
    points: &[Marked],
    colours: &[String],
    markers: &[String],
    paths: &[Line],
    classes: Option<PathClasses<'_>>,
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
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 14))
        .x_label_formatter(&|v| tick(*v, x1 - x0))
        .y_label_formatter(&|v| tick(*v, y1 - y0))
        .draw()?;
    let mut named = vec![false; classes.map_or(0, |c| c.names.len())];
    for (i, l) in paths.iter().enumerate() {
        let (c, label) = match classes {
            Some(k) => {
                let class = k.of.get(i).copied().unwrap_or(0);
                let slot = class.min(named.len() - 1);
                let first = !std::mem::replace(&mut named[slot], true);
                let label = first.then(|| k.names[class.min(k.names.len() - 1)].clone());
                (palette(class, k.names.len()), label)
            }
            None => (palette(i, paths.len()), Some(l.label.clone())),
        };
        let s = chart.draw_series(LineSeries::new(l.points.iter().copied(), c.stroke_width(2)))?;
        if let Some(label) = label {
            s.label(label).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
            });
        }
        if let Some(&start) = l.points.first() {
            chart.draw_series(std::iter::once(Circle::new(start, 7, c.stroke_width(2))))?;
        }
    }
    for (k, name) in colours.iter().enumerate() {
        let c = color(k);
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(name.as_str())
            .legend(move |(x, y)| Circle::new((x + 8, y), 5, c.filled()));
    }
    for (k, name) in markers.iter().enumerate() {
        let grey = BLACK.mix(0.7);
        let s = chart.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?;
        let s = s.label(name.as_str());
        match k % 3 {
            0 => s.legend(move |(x, y)| Circle::new((x + 8, y), 5, grey.stroke_width(2))),
            1 => s.legend(move |(x, y)| TriangleMarker::new((x + 8, y), 6, grey.stroke_width(2))),
            _ => s.legend(move |(x, y)| Cross::new((x + 8, y), 5, grey.stroke_width(2))),
        };
    }
    // Every marker first, so that no label is drawn under a later one.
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
    }
    // Then each label at the first place beside its point (right, left,
    // above, below) where it covers no marker, no label placed before and
    // not the legend; a label with no such place is left out. Boxes are
    // pixels, about 7 px per character at size 12.
    type Box = (i32, i32, i32, i32);
    let apart = |a: &Box, b: &Box| a.2 <= b.0 || b.2 <= a.0 || a.3 <= b.1 || b.3 <= a.1;
    let mut taken: Vec<Box> = points
        .iter()
        .map(|p| {
            let (x, y) = chart.backend_coord(&p.at);
            (x - 10, y - 10, x + 10, y + 10)
        })
        .collect();
    let entries = colours.len()
        + markers.len()
        + usize::from(!paths.is_empty()) * classes.map_or(paths.len(), |c| c.names.len());
    if entries > 0 {
        let widest = colours
            .iter()
            .chain(markers)
            .map(|n| n.chars().count() + 6)
            .chain(paths.iter().map(|l| l.label.chars().count()))
            .max()
            .unwrap_or(0) as i32;
        let ((left, _), (top, _)) = {
            let (xr, yr) = chart.plotting_area().get_pixel_range();
            ((xr.start, xr.end), (yr.start, yr.end))
        };
        taken.push((
            left,
            top,
            left + 60 + 7 * widest,
            top + 20 + 20 * entries as i32,
        ));
    }
    for p in points {
        let (px, py) = chart.backend_coord(&p.at);
        let (w, h) = (7 * p.label.chars().count() as i32, 14);
        let offsets = [
            (11, -h / 2),
            (-11 - w, -h / 2),
            (-w / 2, -11 - h),
            (-w / 2, 11),
        ];
        let spot = offsets.iter().find(|(dx, dy)| {
            let b = (px + dx, py + dy, px + dx + w, py + dy + h);
            taken.iter().all(|t| apart(&b, t))
        });
        let Some(&(dx, dy)) = spot else {
            continue;
        };
        taken.push((px + dx, py + dy, px + dx + w, py + dy + h));
        chart.draw_series(std::iter::once(
            EmptyElement::at(p.at)
                + Text::new(
                    p.label.clone(),
                    (dx, dy),
                    (FAMILY, 12).into_font().color(&BLACK.mix(0.8)),
                ),
        ))?;
    }
    if !colours.is_empty() || !markers.is_empty() || !paths.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.5))
            .label_font((FAMILY, 12))
            .draw()?;
    }
    Ok(())
}
