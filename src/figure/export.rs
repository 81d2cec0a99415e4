//! A figure's SVG, as plotters' SVG backend writes it, turned into PNG (resvg) and PDF
//! (svg2pdf), with a font shipped in the crate so that the output is the same on every
//! machine.
//!
//! Both converters read the SVG through the same usvg (svg2pdf 0.13, its last release, is
//! built on usvg 0.45, so resvg is held at 0.45.1). Text is laid out with
//! [`FONT_FAMILY`] alone: no system font is ever looked at, and every generic family
//! (`sans-serif`, `serif`, `monospace`, …) and any family name that is not DejaVu Sans
//! falls back to it. The PNG is rasterised at [`PNG_WIDTH_PX`] wide; the PDF's page is
//! [`PDF_WIDTH_PT`] wide, the height in proportion, with its text as real, searchable
//! text in an embedded subset of the font.
//!
//! The same SVG gives byte-identical PNG and PDF: resvg and tiny-skia draw without
//! randomness, and svg2pdf writes neither a date nor a document /ID (its document info
//! holds only `/Producer (svg2pdf)`). One caveat is svg2pdf's: it keeps each resource
//! dictionary (a page's graphics states, say) in a `HashMap`, so an SVG whose one page or
//! group holds several such resources of one kind may list them in another order from run
//! to run; [`pdf`] puts those entries back in a fixed order (see
//! `canonical_resource_order`).
//!
//! `<image>` elements are drawn only from `data:` URLs holding an SVG; nothing is read
//! from disk. Plotters' SVG backend writes none for tracksim's figures.
//!

use resvg::tiny_skia;
use resvg::usvg;
use resvg::usvg::fontdb;
use std::fmt;
use std::str::FromStr;
use std::sync::{Arc, LazyLock};

/// The one font the figures are drawn with, shipped in `assets/fonts/` with its licence.
pub const FONT_FAMILY: &str = "DejaVu Sans";

/// The PNG's width: 7 in at 300 dpi.
///
/// A figure is printed at a paper's text width, about 7 in for a two-column
/// journal page set full width, and 300 dpi is the resolution that journals ask of line
/// art's raster fallback; a PNG of exactly this many pixels across therefore prints at
/// 300 dpi with no resampling. Its height keeps the SVG's aspect ratio:
/// `round(PNG_WIDTH_PX * svg_height / svg_width)`.
pub const PNG_WIDTH_PX: u32 = 2100;

/// The tallest PNG [`png`] will make, ten times its width: an SVG taller than 10:1 is
/// refused rather than allocating a pixmap of gigabytes.
const PNG_MAX_HEIGHT_PX: u32 = 10 * PNG_WIDTH_PX;

static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The font database: the shipped font and nothing else, built once.
static FONTS: LazyLock<Arc<fontdb::Database>> = LazyLock::new(|| {
    let mut db = fontdb::Database::new();
    db.load_font_source(fontdb::Source::Binary(Arc::new(FONT_BYTES)));
    db.set_sans_serif_family(FONT_FAMILY);
    db.set_serif_family(FONT_FAMILY);
    db.set_monospace_family(FONT_FAMILY);
    db.set_cursive_family(FONT_FAMILY);
    db.set_fantasy_family(FONT_FAMILY);
    Arc::new(db)
});

/// A figure file's format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// Scalable vector graphics, as drawn.
    Svg,
    /// A raster image, drawn by resvg.
    Png,
    /// A PDF, converted by svg2pdf.
    Pdf,
}

impl Format {
    /// Every format, in the order of their names in messages.
    pub const ALL: [Format; 3] = [Format::Svg, Format::Png, Format::Pdf];

