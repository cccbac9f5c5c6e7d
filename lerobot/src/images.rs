//! Image features: each image group of a dataset becomes
//! `observation.images.<group>`, of dtype `image`: the frame's encoded
//! bytes (PNG, or JPEG as recorded) in the data Parquet, as LeRobot keeps
//! image datasets, with the shape `[height, width, channels]` in info.json
//! and per-channel statistics in stats.json and meta/episodes.
//!
//! Statistics are LeRobot's for images: over the pixel values scaled to
//! [0, 1], per channel, written with shape `[channels, 1, 1]`. They come
//! from per-episode histograms of the 256 byte values, so every frame is
//! counted (the `lerobot` writer samples frames) and the quantiles are
//! exact.

use mtdata_dataset::dataset::Dataset;
use mtdata_dataset::frames::{FrameShape, decode};

use super::stats::{FeatureStats, QUANTILES};
use super::{Error, Result};

/// The feature name of an image group.
pub(crate) fn feature_name(group: &str) -> String {
    format!("observation.images.{group}")
}

/// One image feature: the bytes of every exported frame, in frame order.
#[derive(Debug, Clone)]
pub(crate) struct ImageFeature {
    /// `observation.images.<group>`.
    pub name: String,
    /// Height, width and channels of every frame.
    pub shape: FrameShape,
    /// Encoded bytes per frame.
    pub bytes: Vec<Vec<u8>>,
    /// Per episode, per channel: how many pixels have each byte value.
    pub histograms: Vec<Vec<[u64; 256]>>,
}

/// The image features of `dataset`, one per image group. Each frame is
/// decoded (for its shape and the statistics); a dataset that keeps only
/// frame references is refused, since the export must hold the pixels.
pub(crate) fn build(dataset: &Dataset) -> Result<Vec<ImageFeature>> {
    let mut out = Vec::new();
    for (g, (group, embedded)) in dataset.image_groups().into_iter().enumerate() {
        let fail = |problem: String| Error::Images {
            group: group.to_owned(),
            problem,
        };
        if !embedded {
            return Err(fail(
                "the dataset keeps frame references only; ingest it with setting `embed_images` so the export can hold the pixels".into(),
            ));
        }
        let mut feature = ImageFeature {
            name: feature_name(group),
            shape: FrameShape {
                height: 0,
                width: 0,
                channels: 0,
            },
            bytes: Vec::new(),
            histograms: Vec::new(),
        };
        for seq in &dataset.sequences {
            let track = seq.frames.get(g).and_then(|t| t.image.as_ref());
            let Some(images) = track else {
                return Err(fail(format!("sequence `{}` has no frames", seq.id)));
            };
            let mut hist: Vec<[u64; 256]> = Vec::new();
            for (k, bytes) in images.iter().enumerate() {
                let img = decode(bytes)
                    .map_err(|e| fail(format!("sequence `{}` step {k}: the frame {e}", seq.id)))?;
                let shape = FrameShape {
                    height: img.height(),
                    width: img.width(),
                    channels: img.color().channel_count(),
                };
                if feature.bytes.is_empty() {
                    feature.shape = shape;
                } else if shape != feature.shape {
                    return Err(fail(format!(
                        "sequence `{}` step {k}: a frame of {}x{}x{}, where the others are {}x{}x{}; LeRobot features have one shape",
                        seq.id,
                        shape.height,
                        shape.width,
                        shape.channels,
                        feature.shape.height,
                        feature.shape.width,
                        feature.shape.channels
                    )));
                }
                let c = usize::from(shape.channels);
                hist.resize(c, [0; 256]);
                // 16-bit frames count by their high byte; LeRobot's frames are 8-bit.
                let pixels = match img {
                    image::DynamicImage::ImageLuma16(_)
                    | image::DynamicImage::ImageLumaA16(_)
                    | image::DynamicImage::ImageRgb16(_)
                    | image::DynamicImage::ImageRgba16(_) => img.to_rgba8().into_raw(),
                    img => img.into_bytes(),
                };
                for px in pixels.chunks_exact(c) {
                    for (h, &v) in hist.iter_mut().zip(px) {
                        h[usize::from(v)] += 1;
                    }
                }
                feature.bytes.push(bytes.clone());
            }
            feature.histograms.push(hist);
        }
        out.push(feature);
    }
    Ok(out)
}

/// The statistics of episodes `episodes` of `feature`, `frames` of them.
pub(crate) fn stats(
    feature: &ImageFeature,
    episodes: std::ops::Range<usize>,
    frames: usize,
) -> FeatureStats {
    let c = usize::from(feature.shape.channels);
    let mut total = vec![[0u64; 256]; c];
    for hist in &feature.histograms[episodes] {
        for (t, h) in total.iter_mut().zip(hist) {
            for (a, b) in t.iter_mut().zip(h) {
                *a += b;
            }
        }
    }
    let mut s = FeatureStats {
        min: Vec::with_capacity(c),
        max: Vec::with_capacity(c),
        mean: Vec::with_capacity(c),
        std: Vec::with_capacity(c),
        count: frames as u64,
        quantiles: Default::default(),
        integer: false,
        image: true,
    };
    for h in &total {
        let n: u64 = h.iter().sum();
        let scale = |v: usize| v as f64 / 255.0;
        let min = h.iter().position(|&x| x > 0).unwrap_or(0);
        let max = h.iter().rposition(|&x| x > 0).unwrap_or(0);
        let nf = n.max(1) as f64;
        let mean = h
            .iter()
            .enumerate()
            .map(|(v, &k)| scale(v) * k as f64)
            .sum::<f64>()
            / nf;
        let var = h
            .iter()
            .enumerate()
            .map(|(v, &k)| (scale(v) - mean).powi(2) * k as f64)
            .sum::<f64>()
            / nf;
        s.min.push(scale(min));
        s.max.push(scale(max));
        s.mean.push(mean);
        s.std.push(var.sqrt());
        for (k, (_, q)) in QUANTILES.iter().enumerate() {
            s.quantiles[k].push(quantile(h, n, *q));
        }
    }
    s
}

/// numpy's linear quantile of the `n` values a histogram counts, in [0, 1].
fn quantile(hist: &[u64; 256], n: u64, q: f64) -> f64 {
    let Some(last) = n.checked_sub(1) else {
        return f64::NAN;
    };
    let pos = q * last as f64;
    let lo = pos.floor() as u64;
    let hi = (lo + 1).min(last);
    // The value at sorted index i: the first byte value whose running count passes i.
    let at = |i: u64| {
        let mut seen = 0;
        for (v, &k) in hist.iter().enumerate() {
            seen += k;
            if seen > i {
                return v as f64 / 255.0;
            }
        }
        1.0
    };
    let (a, b) = (at(lo), at(hi));
    a + (b - a) * (pos - lo as f64)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn histogram_quantiles_are_numpys() {
        // Values 0, 51, 51, 255: sorted positions 0..3.
        let mut h = [0u64; 256];
        h[0] = 1;
        h[51] = 2;
        h[255] = 1;
        // q50 at position 1.5: between 51 and 51.
        assert!((quantile(&h, 4, 0.5) - 0.2).abs() < 1e-12);
        // q99 at 2.97: 51 + 0.97 * (255 - 51), scaled.
        assert!((quantile(&h, 4, 0.99) - (51.0 + 0.97 * 204.0) / 255.0).abs() < 1e-12);
        assert_eq!(quantile(&h, 4, 0.0), 0.0);
    }
}
