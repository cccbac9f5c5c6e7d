//! Property tests over generated valid inputs.
#![allow(clippy::unwrap_used)]

use proptest::prelude::*;

use crate::*;

/// Owned data behind one [`StreamRef`].
#[derive(Debug, Clone)]
struct Owned {
    name: String,
    stamp_ns: Vec<i64>,
    width: usize,
    values: Vec<f64>,
    holes: Vec<Hole>,
}

impl Owned {
    fn view(&self) -> StreamRef<'_> {
        StreamRef {
            name: &self.name,
            stamp_ns: &self.stamp_ns,
            width: self.width,
            values: &self.values,
            holes: &self.holes,
        }
    }
}

fn views(streams: &[Owned]) -> Vec<StreamRef<'_>> {
    streams.iter().map(Owned::view).collect()
}

/// A valid stream: start near `base_ns`, positive spacings up to 300 ms, a
/// few holes anywhere around its span.
fn arb_stream(index: usize, base_ns: i64) -> impl Strategy<Value = Owned> {
    (
        0i64..500_000_000,
        prop::collection::vec(1i64..300_000_000, 0..40),
        0usize..3,
        prop::collection::vec((-1_000_000_000i64..15_000_000_000, 0i64..400_000_000), 0..3),
    )
        .prop_flat_map(move |(start, spacings, width, holes)| {
            let mut stamp_ns = vec![base_ns + start];
            for d in spacings {
                stamp_ns.push(stamp_ns[stamp_ns.len() - 1] + d);
            }
            let holes: Vec<Hole> = holes
                .into_iter()
                .map(|(s, len)| Hole {
                    start_ns: base_ns + s,
                    end_ns: base_ns + s + len,
                })
                .collect();
            let n_values = stamp_ns.len() * width;
            prop::collection::vec(-1e6f64..1e6, n_values).prop_map(move |values| Owned {
                name: format!("/s{index}"),
                stamp_ns: stamp_ns.clone(),
                width,
                values,
                holes: holes.clone(),
            })
        })
}

fn arb_streams() -> impl Strategy<Value = Vec<Owned>> {
    // Unix-ns-sized base so precision loss from f64 absolute stamps would show.
    (
        1usize..4,
        1_600_000_000_000_000_000i64..1_700_000_000_000_000_000,
    )
        .prop_flat_map(|(count, base_ns)| {
            (0..count)
                .map(|i| arb_stream(i, base_ns))
                .collect::<Vec<_>>()
        })
}

fn arb_spec() -> impl Strategy<Value = AlignSpec> {
    // Gap thresholds around the generated spacings (up to 300 ms), so inputs
    // range from gap-free to split into many parts.
    let max_gap_ns = prop_oneof![
        1i64..100_000_000,
        100_000_000i64..300_000_000,
        300_000_000i64..1_000_000_000,
    ];
    (0.5f64..500.0, max_gap_ns, 0..4).prop_map(|(rate_hz, max_gap_ns, policy)| AlignSpec {
        rate_hz,
        max_gap_ns,
        // Mostly split: errors end the check early.
        on_gap: if policy == 0 {
            OnGap::Error
        } else {
            OnGap::Split
        },
    })
}