    /// The name, as [`FromStr`] reads it: `svg`, `png` or `pdf`.
    pub fn name(self) -> &'static str {
        match self {
            Format::Svg => "svg",
            Format::Png => "png",
            Format::Pdf => "pdf",
        }
    }

    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        self.name()
    }

    /// The figure's bytes in this format: the SVG itself, or [`png`] or [`pdf`] of it.
    pub fn export(self, svg: &str) -> Result<Vec<u8>, ConvertError> {
        match self {
            Format::Svg => Ok(svg.as_bytes().to_vec()),
            Format::Png => png(svg),
            Format::Pdf => pdf(svg),
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

fn valid_names() -> String {
    Format::ALL.map(Format::name).join(", ")
}

/// A figure format that is not svg, png or pdf.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown figure format {name:?}: the valid ones are {}", valid_names())]
pub struct UnknownFormat {
    /// What was given.
    pub name: String,
}

impl FromStr for Format {
    type Err = UnknownFormat;

    /// `svg`, `png` or `pdf`, in any case.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Format::ALL
            .into_iter()
            .find(|f| s.eq_ignore_ascii_case(f.name()))
            .ok_or_else(|| UnknownFormat { name: s.into() })
    }
}

/// A comma list of formats, such as `svg,png,pdf`, in its order; spaces round a name are
/// allowed. An empty list, an empty entry or a format given twice is refused.
pub fn parse_formats(s: &str) -> Result<Vec<Format>, String> {
    if s.trim().is_empty() {
        return Err(format!(
            "no figure format given: expected a comma list of {}, such as svg,png,pdf",
            valid_names()
        ));
    }
    let mut formats = Vec::new();
    for entry in s.split(',') {
        let entry = entry.trim();
        if entry.is_empty() {
            return Err(format!(
                "empty entry in the figure formats {s:?}: expected a comma list of {}, \
                 such as svg,png,pdf",
                valid_names()
            ));
        }
        let format: Format = entry.parse().map_err(|e: UnknownFormat| e.to_string())?;
        if formats.contains(&format) {
            return Err(format!(
                "figure format {format} given twice in {s:?}: give each once"
            ));
        }
        formats.push(format);
    }
    Ok(formats)
}

/// Why a figure could not be exported, and at which step.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ConvertError {
    /// The SVG could not be read (not XML, no valid size, …).
    #[error("reading the SVG: {0}")]
    Parse(String),
    /// The SVG was read but could not be drawn in this format.
    #[error("rendering the SVG as {format}: {reason}")]
    Render {
        /// The format asked for.
        format: Format,
        /// What went wrong.
        reason: String,
    },
    /// The drawing could not be written out as a file of this format.
    #[error("encoding the {format} file: {reason}")]
    Encode {
        /// The format asked for.
        format: Format,
        /// What went wrong.
        reason: String,
    },
}

/// The parse options: the shipped font only, no file read for `<image>`.
fn options() -> usvg::Options<'static> {
    let mut opt = usvg::Options {
        font_family: FONT_FAMILY.to_string(),
        fontdb: Arc::clone(&FONTS),
        ..usvg::Options::default()
    };
    opt.image_href_resolver.resolve_string = Box::new(|_, _| None);
    opt
}

fn parse(svg: &str) -> Result<usvg::Tree, ConvertError> {
    usvg::Tree::from_str(svg, &options()).map_err(|e| ConvertError::Parse(e.to_string()))
}

/// The PNG's size for an SVG of `width` × `height`: [`PNG_WIDTH_PX`] wide, the height in
/// proportion, rounded (and at least 1).
fn png_size(width: f32, height: f32) -> Result<(u32, u32), ConvertError> {
    let h = (f64::from(PNG_WIDTH_PX) * f64::from(height) / f64::from(width)).round();
    if !h.is_finite() || h > f64::from(PNG_MAX_HEIGHT_PX) {
        return Err(ConvertError::Render {
            format: Format::Png,
            reason: format!(
                "the SVG is {width} × {height}: taller than {} times its width, its PNG \
                 would be over {PNG_MAX_HEIGHT_PX} px high",
                PNG_MAX_HEIGHT_PX / PNG_WIDTH_PX
            ),
        });
    }
    // In 0..=PNG_MAX_HEIGHT_PX by the check above, so the cast is exact.
    Ok((PNG_WIDTH_PX, (h as u32).max(1)))
}

/// The SVG drawn on white as a PNG [`PNG_WIDTH_PX`] wide (RGBA, 8 bits a channel).
pub fn png(svg: &str) -> Result<Vec<u8>, ConvertError> {
    let tree = parse(svg)?;
    let size = tree.size();
    let (w, h) = png_size(size.width(), size.height())?;
    let mut pixmap = tiny_skia::Pixmap::new(w, h).ok_or_else(|| ConvertError::Render {
        format: Format::Png,
        reason: format!("cannot allocate a {w} × {h} pixmap"),
    })?;
    // Plotters fills its background, but a figure drawn on transparency must not turn
    // black in viewers that ignore alpha.
    pixmap.fill(tiny_skia::Color::WHITE);
    let scale = w as f32 / size.width();
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().map_err(|e| ConvertError::Encode {
        format: Format::Png,
        reason: e.to_string(),
    })
}

