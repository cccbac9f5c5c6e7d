//! The baseline that uses no network: the nearest training sequence by the
//! raw observed motion. It tells whether a recognition failure is the
//! data's (the commands are not in the motion) or the model's.
//!
//! Each sequence's observed part (the same fraction as recognition uses)
//! is resampled, per channel, to a fixed number of points by linear
//! interpolation over the frame index, so demonstrations of different
//! durations compare phase by phase. Every channel is standardised by the
//! mean and standard deviation of the training features, so degrees of a
//! finger and of the torso weigh the same, and the nearest training
//! sequence by Euclidean distance is the answer.

use nalgebra::{DMatrix, DMatrixView};

use super::observed_frames;
use crate::data::SequenceData;
use crate::error::{Error, Result};

/// Resampled points per channel by default.
pub const POINTS: usize = 20;

/// The training sequences' features, ready to be searched.
#[derive(Debug, Clone, PartialEq)]
pub struct RawNearest {
    channels: Vec<usize>,
    observed: f64,
    points: usize,
    mean: Vec<f64>,
    scale: Vec<f64>,
    train: Vec<Vec<f64>>,
}

impl RawNearest {
    /// Features of `train` over `channels` (indices into each sequence's
    /// columns), the first `observed` of each sequence, `points` per channel.
    pub fn fit(
        train: &[SequenceData],
        channels: &[usize],
        observed: f64,
        points: usize,
    ) -> Result<Self> {
        if train.is_empty() || channels.is_empty() || points < 2 {
            return Err(Error::Analysis {
                problem: format!(
                    "the raw-motion baseline needs training sequences, channels and at least 2 points (got {} sequences, {} channels, {points} points)",
                    train.len(),
                    channels.len()
                ),
            });
        }
        if !(observed > 0.0 && observed <= 1.0) {
            return Err(Error::InvalidParam {
                field: "observed",
                value: observed.to_string(),
                allowed: "in (0, 1]",
            });
        }
        let raw = train
            .iter()
            .map(|s| features(s, channels, observed, points))
            .collect::<Result<Vec<_>>>()?;
        let n = raw.len() as f64;
        let mut mean = vec![0.0; channels.len()];
        let mut scale = vec![0.0; channels.len()];
        for f in &raw {
            for (k, m) in mean.iter_mut().enumerate() {
                *m += f[k * points..(k + 1) * points].iter().sum::<f64>() / (n * points as f64);
            }
        }
        for f in &raw {
            for (k, v) in scale.iter_mut().enumerate() {
                *v += f[k * points..(k + 1) * points]
                    .iter()
                    .map(|x| (x - mean[k]).powi(2))
                    .sum::<f64>()
                    / (n * points as f64);
            }
        }
        // A channel that never moves carries nothing; weight it 0 rather than divide by 0.
        let scale: Vec<f64> = scale
            .iter()
            .map(|v| {
                if v.sqrt() > 1e-12 {
                    1.0 / v.sqrt()
                } else {
                    0.0
                }
            })
            .collect();
        let mut out = Self {
            channels: channels.to_vec(),
            observed,
            points,
            mean,
            scale,
            train: Vec::new(),
        };
        out.train = raw.into_iter().map(|f| out.standardise(f)).collect();
        Ok(out)
    }

    fn standardise(&self, mut f: Vec<f64>) -> Vec<f64> {
        for (i, x) in f.iter_mut().enumerate() {
            let k = i / self.points;
            *x = (*x - self.mean[k]) * self.scale[k];
        }
        f
    }

