//! `mtdata ingest`: recordings to one aligned Parquet dataset.

use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use mtdata_dataset::assembly::InputSummary;
use mtdata_dataset::pipeline::{IngestSettings, Ingested, ingest};
use mtdata_ingest::ros::{ReaderChoice, StampSource};

use super::outputs::{self, Force};
use super::report;

/// Convert recordings (yarp sessions, ROS bags) or array datasets into one Parquet dataset.
///
/// The dataset is aligned and fixed-rate: one sequence per recording, split at gaps, or one
/// per sequence of an array dataset.
///
/// Each input is a session folder, or a ROS recording: a ROS1 .bag, a ROS2 bag folder
/// (metadata.yaml + .db3/.mcap), a .db3 or a plain .mcap file. In a session, every port
/// folder (info.log + data.log) is found and matched to the layout's groups by the port
/// name in info.log; in a bag, each group names its ros_topic (sensor_msgs/JointState,
/// joints picked by name; the command group may read a std_msgs/String topic). The streams are
/// linearly interpolated onto steps at `t0 + k / rate_hz` between the latest first sample
/// and the earliest last sample, never across a gap (a disconnect in info.log, or samples
/// further apart than the layout's max_gap_s). The spoken command is encoded by the vocab.
///
/// A layout's image groups (kind = "image", e.g. the shipped icub43-cam) pick one whole
/// camera frame per step, never interpolated: the nearest in time (or the previous), within
/// the group's tolerance_s. The dataset keeps the frame's stamp (cam.stamp_ns) and its
/// reference (cam.frame: the file relative to the session), or with --embed-images its
/// PNG/JPEG bytes (cam.image).
///
/// Array datasets (other labs' plain arrays, no clock: step k is at k / rate_hz) are read by
/// the shipped layouts paired (INPUT/target/<modality>_<split>/<session>/*.txt, one-hot
/// language files, as numpy.savetxt writes them) and stacked (INPUT/<split>/joints.npy of
/// N x T x D, images.npy, descriptions.txt), picked from what the folder holds. The split
/// goes into a `split` column; --split keeps one. Without --vocab, a vocab is built from the
/// descriptions (word k of each sentence is slot k) and written beside the output as
/// OUT.vocab.toml. See docs/guide/arrays.md.
///
/// Examples: mtdata ingest session/ --command "grasp the ball" -o grasp.parquet
///           mtdata ingest demo.bag --layout my-robot.toml -o demo.parquet
///           mtdata ingest prae/ --split train -o train.parquet
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct IngestArgs {
    /// Session folders, ROS recordings or array dataset folders to convert (a session or
    /// bag is one sequence before gap splits; an array dataset one per file or stack row).
    #[arg(required = true, value_name = "INPUT")]
    inputs: Vec<PathBuf>,
    /// The Parquet file to write (written beside it and renamed into place only when the
    /// whole run succeeds). It may not be an input nor lie inside an input's port folder.
    #[arg(short, long, value_name = "OUT.parquet")]
    output: PathBuf,
    #[command(flatten)]
    force: Force,
    /// A shipped layout name or a layout TOML file [default: icub43 for yarp sessions,
    /// icub43-ros for ROS recordings]. `mtdata layouts` lists the shipped ones.
    #[arg(long, value_name = "NAME|FILE")]
    layout: Option<String>,
    /// Output rate in Hz [default: the layout's rate_hz, 10 for icub43 and icub43-ros].
    #[arg(long, value_name = "HZ")]
    rate_hz: Option<f64>,
    /// At a gap: split the recording into separate sequences, or fail.
    #[arg(long, value_enum, default_value_t = OnGapArg::Split)]
    on_gap: OnGapArg,
    /// Skip (and report) malformed lines and reorder out-of-order stamps instead of failing.
    #[arg(long)]
    lenient: bool,
    /// The spoken command for every input, e.g. "lift the ball".
    #[arg(long, value_name = "TEXT", conflicts_with = "manifest")]
    command: Option<String>,
    /// A CSV with columns input,command giving each input's command
    /// (paths relative to the manifest). Without --command or --manifest,
    /// a command.txt or words.txt in the session folder is used.
    #[arg(long, value_name = "FILE.csv")]
    manifest: Option<PathBuf>,
    /// A vocab TOML file (default: the shipped Table III).
    #[arg(long, value_name = "FILE")]
    vocab: Option<PathBuf>,
    /// How commands become numbers: table3 (the vocab's two values), onehot (one value
    /// per verb and per noun, 1 for the word said), word2vec:PATH (text or binary) or
    /// glove:PATH. One-hot and embeddings widen the command columns to
    /// command.verb.0..k-1 and command.noun.0..k-1 (verb vector, then noun vector).
    #[arg(long, default_value = "table3", value_name = "ENCODER")]
    encoder: String,
    /// Fail on command words the vocab does not know, instead of ignoring them.
    #[arg(long)]
    strict_words: bool,
    /// Store each chosen camera frame's bytes in the dataset (cam.image: the recorded PNG or
    /// JPEG, or PNG for PPM frames and raw ROS images), so it stands alone without the
    /// recording. Without it the dataset keeps each frame's stamp and reference only.
    #[arg(long)]
    embed_images: bool,
    /// Array datasets: keep only this split (train, test: the suffix of the folder names). The
    /// vocab is built from every split, so each split's file encodes words alike.
    #[arg(long, value_name = "NAME")]
    split: Option<String>,
    /// ROS bags: the reader. auto = native for .mcap files and MCAP bag folders, rosbags (Python) otherwise.
    #[arg(long, value_enum, default_value_t = ReaderArg::Auto)]
    reader: ReaderArg,
    /// ROS bags: sample times from the message's header.stamp, or the bag's log (receive) time.
    #[arg(long, value_enum, default_value_t = StampArg::Header)]
    stamp: StampArg,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Also write a LeRobot v3.0 dataset folder (robot type from the layout, icub for the
    /// icub43 layouts; an existing one is replaced only with --force).
    /// See `mtdata export lerobot --help` for what it holds.
    #[arg(long, value_name = "DIR")]
    lerobot: Option<PathBuf>,
}

/// Which ROS reader (`--reader`), shared with `inspect`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub(super) enum ReaderArg {
    Auto,
    Native,
    Python,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum StampArg {
    Header,
    Log,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum OnGapArg {
    Split,
    Error,
}

impl IngestArgs {
    /// The library's settings for these flags.
    fn settings(&self) -> IngestSettings {
        IngestSettings {
            layout: self.layout.clone(),
            rate_hz: self.rate_hz,
            on_gap: match self.on_gap {
                OnGapArg::Split => mtdata_align::OnGap::Split,
                OnGapArg::Error => mtdata_align::OnGap::Error,
            },
            lenient: self.lenient,
            command: self.command.clone(),
            manifest: self.manifest.clone(),
            vocab: self.vocab.clone(),
            encoder: self.encoder.clone(),
            strict_words: self.strict_words,
            embed_images: self.embed_images,
            split: self.split.clone(),
            reader: match self.reader {
                ReaderArg::Auto => ReaderChoice::Auto,
                ReaderArg::Native => ReaderChoice::Native,
                ReaderArg::Python => ReaderChoice::Python,
            },
            stamp: match self.stamp {
                StampArg::Header => StampSource::Header,
                StampArg::Log => StampSource::Log,
            },
        }
    }
}

pub fn run(args: IngestArgs) -> anyhow::Result<()> {
    let settings = args.settings();
    // The outputs are checked against every input before anything is read.
    let mut inputs: Vec<&Path> = args.inputs.iter().map(PathBuf::as_path).collect();
    inputs.extend(settings.files_read());
    let output = outputs::parquet(&args.output, &inputs, args.force)?;
    let lerobot_dir = args
        .lerobot
        .as_deref()
        .map(|dir| outputs::dir(dir, mtdata_lerobot::is_export_entry, &inputs, args.force))
        .transpose()?;
    let bar = super::report::bar(
        args.inputs.len() as u64,
        "{bar:30} {pos}/{len} inputs, {elapsed} {msg}",
    );
    let ingested = ingest(&args.inputs, &settings, &mut |at| {
        bar.set_position(at.done as u64);
        if let Some(input) = at.input {
            bar.set_message(input.display().to_string());
        }
        ControlFlow::Continue(())
    });
    bar.finish_and_clear();
    let ingested = ingested.map_err(|e| match e {
        mtdata_dataset::Error::Rate { rate_hz } => anyhow::anyhow!(
            "--rate-hz must be a positive number of steps per second, found {rate_hz}"
        ),
        e => e.into(),
    })?;
    let Ingested {
        dataset,
        summaries,
        rate_hz,
        built_vocab,
    } = ingested;
    // A vocab built from an array dataset's sentences goes beside the output,
    // checked like it before anything is written.
    let vocab_out = built_vocab
        .as_ref()
        .map(|_| outputs::file(&vocab_path(&output), &inputs, args.force))
        .transpose()?;
    // The outputs are built under temporary names and published at the end
    // (the dataset first), so a failure or a kill leaves none half-written.
    let mut file = mtdata_output::AtomicFile::create(&output)?;
    dataset.write_to(&mut file, &output)?;
    let vocab_file = match (&vocab_out, &built_vocab) {
        (Some(path), Some(text)) => {
            let mut f = mtdata_output::AtomicFile::create(path)?;
            f.write_all(text.as_bytes())?;
            Some(f)
        }
        _ => None,
    };
    let exported = match &lerobot_dir {
        Some(dir) => {
            let options = mtdata_lerobot::ExportOptions {
                force: args.force.force,
                ..Default::default()
            };
            Some(mtdata_lerobot::export_staged(&dataset, dir, &options)?)
        }
        None => None,
    };
    file.commit()?;
    if let Some(f) = vocab_file {
        f.commit()?;
    }
    let exported = match exported {
        Some((staged, summary)) => {
            staged.commit()?;
            Some(summary)
        }
        None => None,
    };
    if let Some(s) = &exported
        && !report::quiet()
    {
        eprintln!(
            "wrote {}: LeRobot v3.0, {}, {} frames",
            s.dir.display(),
            report::plural(s.episodes, "episode", "episodes"),
            s.frames
        );
    }
    let mut out = std::io::stdout().lock();
    if args.json {
        let json = serde_json::json!({ "output": args.output, "inputs": summaries });
        writeln!(out, "{}", serde_json::to_string_pretty(&json)?)?;
    } else if report::quiet() {
        // Only what was lost or changed, as warnings.
        for summary in &summaries {
            let mut text = Vec::new();
            print_summary(&mut text, summary)?;
            let text = String::from_utf8_lossy(&text);
            if let Some((first, rest)) = text.trim_end().split_once('\n') {
                report::warning(format!("{first}\n{rest}"));
            }
        }
    } else {
        let (arrays, recordings): (Vec<&InputSummary>, Vec<&InputSummary>) =
            summaries.iter().partition(|s| is_array(s));
        for summary in recordings {
            print_summary(&mut out, summary)?;
        }
        if !arrays.is_empty() {
            print_arrays(&mut out, &arrays, &dataset, rate_hz)?;
        }
        if let Some(path) = &vocab_out {
            writeln!(
                out,
                "wrote {}: the vocab built from the descriptions (edit it, then give it with --vocab)",
                path.display()
            )?;
        }
        let rows: usize = dataset.sequences.iter().map(|s| s.len()).sum();
        writeln!(
            out,
            "wrote {}: {}, {rows} rows, {} columns at {rate_hz} Hz",
            args.output.display(),
            report::plural(dataset.sequences.len(), "sequence", "sequences"),
            dataset.column_count()
        )?;
    }
    Ok(())
}

/// `data.parquet` -> `data.vocab.toml`: where a built vocab goes.
fn vocab_path(output: &Path) -> PathBuf {
    output.with_extension("vocab.toml")
}

/// Whether a summary is of an array dataset's sequence (no stamps).
fn is_array(s: &InputSummary) -> bool {
    s.reader
        .as_deref()
        .is_some_and(|r| r.ends_with("(no stamps)"))
}

/// Array datasets' sequences in a few lines (one summary per sequence
/// would be thousands): sequences per split, steps, and one example of a
/// description and its encoding. `-v` lists every sequence.
fn print_arrays(
    out: &mut impl Write,
    arrays: &[&InputSummary],
    dataset: &mtdata_dataset::dataset::Dataset,
    rate_hz: f64,
) -> std::io::Result<()> {
    if report::verbose() {
        for s in arrays {
            print_summary(out, s)?;
        }
        return Ok(());
    }
    let mut splits: std::collections::BTreeMap<&str, (usize, usize)> = Default::default();
    for seq in &dataset.sequences {
        let entry = splits
            .entry(seq.split.as_deref().unwrap_or("-"))
            .or_default();
        entry.0 += 1;
        entry.1 += seq.len();
    }
    let reader = arrays
        .first()
        .and_then(|s| s.reader.clone())
        .unwrap_or_default();
    let parts: Vec<String> = splits
        .iter()
        .map(|(split, (n, steps))| format!("{split}: {n} sequences, {steps} steps"))
        .collect();
    writeln!(
        out,
        "array dataset read by {reader}, steps at {rate_hz} Hz from the layout: {}",
        parts.join("; ")
    )?;
    if let Some(c) = arrays.iter().find_map(|s| s.command.as_ref()) {
        let encoded = encoded_as(c);
        writeln!(
            out,
            "  for example \"{}\" (from {}){encoded}",
            c.text, c.origin
        )?;
    }
    Ok(())
}

/// ` -> lift ball [0.8, 0.2]`: what a command was encoded as, if it was.
fn encoded_as(c: &mtdata_dataset::assembly::CommandSummary) -> String {
    if c.words.is_empty() {
        return String::new();
    }
    format!(" -> {} {:?}", c.words.join(" "), c.values)
}

/// One input's summary: under the default level one line, plus a line for
/// anything lost, changed or split (skipped lines, reorders, dropped
/// samples, gaps, ignored words), which is never hidden; with `-v` every
/// stream and sequence as well.
fn print_summary(out: &mut impl Write, s: &InputSummary) -> std::io::Result<()> {
    let verbose = report::verbose();
    let reader = s
        .reader
        .as_ref()
        .map_or(String::new(), |r| format!(" (read by {r})"));
    let steps: usize = s.sequences.iter().map(|q| q.steps).sum();
    let seconds: f64 = s.sequences.iter().map(|q| q.duration_s).sum();
    let encoded = s.command.as_ref().map(encoded_as);
    if verbose {
        writeln!(out, "{}{reader}", s.input.display())?;
        if let (Some(c), Some(encoded)) = (&s.command, &encoded) {
            writeln!(out, "  command \"{}\" (from {}){encoded}", c.text, c.origin)?;
        }
    } else {
        let command = match (&s.command, &encoded) {
            (Some(c), Some(encoded)) => format!(", \"{}\"{encoded}", c.text),
            _ => String::new(),
        };
        writeln!(
            out,
            "{}{reader}: {}, {steps} steps, {seconds:.2} s{command}",
            s.input.display(),
            report::plural(s.sequences.len(), "sequence", "sequences"),
        )?;
    }
    if let Some(c) = &s.command
        && !c.ignored.is_empty()
    {
        writeln!(
            out,
            "  ignored words not in the vocab: {}",
            c.ignored.join(", ")
        )?;
    }
    if verbose {
        for seq in &s.sequences {
            writeln!(
                out,
                "  sequence {}: {} steps, {:.2} s",
                seq.id, seq.steps, seq.duration_s
            )?;
        }
    }
    for st in &s.streams {
        let mut notes = Vec::new();
        if !st.skipped.is_empty() {
            notes.push(report::plural(
                st.skipped.len(),
                "line skipped",
                "lines skipped",
            ));
        }
        if let Some(f) = &st.frames
            && !f.skipped.is_empty()
        {
            let (frame, why) = &f.skipped[0];
            notes.push(format!(
                "{} (first: {frame}: {why})",
                report::plural(f.skipped.len(), "frame skipped", "frames skipped")
            ));
        }
        if let Some(line) = st.truncated_tail {
            notes.push(format!("cut-off last line {line} skipped"));
        }
        if st.reordered > 0 {
            notes.push(format!("{} reordered", st.reordered));
        }
        if st.duplicates_dropped > 0 {
            notes.push(report::plural(
                st.duplicates_dropped,
                "sample dropped for a repeated stamp (the last is kept)",
                "samples dropped for repeated stamps (the last of each is kept)",
            ));
        }
        if notes.is_empty() && !verbose {
            continue;
        }
        let notes = if notes.is_empty() {
            String::new()
        } else {
            format!("; {}", notes.join("; "))
        };
        match &st.frames {
            Some(f) => writeln!(
                out,
                "  stream {} <- {}: {} frames{}{notes}",
                st.group,
                st.port,
                st.samples,
                f.shape.map_or(String::new(), |s| format!(
                    " of {}x{}x{}",
                    s.height, s.width, s.channels
                )),
            )?,
            None => writeln!(
                out,
                "  stream {} <- {}: {} samples, {} values{notes}",
                st.group, st.port, st.samples, st.width
            )?,
        }
    }
    for g in &s.gaps {
        writeln!(
            out,
            "  gap in {} at {:.3} s into the recording (unix {:.6}): {:.3} s ({})",
            g.stream, g.after_session_s, g.after_s, g.duration_s, g.cause
        )?;
    }
    for d in &s.dropped_parts {
        writeln!(
            out,
            "  dropped a part of {} from {:.3} to {:.3} s into the recording (shorter than 2 steps)",
            report::plural(d.steps, "step", "steps"),
            d.start_session_s,
            d.end_session_s
        )?;
    }
    Ok(())
}
