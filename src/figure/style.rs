//! The one figure style: every figure tracksim draws takes its sizes, colours, line styles
//! and number formats from here, so that a figure reads the same in a paper, in greyscale
//! and on screen.
//!
//! - **Text** is sized from the figure's width: a figure printed at a paper's full text
//!   width (7 in) must have text of at least 8 pt, that is at least 1/63 of its width
//!   (7 in = 504 pt = 63 × 8 pt). [`Sizes::for_width`] keeps every text above that.
//! - **Colours** are Okabe & Ito's colour-blind-safe palette ("Color Universal Design",
//!   2008), and every series also differs in line style or marker, so that it still
//!   reads in greyscale: truth solid, odometry dashed, reference dotted.
//! - **Numbers** on ticks carry no spurious decimals ("5000", not "5000.0"), and negative
//!   ones a true minus sign.

use plotters::style::RGBColor;

/// The font every figure names. It is shipped in the crate (`assets/fonts`), so the PNG
/// and PDF are drawn with it on every machine; a browser without it falls back to its
/// own sans-serif.
pub const FONT: &str = "DejaVu Sans, sans-serif";

/// Okabe & Ito's palette, in their order (black first).
pub mod okabe_ito {
    use plotters::style::RGBColor;
    /// Black, #000000: the reference.
    pub const BLACK: RGBColor = RGBColor(0, 0, 0);
    /// Orange, #E69F00.
    pub const ORANGE: RGBColor = RGBColor(230, 159, 0);
    /// Sky blue, #56B4E9.
    pub const SKY_BLUE: RGBColor = RGBColor(86, 180, 233);
    /// Bluish green, #009E73.
    pub const BLUISH_GREEN: RGBColor = RGBColor(0, 158, 115);
    /// Yellow, #F0E442 (too light on white for a thin line).
    pub const YELLOW: RGBColor = RGBColor(240, 228, 66);
    /// Blue, #0072B2: the truth.
    pub const BLUE: RGBColor = RGBColor(0, 114, 178);
    /// Vermillion, #D55E00: odometry.
    pub const VERMILLION: RGBColor = RGBColor(213, 94, 0);
    /// Reddish purple, #CC79A7.
    pub const REDDISH_PURPLE: RGBColor = RGBColor(204, 121, 167);
}

/// Series colours in the order figures use them. Yellow is left out: on white it is
/// too light for a thin line.
pub const SERIES: [RGBColor; 6] = [
    okabe_ito::BLUE,
    okabe_ito::VERMILLION,
    okabe_ito::BLUISH_GREEN,
    okabe_ito::REDDISH_PURPLE,
    okabe_ito::ORANGE,
    okabe_ito::SKY_BLUE,
];

/// The n-th series colour.
pub fn series_colour(n: usize) -> RGBColor {
    SERIES[n % SERIES.len()]
}

/// Grey of the obstacle map's cells.
pub const GREY: RGBColor = RGBColor(150, 150, 150);
/// Light grey of the panels' grid lines.
pub const LIGHT_GREY: RGBColor = RGBColor(225, 225, 225);

/// How a line is drawn, besides its colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    /// An unbroken line.
    Solid,
    /// A dashed line.
    Dashed,
    /// A dotted line.
    Dotted,
}

impl Dash {
    /// The n-th line style, for series that have no role of their own.
    pub fn nth(n: usize) -> Dash {
        [Dash::Solid, Dash::Dashed, Dash::Dotted][n % 3]
    }
}

/// A line: colour and dash.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stroke {
    /// The line's colour.
    pub colour: RGBColor,
    /// Its dash.
    pub dash: Dash,
}

impl Stroke {
    /// A line of `colour` drawn `dash`.
    pub const fn new(colour: RGBColor, dash: Dash) -> Self {
        Self { colour, dash }
    }
    /// The n-th series without a role: colour and dash both change, so neighbours differ
    /// in greyscale too.
    pub fn nth(n: usize) -> Self {
        // The dash steps once more every round of the palette, so that the first 18
        // series all differ.
        Self::new(series_colour(n), Dash::nth(n + n / SERIES.len()))
    }
}

