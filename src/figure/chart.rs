//! A figure as data (panels of series, one legend, a caption) and its one drawing, with
//! plotters' SVG backend.
//!
//! Figures are described, then drawn, so that every figure gets the same layout from
//! [`super::style`]: the legend in a strip of its own under the panels (never on the
//! data), the caption under it, the axes' ticks in the style's numbers. Plotters draws
//! the axes, series and text; the layout round them is ours.

use super::style::{self, Dash, Shape, Sizes, Stroke};
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::{CoordTranslate, Shift};
use plotters::element::{DashedPathElement, DottedPathElement};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// What a series is drawn as.
#[derive(Debug, Clone, PartialEq)]
pub enum Mark {
    /// A line through the points, in this stroke.
    Line(Stroke),
    /// A line with a filled marker at each point: measured points, not a curve.
    MarkedLine {
        /// The line's colour and dash.
        stroke: Stroke,
        /// The marker at each point.
        shape: Shape,
    },
    /// A marker at each point; hollow for the paper's figures, filled for ours.
    Points {
        /// The marker.
        shape: Shape,
        /// Its colour.
        colour: RGBColor,
        /// Drawn as an outline (the paper's) rather than filled (ours).
        hollow: bool,
    },
    /// Values above the panel's y range (runs that lost the track): triangles on the top
    /// edge at their x; their y is not drawn.
    Clipped(RGBColor),
    /// Small squares: the obstacle map's cells.
    Cells(RGBColor),
    /// Closed outlines, black: walls and boxes.
    Outline,
}

/// One series; in the legend when it has a name (one entry per name in a figure).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend's entry, if it has one.
    pub name: Option<String>,
    /// How it is drawn.
    pub mark: Mark,
    /// Its (x, y) points, in the panel's units.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A named line through `points`, drawn in `stroke`.
    pub fn line(name: impl Into<String>, stroke: Stroke, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: Some(name.into()),
            mark: Mark::Line(stroke),
            points,
        }
    }
}

/// A filled band between `lo` and `hi` at each x, under the series: (x, lo, hi).
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Its fill colour.
    pub colour: RGBColor,
    /// (x, lo, hi) at each x, in the panel's units.
    pub points: Vec<(f64, f64, f64)>,
}

/// How a panel's y axis is fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum YAxis {
    /// Round the data.
    Fit,
    /// From 0 up: magnitudes (errors, torques' size), read against a true zero.
    FromZero,
    /// Logarithmic, round the data's positive values.
    Log,
}

/// One panel of a figure: its axes, series and bands.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Its title over the plot, if any.
    pub title: Option<String>,
    /// The x axis' label, with its unit.
    pub x_label: String,
    /// The y axis' label, with its unit.
    pub y_label: String,
    /// The series, drawn in order.
    pub series: Vec<Series>,
    /// The bands, drawn under the series.
    pub bands: Vec<Band>,
    /// How the y axis is fitted.
    pub y_axis: YAxis,
    /// One metre is as long across as up (the xy figure).
    pub equal_axes: bool,
}

impl Panel {
    /// An empty panel with these axis labels, its y axis fitted round the data.
    pub fn new(x_label: &str, y_label: &str) -> Self {
        Self {
            title: None,
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            bands: Vec::new(),
            y_axis: YAxis::Fit,
            equal_axes: false,
        }
    }
}

/// A figure: panels in a grid, one legend under them, a caption.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Its title, over the panels (none if empty).
    pub title: String,
    /// Width in SVG px; every size follows from it.
    pub width: u32,
    /// Height of one panel, px.
    pub panel_height: u32,
    /// Panels per row of the grid (0 counts as 1).
    pub columns: usize,
    /// The panels, row by row.
    pub panels: Vec<Panel>,
    /// Caption lines (each wrapped to the width).
    pub caption: Vec<String>,
}

/// The width of `text` at `px`, a little over DejaVu Sans' mean advance (about 0.55 em
/// for words), so that what is laid out by it never overlaps.
fn text_width(text: &str, px: f64) -> f64 {
    text.chars().count() as f64 * 0.57 * px
}

/// The width of a number of `digits` characters: DejaVu Sans' digits are 0.636 em.
fn digits_width(digits: usize, px: f64) -> f64 {
    digits as f64 * 0.64 * px
}

