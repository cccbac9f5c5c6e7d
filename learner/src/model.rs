//! A trained network with what it needs to be used on data ([`Model`]).
//! `checkpoint.rs` saves and loads it.

use crate::network::Network;
use crate::normalize::Normalization;

/// A trained network with what it needs to be used on data.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Weights and settings.
    pub network: Network<f32>,
    /// Mixing ratio it was trained at.
    pub alpha: f64,
    /// Channel names, in input order.
    pub channels: Vec<String>,
    /// Training sequence ids, in `slow_init` row order.
    pub sequences: Vec<String>,
    /// Data units to model units.
    pub normalization: Normalization,
}
