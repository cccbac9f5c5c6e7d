//! Every error the input can cause.

use super::*;
use crate::*;

#[test]
fn on_gap_error_names_earliest_gap() {
    // A has a gap 1000..2000 ms, B an earlier one 500..1500 ms: B's is reported.
    let mut a_t = every(0, 1000, 100);
    a_t.extend(every(2000, 3000, 100));
    let mut b_t = every(0, 500, 100);
    b_t.extend(every(1500, 3000, 100));
    let a_v = index_values(a_t.len());
    let b_v = index_values(b_t.len());
    let streams = [stream("/a:o", &a_t, 1, &a_v), stream("/b:o", &b_t, 1, &b_v)];
    let spec = AlignSpec {
        on_gap: OnGap::Error,
        ..spec(10.0, 500 * MS)
    };
    let err = align(&streams, &spec).unwrap_err();
    assert_eq!(
        err,
        Error::Gap {
            stream: "/b:o".into(),
            origin_ns: 0,
            after_ns: 500 * MS,
            before_ns: 1500 * MS,
            cause: GapCause::Spacing,
        }
    );
    let msg = err.to_string();
    assert!(
        msg.contains("/b:o") && msg.contains("setting `on_gap=split`"),
        "{msg}"
    );
    assert!(msg.contains("1.000 s"), "{msg}");
    assert!(msg.contains("at 0.500 s into the recording"), "{msg}");
}

#[test]
fn no_overlap_lists_ranges() {
    let a_t = every(0, 1000, 100);
    let b_t = every(2000, 3000, 100);
    let v = index_values(11);
    let err = align(
        &[stream("A", &a_t, 1, &v), stream("B", &b_t, 1, &v)],
        &spec(10.0, 500 * MS),
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, Error::NoOverlap { ref spans } if spans.len() == 2));
    assert!(
        msg.contains("A 0..1000000000 ns") && msg.contains("B 2000000000..3000000000 ns"),
        "{msg}"
    );
}

#[test]
fn input_errors() {
    let good = spec(10.0, 500 * MS);
    let err = align(&[stream("E", &[], 1, &[])], &good).unwrap_err();
    assert_eq!(err, Error::EmptyStream { stream: "E".into() });

    let err = align(&[stream("N", &[0, 10, 10], 1, &[0.0; 3])], &good).unwrap_err();
    let expected = Error::NotIncreasing {
        stream: "N".into(),
        index: 2,
        prev_ns: 10,
        next_ns: 10,
    };
    assert_eq!(err, expected);
    assert!(
        err.to_string()
            .contains("sample 2 at 10 ns is not after sample 1")
    );

    let err = align(&[stream("S", &[0, 1, 2], 2, &[0.0; 5])], &good).unwrap_err();
    let expected = Error::Shape {
        stream: "S".into(),
        samples: 3,
        width: 2,
        values: 5,
    };
    assert_eq!(err, expected);

    let holes = [Hole {
        start_ns: 5,
        end_ns: 4,
    }];
    let s = StreamRef {
        holes: &holes,
        ..stream("H", &[0, 10], 1, &[0.0; 2])
    };
    assert!(matches!(align(&[s], &good), Err(Error::BadHole { .. })));

    let ok = stream("A", &[0, 10], 1, &[0.0; 2]);
    assert_eq!(align(&[], &good), Err(Error::NoStreams));
    for rate_hz in [0.0, -1.0, f64::NAN, f64::INFINITY, 2e9] {
        assert!(matches!(
            align(&[ok], &spec(rate_hz, 1)),
            Err(Error::InvalidRate { .. })
        ));
    }
    assert_eq!(
        align(&[ok], &spec(10.0, 0)),
        Err(Error::InvalidMaxGap { max_gap_ns: 0 })
    );
}
