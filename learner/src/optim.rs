//! Parameter updates: SGD, Adam, and global-norm clipping, on the flat
//! parameter and gradient vectors.

use serde::{Deserialize, Serialize};

use crate::params::{OptimizerKind, ValidTrainParams};

/// Everything an optimiser carries from step to step (saved for `--resume`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimizerState {
    /// Update rule the state belongs to.
    pub kind: OptimizerKind,
    /// Updates applied so far (Adam's bias-correction counter).
    pub step: u64,
    /// Adam's first moments (empty for SGD).
    pub m: Vec<f32>,
    /// Adam's second moments (empty for SGD).
    pub v: Vec<f32>,
}

impl OptimizerState {
    /// Fresh state for `len` parameters.
    pub fn new(kind: OptimizerKind, len: usize) -> Self {
        let moments = if kind == OptimizerKind::Adam { len } else { 0 };
        Self {
            kind,
            step: 0,
            m: vec![0.0; moments],
            v: vec![0.0; moments],
        }
    }

    /// Clips `grad` to `params.clip` (global L2 norm, summed in f64) and
    /// applies one update to `weights`. Returns the gradient norm before
    /// clipping when clipping is on; without it the norm is not computed
    /// (a pass over every gradient entry: 0.1 ms of a Case 2 MTGRU step).
    pub fn update(
        &mut self,
        params: &ValidTrainParams,
        weights: &mut [f32],
        grad: &mut [f32],
    ) -> Option<f64> {
        let norm = params.clip.map(|clip| {
            let norm = l2_norm(grad);
            if norm > clip {
                let s = (clip / norm) as f32;
                grad.iter_mut().for_each(|g| *g *= s);
            }
            norm
        });
        self.step += 1;
        match self.kind {
            OptimizerKind::Sgd => {
                let lr = params.lr as f32;
                for (w, &g) in weights.iter_mut().zip(grad.iter()) {
                    *w -= lr * g;
                }
            }
            OptimizerKind::Adam => {
                let (b1, b2) = (params.adam_beta1, params.adam_beta2);
                // Bias corrections in f64 (b^t underflows gracefully), then
                // PyTorch's arrangement: w -= lr/bc1 * m / (sqrt(v)/sqrt(bc2) + eps).
                let bc1 = 1.0 - b1.powf(self.step as f64);
                let bc2 = 1.0 - b2.powf(self.step as f64);
                let step_size = (params.lr / bc1) as f32;
                let inv_sqrt_bc2 = (1.0 / bc2.sqrt()) as f32;
                let (b1, b2, eps) = (b1 as f32, b2 as f32, params.adam_eps as f32);
                for (((w, &g), m), v) in weights
                    .iter_mut()
                    .zip(grad.iter())
                    .zip(&mut self.m)
                    .zip(&mut self.v)
                {
                    *m = b1 * *m + (1.0 - b1) * g;
                    *v = b2 * *v + (1.0 - b2) * g * g;
                    *w -= step_size * *m / (v.sqrt() * inv_sqrt_bc2 + eps);
                }
            }
        }
        norm
    }
}

/// L2 norm in f64 with 8 partial sums: one running sum made this a
/// latency-bound chain of dependent adds, 0.85 ms of a 10 ms Case 2 MTGRU
/// step (708k parameters).
fn l2_norm(v: &[f32]) -> f64 {
    let mut acc = [0.0f64; 8];
    let chunks = v.chunks_exact(8);
    let tail: f64 = chunks
        .remainder()
        .iter()
        .map(|&g| f64::from(g) * f64::from(g))
        .sum();
    for c in chunks {
        for (a, &g) in acc.iter_mut().zip(c) {
            *a += f64::from(g) * f64::from(g);
        }
    }
    (acc.iter().sum::<f64>() + tail).sqrt()
}

#[cfg(test)]
mod tests {
    use super::OptimizerState;
    use crate::params::{ModelKind, OptimizerKind};
    use crate::preset::Preset;

    /// SGD with and without clipping, by hand: g = (3, 4) has norm 5.
    /// Clipped to 1 the step is lr * (0.6, 0.8) and the norm is returned;
    /// unclipped the step is lr * g and no norm is computed.
    #[test]
    fn clipping_rescales_to_the_norm_and_is_off_by_default() {
        for clip in [Some(1.0), Some(10.0), None] {
            let mut p = Preset::Case1.params(ModelKind::Mtrnn);
            p.optimizer = OptimizerKind::Sgd;
            p.lr = 0.5;
            p.clip = clip;
            let p = p.check().expect("valid settings");
            let mut state = OptimizerState::new(OptimizerKind::Sgd, 2);
            let (mut w, mut g) = ([1.0f32, 1.0], [3.0f32, 4.0]);
            let norm = state.update(&p, &mut w, &mut g);
            let want = if clip == Some(1.0) {
                [1.0 - 0.5 * 0.6, 1.0 - 0.5 * 0.8]
            } else {
                [1.0 - 0.5 * 3.0, 1.0 - 0.5 * 4.0]
            };
            assert_eq!(norm, clip.map(|_| 5.0), "clip {clip:?}");
            for (a, b) in w.iter().zip(want) {
                assert!(
                    (a - b).abs() < 1e-6,
                    "clip {clip:?}: {w:?} against {want:?}"
                );
            }
        }
    }
}