/// The width of a PDF page, pt: 7 in, a paper's full text width, so that a figure's
/// text (at least 1/63 of its width) is at least 8 pt at the PDF's own size.
pub const PDF_WIDTH_PT: f32 = 504.0;

/// The SVG as a one-page PDF [`PDF_WIDTH_PT`] wide, the height in proportion, its text
/// set in an embedded subset of [`FONT_FAMILY`].
pub fn pdf(svg: &str) -> Result<Vec<u8>, ConvertError> {
    let tree = parse(svg)?;
    // svg2pdf maps `dpi` SVG pixels to an inch (72 pt).
    let dpi = tree.size().width() * 72.0 / PDF_WIDTH_PT;
    let bytes = svg2pdf::to_pdf(
        &tree,
        svg2pdf::ConversionOptions::default(),
        svg2pdf::PageOptions { dpi },
    )
    .map_err(|e| ConvertError::Render {
        format: Format::Pdf,
        reason: e.to_string(),
    })?;
    Ok(canonical_resource_order(bytes))
}

/// Puts the entries of the PDF's resource dictionaries in a fixed order.
///
/// svg2pdf 0.13 writes each `/ExtGState`, `/XObject`, `/Pattern`, `/Shading`, `/Font`
/// and `/ColorSpace` dictionary from a `HashMap`, so with two entries or more their order
/// changes from run to run. They are written uncompressed as `/Name n 0 R` pairs, so
/// sorting the pairs within each such dictionary gives the same bytes every time
/// without changing the file's length, and so without touching its cross-reference
/// table. Anything that is not such a dictionary of plain references is left as it is.
fn canonical_resource_order(mut bytes: Vec<u8>) -> Vec<u8> {
    const KEYS: [&[u8]; 6] = [
        b"/ExtGState <<",
        b"/XObject <<",
        b"/Pattern <<",
        b"/Shading <<",
        b"/Font <<",
        b"/ColorSpace <<",
    ];
    let mut i = 0;
    while i < bytes.len() {
        // A stream's data (compressed content, font and ICC programs) is skipped whole.
        if bytes[i..].starts_with(b"\nstream\n") {
            let data = i + b"\nstream\n".len();
            match bytes[data..].windows(10).position(|w| w == b"\nendstream") {
                Some(n) => i = data + n + 10,
                None => break,
            }
            continue;
        }
        let key = match bytes[i] {
            b'/' => KEYS.iter().find(|k| bytes[i..].starts_with(k)),
            _ => None,
        };
        let Some(key) = key else {
            i += 1;
            continue;
        };
        let start = i + key.len();
        let Some(len) = bytes[start..].windows(2).position(|w| w == b">>") else {
            break;
        };
        let end = start + len;
        if let Some(sorted) = sorted_reference_pairs(&bytes[start..end]) {
            bytes[start..end].copy_from_slice(&sorted);
        }
        i = end;
    }
    bytes
}