/// `text` broken into lines of at most `width` px.
fn wrap(text: &str, px: f64, width: f64) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if text_width(&candidate, px) > width && !line.is_empty() {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        } else {
            line = candidate;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

fn font(px: f64) -> TextStyle<'static> {
    (style::FONT, style::plotters_font_size(px))
        .into_font()
        .color(&BLACK)
}

/// The legend's entries: each named series once; ours (lines) first, then the runs
/// clipped, then the paper's markers and the rest, each group in order of appearance.
fn legend_entries(fig: &Figure) -> Vec<(&str, &Mark)> {
    let mut out: Vec<(&str, &Mark)> = Vec::new();
    for s in fig.panels.iter().flat_map(|p| &p.series) {
        if let Some(name) = &s.name {
            if !out.iter().any(|(n, _)| n == name) {
                out.push((name, &s.mark));
            }
        }
    }
    let rank = |m: &Mark| match m {
        Mark::Line(_) | Mark::MarkedLine { .. } => 0,
        Mark::Clipped(_) => 1,
        Mark::Points { .. } => 2,
        _ => 3,
    };
    out.sort_by_key(|(_, m)| rank(m));
    out
}

/// The legend as a grid: rows of (x offset, entry), every column as wide as the widest
/// entry, so that entries line up.
fn legend_rows<'a>(
    entries: &[(&'a str, &'a Mark)],
    sizes: &Sizes,
    width: f64,
) -> Vec<Vec<(f64, &'a str, &'a Mark)>> {
    let sample = 3.0 * sizes.text_px;
    let column = entries
        .iter()
        .map(|(name, _)| sample + 0.5 * sizes.text_px + text_width(name, sizes.text_px))
        .fold(0.0, f64::max)
        + 1.5 * sizes.text_px;
    // The last column needs no gap after it.
    let per_row = (((width + 1.5 * sizes.text_px) / column).floor() as usize).max(1);
    entries
        .chunks(per_row)
        .map(|row| {
            row.iter()
                .enumerate()
                .map(|(k, &(name, mark))| (k as f64 * column, name, mark))
                .collect()
        })
        .collect()
}

type Error = String;

fn err(e: impl std::fmt::Display) -> Error {
    e.to_string()
}

