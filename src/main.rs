//! The `mtdata` command line: a thin layer over the `mtdata` library.

mod cli;

use std::io::ErrorKind;
use std::process::ExitCode;

/// A command stopped by a signal (Ctrl-C, SIGTERM, SIGHUP: `cli::stop`)
/// after saving what it promised. `main` prints its message (what was kept,
/// how to continue) without `error:` and exits with `code`, 128 + the
/// signal as shells report it, so a script can tell it from success and
/// from failure. Any command may return it.
#[derive(Debug)]
pub struct Interrupted {
    /// What was kept and how to continue.
    pub message: String,
    /// The exit status: 128 + the signal.
    pub code: u8,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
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
        if !stopped.message.is_empty() {
            eprintln!("{stopped}");
        }
        return ExitCode::from(stopped.code);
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
