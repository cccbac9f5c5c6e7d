//! Writing outputs without losing anything.
//!
//! Every file and folder that mtdata writes goes through this crate, so that
//! every command behaves the same way:
//!
//! - **Atomic**: [`AtomicFile`] and [`AtomicDir`] write beside the target
//!   under `<name>.mtdata-tmp`, fsync, and rename into place only when the
//!   whole output is complete; [`write_atomic`] does it for bytes in memory.
//!   A killed command leaves no file at the output, only a temporary one,
//!   which the next run for the same output removes.
//! - **Modes**: new files get the mode the umask gives (0644 under 0022),
//!   and a replaced file keeps the mode it had.
//! - **One overwrite policy** ([`Target`]): an existing output is refused
//!   unless the caller allows replacing it, and a folder is replaced only when
//!   it holds nothing but what the command itself writes.
//! - **Outputs never clobber inputs**: [`Target::check`] resolves the output
//!   (symlinks included) and refuses it when it is one of the inputs, lies
//!   inside an input recording, or is a folder that holds an input.
//! - **Messages name settings, not flags** ([`setting`]): a library error
//!   says which setting fixes it, and each front end words it as its flag
//!   or keyword; [`message`] keeps lists in messages short.
//!
//! ```
//! use mtdata_output::{Target, write_atomic};
//! # let dir = tempfile::tempdir().unwrap();
//! let out = dir.path().join("out.csv");
//! let input = dir.path().join("in.csv");
//! std::fs::write(&input, "a\n").unwrap();
//! let target = Target::file(&out).check(&[input.as_path()], false).unwrap();
//! write_atomic(target.path(), b"a,b\n").unwrap();
//! // The same path again, without permission to replace it, is refused.
//! assert!(Target::file(&out).check(&[input.as_path()], false).is_err());
//! ```

mod atomic;
mod error;
pub mod message;
pub mod setting;
pub mod target;

pub use atomic::{AtomicDir, AtomicFile, TEMP_SUFFIX, temp_path, write_atomic};
pub use error::{Error, Result};
pub use target::{Checked, Target};
