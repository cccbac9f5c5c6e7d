//! `mtdata vocab list|check`: showing and validating a vocab file.

use std::io::Write;

use mtdata_vocab::Vocab;

use super::VocabArg;

/// List each slot's words (verbs and nouns for Table III) with their values and aliases, the stopwords and the range.
#[derive(Debug, clap::Args)]
pub struct ListArgs {
    #[command(flatten)]
    vocab: VocabArg,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
}

/// Validate a vocab file; errors give file, line and column.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    #[command(flatten)]
    vocab: VocabArg,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
}

pub fn list(args: ListArgs) -> anyhow::Result<()> {
    let vocab = args.vocab.load()?;
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&to_json(&vocab))?)?;
        return Ok(());
    }
    let range = vocab.range();
    writeln!(
        out,
        "{} ({}), values in [{}, {}]",
        vocab.name(),
        vocab.source(),
        range.start(),
        range.end()
    )?;
    for slot in vocab.slots() {
        writeln!(out, "{}s:", slot.name)?;
        let width = slot
            .entries
            .iter()
            .map(|e| e.phrase.chars().count())
            .max()
            .unwrap_or(0);
        for e in &slot.entries {
            let aliases = if e.aliases.is_empty() {
                String::new()
            } else {
                format!("  (also: {})", e.aliases.join(", "))
            };
            writeln!(out, "  {:<width$}  {:?}{aliases}", e.phrase, e.value)?;
        }
    }
    writeln!(out, "stopwords: {}", vocab.stopwords().join(", "))?;
    Ok(())
}

pub fn check(args: CheckArgs) -> anyhow::Result<()> {
    let vocab = args.vocab.load()?;
    let aliases = vocab.aliases().count();
    if args.json {
        // One count per slot: `verbs`, `nouns` for Table III.
        let mut json = serde_json::json!({"source": vocab.source(), "ok": true});
        for slot in vocab.slots() {
            json[format!("{}s", slot.name)] = slot.entries.len().into();
        }
        json["aliases"] = aliases.into();
        json["stopwords"] = vocab.stopwords().len().into();
        println!("{json}");
    } else {
        let counts: Vec<String> = vocab
            .slots()
            .iter()
            .map(|s| format!("{} {}s", s.entries.len(), s.name))
            .collect();
        println!(
            "{}: ok, {}, {aliases} aliases, {} stopwords",
            vocab.source(),
            counts.join(", "),
            vocab.stopwords().len()
        );
    }
    Ok(())
}

fn to_json(vocab: &Vocab) -> serde_json::Value {
    let entries = |slot: &mtdata_vocab::Slot| -> Vec<serde_json::Value> {
        slot.entries
            .iter()
            .map(
                |e| serde_json::json!({"phrase": e.phrase, "value": e.value, "aliases": e.aliases}),
            )
            .collect()
    };
    let range = vocab.range();
    let mut json = serde_json::json!({
        "name": vocab.name(),
        "source": vocab.source(),
        "range": [range.start(), range.end()],
        "stopwords": vocab.stopwords(),
        "slots": vocab.slot_names(),
    });
    // One list per slot: `verbs`, `nouns` for Table III.
    for slot in vocab.slots() {
        json[format!("{}s", slot.name)] = entries(slot).into();
    }
    json
}
