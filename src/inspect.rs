//! What a recording holds, stream by stream, before any alignment.

use std::path::Path;

use mtdata_ingest::yarp::{ParseOptions, Samples, discover_ports};
use serde::Serialize;

use crate::error::Result;

/// One stream of a recording.
#[derive(Debug, Clone, Serialize)]
pub struct StreamInfo {
    /// Folder relative to the session.
    pub folder: String,
    /// Port name from info.log.
    pub port: Option<String>,
    /// Data type from info.log.
    pub data_type: String,
    /// Samples read.
    pub samples: usize,
    /// 1 / median sample interval, Hz.
    pub rate_hz: Option<f64>,
    /// First to last sample, s.
    pub duration_s: f64,
    /// Values per sample (None for frame streams).
    pub width: Option<usize>,
    /// Stamp columns detected.
    pub stamp_columns: u8,
    /// Disconnect..reconnect holes in info.log.
    pub disconnects: usize,
    /// Sample intervals longer than `max_gap_s`.
    pub spacing_gaps: usize,
    /// Places where seq jumps.
    pub seq_jumps: usize,
    /// Line number of a cut-off last line.
    pub truncated_tail: Option<usize>,
    /// Lines skipped (--lenient).
    pub skipped: usize,
    /// Why data.log could not be read, if it could not.
    pub error: Option<String>,
}

/// Lists every port of a yarp session. A data.log that fails to parse is
/// reported in its row, not as a failure of the whole listing.
pub fn inspect_yarp(input: &Path, parse: &ParseOptions, max_gap_s: f64) -> Result<Vec<StreamInfo>> {
    let max_gap_ns = (max_gap_s * 1e9) as i64;
    let mut rows = Vec::new();
    for port in discover_ports(input)? {
        let mut row = StreamInfo {
            folder: port.rel.clone(),
            port: port.name().map(str::to_string),
            data_type: port.info.data_type.to_string(),
            samples: 0,
            rate_hz: None,
            duration_s: 0.0,
            width: None,
            stamp_columns: 0,
            disconnects: port.info.holes_ns().len(),
            spacing_gaps: 0,
            seq_jumps: 0,
            truncated_tail: None,
            skipped: 0,
            error: None,
        };
        match port.read_data(parse) {
            Err(e) => row.error = Some(e.to_string()),
            Ok(log) => {
                let stamps = &log.stamp_ns;
                let mut intervals: Vec<i64> = stamps.windows(2).map(|w| w[1] - w[0]).collect();
                row.spacing_gaps = intervals.iter().filter(|&&d| d > max_gap_ns).count();
                intervals.sort_unstable();
                row.rate_hz = intervals
                    .get(intervals.len() / 2)
                    .filter(|&&d| d > 0)
                    .map(|&d| 1e9 / d as f64);
                row.samples = log.len();
                row.duration_s = match (stamps.first(), stamps.last()) {
                    (Some(a), Some(b)) => (b - a) as f64 * 1e-9,
                    _ => 0.0,
                };
                row.width = match log.samples {
                    Samples::Numbers { width, .. } => Some(width),
                    Samples::Frames { .. } => None,
                };
                row.stamp_columns = log.report.stamp_columns;
                row.seq_jumps = log.report.seq_jumps;
                row.truncated_tail = log.report.truncated_tail;
                row.skipped = log.report.skipped.len();
            }
        }
        rows.push(row);
    }
    Ok(rows)
}