/// Draws `fig` as SVG text.
pub fn svg(fig: &Figure) -> Result<String, Error> {
    let sizes = Sizes::for_width(fig.width);
    let width = f64::from(fig.width);
    let margin = f64::from(sizes.margin_px);
    let inner = width - 2.0 * margin;
    let entries = legend_entries(fig);
    let rows = legend_rows(&entries, &sizes, inner);
    let row_h = (sizes.text_px * 1.7).ceil();
    let caption: Vec<String> = fig
        .caption
        .iter()
        .flat_map(|c| wrap(c, sizes.text_px, inner))
        .collect();
    let caption_h = (sizes.text_px * 1.4).ceil();
    let title_h = if fig.title.is_empty() {
        margin
    } else {
        (sizes.title_px * 2.0).ceil()
    };
    let columns = fig.columns.max(1);
    let grid_rows = fig.panels.len().div_ceil(columns).max(1);
    let grid_h = f64::from(fig.panel_height) * grid_rows as f64;
    let legend_h = rows.len() as f64 * row_h + if rows.is_empty() { 0.0 } else { margin };
    let caption_block = caption.len() as f64 * caption_h + margin;
    let height = (title_h + grid_h + legend_h + caption_block).ceil() as u32;

    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (fig.width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (title_area, rest) = root.split_vertically(title_h as u32);
        if !fig.title.is_empty() {
            title_area
                .draw(&Text::new(
                    fig.title.clone(),
                    ((width / 2.0) as i32, (title_h / 2.0) as i32),
                    font(sizes.title_px).pos(Pos::new(HPos::Center, VPos::Center)),
                ))
                .map_err(err)?;
        }
        let (grid, bottom) = rest.split_vertically(grid_h as u32);
        let panel_w = width / columns as f64 - 2.0 * margin;
        let title_lines = fig
            .panels
            .iter()
            .filter_map(|p| p.title.as_ref())
            .map(|t| wrap(t, sizes.text_px, panel_w).len())
            .max()
            .unwrap_or(0);
        let mut column_y_area = vec![0.0_f64; columns];
        for (k, p) in fig.panels.iter().enumerate() {
            column_y_area[k % columns] = column_y_area[k % columns].max(y_area_of(p, &sizes));
        }
        for (k, (area, panel)) in grid
            .split_evenly((grid_rows, columns))
            .iter()
            .zip(&fig.panels)
            .enumerate()
        {
            let layout = PanelLayout {
                y_area: column_y_area[k % columns],
                title_lines,
            };
            draw_panel(area, panel, &sizes, &layout)?;
        }
        let (legend, caption_area) = bottom.split_vertically(legend_h as u32);
        for (k, row) in rows.iter().enumerate() {
            let y = (k as f64 + 0.5) * row_h;
            for &(x, name, mark) in row {
                draw_legend_entry(&legend, margin + x, y, name, mark, &sizes)?;
            }
        }
        for (k, line) in caption.iter().enumerate() {
            caption_area
                .draw(&Text::new(
                    line.clone(),
                    (margin as i32, ((k as f64 + 0.5) * caption_h) as i32),
                    font(sizes.text_px).pos(Pos::new(HPos::Left, VPos::Center)),
                ))
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(text)
}

/// The x and y ranges of a panel's data, widened as its axes ask.
fn ranges(panel: &Panel, plot_px: (f64, f64)) -> ((f64, f64), (f64, f64)) {
    let mut xs = (f64::INFINITY, f64::NEG_INFINITY);
    let mut ys = (f64::INFINITY, f64::NEG_INFINITY);
    let mut take = |x: f64, y: Option<f64>| {
        if x.is_finite() {
            xs = (xs.0.min(x), xs.1.max(x));
        }
        if let Some(y) = y.filter(|y| y.is_finite() && (panel.y_axis != YAxis::Log || *y > 0.0)) {
            ys = (ys.0.min(y), ys.1.max(y));
        }
    };
    for s in &panel.series {
        let clipped = matches!(s.mark, Mark::Clipped(_));
        for &(x, y) in &s.points {
            take(x, (!clipped).then_some(y));
        }
    }
    for b in &panel.bands {
        for &(x, lo, hi) in &b.points {
            take(x, Some(lo));
            take(x, Some(hi));
        }
    }
    if !xs.0.is_finite() {
        xs = (0.0, 1.0);
    }
    if !ys.0.is_finite() {
        ys = if panel.y_axis == YAxis::Log {
            (1.0, 10.0)
        } else {
            (0.0, 1.0)
        };
    }
    // A flat series still gets an axis a thousandth of its size wide, so that its ticks
    // differ ("0.885067" five times is no axis).
    let widen = |(a, b): (f64, f64)| {
        let least = 1e-3 * a.abs().max(b.abs()).max(1.0);
        if b - a >= least {
            (a, b)
        } else {
            let mid = (a + b) / 2.0;
            (mid - least / 2.0, mid + least / 2.0)
        }
    };
    let pad = |(a, b): (f64, f64), f: f64| {
        let (a, b) = widen((a, b));
        let d = (b - a) * f;
        (a - d, b + d)
    };
    let x = pad(xs, 0.04);
    let y = match panel.y_axis {
        YAxis::Fit => pad(ys, 0.05),
        YAxis::FromZero => (0.0_f64.min(ys.0), pad(ys, 0.08).1),
        // Down to the decade below the data, so that the lowest labelled tick is on it
        // (plotters labels a log axis from its first power of ten).
        YAxis::Log => (10f64.powf((ys.0 / 1.3).log10().floor()), ys.1 * 1.3),
    };
    if !panel.equal_axes {
        return (x, y);
    }
    // Equal axes: both ranges at the larger of their metres per pixel, centred.
    let (w, h) = plot_px;
    let per_px = ((x.1 - x.0) / w).max((y.1 - y.0) / h);
    let (cx, cy) = ((x.0 + x.1) / 2.0, (y.0 + y.1) / 2.0);
    (
        (cx - per_px * w / 2.0, cx + per_px * w / 2.0),
        (cy - per_px * h / 2.0, cy + per_px * h / 2.0),
    )
}

/// Room for a panel's y tick labels and its rotated axis label, px: the longest tick of
/// a rough y range.
fn y_area_of(panel: &Panel, sizes: &Sizes) -> f64 {
    let digits = if panel.y_axis == YAxis::Log {
        // A log axis's ticks run over decades: "0.0001", "1e−5", "1000".
        6
    } else {
        let y = ranges(panel, (1.0, 1.0)).1;
        let step = (y.1 - y.0) / 6.0;
        [y.0, y.1, (y.0 + y.1) / 2.0, y.1 - (y.1 - y.0) / 7.0]
            .iter()
            .map(|v| style::tick_on(round_to(*v, step), step).chars().count())
            .max()
            .unwrap_or(1)
            .max(1)
    };
    digits_width(digits, sizes.text_px) + sizes.label_px * 2.2
}

/// What the panels of a figure share, so that they line up: the y label room of their
/// column, the height of the tallest title.
struct PanelLayout {
    y_area: f64,
    title_lines: usize,
}

fn draw_panel(
    area: &DrawingArea<SVGBackend, Shift>,
    panel: &Panel,
    sizes: &Sizes,
    layout: &PanelLayout,
) -> Result<(), Error> {
    let (w, _) = area.dim_in_pixel();
    let margin = f64::from(sizes.margin_px);
    let line_h = sizes.text_px * 1.4;
    let title_h =
        layout.title_lines as f64 * line_h + if layout.title_lines > 0 { margin } else { 0.0 };
    let (title_area, area) = area.split_vertically(title_h as u32);
    // Titles at the tick labels' size, wrapped to the panel, centred.
    if let Some(title) = &panel.title {
        for (k, line) in wrap(title, sizes.text_px, f64::from(w) - 2.0 * margin)
            .iter()
            .enumerate()
        {
            title_area
                .draw(&Text::new(
                    line.clone(),
                    (
                        (f64::from(w) / 2.0) as i32,
                        (margin + (k as f64 + 0.5) * line_h) as i32,
                    ),
                    font(sizes.text_px).pos(Pos::new(HPos::Center, VPos::Center)),
                ))
                .map_err(err)?;
        }
    }
    let (w, h) = area.dim_in_pixel();
    let x_area = sizes.text_px * 1.6 + sizes.label_px * 1.8;
    let y_area = layout.y_area;
    let plot_px = (
        f64::from(w) - y_area - 2.0 * margin,
        f64::from(h) - x_area - 2.0 * margin,
    );
    let ((x0, x1), (y0, y1)) = ranges(panel, (plot_px.0.max(1.0), plot_px.1.max(1.0)));
    let mut builder = ChartBuilder::on(&area);
    builder
        .margin(sizes.margin_px)
        .x_label_area_size(x_area as u32)
        .y_label_area_size(y_area as u32);
    let steps = ((x1 - x0) / 6.0, (y1 - y0) / 6.0);
    match panel.y_axis {
        YAxis::Log => {
            let chart = builder
                .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                .map_err(err)?;
            fill_panel(chart, panel, sizes, y1, steps)
        }
        _ => {
            let chart = builder.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?;
            fill_panel(chart, panel, sizes, y1, steps)
        }
    }
}

/// `v` rounded to a step's first digit, as a tick would be.
fn round_to(v: f64, step: f64) -> f64 {
    if step <= 0.0 || !step.is_finite() {
        return v;
    }
    let unit = 10f64.powf(step.log10().floor());
    (v / unit).round() * unit
}

type PanelChart<'a, 'b, Y> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, Y>>;

fn fill_panel<Y>(
    mut chart: PanelChart<'_, '_, Y>,
    panel: &Panel,
    sizes: &Sizes,
    y_top: f64,
    (x_step, y_step): (f64, f64),
) -> Result<(), Error>
where
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let text = font(sizes.text_px);
    let label = font(sizes.label_px);
    chart
        .configure_mesh()
        .x_desc(panel.x_label.clone())
        .y_desc(panel.y_label.clone())
        .label_style(text)
        .axis_desc_style(label)
        .x_labels(6)
        // plotters' log axis keeps only the decades it is given labels for.
        .y_labels(if panel.y_axis == YAxis::Log { 24 } else { 6 })
        .x_label_formatter(&|v| style::tick_on(*v, x_step))
        .y_label_formatter(&|v| {
            if panel.y_axis == YAxis::Log {
                if style::one_two_five(*v) {
                    style::tick(*v)
                } else {
                    String::new()
                }
            } else {
                style::tick_on(*v, y_step)
            }
        })
        .bold_line_style(style::LIGHT_GREY.stroke_width(1))
        .light_line_style(TRANSPARENT)
        .axis_style(BLACK.stroke_width(1))
        .draw()
        .map_err(err)?;
    let lw = sizes.line_px;
    let r = sizes.marker_px;
    for b in &panel.bands {
        let mut outline: Vec<(f64, f64)> = b.points.iter().map(|&(x, _, hi)| (x, hi)).collect();
        outline.extend(b.points.iter().rev().map(|&(x, lo, _)| (x, lo)));
        chart
            .draw_series(std::iter::once(Polygon::new(
                outline,
                b.colour.mix(0.22).filled(),
            )))
            .map_err(err)?;
    }
    // Outlines and map cells under the lines, lines under the markers.
    let order = |m: &Mark| match m {
        Mark::Cells(_) | Mark::Outline => 0,
        Mark::Line(_) | Mark::MarkedLine { .. } => 1,
        _ => 2,
    };
    for pass in 0..3 {
        for s in panel.series.iter().filter(|s| order(&s.mark) == pass) {
            let area = chart.plotting_area();
            let pts = s.points.iter().copied();
            match &s.mark {
                Mark::Line(stroke) => {
                    let r = chart.x_range();
                    let thinned = thin(&s.points, ((r.start, r.end), area.dim_in_pixel().0));
                    draw_stroke(area, thinned.to_vec(), *stroke, lw)?
                }
                Mark::MarkedLine { stroke, shape } => {
                    draw_stroke(area, pts.clone().collect(), *stroke, lw)?;
                    draw_markers(area, pts, *shape, r, (stroke.colour, false, lw))?;
                }
                Mark::Points {
                    shape,
                    colour,
                    hollow,
                } => draw_markers(area, pts, *shape, r, (*colour, *hollow, lw))?,
                Mark::Clipped(colour) => {
                    let at_top = s.points.iter().map(|&(x, _)| (x, y_top));
                    draw_markers(area, at_top, Shape::Triangle, r, (*colour, false, lw))?;
                }
                Mark::Cells(colour) => {
                    let h = (lw / 2).max(1) as i32;
                    chart
                        .draw_series(pts.map(|c| {
                            EmptyElement::at(c)
                                + Rectangle::new([(-h, -h), (h, h)], colour.filled())
                        }))
                        .map_err(err)?;
                }
                Mark::Outline => {
                    chart
                        .draw_series(LineSeries::new(pts, BLACK.stroke_width(lw)))
                        .map_err(err)?;
                }
            }
        }
    }
    // A frame round the data, so a panel reads as a box in print.
    let (xr, yr) = (chart.x_range(), chart.y_range());
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(xr.start, yr.start), (xr.end, yr.end)],
            BLACK.stroke_width(1),
        )))
        .map_err(err)?;
    Ok(())
}

