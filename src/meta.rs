//! The keys of a dataset file's `mtdata.*` metadata (the Parquet footer's
//! key-value pairs): the one place they are spelled. Every reader and
//! writer, the tests among them, names them through these constants.
//!
//! What each value holds:
//! - [`VERSION`]: the mtdata version that wrote the file;
//! - [`LAYOUT`], [`LAYOUT_NAME`]: the layout's TOML text and its name;
//! - [`RATE_HZ`]: the fixed rate of the sequences;
//! - [`ENCODER`], [`ENCODER_RECORD`]: the command encoder's kind and its
//!   JSON record; [`COMMAND_COLUMNS`]: the command columns (JSON list);
//!   [`VOCAB`], [`VOCAB_SOURCE`]: the vocab's TOML text and where it came
//!   from;
//! - [`SOURCES`]: the recordings ingested, with their counts (JSON);
//! - [`SYNTH`]: the synthetic set a file was generated as (`case1`);
//! - [`LEROBOT`]: what a LeRobot import came from (JSON);
//! - [`PREDICTIONS`], [`GENERATED`], [`ACTIVITY`]: what `eval`, `generate`
//!   and `activity` wrote (JSON).

/// The mtdata version that wrote the file.
pub const VERSION: &str = "mtdata.version";
/// The layout's TOML text.
pub const LAYOUT: &str = "mtdata.layout";
/// The layout's name.
pub const LAYOUT_NAME: &str = "mtdata.layout_name";
/// The sequences' fixed rate, Hz.
pub const RATE_HZ: &str = "mtdata.rate_hz";
/// The command encoder's kind (`table`, `word2vec`, ...).
pub const ENCODER: &str = "mtdata.encoder";
/// The command encoder's record (JSON).
pub const ENCODER_RECORD: &str = "mtdata.encoder_record";
/// The command columns (JSON list of names).
pub const COMMAND_COLUMNS: &str = "mtdata.command_columns";
/// The vocab's TOML text.
pub const VOCAB: &str = "mtdata.vocab";
/// Where the vocab came from.
pub const VOCAB_SOURCE: &str = "mtdata.vocab_source";
/// The recordings ingested (JSON).
pub const SOURCES: &str = "mtdata.sources";
/// The synthetic set the file was generated as.
pub const SYNTH: &str = "mtdata.synth";
/// What a LeRobot import came from (JSON).
pub const LEROBOT: &str = "mtdata.lerobot";
/// What `mtdata eval` predicted (JSON).
pub const PREDICTIONS: &str = "mtdata.predictions";
/// What `mtdata generate` generated (JSON).
pub const GENERATED: &str = "mtdata.generated";
/// What `mtdata activity` computed (JSON).
pub const ACTIVITY: &str = "mtdata.activity";
