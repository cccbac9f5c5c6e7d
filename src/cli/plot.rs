//! `mtdata plot`: the paper's figures for a run, as PNG and SVG.

use std::path::{Path, PathBuf};

use mtdata_dataset::dataset::Dataset;
use mtdata_plot::confusion::{self, Confusion};
use mtdata_plot::run::{PlotInput, plot_run};

use super::outputs::{self, Force};
use super::run_dir::RunOnData;

/// Draw a run's figures into a folder, each as NAME.png and NAME.svg.
///
///   curve              training loss per epoch, per sequence (log scale)
///   predictions        predicted against recorded trajectories, one panel per channel group
///   activity           Cf and Cs over time (each unit for layers up to 10, else first 3 PCs)
///   slow_trajectories  every sequence's Cs trajectory in the plane of its first two PCs
///   slow_states        the learned slow initial states in PC space, coloured by verb and
///                      marked by noun when the dataset has commands
///   confusion          with --recognition FILE: verbs and nouns, recorded (rows) against
///                      decoded (columns), counts per cell; the title gives the method and
///                      the accuracy over the sequences with a recorded word
///
/// The dataset is DATASET, else the training dataset in RUN/source.json; without either
/// only curve and slow_states are drawn.
///
/// Examples:
///   mtdata plot run c1.parquet -o plots
///   mtdata recognize run heldout.parquet --json > rec.json
///   mtdata plot run --recognition rec.json -o plots
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct PlotArgs {
    #[command(flatten)]
    on: RunOnData,
    /// The sequence for predictions and activity (default: the dataset's first).
    #[arg(long, value_name = "ID")]
    sequence: Option<String>,
    /// A `mtdata recognize RUN DATASET --json` report: also draw its confusion matrices.
    #[arg(long, value_name = "FILE")]
    recognition: Option<PathBuf>,
    /// Title prefix (default: the model kind).
    #[arg(long)]
    title: Option<String>,
    /// The folder to write (built beside it and renamed into place when complete).
    #[arg(short, long, value_name = "DIR")]
    output: PathBuf,
    #[command(flatten)]
    force: Force,
    /// Print the files written as JSON on stdout.
    #[arg(long)]
    json: bool,
}

/// What `plot` writes: pictures only, so --force never replaces other files.
fn is_plot(entry: &Path) -> bool {
    entry.is_file() && entry.extension().is_some_and(|e| e == "png" || e == "svg")
}

pub fn run(args: PlotArgs) -> anyhow::Result<()> {
    // Read first: a bad report fails before anything is drawn.
    let recognition = args
        .recognition
        .as_deref()
        .map(Confusion::read)
        .transpose()?;
    // The run's training dataset draws the recordings beside the model.
    let path = args.on.dataset_or_recorded()?;
    let mut inputs = vec![args.on.run.as_path()];
    inputs.extend(path.as_deref());
    inputs.extend(args.recognition.as_deref());
    let output = outputs::dir(&args.output, is_plot, &inputs, args.force)?;
    let dataset = path.as_deref().map(Dataset::read).transpose()?;
    let model = mtdata_learner::Model::load(&args.on.weights.model_file(&args.on.run))?;
    let title = args
        .title
        .unwrap_or_else(|| model.network.spec().kind.as_str().to_uppercase());
    let input = PlotInput {
        run: &args.on.run,
        dataset: dataset.as_ref().zip(path.as_deref()),
        sequence: args.sequence.as_deref(),
        title: &title,
        weights: args.on.weights.weights(),
    };
    let tmp = mtdata_output::AtomicDir::create(&output)?;
    let mut files = plot_run(&input, tmp.path())?;
    if let Some(c) = &recognition {
        files.extend(confusion::plot(c, &title, tmp.path())?);
    }
    tmp.commit()?;
    let files: Vec<PathBuf> = files
        .iter()
        .filter_map(|f| f.file_name())
        .map(|name| args.output.join(name))
        .collect();
    if args.json {
        let json = serde_json::json!({ "output": args.output, "files": files });
        println!("{json:#}");
        return Ok(());
    }
    if super::report::quiet() {
        return Ok(());
    }
    super::report::done(format!(
        "wrote {} files to {}",
        files.len(),
        args.output.display()
    ));
    for f in files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "png"))
    {
        println!("  {}", f.display());
    }
    Ok(())
}
