//! `mtdata vocab`: the command vocabulary (Table III by default): show,
//! check, edit, encode and decode.

mod code;
mod edit;
mod show;

use std::path::{Path, PathBuf};

use anyhow::bail;
use mtdata_vocab::Vocab;
use mtdata_vocab::encoder::{Encoder, EncoderChoice};

/// Show, check and edit the command vocabulary, and encode commands or decode
/// values with it.
///
/// The vocabulary maps each verb and noun of a spoken command to a value (Table III of
/// the paper by default, built into mtdata). To use other words, make an editable copy
/// and pass it with --vocab, here and to `mtdata ingest`:
///
///   mtdata vocab init my-vocab.toml
///   mtdata vocab add noun box 0.9 --vocab my-vocab.toml
///   mtdata vocab encode "grasp the box" --vocab my-vocab.toml      # 0.7 0.9
///   mtdata vocab decode 0.71 0.19                                   # grasp ball
///
/// Edits keep the file's comments and order, and are refused (file unchanged) when they
/// would break the table: a repeated phrase or alias, two verbs or two nouns with the same
/// value, or a value outside the file's range.
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct VocabArgs {
    #[command(subcommand)]
    which: VocabWhich,
}

#[derive(Debug, clap::Subcommand)]
enum VocabWhich {
    Init(edit::InitArgs),
    List(show::ListArgs),
    Check(show::CheckArgs),
    Add(edit::AddArgs),
    Set(edit::SetArgs),
    Remove(edit::RemoveArgs),
    Rename(edit::RenameArgs),
    Alias(edit::AliasArgs),
    Encode(code::EncodeArgs),
    Decode(code::DecodeArgs),
}

pub fn run(args: VocabArgs) -> anyhow::Result<()> {
    match args.which {
        VocabWhich::Init(a) => edit::init(a),
        VocabWhich::List(a) => show::list(a),
        VocabWhich::Check(a) => show::check(a),
        VocabWhich::Add(a) => edit::add(a),
        VocabWhich::Set(a) => edit::set(a),
        VocabWhich::Remove(a) => edit::remove(a),
        VocabWhich::Rename(a) => edit::rename_phrase(a),
        VocabWhich::Alias(a) => edit::alias(a),
        VocabWhich::Encode(a) => code::encode(a),
        VocabWhich::Decode(a) => code::decode(a),
    }
}

/// `--vocab` for commands that read the vocabulary.
#[derive(Debug, clap::Args)]
struct VocabArg {
    /// A vocab TOML file (default: the shipped Table III).
    #[arg(long, value_name = "FILE")]
    vocab: Option<PathBuf>,
}

impl VocabArg {
    fn load(&self) -> anyhow::Result<Vocab> {
        Ok(Vocab::load_or_table3(self.vocab.as_deref())?)
    }
}

/// `--vocab` for commands that edit it: required, with a hint when missing.
#[derive(Debug, clap::Args)]
struct EditVocabArg {
    /// The vocab TOML file to edit (make one with `mtdata vocab init FILE`).
    #[arg(long, value_name = "FILE")]
    vocab: Option<PathBuf>,
}

impl EditVocabArg {
    fn path(&self) -> anyhow::Result<&Path> {
        match &self.vocab {
            Some(path) => Ok(path),
            None => bail!(
                "the shipped Table III is built into mtdata and cannot be edited; make an editable copy with `mtdata vocab init my-vocab.toml`, then pass `--vocab my-vocab.toml`"
            ),
        }
    }
}

/// `--encoder` for encode and decode.
#[derive(Debug, clap::Args)]
struct EncoderArg {
    /// How commands become numbers: table3 (the vocab's values, 2 numbers), onehot
    /// (one channel per verb and per noun), word2vec:PATH (word2vec text or binary file) or glove:PATH (GloVe text file);
    /// embeddings give the verb's vector then the noun's.
    #[arg(long, default_value = "table3", value_name = "ENCODER")]
    encoder: String,
}

impl EncoderArg {
    fn build(&self, vocab: Vocab) -> anyhow::Result<Box<dyn Encoder>> {
        let choice: EncoderChoice = self.encoder.parse()?;
        Ok(choice.build(vocab)?)
    }
}