/// `body` (the inside of a dictionary, such as ` /gs0 5 0 R /gs1 7 0 R `) with its
/// `/Name n 0 R` pairs sorted, in the same length; `None` if it is anything else.
fn sorted_reference_pairs(body: &[u8]) -> Option<Vec<u8>> {
    let text = std::str::from_utf8(body).ok()?;
    let tokens: Vec<&str> = text.split_ascii_whitespace().collect();
    if tokens.is_empty() || !tokens.len().is_multiple_of(4) {
        return None;
    }
    let mut pairs = Vec::new();
    for t in tokens.chunks(4) {
        let is_number = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
        if !(t[0].starts_with('/') && is_number(t[1]) && is_number(t[2]) && t[3] == "R") {
            return None;
        }
        pairs.push(t);
    }
    if pairs.len() < 2 {
        return None;
    }
    // Only the pairs move: keep the whitespace that runs between them as it was.
    let separators: Vec<&str> = text
        .split(|c: char| !c.is_ascii_whitespace())
        .filter(|s| !s.is_empty())
        .collect();
    let lead = text.len() - text.trim_start().len();
    let trail = text.len() - text.trim_end().len();
    // One separator between each two tokens, plus the leading and trailing runs.
    if separators.len() != tokens.len() - 1 + usize::from(lead > 0) + usize::from(trail > 0) {
        return None;
    }
    pairs.sort_by(|a, b| (a[0].len(), a[0]).cmp(&(b[0].len(), b[0])));
    let mut seps = separators.into_iter();
    let mut out = String::with_capacity(text.len());
    if lead > 0 {
        out.push_str(seps.next()?);
    }
    let mut first = true;
    for t in pairs.iter().flat_map(|p| p.iter()) {
        if !first {
            out.push_str(seps.next()?);
        }
        first = false;
        out.push_str(t);
    }
    if trail > 0 {
        out.push_str(seps.next()?);
    }
    (out.len() == body.len()).then(|| out.into_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small figure as plotters writes one: a white background, a line, a label.
    const FIGURE: &str = r##"<svg width="900" height="500" viewBox="0 0 900 500" xmlns="http://www.w3.org/2000/svg">
<rect x="0" y="0" width="900" height="500" opacity="1" fill="#FFFFFF" stroke="none"/>
<polyline fill="none" opacity="1" stroke="#FF0000" stroke-width="2" points="80,400 300,120 520,300 820,80 "/>
<text x="450" y="470" dy="-0.5ex" text-anchor="middle" font-family="DejaVu Sans, sans-serif" font-size="16" opacity="1" fill="#000000">
θ (rad) −5
</text>
</svg>
"##;

    fn ihdr_size(png: &[u8]) -> (u32, u32) {
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        assert_eq!(&png[12..16], b"IHDR", "the first chunk is IHDR");
        let be = |b: &[u8]| u32::from_be_bytes(b.try_into().unwrap());
        (be(&png[16..20]), be(&png[20..24]))
    }

    fn contains(haystack: &[u8], needle: &[u8]) -> bool {
        haystack.windows(needle.len()).any(|w| w == needle)
    }

    #[test]
    fn the_font_database_holds_the_shipped_font_alone() {
        let faces: Vec<_> = FONTS.faces().collect();
        assert_eq!(faces.len(), 1);
        assert!(faces[0]
            .families
            .iter()
            .any(|(name, _)| name == FONT_FAMILY));
        for family in [
            fontdb::Family::SansSerif,
            fontdb::Family::Serif,
            fontdb::Family::Monospace,
        ] {
            assert_eq!(FONTS.family_name(&family), FONT_FAMILY);
        }
    }

    #[test]
    fn png_is_2100_wide_and_keeps_the_aspect_ratio() {
        let png = png(FIGURE).unwrap();
        // 2100 * 500 / 900 = 1166.67.
        assert_eq!(ihdr_size(&png), (2100, 1167));
        let img = image::load_from_memory(&png).unwrap().to_rgba8();
        assert_eq!(img.dimensions(), (2100, 1167));
        // The corner is the white background; the red line is drawn.
        assert_eq!(img.get_pixel(5, 5).0, [255, 255, 255, 255]);
        assert!(img
            .pixels()
            .any(|p| p.0[0] > 200 && p.0[1] < 50 && p.0[2] < 50));
    }

    #[test]
    fn png_size_rounds_and_refuses_a_sliver() {
        assert_eq!(png_size(900.0, 500.0).unwrap(), (2100, 1167));
        assert_eq!(png_size(800.0, 800.0).unwrap(), (2100, 2100));
        assert_eq!(png_size(10_000.0, 1.0).unwrap(), (2100, 1));
        assert!(png_size(1.0, 11.0).is_err());
    }

    #[test]
    fn png_draws_text_with_the_shipped_font() {
        // Text alone on a transparent SVG: any dark pixel is a glyph, so the font was
        // found (with no font, usvg drops the text and the PNG is all white).
        for family in ["DejaVu Sans, sans-serif", "sans-serif", "serif", "Arial"] {
            let svg = format!(
                r#"<svg width="200" height="60" xmlns="http://www.w3.org/2000/svg"><text x="10" y="40" font-family="{family}" font-size="24">θ (rad) −5</text></svg>"#
            );
            let img = image::load_from_memory(&png(&svg).unwrap())
                .unwrap()
                .to_rgba8();
            assert_eq!(img.dimensions(), (2100, 630));
            let dark = img.pixels().filter(|p| p.0[0] < 100).count();
            assert!(dark > 1000, "{family}: {dark} dark pixels");
            assert!(img.pixels().all(|p| p.0[3] == 255), "opaque, on white");
        }
    }

    #[test]
    fn pdf_is_a_pdf_with_the_font_embedded() {
        let pdf = pdf(FIGURE).unwrap();
        assert!(pdf.starts_with(b"%PDF"));
        assert!(contains(&pdf, b"/FontFile2") || contains(&pdf, b"/FontFile3"));
        assert!(contains(&pdf, b"DejaVuSans"), "the font's name");
        assert!(contains(&pdf, b"/ToUnicode"), "the text is searchable");
        // 7 in wide (504 pt), the height in proportion.
        assert!(contains(&pdf, b"/MediaBox [0 0 504 280]"));
        assert!(!contains(&pdf, b"/CreationDate") && !contains(&pdf, b"/ID"));
    }

    #[test]
    fn export_is_deterministic() {
        assert_eq!(png(FIGURE).unwrap(), png(FIGURE).unwrap());
        assert_eq!(pdf(FIGURE).unwrap(), pdf(FIGURE).unwrap());
        // Several graphics states and groups in one page: svg2pdf lists them from a
        // HashMap, whose order changes with each map's random seed.
        let mut busy = String::from(
            r#"<svg width="300" height="200" xmlns="http://www.w3.org/2000/svg"><rect width="300" height="200" fill="white"/>"#,
        );
        for i in 0..12 {
            busy.push_str(&format!(
                r#"<rect x="{x}" y="20" width="15" height="150" fill="blue" opacity="0.{o}"/><text x="{x}" y="190" font-size="10" opacity="0.5">{i}</text>"#,
                x = 10 + 24 * i,
                o = i % 9 + 1,
            ));
        }
        busy.push_str("</svg>");
        let first = pdf(&busy).unwrap();
        for _ in 0..20 {
            assert_eq!(pdf(&busy).unwrap(), first);
        }
        assert_eq!(png(&busy).unwrap(), png(&busy).unwrap());
    }

    #[test]
    fn resource_dictionaries_are_sorted_in_place() {
        let raw = b"<< /ExtGState << /gs10 9 0 R /gs2 7 0 R  /gs1 5 0 R >> /Font << /f0 3 0 R >> >>\nstream\n/Font << /b 1 0 R /a 2 0 R >>\nendstream";
        let out = canonical_resource_order(raw.to_vec());
        assert_eq!(out.len(), raw.len());
        assert_eq!(
            &out[..],
            &b"<< /ExtGState << /gs1 5 0 R /gs2 7 0 R  /gs10 9 0 R >> /Font << /f0 3 0 R >> >>\nstream\n/Font << /b 1 0 R /a 2 0 R >>\nendstream"[..]
        );
        // Not plain references: left alone.
        let other = b"/ColorSpace << /cs0 [/ICCBased 4 0 R] /cs1 5 0 R >>".to_vec();
        assert_eq!(canonical_resource_order(other.clone()), other);
    }

    #[test]
    fn bad_svg_is_an_error() {
        for bad in [
            "",
            "not svg at all",
            "<svg width=\"900\" height=\"500\"><rect></svg>",
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"0\" height=\"500\"></svg>",
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"900\" height=\"-5\"></svg>",
        ] {
            assert!(png(bad).is_err(), "png of {bad:?}");
            assert!(pdf(bad).is_err(), "pdf of {bad:?}");
        }
        // A sliver is refused for PNG (its pixmap would be huge), drawn as PDF.
        let sliver = r#"<svg xmlns="http://www.w3.org/2000/svg" width="1" height="500"></svg>"#;
        assert!(matches!(png(sliver), Err(ConvertError::Render { .. })));
        assert!(pdf(sliver).is_ok());
        let e = png("not svg").unwrap_err();
        assert!(matches!(e, ConvertError::Parse(_)), "{e}");
        assert!(e.to_string().starts_with("reading the SVG: "), "{e}");
    }

    #[test]
    fn formats_parse() {
        assert_eq!(
            parse_formats("svg,png,pdf").unwrap(),
            vec![Format::Svg, Format::Png, Format::Pdf]
        );
        assert_eq!(
            parse_formats(" pdf , SVG ").unwrap(),
            vec![Format::Pdf, Format::Svg]
        );
        assert_eq!(parse_formats("png").unwrap(), vec![Format::Png]);
        let e = parse_formats("svg,jpg").unwrap_err();
        assert!(e.contains("\"jpg\"") && e.contains("svg, png, pdf"), "{e}");
        let e = parse_formats("png,svg,png").unwrap_err();
        assert!(e.contains("png given twice"), "{e}");
        for empty in ["", " ", "svg,", ",svg", "svg,,pdf"] {
            assert!(parse_formats(empty).is_err(), "{empty:?}");
        }
        assert_eq!("Pdf".parse::<Format>(), Ok(Format::Pdf));
        assert_eq!(Format::Png.extension(), "png");
        assert_eq!(Format::Svg.export("<svg/>").unwrap(), b"<svg/>");
    }
}
