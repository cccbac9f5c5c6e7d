//! `mtdata activity`: Cf/Cs activations and their principal components.

use std::path::PathBuf;

use anyhow::bail;
use mtdata_dataset::dataset::{Dataset, Sequence};
use mtdata_learner::{Model, Pca, TrainData, activity};
use mtdata_run::learn::train_data_for;
use nalgebra::DMatrix;

use super::outputs::{self, Force};
use super::run_dir::WeightsArg;

/// Export a run's context activity on a dataset, step by step, with principal components.
///
/// One row per frame, in the dataset schema (sequence, step, stamp_ns, time_s, command),
/// then the Cf units fast.0..F-1, the Cs units slow.0..S-1 and the first principal
/// components fast_pc.0.. and slow_pc.0.. (PCA by SVD, fitted over all chosen sequences
/// together, so sequences share the axes). Row k holds the state from which frame k is
/// predicted: row 0 is the initial state (Cf 0, Cs tanh p), row k the state after frame
/// k - 1. The explained variance of each component is in the `mtdata.activity` metadata.
///
/// Example: mtdata activity run c1.parquet -o act.parquet
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// A run folder written by `mtdata train` or `mtdata demo`.
    #[arg(value_name = "RUN")]
    run: PathBuf,
    /// A dataset with the model's channels.
    #[arg(value_name = "DATASET")]
    dataset: PathBuf,
    /// Only these sequences (repeat or comma-separate); default all.
    #[arg(long, value_delimiter = ',', value_name = "ID")]
    sequence: Vec<String>,
    /// Principal components per layer.
    #[arg(long, default_value_t = 3, value_name = "K")]
    components: usize,
    /// Mixing ratio of the pass (default: the one the model was trained at).
    #[arg(long, value_name = "A")]
    alpha: Option<f64>,
    /// The Parquet file to write.
    #[arg(short, long, value_name = "OUT.parquet")]
    output: PathBuf,
    #[command(flatten)]
    force: Force,
    #[command(flatten)]
    weights: WeightsArg,
}

fn stack(blocks: &[&DMatrix<f64>]) -> DMatrix<f64> {
    let rows = blocks.iter().map(|b| b.nrows()).sum();
    let cols = blocks.first().map_or(0, |b| b.ncols());
    let mut m = DMatrix::zeros(rows, cols);
    let mut r = 0;
    for b in blocks {
        m.view_mut((r, 0), b.shape()).copy_from(b);
        r += b.nrows();
    }
    m
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.components == 0 {
        bail!("--components must be at least 1");
    }
    let output = outputs::parquet(&args.output, &[&args.run, &args.dataset], args.force)?;
    let model = Model::load(&args.weights.model_file(&args.run))?;
    let dataset = Dataset::read(&args.dataset)?;
    let mut data = train_data_for(&dataset, &args.dataset, &model.channels)?;
    if !args.sequence.is_empty() {
        for id in &args.sequence {
            if !data.sequences.iter().any(|s| s.id == *id) {
                bail!(
                    "no sequence `{id}` in {}; it has {}",
                    args.dataset.display(),
                    data.ids().join(", ")
                );
            }
        }
        data = TrainData {
            channels: data.channels,
            sequences: data
                .sequences
                .into_iter()
                .filter(|s| args.sequence.contains(&s.id))
                .collect(),
        };
    }
    let alpha = args.alpha.unwrap_or(model.alpha);
    let acts = activity(&model, &data, alpha)?;
    let fast_pca = Pca::fit(
        &stack(&acts.iter().map(|a| &a.fast).collect::<Vec<_>>()),
        args.components,
    )?;
    let slow_pca = Pca::fit(
        &stack(&acts.iter().map(|a| &a.slow).collect::<Vec<_>>()),
        args.components,
    )?;
    let (f, s) = (acts[0].fast.ncols(), acts[0].slow.ncols());
    let mut channels: Vec<String> = (0..f).map(|i| format!("fast.{i}")).collect();
    channels.extend((0..s).map(|i| format!("slow.{i}")));
    channels.extend((0..fast_pca.len()).map(|i| format!("fast_pc.{i}")));
    channels.extend((0..slow_pca.len()).map(|i| format!("slow_pc.{i}")));
    let mut sequences = Vec::new();
    for a in &acts {
        let fp = fast_pca.transform(&a.fast)?;
        let sp = slow_pca.transform(&a.slow)?;
        let source = dataset.sequences.iter().find(|q| q.id == a.sequence);
        let mut values = Vec::with_capacity(a.fast.nrows() * channels.len());
        for k in 0..a.fast.nrows() {
            values.extend(a.fast.row(k).iter());
            values.extend(a.slow.row(k).iter());
            values.extend(fp.row(k).iter());
            values.extend(sp.row(k).iter());
        }
        sequences.push(Sequence {
            id: a.sequence.clone(),
            command: source.and_then(|q| q.command.clone()),
            stamp_ns: source.map_or_else(
                || {
                    (0..a.fast.nrows() as i64)
                        .map(|k| k * mtdata_run::learn::SYNTH_STEP_NS)
                        .collect()
                },
                |q| q.stamp_ns.clone(),
            ),
            values,
        });
    }
    let meta = serde_json::json!({
        "run": args.run,
        "dataset": args.dataset,
        "model": model.network.spec().kind.as_str(),
        "alpha": alpha,
        "rows": "row k: the state that predicts frame k; row 0 the initial state",
        "fast_pca": fast_pca,
        "slow_pca": slow_pca,
    });
    let meta = mtdata_dataset::meta::Meta {
        activity: Some(meta),
        ..mtdata_dataset::meta::Meta::new()
    };
    Dataset {
        channels,
        sequences,
        meta,
    }
    .write(&output)?;
    let pct = |p: &Pca| {
        p.explained_variance_ratio
            .iter()
            .map(|r| format!("{:.1}%", r * 100.0))
            .collect::<Vec<_>>()
            .join(" ")
    };
    println!(
        "wrote {}: {} sequences, Cf {f} units (PCs {}), Cs {s} units (PCs {})",
        args.output.display(),
        acts.len(),
        pct(&fast_pca),
        pct(&slow_pca)
    );
    Ok(())
}
