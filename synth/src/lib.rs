//! Generated recordings for mtdata: [`icub`], synthetic iCub demonstrations
//! of verb x object commands (the paper's Case 2 task) written as
//! yarpdatadumper sessions, ROS bags and MCAP files; and [`samples`], the
//! small sessions shipped in `data/samples` that the golden tests convert.
//!
//! Everything is derived from a seed, byte for byte, so a set is the same on
//! every run and platform. Errors are the dataset pipeline's
//! ([`mtdata_dataset::Error`]).

pub mod icub;
pub mod samples;
