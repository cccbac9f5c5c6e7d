//! MTRNN and MTGRU learners (hand-written BPTT on nalgebra): not yet
//! implemented. This crate is reserved by the workspace layout so that the
//! learner builds and tests without polars; its issue fills it in.
