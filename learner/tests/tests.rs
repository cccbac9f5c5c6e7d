//! The integration tests of mtdata-learner, as one binary with a module per
//! area (ripgrep's layout): each test file links the workspace once, not
//! once per file.

mod analysis;
mod analysis_grad;
mod block;
mod checkpoint_bytes;
mod common;
mod data;
mod gradcheck;
mod plateau;
mod reference;
mod settings;
mod training;
