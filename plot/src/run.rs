//! Every chart of one run, computed from its folder (model, curve.csv) and,
//! when given, a dataset over the model's channels.

use std::path::{Path, PathBuf};

use mtdata_learner::{CurveRow, Model, Pca, activity, evaluate};
use nalgebra::DMatrix;

use super::charts::{self, Line, Marked, Panel, PathClasses};
use super::{PlotError, Result, ensure_dir};
use mtdata_dataset::dataset::Dataset;
use mtdata_run::analysis::codec::CommandCodec;
use mtdata_run::analysis::source::{Weights, model_file};
use mtdata_run::learn::train_data_for;

/// Layers up to this size are drawn unit by unit; larger ones by their
/// first principal components.
pub const RAW_MAX: usize = 10;
/// Principal components drawn for a large layer.
pub const PCS: usize = 3;

/// What to plot.
pub struct PlotInput<'a> {
    /// The run folder.
    pub run: &'a Path,
    /// A dataset with the model's channels, and its path.
    pub dataset: Option<(&'a Dataset, &'a Path)>,
    /// The sequence for the per-sequence charts (default: the first).
    pub sequence: Option<&'a str>,
    /// Prefix of every title, e.g. `MTGRU`.
    pub title: &'a str,
    /// The run's best or last weights.
    pub weights: Weights,
}

fn read_curve(path: &Path) -> Result<Vec<CurveRow>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let bad = |message: String| PlotError::RunFile {
        message,
        path: path.to_path_buf(),
    };
    let mut reader = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    reader
        .deserialize()
        .map(|r| r.map_err(|e| bad(e.to_string())))
        .collect()
}

