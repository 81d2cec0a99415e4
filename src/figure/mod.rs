//! Figures: a run's (from its log) and a sweep's, in one style, as SVG, PNG or PDF.
//!
//! - [`style`]: the one figure style (text size, palette, line styles, tick numbers).
//! - [`chart`]: a figure as data, and its drawing with plotters' SVG backend.
//! - [`run`] and [`sweep`]: what the figures of a run and of a sweep show.
//! - [`export`]: the same SVG as PNG (resvg) and PDF (svg2pdf), with the shipped font.

pub mod chart;
pub mod export;
pub mod run;
pub mod style;
pub mod sweep;

pub use export::Format;
use std::path::{Path, PathBuf};

/// A figure that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("{action} {path}: {reason}")]
pub struct FigureError {
    /// "drawing" or "writing".
    pub action: &'static str,
    /// The file it was for.
    pub path: String,
    /// What went wrong.
    pub reason: String,
}

/// A figure drawn: its file stem, the figure as data (its title, its caption) and its
/// SVG text.
#[derive(Debug, Clone)]
pub struct Drawn {
    /// The file name without its extension (`xy`).
    pub stem: String,
    /// The figure drawn, as data: a page sets its title and caption as text, and draws
    /// it again without the caption.
    pub figure: chart::Figure,
    /// The figure as SVG text.
    pub svg: String,
}

impl Drawn {
    /// The figure as SVG text without its caption, for a page that sets the caption as
    /// its own text (so that it is there once); the captioned SVG if that fails.
    pub fn svg_uncaptioned(&self) -> String {
        let uncaptioned = chart::Figure {
            caption: Vec::new(),
            ..self.figure.clone()
        };
        chart::svg(&uncaptioned).unwrap_or_else(|_| self.svg.clone())
    }
}

/// Draws `figure` as the file `stem`.
pub fn draw(stem: &str, figure: chart::Figure) -> Result<Drawn, FigureError> {
    let svg = chart::svg(&figure).map_err(|reason| FigureError {
        action: "drawing",
        path: format!("{stem}.svg"),
        reason,
    })?;
    Ok(Drawn {
        stem: stem.into(),
        figure,
        svg,
    })
}

/// Writes each figure into `dir` in each format; returns the files written.
pub fn write(drawn: &[Drawn], dir: &Path, formats: &[Format]) -> Result<Vec<PathBuf>, FigureError> {
    let failed = |path: &Path, reason: String| FigureError {
        action: "writing",
        path: path.display().to_string(),
        reason,
    };
    std::fs::create_dir_all(dir).map_err(|e| failed(dir, e.to_string()))?;
    let mut files = Vec::new();
    for d in drawn {
        for &format in formats {
            let path = dir.join(format!("{}.{}", d.stem, format.extension()));
            let bytes = format
                .export(&d.svg)
                .map_err(|e| failed(&path, e.to_string()))?;
            crate::output::write_whole(&path, bytes).map_err(|e| failed(&path, e.to_string()))?;
            files.push(path);
        }
    }
    Ok(files)
}

/// A run's figures, drawn.
pub fn run_figures(replay: &crate::replay::Replay) -> Result<Vec<Drawn>, FigureError> {
    run::figures(replay)
        .into_iter()
        .map(|(stem, f)| draw(stem, f))
        .collect()
}

/// A run's figures, written into `dir` in `formats`; returns the files.
pub fn write_run_figures(
    replay: &crate::replay::Replay,
    dir: &Path,
    formats: &[Format],
) -> Result<Vec<PathBuf>, FigureError> {
    write(&run_figures(replay)?, dir, formats)
}

/// The file stem of a sweep's figure.
pub const SWEEP_FIGURE: &str = "max_error";

/// A sweep's figure, drawn, and the runs it clipped as lost.
pub fn sweep_figure(
    results: &[crate::study::sweep::PointResult],
    world: Option<&crate::world::World>,
    registry: &crate::registry::Registry,
    style: sweep::SweepStyle,
) -> Result<(Drawn, Vec<sweep::LostRun>), FigureError> {
    let f = sweep::figure(results, world, registry, style);
    Ok((draw(SWEEP_FIGURE, f.figure)?, f.lost))
}
