//! `mtdata synth`: synthetic datasets and recordings.

use std::path::PathBuf;

use mtdata_synth::icub::{Format, SynthOptions, is_synth_entry, plan, word_list, write_sessions};
use mtdata_vocab::Vocab;

use super::outputs::{self, Force};

/// Write synthetic data: the paper's Case 1 as a dataset, or iCub demonstrations as
/// yarpdatadumper sessions.
#[derive(Debug, clap::Args)]
pub struct SynthArgs {
    #[command(subcommand)]
    which: SynthWhich,
}

#[derive(Debug, clap::Subcommand)]
enum SynthWhich {
    Case1(Case1Args),
    Icub(IcubArgs),
}

/// The paper's Case 1 (Eqs. 14-15) as a dataset in the ingest schema.
///
/// Two sequences of 100 steps, channels case1.x1 and case1.x2, with t_k = (k - 50) / 50 * pi:
///   seq1: x1 = sin 2t,           x2 = sin t
///   seq2: x1 = sin 2t * cos 3t,  x2 = (sin 3t / 2t) (sin t / t) - 0.5
/// (at t = 0 seq2's x2 takes its limit, 1.0). Stamps are 100 ms apart.
///
/// Example: mtdata synth case1 -o case1.parquet
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
struct Case1Args {
    /// The Parquet file to write.
    #[arg(short, long, value_name = "OUT.parquet")]
    output: PathBuf,
    #[command(flatten)]
    force: Force,
}

/// Synthetic iCub demonstrations (SYNTHETIC, not recordings): one yarpdatadumper session
/// per verb x object x location x repeat, read by `mtdata ingest` like real ones.
///
/// The head turns to the object's table location, the torso leans with the reach, the arm
/// on the object's side runs the verb's primitive towards it (slide left/right sideways,
/// touch/reach extend, push/pull forward/back, point with the index open, grasp closes the
/// hand, lift closes then raises; each verb sets up its contact already on the way in),
/// and the other arm rests.
///
/// Each object has physical properties (README table; other nouns get them from a hash of
/// the name) that show from the approach on, for every verb:
///   width   how wide the hand opens (fingers spread, thumb and index apart)
///   grasp   power, precision, pinch or handle: which fingers pre-shape and close
///           (a handle also turns the wrist)
///   height  where the arm aims: shoulder and wrist pitch; the head looks less far down
///   mass    a heavy object slides and is lifted more slowly, and sags the held arm
/// Each demonstration varies the placement, the duration (±20%) and every property (±10%).
/// Head and arms at 100 Hz, torso at 50 Hz, with stamp jitter, dropped packets and sensor
/// noise; everything from --seed. Each session has a command.txt ("please grasp the ball",
/// aliases sometimes used), and DIR/demos.csv lists what each session shows, with the
/// properties it used.
///
/// Example:
///   mtdata synth icub -o demos --verbs lift,push --nouns ball,car --locations 2
///   mtdata ingest demos/*/ -o demos.parquet
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
struct IcubArgs {
    /// The folder to write (refused if it exists and is not empty, unless --force).
    #[arg(short, long, value_name = "DIR")]
    output: PathBuf,
    /// Verbs, comma-separated, or all.
    #[arg(long, default_value = "all", value_name = "LIST")]
    verbs: String,
    /// Nouns (the objects), comma-separated, or all. Also spelled --objects.
    #[arg(
        long = "nouns",
        alias = "objects",
        default_value = "all",
        value_name = "LIST"
    )]
    objects: String,
    /// Table locations, spread from the robot's left to its right.
    #[arg(long, default_value_t = 6, value_name = "N")]
    locations: usize,
    /// Demonstrations per verb, object and location.
    #[arg(long, default_value_t = 1, value_name = "N")]
    repeats: usize,
    /// Seed of the jitter, drops, noise, placements and wordings.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Scale of each demonstration's variation of placement, duration and object
    /// properties, 0 to 2: 0 writes every command's nominal demonstration (the truth a
    /// generated demonstration is scored against; jitter, drops and sensor noise stay).
    #[arg(long, default_value_t = 1.0, value_name = "SCALE")]
    variation: f64,
    /// A vocab TOML file giving the verbs and nouns (default: the shipped Table III).
    #[arg(long, value_name = "FILE")]
    vocab: Option<PathBuf>,
    #[command(flatten)]
    force: Force,
    /// yarp: yarpdatadumper session folders (ingest with the icub43 layout);
    /// ros2-mcap: one ROS 2 .mcap per demonstration with a sensor_msgs/JointState topic per
    /// part and the command on /command; ros1: the same as one ROS1 .bag per demonstration
    /// (ingest picks the icub43-ros layout for them by itself).
    #[arg(long, value_enum, default_value_t = FormatArg::Yarp)]
    format: FormatArg,
    /// Print what was written as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Also write a 30 Hz left-eye camera port (cam/left: 320x240 PPM frames and their
    /// data.log, as the dumper writes an image port): the table scene seen from the head,
    /// the object drawn by shape and colour at its location. ROS formats get the same frames
    /// as a sensor_msgs/Image topic, /icub/cam/left/image_raw. Ingest with --layout
    /// icub43-cam (yarp) or icub43-ros-cam (ROS).
    #[arg(long)]
    camera: bool,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum FormatArg {
    Yarp,
    #[value(name = "ros2-mcap")]
    Ros2Mcap,
    Ros1,
}

