//! `mtdata vocab init|add|set|remove|rename|alias`: editing a vocab file.

use std::path::PathBuf;

use anyhow::bail;
use mtdata_vocab::TABLE3_TOML;
use mtdata_vocab::edit::{Edit, edit_file};

use super::EditVocabArg;

/// Write an editable copy of the shipped Table III vocabulary, with its comments.
#[derive(Debug, clap::Args)]
pub struct InitArgs {
    /// The file to create.
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// Replace the file if it exists.
    #[arg(long)]
    force: bool,
}

/// Add a word to a slot (a verb, a noun, or a slot the file declares) with its value
///
/// Example: mtdata vocab add noun box 0.9 --vocab my-vocab.toml
/// With named slots ([slots.colour] in the file):
///          mtdata vocab add colour green 0.5 --vocab prae.toml
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct AddArgs {
    /// Which slot: verb or noun for Table III, else a slot of the file (`mtdata vocab list` shows them).
    #[arg(value_name = "SLOT")]
    kind: String,
    /// The phrase, e.g. box or "slide left" (quote phrases with spaces).
    phrase: String,
    /// Its value, distinct from the slot's other words' and inside the file's range.
    #[arg(allow_negative_numbers = true)]
    value: f64,
    #[command(flatten)]
    vocab: EditVocabArg,
}

/// Change the value of a verb or noun.
///
/// The slot may be given first, as add takes it: both of these work.
///   mtdata vocab set box 0.95 --vocab my-vocab.toml
///   mtdata vocab set noun box 0.95 --vocab my-vocab.toml
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    override_usage = "mtdata vocab set [OPTIONS] [SLOT] <PHRASE> <VALUE>"
)]
pub struct SetArgs {
    /// [SLOT] PHRASE VALUE: an existing word (a verb, a noun, or of a named slot), and its new value.
    #[arg(num_args = 2..=3, required = true, value_name = "WORDS", allow_negative_numbers = true)]
    words: Vec<String>,
    #[command(flatten)]
    vocab: EditVocabArg,
}

/// Remove a verb or noun (and the aliases that stand for it), or an alias.
#[derive(Debug, clap::Args)]
#[command(override_usage = "mtdata vocab remove [OPTIONS] [SLOT] <PHRASE>")]
pub struct RemoveArgs {
    /// [SLOT] PHRASE: an existing word or alias.
    #[arg(num_args = 1..=2, required = true, value_name = "WORDS")]
    words: Vec<String>,
    #[command(flatten)]
    vocab: EditVocabArg,
}

/// Rename a verb, noun or alias; aliases of a renamed entry follow it.
#[derive(Debug, clap::Args)]
#[command(override_usage = "mtdata vocab rename [OPTIONS] [SLOT] <FROM> <TO>")]
pub struct RenameArgs {
    /// [SLOT] FROM TO: the current phrase and the new one.
    #[arg(num_args = 2..=3, required = true, value_name = "WORDS")]
    words: Vec<String>,
    #[command(flatten)]
    vocab: EditVocabArg,
}

/// Add an alias (a synonym) for a verb or noun, e.g. raise for lift.
#[derive(Debug, clap::Args)]
#[command(override_usage = "mtdata vocab alias [OPTIONS] [SLOT] <ALIAS> <TARGET>")]
pub struct AliasArgs {
    /// [SLOT] ALIAS TARGET: the new alias, and the word it stands for.
    #[arg(num_args = 2..=3, required = true, value_name = "WORDS")]
    words: Vec<String>,
    #[command(flatten)]
    vocab: EditVocabArg,
}

/// The words after an optional leading slot (`verb`, `noun`, ...), which
/// every edit takes as `add` does. With a slot, the entry named at
/// `checked` (an index into the rest) must be of that slot.
fn after_kind(
    words: &[String],
    n: usize,
    checked: usize,
    vocab: &EditVocabArg,
) -> anyhow::Result<Vec<String>> {
    if words.len() == n {
        return Ok(words.to_vec());
    }
    let path = vocab.path()?;
    let table = mtdata_vocab::Vocab::load(path)?;
    let kind = words[0].as_str();
    if table.slot_index(kind).is_none() {
        bail!(
            "`{kind}` is not a slot of {}: give one of {} before the {}, or leave it out",
            path.display(),
            table.slot_names().join(", "),
            if n == 1 { "phrase" } else { "phrases" }
        );
    }
    let rest = words[1..].to_vec();
    let phrase = &rest[checked];
    match table.lookup(phrase) {
        Some((found, entry)) if found != kind => bail!(
            "\"{phrase}\" is a {} (= {}) in {}, not a {}; give `{}` or leave the slot out",
            found,
            entry.phrase,
            path.display(),
            kind,
            found
        ),
        _ => Ok(rest),
    }
}

pub fn init(args: InitArgs) -> anyhow::Result<()> {
    if args.file.exists() && !args.force {
        bail!(
            "{} already exists; pass --force to replace it, or pick another name",
            args.file.display()
        );
    }
    mtdata_output::write_atomic(&args.file, TABLE3_TOML.as_bytes())
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", args.file.display()))?;
    super::super::report::done(format!(
        "wrote {} (Table III); edit it with `mtdata vocab add|set|remove|rename|alias ... --vocab {}`",
        args.file.display(),
        args.file.display()
    ));
    Ok(())
}

fn apply(vocab: &EditVocabArg, edit: Edit) -> anyhow::Result<()> {
    let path = vocab.path()?;
    let edited = edit_file(path, &edit)?;
    println!("{}: {}", path.display(), edited.summary);
    Ok(())
}

pub fn add(args: AddArgs) -> anyhow::Result<()> {
    let edit = Edit::Add {
        slot: args.kind,
        phrase: args.phrase,
        value: args.value,
    };
    apply(&args.vocab, edit)
}

pub fn set(args: SetArgs) -> anyhow::Result<()> {
    let w = after_kind(&args.words, 2, 0, &args.vocab)?;
    let value: f64 = w[1].parse().map_err(|_| {
        anyhow::anyhow!(
            "`{}` is not a value: give a number, e.g. mtdata vocab set {} 0.95",
            w[1],
            w[0]
        )
    })?;
    let edit = Edit::Set {
        phrase: w[0].clone(),
        value,
    };
    apply(&args.vocab, edit)
}

pub fn remove(args: RemoveArgs) -> anyhow::Result<()> {
    let w = after_kind(&args.words, 1, 0, &args.vocab)?;
    apply(
        &args.vocab,
        Edit::Remove {
            phrase: w[0].clone(),
        },
    )
}

pub fn rename_phrase(args: RenameArgs) -> anyhow::Result<()> {
    let w = after_kind(&args.words, 2, 0, &args.vocab)?;
    let edit = Edit::Rename {
        from: w[0].clone(),
        to: w[1].clone(),
    };
    apply(&args.vocab, edit)
}

pub fn alias(args: AliasArgs) -> anyhow::Result<()> {
    let w = after_kind(&args.words, 2, 1, &args.vocab)?;
    let edit = Edit::Alias {
        alias: w[0].clone(),
        target: w[1].clone(),
    };
    apply(&args.vocab, edit)
}
