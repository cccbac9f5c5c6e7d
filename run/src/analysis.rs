//! What the analysis commands (`activity`, `generate`, `recognize`, `plot`,
//! `demo`) share: where a run's training data and command vocabulary come
//! from ([`source`]), the command codec ([`codec`]), and reading the
//! command back from the motion ([`recognition`]).

pub mod codec;
pub mod recognition;
pub mod source;
