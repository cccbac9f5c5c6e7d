//! When the team's meetings would wait: another CPU-bound process holding
//! one of the cores deschedules a worker for a whole time slice, and the
//! others spin at the barrier. Measured at Case 2 on 2 cores with a busy
//! loop beside it, the 2-thread MTRNN step took 11-12 ms against 3.8 ms on
//! one thread.
//!
//! So a workspace whose passes split rows keeps a one-thread stand-in for
//! its team ([`Fallback`]): a lane with every row. A pass gives the same
//! bits on one thread as on the team (`exchange.rs`), so which one ran
//! never changes a result. The [`Policy`] times every forward pass and
//! chooses.

use super::Lane;
use crate::float::Float;
use crate::layout::Sizes;
use crate::params::ModelKind;

/// How the last forward pass ran (the backward pass after it runs the same
/// way: it reads that pass's lanes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Mode {
    /// One lane, one thread, every row: no team.
    Solo,
    /// The team's workers, each on its rows.
    Team,
    /// The team's one-thread stand-in ([`Fallback`]).
    Stand,
}

/// A team pass this much slower than the best one says a worker may have
/// waited.
pub(crate) const SLOWER: f64 = 1.3;
/// Team passes in a row that must be slow before the stand-in is tried: a
/// single slow pass is the noise of a shared machine.
pub(crate) const SLOW_IN_A_ROW: u32 = 3;
/// Passes on one thread before the team is tried again; doubled (up to
/// [`PROBE_MAX`]) every time the team is still slower.
pub(crate) const PROBE_EVERY: u32 = 16;
pub(crate) const PROBE_MAX: u32 = 512;

/// Chooses between the team and its stand-in from the passes' times.
///
/// A team pass is slow when it is no faster than the stand-in's last pass
/// (or the stand-in has not been timed yet), or [`SLOWER`] than the team's
/// best. The first test matters when another process was busy from the
/// start: then the team's best is itself a contended time, and only the
/// stand-in says what one thread does.
/// After [`SLOW_IN_A_ROW`] slow passes the stand-in runs one pass; if that
/// was no faster than the team's last, the team goes on, else the stand-in
/// runs [`PROBE_EVERY`] passes (doubling each time the team is still
/// slow when it is tried again, which takes 2 slow passes in a row; 2 fast
/// ones in a row end the back-off).
#[derive(Debug, Clone)]
pub(crate) struct Policy {
    /// `Some`: always this mode (tests, benchmarks).
    pub forced: Option<Mode>,
    pub mode: Mode,
    best_team_s: f64,
    last_team_s: f64,
    /// NaN until the stand-in was timed.
    stand_s: f64,
    /// Team passes in a row that were slow, and that were not.
    slow: u32,
    fast: u32,
    stand_passes: u32,
    /// Stand-in passes before the team is tried again.
    stint: u32,
    /// The team is being tried again after a stint.
    probing: bool,
}

impl Policy {
    fn new() -> Self {
        Self {
            forced: None,
            mode: Mode::Team,
            best_team_s: f64::INFINITY,
            last_team_s: 0.0,
            stand_s: f64::NAN,
            slow: 0,
            fast: 0,
            stand_passes: 0,
            stint: PROBE_EVERY,
            probing: false,
        }
    }

    /// The mode of the next forward pass.
    pub fn choose(&mut self) -> Mode {
        if let Some(m) = self.forced {
            return m;
        }
        match self.mode {
            // A probe is judged on its second pass (the first warms the
            // workers' caches).
            Mode::Team if self.slow >= if self.probing { 2 } else { SLOW_IN_A_ROW } => {
                if self.probing {
                    self.stint = (self.stint * 2).min(PROBE_MAX);
                }
                self.mode = Mode::Stand;
                self.stand_passes = 0;
                self.slow = 0;
                self.fast = 0;
                self.probing = false;
            }
            Mode::Stand => {
                let no_faster = self.stand_passes == 1 && self.stand_s >= self.last_team_s;
                if no_faster || self.stand_passes > self.stint {
                    self.mode = Mode::Team;
                    self.probing = !no_faster;
                }
            }
            _ => {}
        }
        self.mode
    }

