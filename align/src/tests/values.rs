//! Exact interpolated values and part windows.

use super::*;
use crate::*;

#[test]
fn two_rates_exact_values() {
    // A: 10 Hz, samples 0,10,0,10 at 0,100,200,300 ms.
    // B: 2 channels at 0,200,300 ms: (0,1), (8,1), (4,-1).
    // 20 Hz steps every 50 ms over [max first, min last] = [0, 300] ms: 7 steps.
    // A at 50 = 0 + 10*0.5 = 5, at 150 = 10 + (0-10)*0.5 = 5, at 250 = 5.
    // B at 50/100/150 = fractions 0.25/0.5/0.75 of (0..8) = 2/4/6, ch1 stays 1;
    // at 250 = half way (8,1)..(4,-1) = (6,0).
    let a_t = every(0, 300, 100);
    let b_t = [0, 200 * MS, 300 * MS];
    let a = stream("A", &a_t, 1, &[0.0, 10.0, 0.0, 10.0]);
    let b = stream("B", &b_t, 2, &[0.0, 1.0, 8.0, 1.0, 4.0, -1.0]);
    let out = align(&[a, b], &spec(20.0, 500 * MS)).unwrap();
    assert_eq!(out.parts.len(), 1);
    let part = &out.parts[0];
    assert_eq!(part.stamp_ns, every(0, 300, 50));
    assert_eq!(part.width, 3);
    let expected = [
        [0.0, 0.0, 1.0],
        [5.0, 2.0, 1.0],
        [10.0, 4.0, 1.0],
        [5.0, 6.0, 1.0],
        [0.0, 8.0, 1.0],
        [5.0, 6.0, 0.0],
        [10.0, 4.0, -1.0],
    ];
    for (k, row) in expected.iter().enumerate() {
        assert_eq!(part.row(k), row, "step {k}");
    }
    assert_eq!(part.len(), 7);
    assert!(!part.is_empty());
    assert_eq!(part.duration_s(), 0.3);
}

#[test]
fn window_is_common_span() {
    // A covers 0..=400 ms, B 100..=300 ms; steps at 10 Hz run 100..=300 ms.
    // A = index, so A at 100 ms is sample 1 exactly.
    let a_t = every(0, 400, 100);
    let b_t = every(100, 300, 50);
    let a_v = index_values(a_t.len());
    let b_v = index_values(b_t.len());
    let out = align(
        &[stream("A", &a_t, 1, &a_v), stream("B", &b_t, 1, &b_v)],
        &spec(10.0, 500 * MS),
    )
    .unwrap();
    let part = &out.parts[0];
    assert_eq!(part.stamp_ns, every(100, 300, 100));
    assert_eq!(part.values, [1.0, 0.0, 2.0, 2.0, 3.0, 4.0]);
}

#[test]
fn exact_stamps_keep_bits() {
    // A step on a sample copies it, so -0.0 stays -0.0 (0.0 + -0.0 would not).
    let t = [0, 100 * MS];
    let out = align(
        &[stream("A", &t, 2, &[-0.0, f64::NAN, 1.0, 2.0])],
        &spec(10.0, 500 * MS),
    )
    .unwrap();
    let row = out.parts[0].row(0);
    assert!(row[0].to_bits() == (-0.0f64).to_bits() && row[1].is_nan());
}

#[test]
fn part_spans_the_whole_common_window() {
    // A covers 0..=1000 ms; B every 300 ms over 0..=1200 ms. The part is the
    // common span [0, 1000] ms: 11 steps at 10 Hz. At 1000 ms, B is
    // interpolated between its samples at 900 ms (3) and 1200 ms (4):
    // 3 + (1000 - 900) / 300 = 3.333...
    let a_t = every(0, 1000, 100);
    let b_t = every(0, 1200, 300);
    let a_v = index_values(a_t.len());
    let b_v = index_values(b_t.len());
    let streams = [stream("A", &a_t, 1, &a_v), stream("B", &b_t, 1, &b_v)];
    let out = align(&streams, &spec(10.0, 500 * MS)).unwrap();
    assert_eq!(out.parts.len(), 1);
    assert_eq!(out.parts[0].stamp_ns, every(0, 1000, 100));
    assert_eq!(out.parts[0].row(9), [9.0, 3.0]);
    assert!((out.parts[0].row(10)[1] - (3.0 + 1.0 / 3.0)).abs() < 1e-12);
}
