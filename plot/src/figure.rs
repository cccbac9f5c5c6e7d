//! Figures from series a caller computed itself (the demo's generated
//! demonstrations, slow states of held-out commands), written as PNG and
//! SVG with the same charts and font as the run figures.

use std::path::{Path, PathBuf};

use crate::charts::{self, Marked, Panel};
use crate::{Result, ensure_dir};

/// Line panels in `cols` columns, 300 px high each, as `DIR/NAME.png` and
/// `.svg`, over the x axis `x_desc`.
pub fn panels(
    dir: &Path,
    name: &str,
    title: &str,
    x_desc: &str,
    panels: &[Panel],
    cols: usize,
) -> Result<Vec<PathBuf>> {
    ensure_dir(dir)?;
    let cols = cols.max(1);
    let height = 300 * panels.len().div_ceil(cols).max(1) as u32 + 60;
    Ok(crate::plot_both!(
        dir,
        name,
        "panels",
        (1100, height),
        |root| { charts::panels(root, title, x_desc, panels, cols) }
    ))
}

/// A scatter of `points`, coloured by `colours` and marked by `markers`
/// (indices into those names), as `DIR/NAME.png` and `.svg`.
pub fn scatter(
    dir: &Path,
    name: &str,
    title: &str,
    axes: (&str, &str),
    points: &[Marked],
    (colours, markers): (&[String], &[String]),
) -> Result<Vec<PathBuf>> {
    ensure_dir(dir)?;
    Ok(crate::plot_both!(
        dir,
        name,
        "scatter",
        (900, 760),
        |root| { charts::scatter(root, title, axes, points, colours, markers, &[], None) }
    ))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::charts::Line;

    #[test]
    fn both_figures_are_written_as_png_and_svg() {
        let dir = tempfile::tempdir().unwrap();
        let line = |label: &str, k: f64| Line {
            label: label.to_owned(),
            points: (0..50).map(|t| (t as f64, (t as f64 * k).sin())).collect(),
        };
        let panel = Panel {
            title: "joint".to_owned(),
            y_desc: "deg".to_owned(),
            lines: vec![line("truth", 0.1), line("generated", 0.12)],
            under: Vec::new(),
        };
        let files = panels(dir.path(), "p", "t", "step", &[panel], 1).unwrap();
        let points = vec![Marked {
            label: "a".to_owned(),
            at: (0.0, 1.0),
            colour: 0,
            marker: 0,
        }];
        let names = ["seen".to_owned()];
        let more = scatter(
            dir.path(),
            "s",
            "t",
            ("PC1", "PC2"),
            &points,
            (&names, &names),
        )
        .unwrap();
        for f in files.iter().chain(&more) {
            assert!(
                std::fs::metadata(f).unwrap().len() > 1000,
                "{}",
                f.display()
            );
        }
    }
}
