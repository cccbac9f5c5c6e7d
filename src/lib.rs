//! mtdata: robot recordings to aligned, fixed-rate training sequences for
//! multiple-time-scale recurrent networks (MTRNN, MTGRU).
//!
//! This crate is the glue and the only place Parquet (polars) is used:
//! [`layout`] (which streams make a dataset vector), [`command`] (where each
//! input's spoken command comes from), [`convert`] (session in, sequences
//! out) and [`dataset`] (the Parquet file). The parsers live in
//! `mtdata-ingest`, the resampling in `mtdata-align`, command encoding in
//! `mtdata-vocab`. The `mtdata` binary is a thin CLI over these.
//!
//! ```no_run
//! use mtdata::layout::Layout;
//! use mtdata::convert::{ingest_yarp, IngestOptions};
//!
//! let layout = Layout::resolve("icub43")?;
//! let encoder = mtdata_vocab::encoder::TableEncoder::new(mtdata_vocab::Vocab::table3());
//! let options = IngestOptions {
//!     layout: &layout,
//!     rate_hz: layout.rate_hz,
//!     on_gap: mtdata_align::OnGap::Split,
//!     parse: Default::default(),
//!     encoder: &encoder,
//!     strict_words: false,
//! };
//! let command = Some(("grasp the ball".to_string(), "example".to_string()));
//! let (sequences, summary) = ingest_yarp("session".as_ref(), command, &options)?;
//! println!("{} sequences, {} gaps", sequences.len(), summary.gaps.len());
//! # Ok::<(), mtdata::Error>(())
//! ```

pub mod analysis;
pub mod command;
pub mod convert;
pub mod convert_ros;
pub mod dataset;
pub mod error;
pub mod icub_synth;
pub mod inspect;
pub mod layout;
pub mod learn;
pub mod lerobot;
pub mod meta;
pub mod plot;
pub mod samples;

pub use error::{Error, Result};

/// The mtdata version, recorded in every dataset.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
