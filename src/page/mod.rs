//! `report.html`: one self-contained page for a sweep or a run, that opens from disk.
//!
//! Everything is inline: the figures as SVG, the style sheet, no script, no font and no
//! address fetched, so the page reads the same offline, attached to an e-mail or archived
//! with the data. Pages are built with maud, which escapes every text it is given.
//!
//! Numbers in tables are shown rounded; each cell that shows one keeps the exact figure
//! of `table.csv` in its `data-value`, so a reader (or a test) can check the page
//! against the data.

pub mod run;
pub mod sweep;

use crate::figure::Drawn;
use maud::{html, Markup, PreEscaped, DOCTYPE};

/// The page's file name.
pub const REPORT: &str = "report.html";

/// The style sheet. On a narrow screen (a phone, 400 px) the page reflows and never
/// scrolls sideways: a wide table or figure scrolls within its own box, and a figure is
/// never drawn narrower than 36rem, so that its text (1/63 of its width) stays above 9 px.
const STYLE: &str = "
body { font-family: 'DejaVu Sans', system-ui, sans-serif; max-width: 72rem; margin: 2rem auto;
       padding: 0 1rem; color: #111; line-height: 1.4; overflow-wrap: anywhere; }
h1 { font-size: 1.6rem; } h2 { font-size: 1.25rem; margin-top: 2rem; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.5rem 0; font-size: 0.9rem;
        display: block; max-width: 100%; overflow-x: auto; overflow-wrap: normal; }
th, td { border: 1px solid #ccc; padding: 0.2rem 0.5rem; }
th { background: #f0f0f0; text-align: left; }
td.n { text-align: right; font-variant-numeric: tabular-nums; }
tr.fail td { background: #fbe3d6; }
figure { margin: 1rem 0; overflow-x: auto; }
figure svg { max-width: 100%; min-width: 36rem; height: auto; border: 1px solid #eee; }
figcaption { font-size: 0.9rem; color: #333; }
pre { background: #f6f6f6; padding: 0.5rem; overflow-x: auto; font-size: 0.8rem; }
.pass { color: #006d4f; font-weight: bold; } .fail { color: #a33a00; font-weight: bold; }
";

/// The page round `body`.
fn document(title: &str, body: Markup) -> String {
    html! {
        (DOCTYPE)
        html lang="en" {
            head {
                meta charset="utf-8";
                meta name="viewport" content="width=device-width, initial-scale=1";
                meta name="generator" content=(format!("tracksim {}", env!("CARGO_PKG_VERSION")));
                title { (title) }
                style { (PreEscaped(STYLE)) }
            }
            body {
                (body)
                footer {
                    p { "Written by tracksim " (env!("CARGO_PKG_VERSION")) "." }
                }
            }
        }
    }
    .into_string()
}

/// Writes `page` as `dir/report.html`; returns its path.
fn write_page(
    dir: &std::path::Path,
    page: &str,
) -> Result<std::path::PathBuf, crate::figure::FigureError> {
    let path = dir.join(REPORT);
    crate::output::write_whole(&path, page).map_err(|e| crate::figure::FigureError {
        action: "writing",
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    Ok(path)
}

/// A figure inline, with its caption as the page's text (the SVG drawn without it, so
/// that it is on the page once, and reflows).
fn figure(d: &Drawn) -> Markup {
    html! {
        figure id=(format!("fig-{}", d.stem)) data-file=(format!("{}.svg", d.stem)) {
            (PreEscaped(svg_body(&d.svg_uncaptioned())))
            figcaption {
                strong { (d.figure.title) "." }
                @for line in &d.figure.caption { " " (line) }
            }
        }
    }
}

/// The `<svg>` element of an SVG file, without an XML declaration before it (not allowed
/// inside HTML).
fn svg_body(svg: &str) -> &str {
    svg.find("<svg").map_or(svg, |at| &svg[at..])
}

/// A number cell: rounded text, the exact figure in `data-value`; "—" when there is none.
fn number(v: Option<f64>, decimals: usize) -> Markup {
    match v {
        Some(x) => {
            html! { td.n data-value=(x.to_string()) title=(x.to_string()) { (format!("{x:.decimals$}")) } }
        }
        None => html! { td.n data-value="" { "—" } },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped() {
        let page = document("<script>", html! { p { ("a < b & c") } });
        assert!(page.contains("&lt;script&gt;"));
        assert!(page.contains("a &lt; b &amp; c"));
        assert!(!page.contains("<script>"));
    }

    #[test]
    fn an_xml_declaration_is_left_out() {
        assert_eq!(
            svg_body("<?xml version=\"1.0\"?>\n<svg a=\"1\"/>"),
            "<svg a=\"1\"/>"
        );
        assert_eq!(svg_body("<svg/>"), "<svg/>");
    }
}
