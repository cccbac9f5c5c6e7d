//! What the analysis commands (`activity`, `generate`, `recognize`, `plot`,
//! `demo`) share: where a run's training data and command vocabulary come
//! from ([`source`]) and the command codec ([`commands`]).

pub mod commands;
pub mod source;
