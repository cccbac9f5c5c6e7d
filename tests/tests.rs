//! The integration tests of mtdata (the CLI, end to end), as one binary with a module per
//! area (ripgrep's layout): each test file links the workspace once, not
//! once per file.

mod align_pick;
mod analysis_cli;
mod array_readers;
mod arrays_ingest;
mod bad_input;
mod bad_input_arrays;
mod bench_cli;
mod build;
mod camera_ingest;
mod case2_paper;
mod cli_habits;
mod common;
mod demo_case2;
mod demo_unseen;
mod docs;
mod fixture_icubsim;
mod fuzz_corpus;
mod golden;
mod hostile_sizes;
mod icub_camera;
mod icub_synth;
mod learner_cli;
mod lerobot_bad_input;
mod lerobot_export;
mod lerobot_roundtrip;
mod lerobot_speed;
mod onnx_cli;
mod outputs;
mod plots_readable;
mod recognition;
mod ros_bad_input;
mod ros_fixtures;
mod ros_formats;
mod second_look;
mod source_modules;
mod train_kill;
mod vocab_cli;
