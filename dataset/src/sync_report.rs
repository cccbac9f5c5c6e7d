//! The sync report of a sequence: for each stream, how well it was
//! recorded over the sequence's span (rate, stamp jitter, dropped packets,
//! the longest interval and the largest gap) and, for a picked stream
//! (`align = "nearest"` or `"previous"`), the largest distance from a step
//! to the sample chosen for it. Ingest records it per sequence in
//! `mtdata.sources`; `mtdata inspect DATASET` prints it.

use mtdata_align::PickSpec;
use serde::{Deserialize, Serialize};

use crate::inspect::StreamSync;

/// One stream's figures over one sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SequenceSync {
    /// The layout group.
    pub group: String,
    /// The port or topic.
    pub port: String,
    /// Samples in the sequence's span (with the one before and after it).
    pub samples: usize,
    /// Rate, jitter, longest interval, largest gap, dropped packets.
    #[serde(flatten)]
    pub sync: StreamSync,
    /// For a picked stream: the largest step-to-sample distance, ms.
    pub pick_max_offset_ms: Option<f64>,
}

/// What the report needs of one stream.
#[derive(Debug, Clone, Copy)]
pub struct StreamTimes<'a> {
    /// The layout group.
    pub group: &'a str,
    /// The port or topic.
    pub port: &'a str,
    /// Sample stamps, unix ns, increasing.
    pub stamp_ns: &'a [i64],
    /// The sender's counters, where the format has them.
    pub seq: Option<&'a [i64]>,
    /// How the stream is picked, if it is.
    pub pick: Option<PickSpec>,
}

/// The report of the sequence with steps `steps` (unix ns): each stream's
/// samples from the last one at or before the first step to the first one
/// at or after the last step, the ones the steps were made from.
pub fn report(steps: &[i64], streams: &[StreamTimes<'_>], max_gap_ns: i64) -> Vec<SequenceSync> {
    let (Some(&first), Some(&last)) = (steps.first(), steps.last()) else {
        return Vec::new();
    };
    streams
        .iter()
        .map(|s| {
            let lo = s
                .stamp_ns
                .partition_point(|&t| t <= first)
                .saturating_sub(1);
            let hi = (s.stamp_ns.partition_point(|&t| t < last) + 1).min(s.stamp_ns.len());
            let hi = hi.max(lo);
            let seq = s.seq.and_then(|q| q.get(lo..hi));
            let pick_max_offset_ms = s.pick.map(|spec| {
                mtdata_align::pick(s.stamp_ns, steps, &spec)
                    .iter()
                    .flatten()
                    .map(|c| c.offset_ns.unsigned_abs())
                    .max()
                    .unwrap_or(0) as f64
                    / 1e6
            });
            SequenceSync {
                group: s.group.to_owned(),
                port: s.port.to_owned(),
                samples: hi - lo,
                sync: StreamSync::of(&s.stamp_ns[lo..hi], seq, max_gap_ns),
                pick_max_offset_ms,
            }
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_span_is_the_samples_the_steps_were_made_from() {
        // Samples every 10 ms with one 30 ms hole; steps from 25 to 55 ms.
        let stamps = [0, 10, 20, 30, 60, 70, 80];
        let seq = [1, 2, 3, 4, 7, 8, 9];
        let streams = [StreamTimes {
            group: "g",
            port: "/p",
            stamp_ns: &stamps.map(|t| t * 1_000_000),
            seq: Some(&seq),
            pick: Some(PickSpec {
                pick: mtdata_align::Pick::Nearest,
                tolerance_ns: 1_000_000_000,
            }),
        }];
        let steps = [25_000_000, 40_000_000, 55_000_000];
        let r = report(&steps, &streams, 500_000_000);
        // 20, 30, 60: the one before 25 ms to the one after 55 ms.
        assert_eq!(r[0].samples, 3);
        assert_eq!(r[0].sync.dropped_packets, Some(2));
        assert_eq!(r[0].sync.largest_gap_s, Some(0.03));
        // Step 40 ms: nearest 30 ms (10 ms away).
        assert_eq!(r[0].pick_max_offset_ms, Some(10.0));
    }
}
