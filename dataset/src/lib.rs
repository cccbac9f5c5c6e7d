//! The mtdata dataset pipeline: robot recordings in, aligned fixed-rate
//! sequences out, and the Parquet file that holds them.
//!
//! [`layout`] says which streams make a dataset vector, [`command_source`]
//! where each input's spoken command comes from, [`yarp_session`] and
//! [`ros_bag`] are the sources that read one session or bag into streams,
//! and [`assembly`] turns any source's streams into sequences (alignment,
//! picked groups, camera frames, commands, summaries); [`pipeline`] is
//! `mtdata ingest` as one call, [`dataset`] is the Parquet file (and
//! [`folder`] a folder of them) and [`meta`] its typed metadata; [`frames`]
//! checks and encodes camera frames; [`kind`] says what a path is, so that
//! a path of the wrong kind gets a message that says what to give. This is the only crate that reads and
//! writes the dataset file (with polars). The parsers live in
//! `mtdata-ingest`, the resampling in `mtdata-align`, command encoding in
//! `mtdata-vocab`.
//!
//! ```no_run
//! use mtdata_dataset::layout::ChannelLayout;
//! use mtdata_dataset::assembly::IngestOptions;
//! use mtdata_dataset::yarp_session::ingest_yarp;
//!
//! let layout = ChannelLayout::resolve("icub43")?;
//! let encoder = mtdata_vocab::encoder::TableEncoder::new(mtdata_vocab::Vocab::table3());
//! let options = IngestOptions {
//!     layout: &layout,
//!     rate_hz: layout.rate_hz,
//!     on_gap: mtdata_align::OnGap::Split,
//!     parse: Default::default(),
//!     encoder: &encoder,
//!     strict_words: false,
//!     embed_images: false,
//! };
//! let command = Some(("grasp the ball".to_string(), "example".to_string()));
//! let (sequences, summary) = ingest_yarp("session".as_ref(), command, &options)?;
//! println!("{} sequences, {} gaps", sequences.len(), summary.gaps.len());
//! # Ok::<(), mtdata_dataset::Error>(())
//! ```

pub mod arrays;
pub mod assembly;
pub mod command_source;
pub mod dataset;
pub mod error;
pub mod folder;
pub mod frames;
pub mod inspect;
pub mod kind;
pub mod layout;
pub mod meta;
pub mod pipeline;
pub mod ros_bag;
pub mod sync_report;
pub mod yarp_session;

pub use error::{Error, Result};

/// The mtdata version, recorded in every dataset.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