proptest! {
    #[test]
    fn structure_holds_on_valid_inputs(streams in arb_streams(), spec in arb_spec()) {
        let refs = views(&streams);
        let Ok(out) = align(&refs, &spec) else {
            // Only gaps (with OnGap::Error) or disjoint streams may fail.
            let err = align(&refs, &spec).unwrap_err();
            prop_assert!(matches!(err, Error::Gap { .. } | Error::NoOverlap { .. }), "{err}");
            return Ok(());
        };
        if spec.on_gap == OnGap::Error {
            prop_assert!(out.gaps.is_empty());
        }
        let width: usize = streams.iter().map(|s| s.width).sum();
        let period_ns = (1e9 / spec.rate_hz).round() as i64;
        prop_assert!(out.gaps.windows(2).all(|g| (g[0].after_ns, g[0].before_ns) <= (g[1].after_ns, g[1].before_ns)));
        let mut prev_end = i64::MIN;
        for part in &out.parts {
            prop_assert!(part.len() >= 2);
            prop_assert_eq!(part.width, width);
            prop_assert_eq!(part.values.len(), part.len() * width);
            let t0 = part.stamp_ns[0];
            prop_assert!(t0 > prev_end, "parts overlap or are out of order");
            prev_end = part.stamp_ns[part.len() - 1];
            for (k, pair) in part.stamp_ns.windows(2).enumerate() {
                prop_assert!(pair[0] < pair[1]);
                prop_assert!((pair[1] - pair[0] - period_ns).abs() <= 1);
                // Offsets are computed from k, not accumulated.
                let offset = ((k + 1) as f64 * 1e9 / spec.rate_hz).round() as i64;
                prop_assert_eq!(pair[1] - t0, offset);
            }
            for s in &streams {
                prop_assert!(t0 >= s.stamp_ns[0] && prev_end <= s.stamp_ns[s.stamp_ns.len() - 1]);
            }
            // No step falls strictly inside any gap of any stream.
            for gap in &out.gaps {
                prop_assert!(!part.stamp_ns.iter().any(|&t| gap.after_ns < t && t < gap.before_ns));
                prop_assert!(!(t0 < gap.after_ns && gap.before_ns < prev_end), "part spans a gap");
            }
        }
        prop_assert!(out.dropped.iter().all(|d| d.steps < 2 && d.start_ns <= d.end_ns));
    }

    #[test]
    fn grid_samples_come_back_bit_for_bit(
        rate_hz in prop::sample::select(vec![1.0, 2.0, 4.0, 5.0, 10.0, 20.0, 50.0, 100.0, 1000.0]),
        every_steps in 1i64..4,
        t0_ns in 1_600_000_000_000_000_000i64..1_700_000_000_000_000_000,
        values in prop::collection::vec(any::<f64>(), 2..40),
        other_jitter in prop::collection::vec(10_000_000i64..500_000_000, 1..20),
    ) {
        // Stream A sits on every `every_steps`-th step from t0. Stream B starts
        // at t0 too, so the part starts at t0 and steps hit A's stamps.
        let period_ns = (1e9 / rate_hz) as i64;
        let a_t: Vec<i64> = (0..values.len() as i64).map(|i| t0_ns + i * every_steps * period_ns).collect();
        let a_end = a_t[a_t.len() - 1];
        // B needs a sample on A's last stamp: a part ends on every stream's
        // last sample inside it.
        let mut b_t = vec![t0_ns];
        for d in other_jitter.iter().cycle() {
            let next = b_t[b_t.len() - 1] + d;
            if next >= a_end {
                break;
            }
            b_t.push(next);
        }
        b_t.extend([a_end, a_end + 1]);
        let b_v = vec![0.0; b_t.len()];
        let a = StreamRef { name: "A", stamp_ns: &a_t, width: 1, values: &values, holes: &[] };
        let b = StreamRef { name: "B", stamp_ns: &b_t, width: 1, values: &b_v, holes: &[] };
        let spec = AlignSpec { rate_hz, max_gap_ns: i64::MAX, on_gap: OnGap::Error };
        let out = align(&[a, b], &spec).unwrap();
        prop_assert_eq!(out.parts.len(), 1);
        let part = &out.parts[0];
        prop_assert_eq!(part.len() as i64, (a_end - t0_ns) / period_ns + 1);
        for (i, v) in values.iter().enumerate() {
            let step = i * every_steps as usize;
            prop_assert_eq!(part.stamp_ns[step], a_t[i]);
            prop_assert_eq!(part.row(step)[0].to_bits(), v.to_bits());
        }
    }

    #[test]
    fn linear_data_is_reproduced(
        streams in arb_streams(),
        rate_hz in 0.5f64..500.0,
        a in -1e3f64..1e3,
        b in -1e3f64..1e3,
    ) {
        // Every channel holds v = a + b * (seconds since the first stamp of
        // stream 0); interpolation must give the same line at every step.
        let origin = streams[0].stamp_ns[0];
        let line = |t: i64| a + b * ((t - origin) as f64 / 1e9);
        let streams: Vec<Owned> = streams
            .into_iter()
            .map(|mut s| {
                s.values = s.stamp_ns.iter().flat_map(|&t| vec![line(t); s.width]).collect();
                s
            })
            .collect();
        let spec = AlignSpec { rate_hz, max_gap_ns: i64::MAX, on_gap: OnGap::Split };
        let Ok(out) = align(&views(&streams), &spec) else { return Ok(()) };
        for part in &out.parts {
            for (k, &t) in part.stamp_ns.iter().enumerate() {
                let want = line(t);
                for &got in part.row(k) {
                    prop_assert!((got - want).abs() <= 1e-9 * want.abs().max(1.0), "{got} vs {want}");
                }
            }
        }
    }
}
