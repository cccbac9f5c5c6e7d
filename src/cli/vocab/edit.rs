//! `mtdata vocab init|add|set|remove|rename|alias`: editing a vocab file.

use std::path::PathBuf;

use anyhow::bail;
use mtdata_vocab::edit::{Edit, edit_file};
use mtdata_vocab::{Kind, TABLE3_TOML};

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

/// Add a verb or noun with its value
///
/// Example: mtdata vocab add noun box 0.9 --vocab my-vocab.toml
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct AddArgs {
    /// Which table.
    #[arg(value_enum)]
    kind: KindArg,
    /// The phrase, e.g. box or "slide left" (quote phrases with spaces).
    phrase: String,
    /// Its value, distinct from the other verbs' (or nouns') and inside the file's range.
    #[arg(allow_negative_numbers = true)]
    value: f64,
    #[command(flatten)]
    vocab: EditVocabArg,
}

/// Change the value of a verb or noun.
#[derive(Debug, clap::Args)]
pub struct SetArgs {
    /// An existing verb or noun.
    phrase: String,
    /// The new value.
    #[arg(allow_negative_numbers = true)]
    value: f64,
    #[command(flatten)]
    vocab: EditVocabArg,
}

/// Remove a verb or noun (and the aliases that stand for it), or an alias.
#[derive(Debug, clap::Args)]
pub struct RemoveArgs {
    /// An existing verb, noun or alias.
    phrase: String,
    #[command(flatten)]
    vocab: EditVocabArg,
}

/// Rename a verb, noun or alias; aliases of a renamed entry follow it.
#[derive(Debug, clap::Args)]
pub struct RenameArgs {
    /// The current phrase.
    from: String,
    /// The new phrase.
    to: String,
    #[command(flatten)]
    vocab: EditVocabArg,
}

/// Add an alias (a synonym) for a verb or noun, e.g. raise for lift.
#[derive(Debug, clap::Args)]
pub struct AliasArgs {
    /// The new alias.
    alias: String,
    /// The verb or noun it stands for.
    target: String,
    #[command(flatten)]
    vocab: EditVocabArg,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum KindArg {
    Verb,
    Noun,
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
    let kind = match args.kind {
        KindArg::Verb => Kind::Verb,
        KindArg::Noun => Kind::Noun,
    };
    let edit = Edit::Add {
        kind,
        phrase: args.phrase,
        value: args.value,
    };
    apply(&args.vocab, edit)
}

pub fn set(args: SetArgs) -> anyhow::Result<()> {
    let edit = Edit::Set {
        phrase: args.phrase,
        value: args.value,
    };
    apply(&args.vocab, edit)
}

pub fn remove(args: RemoveArgs) -> anyhow::Result<()> {
    apply(
        &args.vocab,
        Edit::Remove {
            phrase: args.phrase,
        },
    )
}

pub fn rename_phrase(args: RenameArgs) -> anyhow::Result<()> {
    let edit = Edit::Rename {
        from: args.from,
        to: args.to,
    };
    apply(&args.vocab, edit)
}

pub fn alias(args: AliasArgs) -> anyhow::Result<()> {
    let edit = Edit::Alias {
        alias: args.alias,
        target: args.target,
    };
    apply(&args.vocab, edit)
}