/// A time series thinned to what `px` pixel columns over `x` can show: in each column,
/// the first, lowest, highest and last point, in their order. The line drawn is the same
/// to the pixel (every column keeps its extremes and its ends), and a run of hours no
/// longer writes a line of millions of points. Left as it is when x goes backwards (a
/// path) or there are at most four points a column.
fn thin(
    points: &[(f64, f64)],
    ((x0, x1), px): ((f64, f64), u32),
) -> std::borrow::Cow<'_, [(f64, f64)]> {
    use std::borrow::Cow;
    let columns = px.max(1) as usize;
    let ordered = points.windows(2).all(|w| w[0].0 <= w[1].0);
    let span = x1 - x0;
    if points.len() <= 4 * columns || !ordered || !(span.is_finite() && span > 0.0) {
        return Cow::Borrowed(points);
    }
    let column = |x: f64| {
        (((x - x0) / (x1 - x0) * columns as f64).floor().max(0.0) as usize).min(columns - 1)
    };
    let mut out = Vec::with_capacity(4 * columns);
    let mut start = 0;
    while start < points.len() {
        let c = column(points[start].0);
        let mut end = start;
        while end + 1 < points.len() && column(points[end + 1].0) == c {
            end += 1;
        }
        let bucket = &points[start..=end];
        let lowest = (0..bucket.len())
            .min_by(|&a, &b| bucket[a].1.total_cmp(&bucket[b].1))
            .unwrap_or(0);
        let highest = (0..bucket.len())
            .max_by(|&a, &b| bucket[a].1.total_cmp(&bucket[b].1))
            .unwrap_or(0);
        let mut keep = [0, lowest, highest, bucket.len() - 1];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(bucket[k]);
                last = k;
            }
        }
        start = end + 1;
    }
    Cow::Owned(out)
}

