//! The paper's figures for any run, as PNG and SVG (plotters): training
//! curve, predicted against real trajectories, Cf/Cs activity, Cs
//! trajectories in PC space, and the slow initial states in PC space
//! coloured by verb and marked by noun; and, from a recognition report,
//! the verb and noun confusion matrices ([`confusion`]); and figures of
//! series a caller computed ([`figure`]).
//!
//! Text renders with DejaVu Sans, embedded in the binary
//! (`data/fonts/DejaVuSans.ttf`, licence beside it), so no system font is
//! needed. [`charts`] draws from plain series, [`run`] computes them from a
//! run folder and a dataset.

pub mod charts;
pub mod confusion;
pub mod figure;
pub mod run;

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

/// The embedded font.
static FONT: &[u8] = include_bytes!("../../data/fonts/DejaVuSans.ttf");
/// The family name every chart asks for.
pub const FAMILY: &str = "sans-serif";
// Every size used with it is even: plotters 0.3.7's ab_glyph backend places
// each glyph at `size / 2 + top` truncated, so at odd sizes a glyph that
// starts below the half line (`.`, `_`) lands a pixel above the others' baseline.

/// Errors of plotting.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Drawing or writing a file failed.
    #[error("cannot draw {what}: {message}: {}", path.display())]
    Draw {
        /// Which chart.
        what: &'static str,
        /// The backend's message.
        message: String,
        /// The file.
        path: PathBuf,
    },
    /// The run or dataset cannot be plotted.
    #[error(transparent)]
    Data(#[from] mtdata_run::Error),
    /// The learner refused (channels, sizes).
    #[error(transparent)]
    Learner(#[from] mtdata_learner::Error),
    /// A recognition report (`recognize --json`) that cannot be read or
    /// does not have the expected shape.
    #[error("recognition report: {message}: {}", path.display())]
    Recognition {
        /// What is wrong and where in the report.
        message: String,
        /// The file.
        path: PathBuf,
    },
    /// A run file is unreadable.
    #[error("cannot read {}: {message}", path.display())]
    RunFile {
        /// What failed.
        message: String,
        /// The file.
        path: PathBuf,
    },
}

/// Result of plotting.
pub type Result<T> = std::result::Result<T, PlotError>;

/// Registers the embedded font once per process, for normal and bold text.
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            // The font is a fixed, valid file (tests render with it), so a
            // failure here would only leave text undrawn; nothing to report.
            let _ = plotters::style::register_font(FAMILY, style, FONT);
        }
    });
}

/// Draws `draw` into `DIR/NAME.png` and `DIR/NAME.svg` at `size` pixels;
/// returns both paths.
#[macro_export]
macro_rules! plot_both {
    ($dir:expr, $name:expr, $what:expr, $size:expr, $draw:expr) => {{
        $crate::register_font();
        let dir: &std::path::Path = $dir;
        let png = dir.join(format!("{}.png", $name));
        let svg = dir.join(format!("{}.svg", $name));
        let fail = |path: &std::path::Path, e: String| $crate::PlotError::Draw {
            what: $what,
            message: e,
            path: path.to_path_buf(),
        };
        {
            let root = plotters::prelude::IntoDrawingArea::into_drawing_area(
                plotters::prelude::BitMapBackend::new(&png, $size),
            );
            $draw(&root).map_err(|e| fail(&png, e.to_string()))?;
            root.present().map_err(|e| fail(&png, e.to_string()))?;
        }
        {
            let root = plotters::prelude::IntoDrawingArea::into_drawing_area(
                plotters::prelude::SVGBackend::new(&svg, $size),
            );
            $draw(&root).map_err(|e| fail(&svg, e.to_string()))?;
            root.present().map_err(|e| fail(&svg, e.to_string()))?;
        }
        vec![png, svg]
    }};
}

/// Colour `i` of `n` that do not repeat within a figure: the 10-colour
/// palette up to 10, else `n` hues evenly spaced round the colour wheel,
/// alternately darker and lighter so that neighbours differ in two ways.
pub fn palette(i: usize, n: usize) -> RGBColor {
    if n <= 10 {
        return color(i);
    }
    let hue = (i % n) as f64 / n as f64;
    let lightness = if i.is_multiple_of(2) { 0.38 } else { 0.55 };
    let (r, g, b) = plotters::style::HSLColor(hue, 0.75, lightness).rgb();
    RGBColor(r, g, b)
}

/// Colour `i` of a palette that stays readable on white.
pub fn color(i: usize) -> RGBColor {
    const C: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    C[i % C.len()]
}

/// Makes `dir` (and parents).
pub fn ensure_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|error| {
        PlotError::Data(
            mtdata_dataset::Error::Io {
                path: dir.to_path_buf(),
                error,
            }
            .into(),
        )
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use plotters::prelude::*;

    /// The lowest row a text's glyphs ink, drawn with the embedded font.
    fn bottom(text: &str, size: u32) -> usize {
        super::register_font();
        let (w, h) = (60usize, 60usize);
        let mut buf = vec![255u8; w * h * 3];
        {
            let root =
                BitMapBackend::with_buffer(&mut buf, (w as u32, h as u32)).into_drawing_area();
            root.draw(&Text::new(text, (5, 5), (super::FAMILY, size).into_font()))
                .unwrap();
            root.present().unwrap();
        }
        (0..h)
            .filter(|y| (0..w).any(|x| buf[(y * w + x) * 3] < 128))
            .max()
            .unwrap()
    }

    /// Every font size the charts use is even, where `.` sits on the
    /// baseline of `0`; at odd sizes plotters' glyph placement raises it.
    #[test]
    fn a_period_sits_on_the_baseline_at_the_sizes_used() {
        for size in [12, 14, 16, 22] {
            assert_eq!(bottom(".", size), bottom("0", size), "size {size}");
        }
        // The check can fail: an odd size raises the period.
        assert_ne!(bottom(".", 13), bottom("0", 13));
        for source in [include_str!("charts.rs"), include_str!("confusion.rs")] {
            for (at, _) in source.match_indices("(FAMILY, ") {
                let size: String = source[at + 9..]
                    .chars()
                    .take_while(char::is_ascii_digit)
                    .collect();
                if let Ok(size) = size.parse::<u32>() {
                    assert!(size.is_multiple_of(2), "an odd font size {size}");
                }
            }
        }
    }
}