/// Draws every chart the inputs allow into `out`; returns the files written.
pub fn plot_run(input: &PlotInput<'_>, out: &Path) -> Result<Vec<PathBuf>> {
    ensure_dir(out)?;
    let model = Model::load(&model_file(input.run, input.weights))?;
    let mut files = Vec::new();
    let t = input.title;

    // Training curve.
    let rows = read_curve(&input.run.join("curve.csv"))?;
    if !rows.is_empty() {
        let mut lines: Vec<Line> = Vec::new();
        for r in &rows {
            let label = if r.sequence == "*" {
                "all (batch mean)".to_owned()
            } else {
                r.sequence.clone()
            };
            let i = match lines.iter().position(|l| l.label == label) {
                Some(i) => i,
                None => {
                    lines.push(Line {
                        label,
                        points: Vec::new(),
                    });
                    lines.len() - 1
                }
            };
            lines[i].points.push((r.epoch as f64, r.loss));
        }
        let x_desc = if rows.iter().any(|r| r.sequence == "*") {
            "GD step"
        } else {
            "epoch"
        };
        let title = if lines.len() == 1 && x_desc == "GD step" {
            format!("{t}: training loss (mean over the batch of sequences)")
        } else {
            format!("{t}: training loss per sequence")
        };
        files.extend(crate::plot_both!(
            out,
            "curve",
            "the training curve",
            (900, 600),
            |root| { charts::curve(root, &title, x_desc, &lines) }
        ));
    }

    let commands = match input.dataset {
        Some((d, p)) => CommandCodec::of_dataset(d, p)?,
        None => None,
    };
    if let Some((dataset, path)) = input.dataset {
        let data = train_data_for(dataset, path, &model.channels)?;
        let pick = match input.sequence {
            Some(id) => data
                .sequences
                .iter()
                .position(|s| s.id == id)
                .ok_or_else(|| {
                    PlotError::Data(
                        mtdata_dataset::Error::Channels {
                            path: path.to_path_buf(),
                            problem: format!(
                                "no sequence `{id}`; it has {}",
                                data.ids().join(", ")
                            ),
                        }
                        .into(),
                    )
                })?,
            None => 0,
        };
        let seq = &data.sequences[pick];
        // The axis says the unit when the dataset's layout knows it, and
        // the title what the thick lines are: a recording, or not.
        let layout = dataset.meta.layout.as_deref().and_then(|t| {
            mtdata_dataset::layout::ChannelLayout::from_toml(t, "the dataset's layout").ok()
        });
        let y_desc = |column: &str| -> String {
            match layout.as_ref().and_then(|l| l.unit_of(column)) {
                Some("deg") => "degrees".into(),
                Some("rad") => "radians".into(),
                Some(u) => u.to_owned(),
                None => "data units".into(),
            }
        };
        let shown = if dataset.meta.generated.is_some() {
            "generated"
        } else if dataset.meta.predictions.is_some() {
            "predicted (a predictions dataset)"
        } else if dataset.meta.synth.is_some() {
            "synthetic"
        } else {
            "recorded"
        };
        let evals = evaluate(&model, &data, model.alpha)?;
        let e = &evals[pick];
        // Predicted against real, one panel per channel group.
        let mut groups: Vec<Panel> = Vec::new();
        for (c, name) in model.channels.iter().enumerate() {
            let group = mtdata_dataset::layout::group_of(name).to_owned();
            let i = match groups.iter().position(|g| g.title == group) {
                Some(i) => i,
                None => {
                    groups.push(Panel {
                        title: group,
                        y_desc: y_desc(name),
                        lines: Vec::new(),
                        under: Vec::new(),
                    });
                    groups.len() - 1
                }
            };
            let real = (0..seq.values.nrows())
                .map(|k| (k as f64, seq.values[(k, c)]))
                .collect();
            let pred = (0..e.predictions_data.nrows())
                .map(|k| ((k + 1) as f64, e.predictions_data[(k, c)]))
                .collect();
            groups[i].under.push(Line {
                label: format!("{name} ({shown})"),
                points: real,
            });
            groups[i].lines.push(Line {
                label: name.clone(),
                points: pred,
            });
        }
        // A legend tells at most 8 lines apart: larger groups become
        // several panels (small multiples), each with its own legend.
        let groups = split_panels(groups, 8);
        let title = format!(
            "{t}: predicted (thin) vs {shown} (thick, light), {} at alpha {}",
            seq.id, model.alpha
        );
        let cols = if groups.len() > 2 { 2 } else { 1 };
        let height = 300 * groups.len().div_ceil(cols) as u32 + 60;
        files.extend(crate::plot_both!(
            out,
            "predictions",
            "predictions",
            (1100, height),
            |root| { charts::panels(root, &title, "step", &groups, cols) }
        ));

        // Cf and Cs over time for the chosen sequence; PCA fitted over all.
        let acts = activity(&model, &data, model.alpha)?;
        let stack = |f: &dyn Fn(&mtdata_learner::SequenceActivity) -> &DMatrix<f64>| {
            let rows: usize = acts.iter().map(|a| f(a).nrows()).sum();
            let cols = f(&acts[0]).ncols();
            let mut m = DMatrix::zeros(rows, cols);
            let mut r = 0;
            for a in &acts {
                let x = f(a);
                m.view_mut((r, 0), x.shape()).copy_from(x);
                r += x.nrows();
            }
            m
        };
        let fast_all = stack(&|a| &a.fast);
        let slow_all = stack(&|a| &a.slow);
        let layer = |name: &str, all: &DMatrix<f64>, own: &DMatrix<f64>| -> Result<Panel> {
            let over_time = |m: &DMatrix<f64>, label: &dyn Fn(usize) -> String| {
                (0..m.ncols())
                    .map(|j| Line {
                        label: label(j),
                        points: (0..m.nrows()).map(|k| (k as f64, m[(k, j)])).collect(),
                    })
                    .collect::<Vec<_>>()
            };
            if own.ncols() <= RAW_MAX {
                return Ok(Panel {
                    title: format!("{name}: all {} units", own.ncols()),
                    y_desc: "activation".into(),
                    lines: over_time(own, &|j| format!("{name} {j}")),
                    under: Vec::new(),
                });
            }
            let pca = Pca::fit(all, PCS)?;
            let scores = pca.transform(own)?;
            let share: Vec<String> = pca
                .explained_variance_ratio
                .iter()
                .map(|r| format!("{:.0}%", r * 100.0))
                .collect();
            Ok(Panel {
                title: format!(
                    "{name} ({} units): first PCs, variance {}",
                    own.ncols(),
                    share.join(" / ")
                ),
                y_desc: "PC score".into(),
                lines: over_time(&scores, &|j| format!("PC{}", j + 1)),
                under: Vec::new(),
            })
        };
        let a = &acts[pick];
        let layers = vec![
            layer("Cf", &fast_all, &a.fast)?,
            layer("Cs", &slow_all, &a.slow)?,
        ];
        let title = format!("{t}: context activity, {}", a.sequence);
        files.extend(crate::plot_both!(
            out,
            "activity",
            "the activity",
            (1000, 760),
            |root| { charts::panels(root, &title, "step", &layers, 1) }
        ));

        // Cs of every sequence in the plane of its first two PCs.
        let pca = Pca::fit(&slow_all, 2)?;
        let paths: Vec<Line> = acts
            .iter()
            .map(|a| {
                let s = pca.transform(&a.slow)?;
                let y = |k: usize| if s.ncols() > 1 { s[(k, 1)] } else { 0.0 };
                Ok(Line {
                    label: a.sequence.clone(),
                    points: (0..s.nrows()).map(|k| (s[(k, 0)], y(k))).collect(),
                })
            })
            .collect::<Result<_>>()?;
        let share = |i: usize| {
            pca.explained_variance_ratio
                .get(i)
                .map_or(0.0, |r| r * 100.0)
        };
        let (ax, ay) = (
            format!("Cs PC1 ({:.0}%)", share(0)),
            format!("Cs PC2 ({:.0}%)", share(1)),
        );
        // One colour per command when the dataset has them (a legend of
        // commands), else one per sequence.
        let mut names: Vec<String> = Vec::new();
        let mut of: Vec<usize> = Vec::new();
        if let (Some(codec), Some((dataset, _))) = (commands.as_ref(), input.dataset) {
            for a in &acts {
                let words = dataset
                    .sequences
                    .iter()
                    .find(|s| s.id == a.sequence)
                    .and_then(|s| codec.canonical(s.command.as_deref()?));
                match words {
                    Some(w) => of.push(index_of(&mut names, &w.join(" "))),
                    None => of.push(index_of(&mut names, "no command")),
                }
            }
        }
        let classes = (!names.is_empty() && names.len() < paths.len()).then_some(PathClasses {
            of: &of,
            names: &names,
        });
        let title = match classes {
            Some(_) => format!(
                "{t}: Cs trajectories of {} sequences by command (ring: initial state)",
                paths.len()
            ),
            None => format!("{t}: Cs trajectories (ring: initial state)"),
        };
        files.extend(crate::plot_both!(
            out,
            "slow_trajectories",
            "the Cs trajectories",
            (900, 700),
            |root| { charts::scatter(root, &title, (&ax, &ay), &[], &[], &[], &paths, classes) }
        ));
    }

    // The learned slow initial states in PC space.
    let si = model.network.layout().find("slow_init").cloned();
    if let Some(si) = si.filter(|s| s.rows > 0) {
        let params = model.network.params();
        let p = DMatrix::from_fn(si.rows, si.cols, |r, c| {
            f64::from(params[si.offset + c * si.rows + r])
        });
        let (xy, axes) = if si.rows >= 2 {
            let pca = Pca::fit(&p, 2)?;
            let s = pca.transform(&p)?;
            let share = |i: usize| {
                pca.explained_variance_ratio
                    .get(i)
                    .map_or(0.0, |r| r * 100.0)
            };
            let xy: Vec<(f64, f64)> = (0..s.nrows())
                .map(|r| (s[(r, 0)], if s.ncols() > 1 { s[(r, 1)] } else { 0.0 }))
                .collect();
            (
                xy,
                (
                    format!("PC1 ({:.0}%)", share(0)),
                    format!("PC2 ({:.0}%)", share(1)),
                ),
            )
        } else {
            (
                vec![(p[(0, 0)], if si.cols > 1 { p[(0, 1)] } else { 0.0 })],
                ("p 0".to_owned(), "p 1".to_owned()),
            )
        };
        let mut verbs: Vec<String> = Vec::new();
        let mut nouns: Vec<String> = Vec::new();
        let mut points = Vec::new();
        for (r, id) in model.sequences.iter().enumerate() {
            let words = commands.as_ref().and_then(|c| {
                let text = input
                    .dataset?
                    .0
                    .sequences
                    .iter()
                    .find(|s| s.id == *id)?
                    .command
                    .clone()?;
                c.canonical(&text)
            });
            // Colour by the first slot's word (the verb), marker by the second's.
            let (colour, marker) = match words.as_deref() {
                Some([v, n, ..]) => (index_of(&mut verbs, v), index_of(&mut nouns, n)),
                Some([v]) => (index_of(&mut verbs, v), 0),
                _ => (r, 0),
            };
            points.push(Marked {
                label: id.clone(),
                at: xy[r],
                colour,
                marker,
            });
        }
        let title = format!("{t}: learned slow initial states (p) in PC space");
        let verbs: Vec<String> = verbs.iter().map(|v| format!("verb: {v}")).collect();
        let nouns: Vec<String> = nouns.iter().map(|n| format!("noun: {n}")).collect();
        files.extend(crate::plot_both!(
            out,
            "slow_states",
            "the slow states",
            (900, 700),
            |root| {
                charts::scatter(
                    root,
                    &title,
                    (&axes.0, &axes.1),
                    &points,
                    &verbs,
                    &nouns,
                    &[],
                    None,
                )
            }
        ));
    }
    Ok(files)
}

fn index_of(list: &mut Vec<String>, item: &str) -> usize {
    match list.iter().position(|x| x == item) {
        Some(i) => i,
        None => {
            list.push(item.to_owned());
            list.len() - 1
        }
    }
}

/// Panels of more than `most` lines as several panels of at most `most`,
/// titled `group (1-8 of 16)`, ...
fn split_panels(panels: Vec<Panel>, most: usize) -> Vec<Panel> {
    let mut out = Vec::new();
    for p in panels {
        let n = p.lines.len();
        if n <= most {
            out.push(p);
            continue;
        }
        let parts = n.div_ceil(most);
        let size = n.div_ceil(parts);
        for start in (0..n).step_by(size) {
            let end = (start + size).min(n);
            out.push(Panel {
                title: format!("{}, channels {}-{end} of {n}", p.title, start + 1),
                y_desc: p.y_desc.clone(),
                lines: p.lines[start..end].to_vec(),
                under: p.under[start.min(p.under.len())..end.min(p.under.len())].to_vec(),
            });
        }
    }
    out
}
