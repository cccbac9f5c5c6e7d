//! Generation: a closed-loop rollout from a slow state and a first frame,
//! optionally with some channels (the command) pinned to given values.

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::eval::model_input;
use crate::masks::{Feed, Masks, SlowStart};
use crate::model::Model;

/// What to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct GenerateRequest {
    /// The slow start: a training sequence's `slow_init` row, or p = 0.
    pub slow_init_row: Option<usize>,
    /// A slow start given as a state p (`slow` values), e.g. the mean of
    /// several learned states; it takes the place of `slow_init_row`.
    pub slow_state: Option<Vec<f64>>,
    /// A recording in data units, `T x D`; frame 0 starts the rollout, the
    /// rest is mixed in only when `alpha < 1`.
    pub recording: DMatrix<f64>,
    /// Frames to produce, frame 0 included (>= 2).
    pub steps: usize,
    /// Mixing ratio: 1 pure closed loop; below 1 the recording is mixed in
    /// while it lasts, and the rollout runs closed loop after its end.
    pub alpha: f64,
    /// Channels held at a data-unit value at every step (the command).
    pub pinned: Vec<(usize, f64)>,
}

/// The generated frames, `steps x D`, data units: frame 0 is the first
/// recorded frame (with the pinned values), frames 1.. the network's
/// predictions, except that pinned channels keep their given value.
pub fn generate(model: &Model, req: &GenerateRequest) -> Result<DMatrix<f64>> {
    let net = &model.network;
    let d = model.channels.len();
    let (rec_len, rec_d) = req.recording.shape();
    if rec_d != d || rec_len == 0 {
        return Err(Error::Mismatch {
            what: "recording (frames x channels)",
            model: format!("at least 1 x {d}"),
            data: format!("{rec_len} x {rec_d}"),
        });
    }
    if req.steps < 2 {
        return Err(Error::InvalidParam {
            field: "steps",
            value: req.steps.to_string(),
            allowed: "at least 2 (the first frame and one prediction)",
        });
    }
    if let Some(&(c, _)) = req.pinned.iter().find(|(c, _)| *c >= d) {
        return Err(Error::Mismatch {
            what: "pinned channel index",
            model: format!("< {d}"),
            data: c.to_string(),
        });
    }
    let mut values = DMatrix::zeros(req.steps, d);
    for t in 0..req.steps.min(rec_len) {
        values.set_row(t, &req.recording.row(t));
    }
    for &(c, v) in &req.pinned {
        values.column_mut(c).fill(v);
    }
    let x = model_input(model, &values);
    let pinned: Vec<usize> = req.pinned.iter().map(|(c, _)| *c).collect();
    let mut masks = Masks::uniform(d, req.alpha).with(&pinned, Feed::Pinned);
    if req.steps > rec_len {
        masks = masks.closed_from(rec_len);
    }
    let slow = net.spec().sizes.slow;
    if let Some(p) = req.slow_state.as_ref().filter(|p| p.len() != slow) {
        return Err(Error::Mismatch {
            what: "slow state values",
            model: slow.to_string(),
            data: p.len().to_string(),
        });
    }
    let state: Option<Vec<f32>> = req
        .slow_state
        .as_ref()
        .map(|p| p.iter().map(|&v| v as f32).collect());
    let start = match &state {
        Some(p) => SlowStart::State(p),
        None => req.slow_init_row.map_or(SlowStart::Zero, SlowStart::Row),
    };
    let mut ws = net.workspace(req.steps);
    net.forward_masked(&mut ws, &x, start, &masks)?;
    let norm = &model.normalization;
    let mut out = values;
    for t in 1..req.steps {
        for c in (0..d).filter(|c| !pinned.contains(c)) {
            out[(t, c)] = norm.to_data(c, f64::from(ws.prediction(t, c)));
        }
    }
    Ok(out)
}
