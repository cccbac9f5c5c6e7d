//! The `mtdata` command line: a thin layer over the `mtdata` library.

mod cli;

use std::io::ErrorKind;
use std::process::ExitCode;

/// Exit code of a command stopped by Ctrl-C: 128 + SIGINT, as shells report it.
const EXIT_INTERRUPTED: u8 = 130;

/// A command stopped by the user (Ctrl-C) after saving what it promised.
/// `main` prints its message (what was kept, how to continue) without
/// `error:` and exits 130, so a script can tell it from success and from
/// failure. Any command may return it.
#[derive(Debug)]
pub struct Interrupted(pub String);

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Interrupted {}

fn main() -> ExitCode {
    // ROS1 .bag and ROS2 .db3 are read by rosbags, embedded (the interpreter
    // starts at the first bag that needs it).
    #[cfg(feature = "python")]
    mtdata_bridge::install();
    let cli = cli::Cli::from_env();
    let err = match cli::dispatch(cli) {
        Ok(()) => return ExitCode::SUCCESS,
        Err(err) => err,
    };
    if is_broken_pipe(&err) {
        return ExitCode::SUCCESS;
    }
    if let Some(stopped) = err.downcast_ref::<Interrupted>() {
        if !stopped.0.is_empty() {
            eprintln!("{stopped}");
        }
        return ExitCode::from(EXIT_INTERRUPTED);
    }
    cli::report::error(cli::flags(&format!("{err:#}")));
    ExitCode::FAILURE
}

/// `mtdata inspect x | head` closing the pipe is not a failure.
fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain()
        .filter_map(|e| e.downcast_ref::<std::io::Error>())
        .any(|e| e.kind() == ErrorKind::BrokenPipe)
}
