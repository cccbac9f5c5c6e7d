//! Stopping a long command on a signal. SIGINT (Ctrl-C), SIGTERM (what
//! SLURM, Kubernetes, systemd, Ray and `timeout` send) and SIGHUP (a closed
//! terminal or SSH session) all ask the same thing: stop after the GD step in
//! progress, save a checkpoint, and exit with 128 + the signal.
//!
//! A second signal within [`SAME_REQUEST`] of the first is the same request:
//! `timeout` and a terminal send one to the process and one to its group. A
//! signal after that means "now": the process exits at once, says that it did
//! not save, and keeps the last checkpoint, which is intact because every file
//! of a run folder is replaced atomically and in an order that resumes (see
//! `mtdata_run::folder::save_checkpoint`).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::time::{Duration, Instant};

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

use crate::Interrupted;

/// Signals this close to the first are the same request.
pub const SAME_REQUEST: Duration = Duration::from_secs(1);

/// The stop request of a long command: a flag the trainer polls between GD
/// steps, and the signal that set it.
#[derive(Clone)]
pub struct Stop {
    flag: Arc<AtomicBool>,
    signal: Arc<AtomicI32>,
}

/// `SIGTERM` for 15, and so on.
pub fn name(signal: i32) -> &'static str {
    match signal {
        SIGINT => "SIGINT",
        SIGTERM => "SIGTERM",
        SIGHUP => "SIGHUP",
        _ => "a signal",
    }
}

impl Stop {
    /// Handles SIGINT, SIGTERM and SIGHUP for the rest of the process.
    /// `kept` says what a later signal leaves behind ("the last checkpoint
    /// in run"). Without handlers (they are installed once per process) a
    /// signal ends the process as by default, which is as safe for the run
    /// folder.
    pub fn on_signals(kept: String) -> Stop {
        let stop = Stop {
            flag: Arc::new(AtomicBool::new(false)),
            signal: Arc::new(AtomicI32::new(0)),
        };
        let Ok(mut signals) = Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
            return stop;
        };
        let (flag, signal) = (Arc::clone(&stop.flag), Arc::clone(&stop.signal));
        std::thread::spawn(move || {
            let mut first: Option<Instant> = None;
            for sig in signals.forever() {
                match first {
                    None => {
                        first = Some(Instant::now());
                        signal.store(sig, Ordering::SeqCst);
                        flag.store(true, Ordering::SeqCst);
                        super::report::note(format!(
                            "{}: stopping after the GD step in progress and saving (another signal after {} s exits without saving)",
                            name(sig),
                            SAME_REQUEST.as_secs()
                        ));
                    }
                    Some(at) if at.elapsed() < SAME_REQUEST => {}
                    Some(at) => {
                        super::report::warning(format!(
                            "{} {:.1} s after the first signal: exiting now, without saving; {kept}",
                            name(sig),
                            at.elapsed().as_secs_f64()
                        ));
                        std::process::exit(128 + sig);
                    }
                }
            }
        });
        stop
    }

    /// The flag the trainer polls.
    pub fn flag(&self) -> &AtomicBool {
        &self.flag
    }

    /// The signal that asked to stop: `SIGINT`, `SIGTERM`, `SIGHUP`.
    pub fn signal_name(&self) -> &'static str {
        name(self.signal.load(Ordering::SeqCst))
    }

    /// The exit of a command that stopped on this request and saved:
    /// `message` (what was kept, how to continue) and 128 + the signal.
    pub fn interrupted(&self, message: String) -> Interrupted {
        let sig = self.signal.load(Ordering::SeqCst);
        let code = if sig > 0 { 128 + sig } else { 128 + SIGINT };
        Interrupted {
            message,
            code: u8::try_from(code).unwrap_or(130),
        }
    }
}
