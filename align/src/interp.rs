//! Fixed-rate step times and linear interpolation onto them.

use crate::StreamRef;

/// Upper bound on the initial reservation, so an absurd span cannot make the
/// first allocation fail before any step is produced.
const MAX_RESERVE_STEPS: usize = 1 << 20;

/// `2^64` as f64: any offset at or above it exceeds every possible span.
const U64_RANGE_F64: f64 = 18_446_744_073_709_551_616.0;

/// Step times `t0 + round(k * 1e9 / rate_hz)` for `k = 0, 1, ...` up to and
/// including `t_end`.
///
/// Each offset is computed from `k` directly so rounding never accumulates.
/// `rate_hz` must be finite, > 0 and <= 1e9: with a period of at least 1 ns,
/// consecutive rounded offsets differ by at least 1, so stamps strictly
/// increase.
pub(crate) fn step_stamps(t0_ns: i64, t_end_ns: i64, rate_hz: f64) -> Vec<i64> {
    if t_end_ns < t0_ns {
        return Vec::new();
    }
    let span_ns = t_end_ns.abs_diff(t0_ns);
    let period_ns = 1e9 / rate_hz;
    let estimate = (span_ns as f64 / period_ns) as usize;
    let mut out = Vec::with_capacity(estimate.saturating_add(1).min(MAX_RESERVE_STEPS));
    let mut k: u64 = 0;
    loop {
        let offset_f = (k as f64 * 1e9 / rate_hz).round();
        // Checked in f64 before the saturating cast, so a huge offset cannot
        // saturate to a value <= span and loop forever.
        if offset_f >= U64_RANGE_F64 {
            break;
        }
        let offset_ns = offset_f as u64;
        if offset_ns > span_ns {
            break;
        }
        // offset <= span, so t0 + offset <= t_end fits in i64.
        out.push(t0_ns.saturating_add_unsigned(offset_ns));
        k += 1;
    }
    out
}

/// Writes `stream` interpolated at `steps` into columns
/// `column..column + stream.width` of the row-major `out` (`row_width` wide).
///
/// Every step must lie within `[stamp[first], stamp[last]]` of the samples the
/// caller allows, and no break may lie between those samples; then the sample
/// pair used for each step is always one the stream may be interpolated over.
/// The search position only moves forward, so this is O(steps + samples).
pub(crate) fn fill_stream(
    stream: &StreamRef<'_>,
    steps: &[i64],
    out: &mut [f64],
    row_width: usize,
    column: usize,
) {
    let width = stream.width;
    let stamps = stream.stamp_ns;
    let values = stream.values;
    let Some(&first_step) = steps.first() else {
        return;
    };
    if width == 0 {
        return;
    }
    let n = stamps.len();
    let mut i = stamps
        .partition_point(|&s| s <= first_step)
        .saturating_sub(1);
    let rows = out.chunks_exact_mut(row_width);
    for (&t, row) in steps.iter().zip(rows) {
        while i + 1 < n && stamps[i + 1] <= t {
            i += 1;
        }
        let dst = &mut row[column..column + width];
        let lo = &values[i * width..(i + 1) * width];
        // Copying on an exact hit (rather than adding a zero increment) keeps
        // the sample bit for bit, including -0.0 and non-finite values. The
        // `i + 1 == n` arm only holds the last value; callers never ask for
        // steps past the last sample.
        if t == stamps[i] || i + 1 == n {
            dst.copy_from_slice(lo);
            continue;
        }
        let hi = &values[(i + 1) * width..(i + 2) * width];
        // Integer differences of stamps keep ns precision that absolute unix
        // ns (~1.7e18) would lose as f64.
        let frac = t.abs_diff(stamps[i]) as f64 / stamps[i + 1].abs_diff(stamps[i]) as f64;
        for ((d, &a), &b) in dst.iter_mut().zip(lo).zip(hi) {
            *d = a + (b - a) * frac;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_include_end_and_do_not_drift() {
        // 3 Hz: period 333_333_333.33 ns; offsets round(k * 333333333.33).
        let steps = step_stamps(1_000, 1_000 + 1_000_000_000, 3.0);
        assert_eq!(
            steps,
            [
                1_000,
                1_000 + 333_333_333,
                1_000 + 666_666_667,
                1_000 + 1_000_000_000
            ]
        );
    }

    #[test]
    fn steps_survive_extreme_ranges() {
        // A rate so low that the second offset overflows u64 must stop, not spin.
        assert_eq!(step_stamps(i64::MIN, i64::MAX, 1e-20), [i64::MIN]);
        assert_eq!(step_stamps(5, 4, 10.0), Vec::<i64>::new());
        assert_eq!(
            step_stamps(i64::MAX - 2, i64::MAX, 1e9),
            [i64::MAX - 2, i64::MAX - 1, i64::MAX]
        );
    }

    #[test]
    fn fill_writes_its_columns_only() {
        let stream = StreamRef {
            name: "s",
            stamp_ns: &[0, 10],
            width: 1,
            values: &[0.0, 1.0],
            holes: &[],
        };
        let mut out = vec![9.0; 6];
        // Rows of width 2, stream in column 1; at 0, 5 and 10 ns.
        fill_stream(&stream, &[0, 5, 10], &mut out, 2, 1);
        assert_eq!(out, [9.0, 0.0, 9.0, 0.5, 9.0, 1.0]);
    }
}