/// The pose the robot really had: solid.
pub const TRUTH: Stroke = Stroke::new(okabe_ito::BLUE, Dash::Solid);
/// The pose the robot believed (odometry, the tracker's pose): dashed, over the truth.
pub const ODOMETRY: Stroke = Stroke::new(okabe_ito::VERMILLION, Dash::Dashed);
/// What the robot was asked to follow: dotted.
pub const REFERENCE: Stroke = Stroke::new(okabe_ito::BLACK, Dash::Dotted);

/// Marker shapes; filled ones are ours, hollow ones the paper's. The triangle is kept
/// for runs that lost the track (drawn on a panel's top edge).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A circle.
    Circle,
    /// A square.
    Square,
    /// A diamond (a square on its corner).
    Diamond,
    /// An upward triangle: runs that lost the track.
    Triangle,
}

impl Shape {
    /// The n-th marker of a series: never the lost runs' triangle.
    pub fn nth(n: usize) -> Shape {
        [Shape::Circle, Shape::Square, Shape::Diamond][n % 3]
    }
}

/// Sizes of one figure, in SVG px, all from its width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sizes {
    /// The figure's width, px.
    pub width: u32,
    /// Tick labels, legend and caption: the smallest text, just above width / 63.
    pub text_px: f64,
    /// Axis labels and panel titles.
    pub label_px: f64,
    /// The figure's title.
    pub title_px: f64,
    /// Width of the series' lines, px.
    pub line_px: u32,
    /// Half the size of a marker (a circle's radius), px.
    pub marker_px: u32,
    /// Margin round each panel and the figure's blocks, px.
    pub margin_px: u32,
}

/// The smallest text a figure may have, as a fraction of its width: 8 pt at 7 in.
pub const MIN_TEXT_OF_WIDTH: f64 = 1.0 / 63.0;

impl Sizes {
    /// The sizes of a figure `width` px wide, its smallest text above [`MIN_TEXT_OF_WIDTH`]
    /// of it.
    pub fn for_width(width: u32) -> Self {
        let w = f64::from(width);
        // A tenth above the floor, so rounding never takes a text below it.
        let text_px = (w * MIN_TEXT_OF_WIDTH * 1.1).ceil();
        Self {
            width,
            text_px,
            label_px: (text_px * 1.15).ceil(),
            title_px: (text_px * 1.3).ceil(),
            line_px: ((w / 400.0).round() as u32).max(2),
            marker_px: (text_px * 0.4).round().max(4.0) as u32,
            margin_px: (text_px * 0.8).round() as u32,
        }
    }
}

/// The size to ask plotters for so that its SVG text is `px` high: plotters' SVG backend
/// writes `font-size` as the asked size / 1.24 (`plotters-svg`, `draw_text`).
pub fn plotters_font_size(px: f64) -> f64 {
    px * 1.24
}