    /// A forward pass in `mode` took `secs`.
    pub fn record(&mut self, mode: Mode, secs: f64) {
        match mode {
            Mode::Team => {
                self.last_team_s = secs;
                self.best_team_s = self.best_team_s.min(secs);
                // A stand-in not timed yet (NaN) may be faster: try it.
                let faster_than_stand = self.stand_s.is_finite() && secs < self.stand_s;
                let slow = !faster_than_stand || secs > SLOWER * self.best_team_s;
                if slow {
                    self.slow += 1;
                    self.fast = 0;
                } else {
                    self.slow = 0;
                    self.fast += 1;
                    // The team is back: start again from short stints. Two
                    // fast passes in a row, so that one lucky pass during a
                    // busy spell does not undo the back-off.
                    if self.probing && self.fast >= 2 {
                        self.probing = false;
                        self.stint = PROBE_EVERY;
                    }
                }
            }
            Mode::Stand => {
                self.stand_s = secs;
                self.stand_passes += 1;
            }
            Mode::Solo => {}
        }
    }
}

/// The one-thread stand-in of a team: a lane with every row.
#[derive(Debug, Clone)]
pub(crate) struct Fallback<T> {
    pub lane: Lane<T>,
    pub policy: Policy,
}

impl<T: Float> Fallback<T> {
    pub(crate) fn new(kind: ModelKind, sizes: Sizes, n: usize) -> Self {
        Self {
            lane: Lane::new(kind, sizes, 0..sizes.fast, n, 1),
            policy: Policy::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs `passes` forward passes through the policy, the team's taking
    /// `team_s(k)` and the stand-in's `stand_s` seconds; returns the modes.
    fn drive(
        p: &mut Policy,
        passes: usize,
        team_s: impl Fn(usize) -> f64,
        stand_s: f64,
    ) -> Vec<Mode> {
        (0..passes)
            .map(|k| {
                let mode = p.choose();
                let secs = if mode == Mode::Team {
                    team_s(k)
                } else {
                    stand_s
                };
                p.record(mode, secs);
                mode
            })
            .collect()
    }

    fn count(modes: &[Mode], mode: Mode) -> usize {
        modes.iter().filter(|&&m| m == mode).count()
    }

    #[test]
    fn an_idle_machine_keeps_the_team() {
        let mut p = Policy::new();
        // The team twice as fast as one thread, with 20% noise.
        let modes = drive(
            &mut p,
            2000,
            |k| 1.0e-3 * (1.0 + 0.2 * ((k % 7) as f64 / 7.0)),
            2.0e-3,
        );
        assert!(
            count(&modes, Mode::Stand) <= 1,
            "{} stand-in passes",
            count(&modes, Mode::Stand)
        );
    }

    #[test]
    fn a_busy_machine_from_the_start_backs_off_the_team() {
        // Measured at Case 2 with a busy loop beside it: the team's passes
        // about 3x one thread's, within 20% of each other, so that none is
        // SLOWER than the team's (contended) best.
        let mut p = Policy::new();
        let modes = drive(
            &mut p,
            2000,
            |k| 5.0e-3 * (1.0 + 0.2 * ((k % 5) as f64 / 5.0)),
            1.6e-3,
        );
        let team = count(&modes, Mode::Team);
        // 3 to start with, then 2 per probe after stints of 16, 32, ..., 512.
        assert!(team <= 3 + 2 * 8, "{team} team passes of 2000");
        assert_eq!(p.stint, PROBE_MAX);
    }

    #[test]
    fn a_lucky_team_pass_does_not_undo_the_back_off() {
        // Busy, but every third team pass runs while the other process
        // waits, as fast as on a free machine.
        let mut p = Policy::new();
        drive(
            &mut p,
            4000,
            |k| if k % 3 == 0 { 1.0e-3 } else { 5.0e-3 },
            1.6e-3,
        );
        assert_eq!(p.stint, PROBE_MAX);
    }

    #[test]
    fn the_team_comes_back_when_the_machine_frees_up() {
        let mut p = Policy::new();
        drive(&mut p, 1000, |_| 5.0e-3, 1.6e-3);
        // Free again: the team is tried within one stint and then kept.
        let modes = drive(&mut p, 3 * PROBE_MAX as usize, |_| 1.0e-3, 1.6e-3);
        let last = &modes[PROBE_MAX as usize + 2..];
        assert_eq!(count(last, Mode::Stand), 0, "the stand-in still runs");
        assert_eq!(p.stint, PROBE_EVERY);
    }
}
