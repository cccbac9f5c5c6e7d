//! Per-channel input feedback and loss masks, and where the slow context
//! starts: what generation and recognition change about a pass.
//!
//! Training mixes every channel the same way (`x~_t = alpha y_t + (1 - alpha)
//! x_t`) and puts every channel in the loss. Analysis needs three more
//! per-channel behaviours ([`Feed`]):
//!
//! - **hidden** (recognition's command channels): never read from the data:
//!   `x~_0 = 0` (the middle of the model range) and `x~_t = y_t` after, and
//!   not in the loss, so whatever the network says about them comes from
//!   the other channels alone;
//! - **pinned** (generation's `--command`): always the given value,
//!   `x~_t = x_t`;
//! - **given** (recognition's candidate command): pinned, but not in the
//!   loss, so a candidate is scored by the error on the motion alone;
//! - **mixed**: as in training, and from [`Masks::closed_from`] on pure
//!   closed loop (`x~_t = y_t`), so the part of a sequence after it is
//!   predicted, not tracked.
//!
//! The gradient of a masked pass is exact for these masks (the feedback path
//! of every channel with `alpha > 0` is differentiated, MODEL.md's "no
//! detach"); `tests/analysis_grad.rs` checks it by finite differences.

use crate::error::{Error, Result};

/// How one channel's input is formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feed {
    /// Mixed with the trained ratio (closed loop from `closed_from`); in the loss.
    Mixed,
    /// The network's own prediction only; `x~_0 = 0`; not in the loss.
    Hidden,
    /// The data only (alpha 0 at every step); in the loss.
    Pinned,
    /// The data only (alpha 0 at every step); not in the loss.
    Given,
}

impl Feed {
    /// Whether the channel's error counts in the loss.
    pub fn in_loss(self) -> bool {
        matches!(self, Feed::Mixed | Feed::Pinned)
    }
}

/// Per-channel feedback and loss of one pass.
#[derive(Debug, Clone, PartialEq)]
pub struct Masks {
    /// Mixing ratio of the [`Feed::Mixed`] channels.
    pub alpha: f64,
    /// First step `t` whose mixed channels take `x~_t = y_t` (`None`: never).
    pub closed_from: Option<usize>,
    /// One entry per channel.
    pub feed: Vec<Feed>,
}

impl Masks {
    /// Every channel mixed at `alpha`, as in training.
    pub fn uniform(channels: usize, alpha: f64) -> Self {
        Self {
            alpha,
            closed_from: None,
            feed: vec![Feed::Mixed; channels],
        }
    }

    /// Sets `channels` to `feed`; indices past the end are ignored (and
    /// rejected later by its check through the count).
    pub fn with(mut self, channels: &[usize], feed: Feed) -> Self {
        for &c in channels {
            if let Some(f) = self.feed.get_mut(c) {
                *f = feed;
            }
        }
        self
    }

    /// Mixed channels run closed loop from step `t` on.
    pub fn closed_from(mut self, t: usize) -> Self {
        self.closed_from = Some(t);
        self
    }

    /// Rejects masks that do not fit `channels` or leave nothing to learn from.
    pub(crate) fn check(&self, channels: usize) -> Result<()> {
        if self.feed.len() != channels {
            return Err(Error::Mismatch {
                what: "channels in the feedback mask",
                model: channels.to_string(),
                data: self.feed.len().to_string(),
            });
        }
        if !(0.0..=1.0).contains(&self.alpha) {
            return Err(Error::InvalidParam {
                field: "alpha",
                value: self.alpha.to_string(),
                allowed: "in [0, 1]",
            });
        }
        if !self.feed.iter().any(|f| f.in_loss()) {
            return Err(Error::InvalidParam {
                field: "hidden or given channels",
                value: format!("all {channels}"),
                allowed: "fewer than all channels: the loss needs at least one",
            });
        }
        Ok(())
    }

    /// Input weight at step 0, ratio before and from `closed_from`, and loss weight.
    pub(crate) fn factors(&self, c: usize) -> (f64, f64, f64, f64) {
        match self.feed.get(c).copied().unwrap_or(Feed::Mixed) {
            Feed::Mixed => (1.0, self.alpha, 1.0, 1.0),
            Feed::Hidden => (0.0, 1.0, 1.0, 0.0),
            Feed::Pinned => (1.0, 0.0, 0.0, 1.0),
            Feed::Given => (1.0, 0.0, 0.0, 0.0),
        }
    }
}

/// Where the slow context starts (MODEL.md, initial states).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SlowStart<'a, T> {
    /// p = 0.
    Zero,
    /// A training sequence's learned `slow_init` row.
    Row(usize),
    /// A given p (length S), e.g. one being fitted by recognition.
    State(&'a [T]),
}
