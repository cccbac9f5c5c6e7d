//! Learner runs over mtdata datasets: the datasets a run trains on and
//! predicts into ([`learn`]), and what the analysis commands share
//! ([`analysis`]): where a run's data and command vocabulary come from, the
//! command codec, and reading the command back from the motion.

pub mod analysis;
pub mod error;
pub mod learn;

pub use error::{Error, Result};
