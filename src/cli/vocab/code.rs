//! `mtdata vocab encode|decode`: commands to numbers and back.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use mtdata_dataset::dataset::Dataset;
use mtdata_run::analysis::codec::CommandCodec;
use mtdata_vocab::Decoding;

use super::{EncoderArg, VocabArg};

/// Encode a spoken command: print its values (the verb's, then the noun's)
///
/// Case, punctuation and stopwords are ignored; unknown words are reported on stderr
/// and ignored, unless --strict-words.
///
/// Example: mtdata vocab encode "Lift the ball."      # prints 0.8 0.2
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct EncodeArgs {
    /// The command; several arguments are joined with spaces.
    #[arg(required = true, value_name = "TEXT")]
    text: Vec<String>,
    #[command(flatten)]
    vocab: VocabArg,
    #[command(flatten)]
    encoder: EncoderArg,
    /// Fail on words the vocab does not know.
    #[arg(long)]
    strict_words: bool,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
}

/// Decode values back to the nearest verb and noun, with their distances
///
/// Give the values (the verb's, then the noun's: 2 for table3, twice the vector size for
/// embeddings), or --dataset to decode every sequence of a dataset with the encoder
/// recorded in it, beside the command it was recorded with.
///
/// Examples: mtdata vocab decode 0.71 0.19            # grasp ball
///           mtdata vocab decode --dataset samples.parquet
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct DecodeArgs {
    /// The values to decode.
    #[arg(
        value_name = "VALUE",
        allow_negative_numbers = true,
        required_unless_present = "dataset",
        conflicts_with = "dataset"
    )]
    values: Vec<f64>,
    /// Decode the command columns of a dataset written by `mtdata ingest`.
    #[arg(long, value_name = "FILE.parquet")]
    dataset: Option<PathBuf>,
    #[command(flatten)]
    vocab: VocabArg,
    #[command(flatten)]
    encoder: EncoderArg,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
}

pub fn encode(args: EncodeArgs) -> anyhow::Result<()> {
    let encoder = args.encoder.build(args.vocab.load()?)?;
    let text = args.text.join(" ");
    let (encoding, values) = encoder.encode(&text, args.strict_words)?;
    let mut out = std::io::stdout().lock();
    if args.json {
        // One key per slot (`verb`, `noun` for Table III), then the values.
        let mut json = serde_json::json!({"text": text});
        for w in &encoding.words {
            json[&w.slot] = w.phrase.clone().into();
        }
        json["values"] = values.into();
        json["ignored"] = encoding.ignored.clone().into();
        writeln!(out, "{json}")?;
        return Ok(());
    }
    let numbers: Vec<String> = values.iter().map(f64::to_string).collect();
    writeln!(out, "{}", numbers.join(" "))?;
    if !encoding.ignored.is_empty() {
        super::super::report::note(format!(
            "ignored words not in the vocab: {}",
            encoding.ignored.join(", ")
        ));
    }
    Ok(())
}

pub fn decode(args: DecodeArgs) -> anyhow::Result<()> {
    if let Some(path) = &args.dataset {
        return decode_dataset(path, args.json);
    }
    let encoder = args.encoder.build(args.vocab.load()?)?;
    let decoded = encoder.decode(&args.values)?;
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{}", decoding_json(&decoded))?;
        return Ok(());
    }
    writeln!(out, "{}", decoded.words())?;
    write_details(&mut out, &decoded)?;
    Ok(())
}

/// A decoding as JSON: `metric`, then per slot `<slot>s` with its
/// candidates nearest first (`verbs`, `nouns` for Table III).
fn decoding_json(decoded: &Decoding) -> serde_json::Value {
    let mut json = serde_json::json!({"metric": decoded.metric});
    for slot in &decoded.slots {
        json[format!("{}s", slot.slot)] = serde_json::json!(slot.candidates);
    }
    json
}

fn write_details(out: &mut impl Write, decoded: &Decoding) -> std::io::Result<()> {
    let metric = match decoded.metric {
        mtdata_vocab::Metric::Absolute => "|value - entry|",
        mtdata_vocab::Metric::Cosine => "1 - cosine",
    };
    for slot in &decoded.slots {
        let (kind, ranked) = (&slot.slot, &slot.candidates);
        let mut parts = ranked
            .iter()
            .map(|s| format!("{} {:.4}", s.phrase, s.distance));
        let best = parts.next().unwrap_or_default();
        let rest: Vec<String> = parts.collect();
        let next = if rest.is_empty() {
            String::new()
        } else {
            format!("   next: {}", rest.join(", "))
        };
        writeln!(out, "  {kind}: {best}{next}   ({metric})")?;
    }
    Ok(())
}

fn decode_dataset(path: &Path, json: bool) -> anyhow::Result<()> {
    let dataset = Dataset::read(path)?;
    // The same reading of the command metadata as recognize and generate use.
    let Some(commands) = CommandCodec::of_dataset(&dataset, path)? else {
        bail!(
            "{} has no command columns with mtdata.command_columns, mtdata.vocab and mtdata.encoder_record metadata; decode works on datasets written by `mtdata ingest` 0.1 or later",
            path.display()
        );
    };
    let (columns, encoder) = (&commands.columns, &commands.encoder);
    let record = encoder.record();
    let index: Vec<usize> = columns
        .iter()
        .map(|c| {
            dataset
                .channels
                .iter()
                .position(|ch| ch == c)
                .with_context(|| format!("{}: command column {c} is missing", path.display()))
        })
        .collect::<anyhow::Result<_>>()?;
    let width = dataset.channels.len();
    let mut rows = Vec::new();
    for seq in &dataset.sequences {
        let Some(first) = seq.values.get(..width) else {
            continue;
        };
        let values: Vec<f64> = index.iter().map(|&i| first[i]).collect();
        let decoded = encoder.decode(&values)?;
        let recorded = seq
            .command
            .as_deref()
            .and_then(|text| encoder.vocab().encode(text).ok())
            .map(|e| e.phrases().join(" "));
        rows.push((seq, decoded, recorded));
    }
    let mut out = std::io::stdout().lock();
    if json {
        let items: Vec<serde_json::Value> = rows
            .iter()
            .map(|(seq, decoded, recorded)| {
                serde_json::json!({
                    "sequence": seq.id,
                    "command": seq.command,
                    "recorded": recorded,
                    "decoded": decoded.words(),
                    "matches": recorded.as_deref() == Some(decoded.words().as_str()),
                    "decoding": decoding_json(decoded),
                })
            })
            .collect();
        let json = serde_json::json!({"encoder": record.kind, "sequences": items});
        writeln!(out, "{}", serde_json::to_string_pretty(&json)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "{} ({} encoder, {} values per command)",
        path.display(),
        record.kind,
        index.len()
    )?;
    for (seq, decoded, recorded) in &rows {
        let verdict = match recorded {
            Some(r) if *r == decoded.words() => "matches the recorded command".to_owned(),
            Some(r) => format!("DIFFERS from the recorded command ({r})"),
            None => "no recorded command to compare".to_owned(),
        };
        let distances: Vec<String> = decoded
            .slots
            .iter()
            .map(|s| format!("{} {:.4}", s.slot, s.candidates[0].distance))
            .collect();
        writeln!(
            out,
            "{}: {}  ({}) {verdict}",
            seq.id,
            decoded.words(),
            distances.join(", ")
        )?;
    }
    Ok(())
}