pub fn run(args: SynthArgs) -> anyhow::Result<()> {
    match args.which {
        SynthWhich::Case1(a) => case1(a),
        SynthWhich::Icub(a) => icub(a),
    }
}

fn case1(args: Case1Args) -> anyhow::Result<()> {
    let output = outputs::parquet(&args.output, &[], args.force)?;
    let dataset = mtdata_run::learn::case1_dataset();
    dataset.write(&output)?;
    let rows: usize = dataset.sequences.iter().map(|s| s.len()).sum();
    super::report::done(format!(
        "wrote {}: case1, {} sequences, {rows} rows, channels {}",
        args.output.display(),
        dataset.sequences.len(),
        dataset.channels.join(", ")
    ));
    Ok(())
}

fn icub(args: IcubArgs) -> anyhow::Result<()> {
    let inputs: Vec<&std::path::Path> = args.vocab.as_deref().into_iter().collect();
    let output = outputs::dir(&args.output, is_synth_entry, &inputs, args.force)?;
    let vocab = Vocab::load_or_table3(args.vocab.as_deref())?;
    let options = SynthOptions {
        verbs: word_list(&args.verbs),
        objects: word_list(&args.objects),
        locations: args.locations,
        repeats: args.repeats,
        seed: args.seed,
        variation: args.variation,
    };
    let demos = plan(&vocab, &options)?;
    let bar = super::report::spinner();
    bar.set_message(format!("writing {} sessions", demos.len()));
    let format = match args.format {
        FormatArg::Yarp => Format::Yarp,
        FormatArg::Ros2Mcap => Format::Ros2Mcap,
        FormatArg::Ros1 => Format::Ros1,
    };
    let given = args.vocab.is_some().then_some(&vocab);
    write_sessions(
        &output,
        &demos,
        format,
        args.camera,
        args.force.force,
        given,
    )?;
    bar.finish_and_clear();
    let seconds: f64 = demos.iter().map(|d| d.duration_us as f64 / 1e6).sum();
    if args.json {
        let json = serde_json::json!({
            "output": args.output,
            "demonstrations": demos.len(),
            "seconds": seconds,
            "index": args.output.join("demos.csv"),
        });
        println!("{json:#}");
        return Ok(());
    }
    super::report::done(format!(
        "wrote {}: {} synthetic demonstrations ({:.0} s of recording), index in {}",
        args.output.display(),
        demos.len(),
        seconds,
        args.output.join("demos.csv").display()
    ));
    Ok(())
}
