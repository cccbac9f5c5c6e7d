//! The integration tests of mtdata-vocab, as one binary with a module per
//! area (ripgrep's layout): each test file links the workspace once, not
//! once per file.

mod common;
mod edit;
mod embeddings;
mod encode;
mod encoder;
mod files;
mod phrases;
mod props;
mod slots;
mod validation;
