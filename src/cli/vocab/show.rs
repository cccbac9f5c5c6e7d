//! `mtdata vocab list|check`: showing and validating a vocab file.

use std::io::Write;

use mtdata_vocab::{Kind, Vocab};

use super::VocabArg;

/// List the verbs and nouns with their values and aliases, the stopwords and the range.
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
    for kind in [Kind::Verb, Kind::Noun] {
        writeln!(out, "{kind}s:")?;
        let width = vocab
            .entries(kind)
            .iter()
            .map(|e| e.phrase.chars().count())
            .max()
            .unwrap_or(0);
        for e in vocab.entries(kind) {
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
        let json = serde_json::json!({
            "source": vocab.source(),
            "ok": true,
            "verbs": vocab.verbs().len(),
            "nouns": vocab.nouns().len(),
            "aliases": aliases,
            "stopwords": vocab.stopwords().len(),
        });
        println!("{json}");
    } else {
        println!(
            "{}: ok, {} verbs, {} nouns, {aliases} aliases, {} stopwords",
            vocab.source(),
            vocab.verbs().len(),
            vocab.nouns().len(),
            vocab.stopwords().len()
        );
    }
    Ok(())
}

fn to_json(vocab: &Vocab) -> serde_json::Value {
    let entries = |kind: Kind| -> Vec<serde_json::Value> {
        vocab
            .entries(kind)
            .iter()
            .map(
                |e| serde_json::json!({"phrase": e.phrase, "value": e.value, "aliases": e.aliases}),
            )
            .collect()
    };
    let range = vocab.range();
    serde_json::json!({
        "name": vocab.name(),
        "source": vocab.source(),
        "range": [range.start(), range.end()],
        "stopwords": vocab.stopwords(),
        "verbs": entries(Kind::Verb),
        "nouns": entries(Kind::Noun),
    })
}
