//! Spacing gaps, holes and dropped pieces.

use super::*;
use crate::*;

#[test]
fn spacing_gap_splits() {
    // A: 0..=1000 ms and 2000..=3000 ms every 100 ms; 1000 ms apart > 500 ms max gap.
    // B: continuous 0..=3000 ms. Pieces [0,1000] and [2000,3000] ms: 11 steps each at 10 Hz.
    let mut a_t = every(0, 1000, 100);
    a_t.extend(every(2000, 3000, 100));
    let b_t = every(0, 3000, 100);
    let a_v = index_values(a_t.len());
    let b_v = index_values(b_t.len());
    let streams = [stream("A", &a_t, 1, &a_v), stream("B", &b_t, 1, &b_v)];
    let out = align(&streams, &spec(10.0, 500 * MS)).unwrap();
    assert_eq!(
        out.gaps,
        [Gap {
            stream: "A".into(),
            after_ns: 1000 * MS,
            before_ns: 2000 * MS,
            cause: GapCause::Spacing,
        }]
    );
    assert_eq!(out.parts.len(), 2);
    assert_eq!(out.parts[0].stamp_ns, every(0, 1000, 100));
    assert_eq!(out.parts[1].stamp_ns, every(2000, 3000, 100));
    // Part 2 starts on A's sample 11 (2000 ms) and B's sample 20.
    assert_eq!(out.parts[1].row(0), [11.0, 20.0]);
    assert!(out.dropped.is_empty());
}

#[test]
fn hole_splits() {
    // A every 100 ms over 0..=2000 ms; hole 1020..1080 ms has midpoint 1050 ms.
    // 11 samples are <= 1050 ms, so the break is between 1000 and 1100 ms.
    // Pieces [0,1000] (11 steps) and [1100,2000] (10 steps).
    let a_t = every(0, 2000, 100);
    let a_v = index_values(a_t.len());
    let holes = [Hole {
        start_ns: 1020 * MS,
        end_ns: 1080 * MS,
    }];
    let a = StreamRef {
        holes: &holes,
        ..stream("A", &a_t, 1, &a_v)
    };
    let out = align(&[a], &spec(10.0, 500 * MS)).unwrap();
    assert_eq!(out.gaps.len(), 1);
    assert_eq!(out.gaps[0].cause, GapCause::Hole);
    assert_eq!(
        (out.gaps[0].after_ns, out.gaps[0].before_ns),
        (1000 * MS, 1100 * MS)
    );
    assert_eq!(out.parts[0].stamp_ns, every(0, 1000, 100));
    assert_eq!(out.parts[1].stamp_ns, every(1100, 2000, 100));
}

#[test]
fn hole_outside_data_is_no_break() {
    // Midpoints -1500 ms (no sample <= it) and 5500 ms (all samples <= it).
    let a_t = every(0, 2000, 100);
    let a_v = index_values(a_t.len());
    let holes = [
        Hole {
            start_ns: -2000 * MS,
            end_ns: -1000 * MS,
        },
        Hole {
            start_ns: 5000 * MS,
            end_ns: 6000 * MS,
        },
    ];
    let a = StreamRef {
        holes: &holes,
        ..stream("A", &a_t, 1, &a_v)
    };
    let out = align(&[a], &spec(10.0, 500 * MS)).unwrap();
    assert!(out.gaps.is_empty());
    assert_eq!(out.parts.len(), 1);
    assert_eq!(out.parts[0].len(), 21);
}

#[test]
fn short_piece_is_dropped() {
    // A: 0..=1000 ms, then 1500 and 1550 ms, then 2000..=3000 ms; max gap 300 ms.
    // Gaps (1000,1500) and (1550,2000). The middle piece [1500,1550] ms holds
    // one 10 Hz step (1600 > 1550), so it is dropped with steps = 1.
    let mut a_t = every(0, 1000, 100);
    a_t.extend([1500 * MS, 1550 * MS]);
    a_t.extend(every(2000, 3000, 100));
    let a_v = index_values(a_t.len());
    let out = align(&[stream("A", &a_t, 1, &a_v)], &spec(10.0, 300 * MS)).unwrap();
    assert_eq!(out.gaps.len(), 2);
    assert_eq!(out.parts.len(), 2);
    assert_eq!(
        out.dropped,
        [DroppedPart {
            start_ns: 1500 * MS,
            end_ns: 1550 * MS,
            steps: 1,
        }]
    );
}

#[test]
fn hole_on_wide_spacing_is_one_gap_named_hole() {
    // Samples at 0, 100, 1000, 1100 ms with max gap 500 ms: spacing break at
    // index 1. A hole 200..800 ms (midpoint 500 ms) breaks there too; the
    // break is reported once, as the hole.
    let t = [0, 100 * MS, 1000 * MS, 1100 * MS];
    let holes = [Hole {
        start_ns: 200 * MS,
        end_ns: 800 * MS,
    }];
    let a = StreamRef {
        holes: &holes,
        ..stream("A", &t, 1, &[0.0; 4])
    };
    let out = align(&[a], &spec(10.0, 500 * MS)).unwrap();
    assert_eq!(out.gaps.len(), 1);
    assert_eq!(out.gaps[0].cause, GapCause::Hole);
    assert_eq!(out.parts.len(), 2);
}

#[test]
fn gap_outside_common_span_is_reported_but_does_not_split() {
    // A has a gap 100..1000 ms, before B starts at 1000 ms: the common span
    // [1000, 2000] ms is whole, but the gap is still listed.
    let mut a_t = vec![0, 100 * MS];
    a_t.extend(every(1000, 2000, 100));
    let b_t = every(1000, 2000, 100);
    let a_v = index_values(a_t.len());
    let b_v = index_values(b_t.len());
    let streams = [stream("A", &a_t, 1, &a_v), stream("B", &b_t, 1, &b_v)];
    let out = align(&streams, &spec(10.0, 500 * MS)).unwrap();
    assert_eq!(out.gaps.len(), 1);
    assert_eq!(out.parts.len(), 1);
    assert_eq!(out.parts[0].stamp_ns, every(1000, 2000, 100));
    assert!(out.dropped.is_empty());
}
