//! Per-channel affine rescaling between data units and model units:
//! `model = (data - offset) * scale`, inverted for every output.

use serde::{Deserialize, Serialize};

use crate::data::TrainData;
use crate::error::{Error, Result};
use crate::params::NormalizeMode;

/// One channel's transform.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelNorm {
    /// Channel name.
    pub channel: String,
    /// Subtracted first (data units).
    pub offset: f64,
    /// Multiplied second (model units per data unit).
    pub scale: f64,
}

/// The transform of every channel, stored in the checkpoint as JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Normalization {
    /// One entry per channel, in channel order.
    pub channels: Vec<ChannelNorm>,
}

impl Normalization {
    /// No rescaling (offset 0, scale 1) for the given channels.
    pub fn identity(channels: &[String]) -> Self {
        Self {
            channels: channels
                .iter()
                .map(|c| ChannelNorm {
                    channel: c.clone(),
                    offset: 0.0,
                    scale: 1.0,
                })
                .collect(),
        }
    }

    /// Fits the transform: each rescaled channel's `[min, max]` maps onto
    /// `[-target, target]`. The range is `ranges[c]` when given (e.g. a
    /// layout's joint limits), else min-max over all sequences. In
    /// [`NormalizeMode::Auto`] a channel whose range lies inside [-1, 1] is
    /// left as is. A constant channel is only centred (scale 1), since any
    /// scale would be arbitrary.
    pub fn fit(
        data: &TrainData,
        mode: NormalizeMode,
        target: f64,
        ranges: Option<&[(f64, f64)]>,
    ) -> Result<Self> {
        data.validate()?;
        let d = data.channels.len();
        if let Some(r) = ranges
            && r.len() != d
        {
            return Err(Error::BadRange {
                channel: format!("(got {} ranges)", r.len()),
                min: f64::NAN,
                max: f64::NAN,
                expected: d,
            });
        }
        let mut out = Self::identity(&data.channels);
        for (c, norm) in out.channels.iter_mut().enumerate() {
            let (min, max) = match ranges.and_then(|r| r.get(c)) {
                Some(&(min, max)) => {
                    if !(min.is_finite() && max.is_finite() && min <= max) {
                        return Err(Error::BadRange {
                            channel: norm.channel.clone(),
                            min,
                            max,
                            expected: d,
                        });
                    }
                    (min, max)
                }
                None => data
                    .sequences
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |acc, s| {
                        s.values
                            .column(c)
                            .iter()
                            .fold(acc, |(lo, hi), &v| (lo.min(v), hi.max(v)))
                    }),
            };
            let inside = min >= -1.0 && max <= 1.0;
            let rescale = match mode {
                NormalizeMode::Never => false,
                NormalizeMode::Always => true,
                NormalizeMode::Auto => !inside,
            };
            if rescale {
                norm.offset = 0.5 * (min + max);
                let half = 0.5 * (max - min);
                norm.scale = if half > 0.0 { target / half } else { 1.0 };
            }
        }
        Ok(out)
    }

    /// Data units to model units for channel `c`.
    pub fn to_model(&self, c: usize, v: f64) -> f64 {
        self.channels.get(c).map_or(v, |n| (v - n.offset) * n.scale)
    }

    /// Model units to data units for channel `c`.
    pub fn to_data(&self, c: usize, v: f64) -> f64 {
        self.channels.get(c).map_or(v, |n| v / n.scale + n.offset)
    }

    /// Applies [`Self::to_model`] to a `T x D` matrix.
    pub fn matrix_to_model(&self, m: &nalgebra::DMatrix<f64>) -> nalgebra::DMatrix<f64> {
        nalgebra::DMatrix::from_fn(m.nrows(), m.ncols(), |t, c| self.to_model(c, m[(t, c)]))
    }

    /// Applies [`Self::to_data`] to a `T x D` matrix.
    pub fn matrix_to_data(&self, m: &nalgebra::DMatrix<f64>) -> nalgebra::DMatrix<f64> {
        nalgebra::DMatrix::from_fn(m.nrows(), m.ncols(), |t, c| self.to_data(c, m[(t, c)]))
    }
}
