//! Per-feature statistics: min, max, mean, std, count and the quantiles
//! q01, q10, q50, q90, q99, per dimension.
//!
//! Computed exactly, in f64, over the values as stored (float32 features
//! widened). `std` is the population deviation (ddof 0), as the `lerobot`
//! package's running statistics give. Quantiles are numpy's default
//! (`linear`) method on the sorted values: the reference writer
//! approximates them with 5000-bin histograms per episode and averages
//! episodes' quantiles weighted by length for the dataset, whereas here the
//! dataset's quantiles are those of all its frames.

use serde_json::{Map, Value, json};

/// The quantiles LeRobot records, with their key names.
pub const QUANTILES: [(&str, f64); 5] = [
    ("q01", 0.01),
    ("q10", 0.10),
    ("q50", 0.50),
    ("q90", 0.90),
    ("q99", 0.99),
];

/// Statistics of one feature over some frames, one entry per dimension.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureStats {
    /// Per-dimension minimum.
    pub min: Vec<f64>,
    /// Per-dimension maximum.
    pub max: Vec<f64>,
    /// Per-dimension mean.
    pub mean: Vec<f64>,
    /// Per-dimension population standard deviation.
    pub std: Vec<f64>,
    /// Number of frames.
    pub count: u64,
    /// Per-dimension quantiles, in the order of the `QUANTILES` levels.
    pub quantiles: [Vec<f64>; 5],
    /// An integer feature: min and max are written as integers.
    pub integer: bool,
    /// An image feature: one entry per channel, each written as `[[v]]`
    /// (LeRobot's image statistics have shape `[channels, 1, 1]`).
    pub image: bool,
}

impl FeatureStats {
    /// Statistics of `rows` frames of `dims` values each, row-major.
    pub fn compute(values: &[f64], dims: usize, integer: bool) -> FeatureStats {
        let rows = values.len().checked_div(dims).unwrap_or(0);
        let mut stats = FeatureStats {
            min: Vec::with_capacity(dims),
            max: Vec::with_capacity(dims),
            mean: Vec::with_capacity(dims),
            std: Vec::with_capacity(dims),
            count: rows as u64,
            quantiles: Default::default(),
            integer,
            image: false,
        };
        let mut column = Vec::with_capacity(rows);
        for d in 0..dims {
            column.clear();
            column.extend(values.iter().skip(d).step_by(dims).copied());
            column.sort_by(f64::total_cmp);
            let n = column.len().max(1) as f64;
            let mean = column.iter().sum::<f64>() / n;
            // Two-pass variance: stable where sum-of-squares minus mean squared is not.
            let var = column.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
            stats.min.push(column.first().copied().unwrap_or(f64::NAN));
            stats.max.push(column.last().copied().unwrap_or(f64::NAN));
            stats.mean.push(mean);
            stats.std.push(var.sqrt());
            for (k, (_, q)) in QUANTILES.iter().enumerate() {
                stats.quantiles[k].push(quantile(&column, *q));
            }
        }
        stats
    }

    /// The stats as LeRobot's JSON object: every entry a list.
    pub fn to_json(&self) -> Value {
        let floats = |v: &[f64]| -> Value {
            if self.image {
                json!(v.iter().map(|x| [[*x]]).collect::<Vec<_>>())
            } else {
                json!(v)
            }
        };
        let ints = |v: &[f64]| -> Value {
            if self.integer {
                json!(v.iter().map(|x| *x as i64).collect::<Vec<_>>())
            } else {
                floats(v)
            }
        };
        let mut map = Map::new();
        map.insert("min".into(), ints(&self.min));
        map.insert("max".into(), ints(&self.max));
        map.insert("mean".into(), floats(&self.mean));
        map.insert("std".into(), floats(&self.std));
        map.insert("count".into(), json!([self.count]));
        for ((name, _), values) in QUANTILES.iter().zip(&self.quantiles) {
            map.insert((*name).into(), floats(values));
        }
        Value::Object(map)
    }
}

/// numpy's `quantile(..., method="linear")` of sorted values.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let Some(last) = sorted.len().checked_sub(1) else {
        return f64::NAN;
    };
    let pos = q * last as f64;
    let lo = pos.floor() as usize;
    let hi = (lo + 1).min(last);
    let frac = pos - lo as f64;
    sorted[lo] + (sorted[hi] - sorted[lo]) * frac
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn small_case_by_hand() {
        // Column 0 is 1, 2, 3, 4: mean 2.5, population variance
        // (2.25 + 0.25 + 0.25 + 2.25) / 4 = 1.25. q50 at position 1.5: 2.5;
        // q10 at 0.3: 1.3; q99 at 2.97: 3.97. Column 1 is constant 7.
        let values = [1.0, 7.0, 2.0, 7.0, 3.0, 7.0, 4.0, 7.0];
        let s = FeatureStats::compute(&values, 2, false);
        assert_eq!(s.count, 4);
        assert_eq!((s.min[0], s.max[0], s.mean[0]), (1.0, 4.0, 2.5));
        assert!((s.std[0] - 1.25f64.sqrt()).abs() < 1e-12);
        assert!((s.quantiles[1][0] - 1.3).abs() < 1e-12);
        assert!((s.quantiles[2][0] - 2.5).abs() < 1e-12);
        assert!((s.quantiles[4][0] - 3.97).abs() < 1e-12);
        assert_eq!((s.std[1], s.quantiles[0][1]), (0.0, 7.0));
    }

    #[test]
    fn integer_min_max_are_json_integers() {
        let s = FeatureStats::compute(&[0.0, 1.0, 2.0], 1, true);
        let json = s.to_json();
        assert_eq!(json["min"], json!([0]));
        assert_eq!(json["max"], json!([2]));
        assert_eq!(json["mean"], json!([1.0]));
        assert_eq!(json["count"], json!([3]));
    }
}
