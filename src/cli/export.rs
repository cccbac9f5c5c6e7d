//! `mtdata export`: datasets to other formats (LeRobot v3.0), and trained
//! runs to ONNX (`export_onnx.rs`).

use std::io::Write;
use std::path::PathBuf;

use anyhow::anyhow;
use mtdata_dataset::dataset::Dataset;
use mtdata_lerobot::{self as lerobot, ActionSpec, ExportOptions};

use super::outputs::{self, Force};

/// Export a dataset to another format (LeRobot), or a trained run to ONNX
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    #[command(subcommand)]
    format: ExportFormat,
}

#[derive(Debug, clap::Subcommand)]
enum ExportFormat {
    Lerobot(ExportLerobotArgs),
    Onnx(super::export_onnx::ExportOnnxArgs),
}

/// Write a LeRobot v3.0 dataset folder: one episode per sequence, the command as its task
///
/// observation.state is the joint channels (float32, named after the channels), action the
/// next step's state by default, and each episode's task its command as the dataset's vocab
/// decodes it from the command columns ("lift the ball"), so a command is one task however it
/// was worded; the recorded transcript is kept per episode (mtdata/transcript in
/// meta/episodes) and becomes the task with --task transcript. Writes meta/info.json, meta/stats.json,
/// meta/tasks.parquet, meta/episodes/chunk-000/file-000.parquet and data/chunk-*/file-*.parquet,
/// as the `lerobot` package does; load it with LeRobotDataset("local/x", root=DIR).
///
/// Each camera (image group, ingested with --embed-images) becomes an observation.images.GROUP
/// feature of dtype image: its PNG or JPEG bytes in the data Parquet, its [height, width,
/// channels] in info.json and per-channel statistics in stats.json, as LeRobot keeps image
/// datasets. Video (dtype video) is not written: no pure-Rust AV1/H.264 encoder is at hand.
///
/// The folder is written beside DIR under a temporary name and renamed into place when
/// complete. An existing DIR is refused unless --force, which replaces only a folder that holds
/// nothing but a LeRobot dataset (meta/, data/, videos/, images/, README.md).
///
/// Example: mtdata export lerobot x.parquet -o lr/ --robot-type icub
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
struct ExportLerobotArgs {
    /// The dataset written by `mtdata ingest`.
    #[arg(value_name = "DATASET.parquet")]
    dataset: PathBuf,
    /// The LeRobot dataset folder to write.
    #[arg(short, long, value_name = "DIR")]
    output: PathBuf,
    /// Groups that make observation.state, comma-separated (default: every non-command group).
    #[arg(long, value_name = "GROUPS", value_delimiter = ',')]
    state: Option<Vec<String>>,
    /// `next` (the next step's state; the last frame repeats its own), `delta` (next minus
    /// this), or comma-separated groups whose values at each step are the action.
    #[arg(long, value_name = "next|delta|GROUPS", default_value = "next")]
    action: String,
    /// robot_type in info.json [default: the layout's robot: icub for icub43 and icub43-ros].
    #[arg(long, value_name = "NAME")]
    robot_type: Option<String>,
    /// Each episode's task: the decoded command, or the recorded transcript (one task per
    /// wording).
    #[arg(long, value_enum, default_value_t = TaskArg::Command)]
    task: TaskArg,
    /// Frames per second (default: the dataset's rate); steps must be 1/fps apart.
    #[arg(long, value_name = "F")]
    fps: Option<f64>,
    #[command(flatten)]
    force: Force,
    /// Data files per chunk folder.
    #[arg(long, value_name = "N", default_value_t = 1000)]
    chunks_size: usize,
    /// Start a new data file before one would reach this size.
    #[arg(long, value_name = "MB", default_value_t = 100.0)]
    data_files_size_mb: f64,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum TaskArg {
    Command,
    Transcript,
}

pub fn run(args: ExportArgs) -> anyhow::Result<()> {
    match args.format {
        ExportFormat::Lerobot(args) => run_lerobot(args),
        ExportFormat::Onnx(args) => super::export_onnx::run(args),
    }
}

fn run_lerobot(args: ExportLerobotArgs) -> anyhow::Result<()> {
    let output = outputs::dir(
        &args.output,
        lerobot::is_export_entry,
        &[&args.dataset],
        args.force,
    )?;
    let dataset = Dataset::read(&args.dataset)?;
    let options = ExportOptions {
        state_groups: args.state,
        action: ActionSpec::parse(&args.action),
        robot_type: args.robot_type,
        task: match args.task {
            TaskArg::Command => lerobot::TaskSource::Command,
            TaskArg::Transcript => lerobot::TaskSource::Transcript,
        },
        fps: args.fps,
        force: args.force.force,
        chunks_size: args.chunks_size,
        data_files_size_in_mb: args.data_files_size_mb,
    };
    let summary = lerobot::export(&dataset, &output, &options).map_err(|e| {
        // Errors about the dataset's content name the dataset; those about
        // the target already end with its path.
        use lerobot::Error as E;
        match e {
            E::Io { .. } | E::Output(_) | E::Parquet { .. } => {
                anyhow!(e)
            }
            e => anyhow!("{e}: {}", args.dataset.display()),
        }
    })?;
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{:#}", summary.to_json())?;
        return Ok(());
    }
    if super::report::quiet() {
        return Ok(());
    }
    let tasks: Vec<String> = summary.tasks.iter().map(|t| format!("\"{t}\"")).collect();
    let images: String = summary
        .images
        .iter()
        .map(|(name, [h, w, c])| format!(", {name} {h}x{w}x{c}"))
        .collect();
    writeln!(
        out,
        "wrote {}: {}, {} frames at {} fps, {} data file(s); observation.state {} values, action {} ({}){images}; tasks: {}",
        summary.dir.display(),
        super::report::plural(summary.episodes, "episode", "episodes"),
        summary.frames,
        summary.fps,
        summary.data_files,
        summary.state_names.len(),
        summary.action_names.len(),
        args.action,
        tasks.join(", ")
    )?;
    Ok(())
}