/// A line through `pts` in `stroke`'s dash, on a panel's plotting area (data
/// coordinates) or on the legend (pixels): one drawing for both, so that a legend's
/// sample is the line it names.
fn draw_stroke<CT: CoordTranslate>(
    area: &DrawingArea<SVGBackend, CT>,
    pts: Vec<CT::From>,
    stroke: Stroke,
    lw: u32,
) -> Result<(), Error>
where
    CT::From: Clone + 'static,
{
    let st = stroke.colour.stroke_width(lw);
    match stroke.dash {
        Dash::Solid => area.draw(&PathElement::new(pts, st)),
        Dash::Dashed => area.draw(&DashedPathElement::new(pts, 5 * lw, 3 * lw, st)),
        Dash::Dotted => {
            let colour = stroke.colour;
            area.draw(&DottedPathElement::new(pts, 0, 3 * lw, move |c| {
                Circle::new(c, lw, colour.filled())
            }))
        }
    }
    .map_err(err)
}

/// A marker at each of `pts`, on a panel's plotting area or on the legend.
fn draw_markers<CT: CoordTranslate>(
    area: &DrawingArea<SVGBackend, CT>,
    pts: impl Iterator<Item = CT::From>,
    shape: Shape,
    r: u32,
    (colour, hollow, lw): (RGBColor, bool, u32),
) -> Result<(), Error>
where
    CT::From: Clone + 'static,
{
    let (r, st) = (r as i32, marker_style(colour, hollow, lw));
    let corners = corners(shape, r);
    for at in pts {
        match &corners {
            None => area.draw(&(EmptyElement::at(at) + Circle::new((0, 0), r, st))),
            Some(k) if hollow => {
                area.draw(&(EmptyElement::at(at) + PathElement::new(closed(k), st)))
            }
            Some(k) => area.draw(&(EmptyElement::at(at) + Polygon::new(k.clone(), st))),
        }
        .map_err(err)?;
    }
    Ok(())
}

