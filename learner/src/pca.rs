//! Principal component analysis by SVD (nalgebra), for looking at Cf and Cs
//! activity in a few dimensions as the paper's Figs. 5 and 11 do.
//!
//! The rows of the centred data `X - mean` are `U Sigma V^T`; the components
//! are the rows of `V^T` by descending singular value, the variance along
//! component i is `sigma_i^2 / (n - 1)`, and its share of the total is
//! `sigma_i^2 / sum_j sigma_j^2`. Each component's sign is fixed so that its
//! largest loading is positive, so a refit on the same data gives the same
//! picture.

use nalgebra::DMatrix;
use serde::Serialize;

use crate::error::{Error, Result};

/// A fitted PCA.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pca {
    /// Column means of the fitted data.
    pub mean: Vec<f64>,
    /// Components, one per row (`k x dim`), unit length.
    #[serde(skip)]
    pub components: DMatrix<f64>,
    /// Variance along each component (`sigma^2 / (n - 1)`; 0 when n = 1).
    pub explained_variance: Vec<f64>,
    /// Share of the total variance along each component (0 for constant data).
    pub explained_variance_ratio: Vec<f64>,
}

impl Pca {
    /// Fits up to `k` components to the rows of `data` (`n x dim`); fewer
    /// when `min(n, dim) < k`.
    pub fn fit(data: &DMatrix<f64>, k: usize) -> Result<Self> {
        let (n, dim) = data.shape();
        if n == 0 || dim == 0 || k == 0 {
            return Err(Error::Analysis {
                problem: format!(
                    "PCA needs at least one row, one column and one component; got {n} x {dim}, k = {k}"
                ),
            });
        }
        if data.iter().any(|v| !v.is_finite()) {
            return Err(Error::Analysis {
                problem: "PCA input has NaN or infinite values".into(),
            });
        }
        let mean: Vec<f64> = (0..dim).map(|c| data.column(c).mean()).collect();
        let centred = DMatrix::from_fn(n, dim, |r, c| data[(r, c)] - mean[c]);
        let svd = centred.svd(false, true);
        let Some(v_t) = svd.v_t else {
            return Err(Error::Analysis {
                problem: "SVD did not return the right singular vectors".into(),
            });
        };
        let sigma = svd.singular_values;
        let mut order: Vec<usize> = (0..sigma.len()).collect();
        order.sort_by(|&a, &b| sigma[b].total_cmp(&sigma[a]));
        let k = k.min(order.len());
        let total: f64 = sigma.iter().map(|s| s * s).sum();
        let mut components = DMatrix::zeros(k, dim);
        let mut explained_variance = Vec::with_capacity(k);
        let mut explained_variance_ratio = Vec::with_capacity(k);
        for (i, &j) in order.iter().take(k).enumerate() {
            let row = v_t.row(j);
            let lead = row
                .iter()
                .fold(0.0f64, |m, &v| if v.abs() > m.abs() { v } else { m });
            let sign = if lead < 0.0 { -1.0 } else { 1.0 };
            for c in 0..dim {
                components[(i, c)] = sign * row[c];
            }
            let s2 = sigma[j] * sigma[j];
            explained_variance.push(if n > 1 { s2 / (n - 1) as f64 } else { 0.0 });
            explained_variance_ratio.push(if total > 0.0 { s2 / total } else { 0.0 });
        }
        Ok(Self {
            mean,
            components,
            explained_variance,
            explained_variance_ratio,
        })
    }

    /// Number of components.
    pub fn len(&self) -> usize {
        self.components.nrows()
    }

    /// True when there are no components (never after [`Self::fit`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Scores of the rows of `data` (`n x dim`) on each component (`n x k`).
    pub fn transform(&self, data: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        if data.ncols() != self.mean.len() {
            return Err(Error::Mismatch {
                what: "PCA input width",
                model: self.mean.len().to_string(),
                data: data.ncols().to_string(),
            });
        }
        let k = self.len();
        Ok(DMatrix::from_fn(data.nrows(), k, |r, i| {
            (0..self.mean.len())
                .map(|c| (data[(r, c)] - self.mean[c]) * self.components[(i, c)])
                .sum()
        }))
    }
}
