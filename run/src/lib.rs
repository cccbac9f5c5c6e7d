//! Learner runs over mtdata datasets: the datasets a run trains on and
//! predicts into ([`learn`]), the run folder ([`folder`]), training into it
//! ([`train`]), what a trained run does with data ([`ops`]: evaluate,
//! predict, generate, recognise, activity), and what the analyses share
//! ([`analysis`]): where a run's data and command vocabulary come from, the
//! command codec, and reading the command back from the motion.

pub mod analysis;
pub mod error;
pub mod folder;
pub mod learn;
pub mod ops;
pub mod train;

pub use error::{Error, Result};