/// A marker, filled or hollow (its outline only). Plotters' own triangle always fills
/// and a path never does, so every shape but the circle is drawn from its corners: as a
/// polygon when filled, a closed path when hollow.
fn marker_style(colour: RGBColor, hollow: bool, lw: u32) -> ShapeStyle {
    if hollow {
        colour.stroke_width(lw)
    } else {
        colour.filled()
    }
}

/// A marker's corners round its centre, px; `None` for the circle.
fn corners(shape: Shape, r: i32) -> Option<Vec<(i32, i32)>> {
    match shape {
        Shape::Circle => None,
        Shape::Square => Some(vec![(-r, -r), (r, -r), (r, r), (-r, r)]),
        Shape::Triangle => {
            let t = f64::from(r + 2);
            let (dx, dy) = ((t * 0.87).round() as i32, (t * 0.5).round() as i32);
            Some(vec![(0, -(t as i32)), (dx, dy), (-dx, dy)])
        }
        Shape::Diamond => {
            let d = r + 2;
            Some(vec![(0, -d), (d, 0), (0, d), (-d, 0)])
        }
    }
}

fn closed(corners: &[(i32, i32)]) -> Vec<(i32, i32)> {
    let mut out = corners.to_vec();
    out.extend(corners.first().copied());
    out
}

