//! The paper's Case 1 data (MODEL.md, Eqs. 14-15): two 2-channel sequences
//! of 100 steps.

use nalgebra::DMatrix;

use crate::data::{SequenceData, TrainData};

/// Steps per Case 1 sequence.
pub const CASE1_STEPS: usize = 100;

/// `t_k = (k - 50) / 50 * pi`.
pub fn case1_time(k: usize) -> f64 {
    (k as f64 - 50.0) / 50.0 * std::f64::consts::PI
}

/// `sin(a t) / (a t)`, with its limit 1 at t = 0 (the removable singularity).
fn sinc(a: f64, t: f64) -> f64 {
    if t == 0.0 {
        1.0
    } else {
        (a * t).sin() / (a * t)
    }
}

/// Sequences `seq1` (x1 = sin 2t, x2 = sin t) and `seq2` (x1 = sin 2t cos 3t,
/// x2 = (sin 3t / 2t)(sin t / t) - 0.5), channels `case1.x1`, `case1.x2`.
///
/// `sin 3t / 2t = 1.5 * sinc(3t)`, so at t = 0 x2 is its limit 1.5 - 0.5 = 1.
pub fn case1() -> TrainData {
    let seq1 = DMatrix::from_fn(CASE1_STEPS, 2, |k, c| {
        let t = case1_time(k);
        if c == 0 { (2.0 * t).sin() } else { t.sin() }
    });
    let seq2 = DMatrix::from_fn(CASE1_STEPS, 2, |k, c| {
        let t = case1_time(k);
        if c == 0 {
            (2.0 * t).sin() * (3.0 * t).cos()
        } else {
            1.5 * sinc(3.0, t) * sinc(1.0, t) - 0.5
        }
    });
    TrainData {
        channels: vec!["case1.x1".into(), "case1.x2".into()],
        sequences: vec![
            SequenceData {
                id: "seq1".into(),
                values: seq1,
            },
            SequenceData {
                id: "seq2".into(),
                values: seq2,
            },
        ],
    }
}
