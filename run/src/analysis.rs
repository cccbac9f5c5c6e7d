//! What the analysis commands (`activity`, `generate`, `recognize`, `plot`,
//! `demo`) share: where a run's training data and command vocabulary come
//! from ([`source`]), the command codec ([`codec`]), and reading the
//! command back from the motion ([`recognition`]) and what it judged
//! ([`judged`]).

pub mod codec;
pub mod judged;
pub mod recognition;
pub mod source;
