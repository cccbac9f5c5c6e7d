//! `mtdata doctor`: which Python is embedded and whether rosbags imports.

/// Not written yet (the ROS issue adds it).
#[derive(Debug, clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("mtdata doctor is not written yet")
}