    /// Distance from `seq` to every training sequence, in training order.
    pub fn distances(&self, seq: &SequenceData) -> Result<Vec<f64>> {
        let f = self.standardise(features(seq, &self.channels, self.observed, self.points)?);
        Ok(self
            .train
            .iter()
            .map(|t| {
                t.iter()
                    .zip(&f)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect())
    }

    /// Index of the training sequence nearest to `seq`, and the distance.
    pub fn nearest(&self, seq: &SequenceData) -> Result<(usize, f64)> {
        self.distances(seq)?
            .into_iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .ok_or_else(|| Error::Analysis {
                problem: "no training sequences".to_owned(),
            })
    }
}

/// `src` (`S x D`) resampled to `t_len` frames by linear interpolation
/// over the frame index (normalised time), so that sequences of different
/// durations line up phase by phase; a one-frame `src` is repeated.
pub fn resample(src: DMatrixView<'_, f64>, t_len: usize) -> DMatrix<f64> {
    let (s_len, d) = src.shape();
    DMatrix::from_fn(t_len, d, |k, c| {
        if s_len < 2 || t_len < 2 {
            return src[(0, c)];
        }
        let at = k as f64 * (s_len - 1) as f64 / (t_len - 1) as f64;
        let (i, frac) = (at.floor() as usize, at.fract());
        let a = src[(i, c)];
        let b = src[((i + 1).min(s_len - 1), c)];
        a + (b - a) * frac
    })
}

/// The observed part of each channel resampled to `points`, channel after channel.
fn features(
    seq: &SequenceData,
    channels: &[usize],
    observed: f64,
    points: usize,
) -> Result<Vec<f64>> {
    let (t_len, d) = seq.values.shape();
    if t_len < 2 || channels.iter().any(|&c| c >= d) {
        return Err(Error::Analysis {
            problem: format!(
                "sequence `{}` is {t_len} frames x {d} channels: too short or too narrow for the raw-motion baseline",
                seq.id
            ),
        });
    }
    let n_obs = observed_frames(observed, t_len);
    let resampled = resample(seq.values.rows(0, n_obs), points);
    Ok(channels
        .iter()
        .flat_map(|&c| (0..points).map(move |k| (k, c)))
        .map(|at| resampled[at])
        .collect())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn seq(id: &str, t_len: usize, f: impl Fn(f64) -> f64) -> SequenceData {
        SequenceData {
            id: id.to_owned(),
            values: DMatrix::from_fn(t_len, 2, |t, c| {
                let s = t as f64 / (t_len - 1) as f64;
                if c == 0 { f(s) } else { 7.0 }
            }),
        }
    }

    #[test]
    fn resampling_keeps_the_ends_and_interpolates() {
        let src = DMatrix::from_fn(3, 1, |t, _| t as f64 * 10.0);
        let r = resample(src.as_view(), 5);
        let got: Vec<f64> = r.column(0).iter().copied().collect();
        assert_eq!(got, [0.0, 5.0, 10.0, 15.0, 20.0]);
    }

    #[test]
    fn resampling_lines_up_sequences_of_different_lengths() {
        // A ramp over 11 frames and the same ramp over 41 frames give the same
        // 5 points (0, .25, .5, .75, 1 of the ramp's range) at observed 1.0.
        let a = features(&seq("a", 11, |s| s), &[0], 1.0, 5).unwrap();
        let b = features(&seq("b", 41, |s| s), &[0], 1.0, 5).unwrap();
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-12, "{a:?} {b:?}");
        }
        assert!((a[2] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn the_nearest_shape_wins_and_constant_channels_do_not_count() {
        let train = vec![
            seq("up", 30, |s| s),
            seq("down", 30, |s| 1.0 - s),
            seq("bump", 30, |s| (std::f64::consts::PI * s).sin()),
        ];
        let raw = RawNearest::fit(&train, &[0, 1], 1.0, POINTS).unwrap();
        // A slightly noisy, longer "down" is nearest to "down".
        let q = seq("q", 50, |s| 1.0 - s + 0.02 * (9.0 * s).sin());
        assert_eq!(raw.nearest(&q).unwrap().0, 1);
        // Observing only the first half: "up" and "bump" both rise; a rising
        // half-sine is the bump's first half.
        let raw = RawNearest::fit(&train, &[0], 0.5, POINTS).unwrap();
        let q = seq("q", 30, |s| (std::f64::consts::PI * s).sin());
        assert_eq!(raw.nearest(&q).unwrap().0, 2);
    }
}
