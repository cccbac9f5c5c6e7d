//! Parsers of robot recordings into timestamped streams. No resampling
//! happens here: that is `mtdata-align`'s job.
//!
//! Today this reads iCub `yarpdatadumper` sessions ([`yarp`]): a tree of
//! port folders, each with `info.log` (data type, stamp declaration,
//! connect/disconnect events) and `data.log` (one received item per line).
//! The parsers work on bytes, so tests and fuzzers need no files; a thin
//! layer ([`yarp::Port`], [`yarp::discover_ports`]) opens files and puts the
//! path into every error.
//!
//! [`ros`] reads ROS recordings: plain MCAP natively (schema-driven CDR and
//! ROS1 decoding), and ROS1 `.bag` / ROS2 `.db3` / bag folders through the
//! Python `rosbags` library embedded with pyo3, which the `mtdata-bridge`
//! crate installs ([`ros::install_python_reader`]). This crate itself needs
//! no Python.
//!
//! [`array`] reads plain numeric arrays as other labs ship their datasets:
//! numeric text (`numpy.savetxt`, CSV), `.npy` and `.npz`.
//!
//! Main types: [`yarp::DataLog`] (a parsed data.log with its
//! [`yarp::ParseReport`]: cut-off tail, skipped lines, reordering),
//! [`yarp::InfoLog`], and [`NumericStream`], the reader-neutral stream the
//! aligner takes.
//!
//! ```
//! use mtdata_ingest::yarp::{parse_data_log, ParseOptions, Samples};
//!
//! let text = b"932 1489817504.153848 -40.000069 -0.000013 0.000012 -10.0 -0.0 0.0\n\
//!              933 1489817504.175479 -40.000069 -0.000013 0.000012 -10.0 -0.0 0.0\n\
//!              934 14898175";
//! let log = parse_data_log(text, false, &ParseOptions::default())?;
//! assert_eq!(log.len(), 2);
//! assert_eq!(log.stamp_ns[0], 1_489_817_504_153_848_000);
//! assert_eq!(log.report.truncated_tail, Some(3)); // cut off mid-write: reported, skipped
//! let Samples::Numbers { width, .. } = log.samples else { unreachable!() };
//! assert_eq!(width, 6);
//! # Ok::<(), mtdata_ingest::yarp::LineError>(())
//! ```

pub mod array;
pub mod error;
pub mod ros;
pub mod stream;
pub mod yarp;

pub use error::{Error, Problem, Result};
pub use stream::NumericStream;