/// A number for a tick label: as few decimals as it needs, up to six ("5000", "0.25",
/// "0.3" rather than "0.30000000000000004"), a true minus sign, no "−0"; very small or
/// very large numbers in scientific form ("2e−5").
pub fn tick(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let a = v.abs();
    let text = if a != 0.0 && !(1e-4..1e7).contains(&a) {
        // Rust normalises the mantissa after rounding it: −9.99999e−11 is "−1.000e−10".
        let s = format!("{v:.3e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        format!("{}e{e}", trim(m))
    } else {
        trim(&format!("{v:.6}"))
    };
    let text = if text == "-0" { "0".to_string() } else { text };
    text.replace('-', "−")
}

/// A tick label for `v` on an axis whose ticks are about `step` apart: rounded to the
/// step's precision (one digit more), so that a tick at 1e−26 on an axis of 0.1 steps
/// reads "0" and ticks 0.0002 apart read "0.8852", not "0.885067".
pub fn tick_on(v: f64, step: f64) -> String {
    if !(step.is_finite() && step > 0.0) {
        return tick(v);
    }
    if v.abs() < step * 1e-6 {
        return "0".into();
    }
    let decimals = ((-step.log10().floor()).max(0.0) as usize + 1).min(15);
    tick(format!("{v:.decimals$}").parse().unwrap_or(v))
}

/// Whether `v` is 1, 2 or 5 times a power of ten: the ticks a log axis labels (the
/// others are drawn as grid lines only, so that labels never crowd).
pub fn one_two_five(v: f64) -> bool {
    if !(v.is_finite() && v > 0.0) {
        return false;
    }
    let mantissa = v / 10f64.powf(v.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .any(|m| (mantissa - m).abs() < 1e-6 * m)
}

fn trim(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// Colour as CSS `#rrggbb`, for the report's legend swatches.
pub fn css(c: RGBColor) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_have_no_spurious_decimals() {
        assert_eq!(tick(5000.0), "5000");
        assert_eq!(tick(0.25), "0.25");
        assert_eq!(tick(0.1 + 0.2), "0.3");
        assert_eq!(tick(-2.5), "−2.5");
        assert_eq!(tick(-0.0), "0");
        assert_eq!(tick(-1e-12), "−1e−12");
        assert_eq!(tick(2.5e-5), "2.5e−5");
        assert_eq!(tick(0.0001), "0.0001");
        assert_eq!(tick(f64::NAN), "");
        assert_eq!(tick(-9.99999e-11), "−1e−10");
    }

    #[test]
    fn ticks_are_as_precise_as_their_step() {
        assert_eq!(tick_on(1.292e-26, 0.2), "0");
        assert_eq!(tick_on(0.885_200_000_01, 0.0002), "0.8852");
        assert_eq!(tick_on(0.885, 0.0002), "0.885");
        assert_eq!(tick_on(5000.0, 1000.0), "5000");
        assert_eq!(tick_on(0.30000000000000004, 0.1), "0.3");
        assert_eq!(tick_on(-2.5e-5, 5e-6), "−2.5e−5");
    }

    #[test]
    fn a_log_axis_labels_one_two_five() {
        for v in [1.0, 2.0, 5.0, 10.0, 0.02, 5e-5, 2000.0] {
            assert!(one_two_five(v), "{v}");
        }
        for v in [3.0, 0.3, 70.0, 0.0, -1.0, f64::NAN] {
            assert!(!one_two_five(v), "{v}");
        }
    }

    #[test]
    fn text_is_never_below_eight_points_at_seven_inches() {
        for width in [300, 640, 800, 900, 1000, 1333, 1800, 2100] {
            let s = Sizes::for_width(width);
            let floor = f64::from(width) * MIN_TEXT_OF_WIDTH;
            assert!(s.text_px >= floor, "{width}: {} < {floor}", s.text_px);
            assert!(s.label_px >= s.text_px && s.title_px >= s.label_px);
        }
    }

    #[test]
    fn neighbouring_series_differ_in_more_than_colour() {
        let looks: std::collections::BTreeSet<_> = (0..18)
            .map(|n| {
                (
                    Stroke::nth(n).colour.0,
                    Stroke::nth(n).colour.2,
                    Stroke::nth(n).dash as u8,
                )
            })
            .collect();
        assert_eq!(looks.len(), 18);
        for n in 0..5 {
            let (a, b) = (Stroke::nth(n), Stroke::nth(n + 1));
            assert_ne!(a.dash, b.dash);
            assert_ne!(a.colour, b.colour);
        }
        assert_ne!(TRUTH.dash, ODOMETRY.dash);
        assert_ne!(TRUTH.dash, REFERENCE.dash);
        assert_ne!(ODOMETRY.dash, REFERENCE.dash);
    }
}