fn draw_legend_entry(
    area: &DrawingArea<SVGBackend, Shift>,
    x: f64,
    y: f64,
    name: &str,
    mark: &Mark,
    sizes: &Sizes,
) -> Result<(), Error> {
    let sample = 3.0 * sizes.text_px;
    let (x0, x1, yc) = (x as i32, (x + sample) as i32, y as i32);
    let mid = ((x + sample / 2.0) as i32, yc);
    let lw = sizes.line_px;
    let r = sizes.marker_px;
    let line = vec![(x0, yc), (x1, yc)];
    let (stroke, shape) = match mark {
        Mark::Line(stroke) => (Some(*stroke), None),
        Mark::MarkedLine { stroke, shape } => (Some(*stroke), Some((*shape, stroke.colour, false))),
        Mark::Points {
            shape,
            colour,
            hollow,
        } => (None, Some((*shape, *colour, *hollow))),
        _ => (None, None),
    };
    if let Some(stroke) = stroke {
        draw_stroke(area, line.clone(), stroke, lw)?;
    }
    if let Some((shape, colour, hollow)) = shape {
        draw_markers(area, std::iter::once(mid), shape, r, (colour, hollow, lw))?;
    }
    if let Mark::Clipped(colour) = mark {
        draw_markers(
            area,
            std::iter::once(mid),
            Shape::Triangle,
            r,
            (*colour, false, lw),
        )?;
    }
    match mark {
        Mark::Cells(colour) => area.draw(&Rectangle::new(
            [
                (mid.0 - lw as i32, mid.1 - lw as i32),
                (mid.0 + lw as i32, mid.1 + lw as i32),
            ],
            colour.filled(),
        )),
        Mark::Outline => area.draw(&PathElement::new(line, BLACK.stroke_width(lw))),
        _ => Ok(()),
    }
    .map_err(err)?;
    area.draw(&Text::new(
        name.to_string(),
        ((x + sample + 0.5 * sizes.text_px) as i32, yc),
        font(sizes.text_px).pos(Pos::new(HPos::Left, VPos::Center)),
    ))
    .map_err(err)
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapped_lines_fit_the_width() {
        let text = "kx = 0.9, ky = 0.9, kθ = 0.9; To = 0.1 s and 0.05 s; the band is min to max over seeds";
        let lines = wrap(text, 16.0, 300.0);
        assert!(lines.len() > 1);
        assert_eq!(lines.join(" "), text);
        for l in &lines {
            assert!(text_width(l, 16.0) <= 300.0 || !l.contains(' '), "{l}");
        }
    }

    #[test]
    fn a_thinned_series_keeps_each_columns_ends_and_extremes() {
        let points: Vec<(f64, f64)> = (0..100_000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                (t, (t * 7.0).sin() + if k == 51_234 { 5.0 } else { 0.0 })
            })
            .collect();
        let thinned = thin(&points, ((0.0, 100.0), 500));
        assert!(thinned.len() <= 4 * 500, "{}", thinned.len());
        assert_eq!(thinned.first(), points.first());
        assert_eq!(thinned.last(), points.last());
        // The one spike survives, and the extremes per column are the originals'.
        assert!(thinned.iter().any(|p| p.1 > 4.0));
        for c in 0..500 {
            // Columns as `thin` cuts them.
            let column = |v: &[(f64, f64)]| {
                v.iter()
                    .filter(|p| ((p.0 / 100.0 * 500.0).floor() as usize).min(499) == c)
                    .map(|p| p.1)
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
                        (lo.min(y), hi.max(y))
                    })
            };
            assert_eq!(column(&thinned), column(&points), "column {c}");
        }
        assert!(thinned.windows(2).all(|w| w[0].0 <= w[1].0));
        // A path (x going back) and a short series are drawn as they are.
        let path = vec![(0.0, 0.0), (1.0, 1.0), (0.5, 2.0)];
        assert_eq!(thin(&path, ((0.0, 1.0), 1)).len(), 3);
        assert_eq!(thin(&points[..100], ((0.0, 1.0), 500)).len(), 100);
    }

    #[test]
    fn a_log_axis_ignores_values_it_cannot_draw() {
        let mut p = Panel::new("x", "y");
        p.y_axis = YAxis::Log;
        p.series.push(Series::line(
            "a",
            style::TRUTH,
            vec![(0.0, 0.0), (1.0, 10.0), (2.0, 100.0)],
        ));
        let (_, (y0, y1)) = ranges(&p, (1.0, 1.0));
        assert!(y0 > 0.0 && y0 < 10.0 && y1 > 100.0, "{y0} {y1}");
    }

    #[test]
    fn clipped_points_do_not_stretch_the_axis() {
        let mut p = Panel::new("x", "y");
        p.y_axis = YAxis::FromZero;
        p.series.push(Series::line(
            "kept",
            style::TRUTH,
            vec![(0.0, 10.0), (1.0, 50.0)],
        ));
        p.series.push(Series {
            name: Some("lost".into()),
            mark: Mark::Clipped(BLACK),
            points: vec![(1.0, 5000.0)],
        });
        let (_, (y0, y1)) = ranges(&p, (1.0, 1.0));
        assert_eq!(y0, 0.0);
        assert!(y1 > 50.0 && y1 < 60.0, "{y1}");
    }
}
