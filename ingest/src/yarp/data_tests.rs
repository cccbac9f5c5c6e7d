#![allow(clippy::unwrap_used)]
use super::*;

fn strict(text: &str) -> Result<DataLog, LineError> {
    parse_data_log(text.as_bytes(), false, &ParseOptions::default())
}

fn lenient(text: &str) -> DataLog {
    let options = ParseOptions {
        lenient: true,
        ..ParseOptions::default()
    };
    parse_data_log(text.as_bytes(), false, &options).unwrap()
}

fn numbers(log: &DataLog) -> (usize, &[f64]) {
    match &log.samples {
        Samples::Numbers { width, values } => (*width, values),
        Samples::Frames { .. } => panic!("expected numbers"),
    }
}

#[test]
fn bare_numbers_of_a_state_port() {
    // The first line of the fixture's head log.
    let log =
        strict("932 1489817504.153848 -40.000069 -0.000013 0.000012 -10.0 -0.0 0.0\n").unwrap();
    assert_eq!(log.seq, vec![932]);
    assert_eq!(log.stamp_ns, vec![1_489_817_504_153_848_000]);
    assert_eq!(log.rx_stamp_ns, None);
    assert_eq!(
        numbers(&log),
        (6, &[-40.000069, -0.000013, 0.000012, -10.0, -0.0, 0.0][..])
    );
    assert_eq!(log.report.stamp_columns, 1);
    assert_eq!(log.report.lines, 1);
}

#[test]
fn seq_minus_one_and_jumps() {
    let log =
        strict("-1 10.000000 1\n-1 10.100000 2\n5 10.200000 3\n6 10.300000 4\n9 10.400000 5\n")
            .unwrap();
    assert_eq!(log.seq, vec![-1, -1, 5, 6, 9]);
    // -1 never counts as a jump; 6 -> 9 does.
    assert_eq!(log.report.seq_jumps, 1);
}

#[test]
fn two_stamps_are_counted_from_columns() {
    let text = "7 1457614036.659765 1457614036.661002 1.5 2.5\n8 1457614036.679765 1457614036.681002 1.6 2.6\n";
    let log = strict(text).unwrap();
    assert_eq!(log.report.stamp_columns, 2);
    assert_eq!(
        log.stamp_ns,
        vec![1_457_614_036_659_765_000, 1_457_614_036_679_765_000]
    );
    assert_eq!(
        log.rx_stamp_ns,
        Some(vec![1_457_614_036_661_002_000, 1_457_614_036_681_002_000])
    );
    assert_eq!(numbers(&log), (2, &[1.5, 2.5, 1.6, 2.6][..]));
}

#[test]
fn a_value_with_six_decimals_is_not_a_stamp() {
    // Unix stamps and joint values are never within 10 s of each other.
    let log = strict("1 1489817504.153848 -0.000013 1.0\n").unwrap();
    assert_eq!(log.report.stamp_columns, 1);
    assert_eq!(numbers(&log).0, 2);
}

#[test]
fn state_ext_takes_the_first_group() {
    let text =
        "29034 1457614036.659765 (-0.00989 -0.004396 1.0) [ok] (0.0 0.1 0.2) [ok] (5 6) [err]\n";
    let log = strict(text).unwrap();
    assert_eq!(numbers(&log), (3, &[-0.00989, -0.004396, 1.0][..]));
}

#[test]
fn unclosed_or_nested_group_is_an_error() {
    let err = strict("1 10.000000 (1.0 2.0\n").unwrap_err();
    assert_eq!((err.line, err.problem), (1, Problem::Parens));
    let err = strict("1 10.000000 ((1.0) 2.0)\n").unwrap_err();
    assert_eq!(err.problem, Problem::Parens);
}

#[test]
fn image_lines_are_frame_references() {
    let text = "379 1489817504.247738 00000000.ppm [rgb]\n-1 1512784563.547172 00000001.ppm\n";
    let log = parse_data_log(text.as_bytes(), true, &ParseOptions::default()).unwrap();
    let Samples::Frames { files, pixel_codes } = &log.samples else {
        panic!()
    };
    assert_eq!(files, &["00000000.ppm", "00000001.ppm"]);
    assert_eq!(pixel_codes, &[Some("rgb".to_string()), None]);
    let bad =
        parse_data_log(b"1 10.000000 a.ppm rgb\n", true, &ParseOptions::default()).unwrap_err();
    assert_eq!(bad.column, 19);
}

#[test]
fn cut_off_last_line_is_reported_and_skipped() {
    let log = strict("1 10.000000 1.0 2.0\n2 10.010000 1.1 2.1\n3 10.02").unwrap();
    assert_eq!(log.len(), 2);
    assert_eq!(log.report.truncated_tail, Some(3));
    assert_eq!(log.report.lines, 2);
}

#[test]
fn garbage_names_line_and_column() {
    let err = strict("1 10.000000 1.0 2.0\n2 10.010000 1.1 abc\n").unwrap_err();
    assert_eq!((err.line, err.column), (2, 17));
    assert_eq!(
        err.problem,
        Problem::Expected {
            what: "a number",
            found: "abc".into()
        }
    );
    let err = strict("x 10.0 1.0\n").unwrap_err();
    assert_eq!((err.line, err.column), (1, 1));
    let err = strict("1 yesterday 1.0\n").unwrap_err();
    assert_eq!((err.line, err.column), (1, 3));
    let err = strict("1 10.000000\n").unwrap_err();
    assert_eq!(err.problem, Problem::Missing { what: "a value" });
    let err = strict("\n").unwrap_err();
    assert_eq!(
        err.problem,
        Problem::Missing {
            what: "a sequence number"
        }
    );
    let err = strict("1 10.000000 1.0e\n").unwrap_err();
    assert_eq!(err.column, 13);
}

#[test]
fn non_finite_values_are_errors() {
    let err = strict("1 10.000000 nan\n").unwrap_err();
    assert!(matches!(err.problem, Problem::NonFinite { .. }));
    let err = strict("1 10.000000 1.0 inf\n").unwrap_err();
    assert_eq!(err.column, 17);
}

#[test]
fn width_change_is_an_error_or_a_counted_skip() {
    let text = "1 10.000000 1.0 2.0\n2 10.010000 1.1\n3 10.020000 1.2 2.2\n";
    let err = strict(text).unwrap_err();
    assert_eq!(
        (err.line, err.problem),
        (
            2,
            Problem::Width {
                expected: 2,
                found: 1
            }
        )
    );
    let log = lenient(text);
    assert_eq!(log.len(), 2);
    assert_eq!(numbers(&log).1, &[1.0, 2.0, 1.2, 2.2]);
    assert_eq!(
        log.report.skipped,
        vec![(
            2,
            Problem::Width {
                expected: 2,
                found: 1
            }
        )]
    );
}

#[test]
fn out_of_order_stamps_fail_or_are_reordered() {
    let text =
        "1 10.000000 1.0\n2 10.020000 3.0\n3 10.010000 2.0\n4 10.020000 9.0\n5 10.030000 4.0\n";
    let err = strict(text).unwrap_err();
    assert_eq!((err.line, err.column), (3, 3));
    assert!(matches!(err.problem, Problem::OutOfOrder { .. }));
    // Sorted: seq 1, 3, 2, 4, 5; seq 2 and 4 share 10.02, and the later one
    // (4, value 9.0) is kept.
    let log = lenient(text);
    assert_eq!(log.seq, vec![1, 3, 4, 5]);
    assert_eq!(numbers(&log).1, &[1.0, 2.0, 9.0, 4.0]);
    assert_eq!(log.report.duplicates_dropped, 1);
    assert!(log.report.reordered > 0);
}

#[test]
fn repeated_stamps_keep_the_last_sample_without_lenient() {
    // Two runs of equal stamps (2 and 3 samples): the last of each is kept.
    let text = "1 10.000000 1.0\n2 10.000000 2.0\n3 10.010000 3.0\n4 10.010000 4.0\n\
                5 10.010000 5.0\n6 10.020000 6.0\n";
    let log = strict(text).unwrap();
    assert_eq!(log.seq, vec![2, 5, 6]);
    assert_eq!(numbers(&log).1, &[2.0, 5.0, 6.0]);
    assert_eq!(log.report.duplicates_dropped, 3);
    assert_eq!(log.report.reordered, 0);
}

#[test]
fn a_stamp_that_goes_back_is_an_error_when_strict() {
    let err = strict("1 10.010000 1.0\n2 10.000000 1.0\n").unwrap_err();
    assert!(matches!(err.problem, Problem::OutOfOrder { .. }));
}

#[test]
fn crlf_and_tabs_are_accepted() {
    let log = strict("1\t10.000000\t1.0 2.0\r\n2 10.010000 1.1  2.1 \r\n").unwrap();
    assert_eq!(numbers(&log), (2, &[1.0, 2.0, 1.1, 2.1][..]));
}

#[test]
fn long_lines_hit_the_limit() {
    let options = ParseOptions {
        lenient: false,
        max_line_bytes: 16,
    };
    let err = parse_data_log(b"1 10.000000 1.0 2.0 3.0\n", false, &options).unwrap_err();
    assert_eq!(err.problem, Problem::TooLong { limit: 16 });
}

#[test]
fn empty_input_gives_no_samples() {
    let log = strict("").unwrap();
    assert!(log.is_empty());
}

proptest::proptest! {
    #[test]
    fn never_panics(bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..300), frames: bool, lenient: bool) {
        let options = ParseOptions { lenient, ..ParseOptions::default() };
        let _ = parse_data_log(&bytes, frames, &options);
    }

    #[test]
    fn printed_values_read_back(values in proptest::collection::vec(-1.0e6f64..1.0e6, 1..20)) {
        let payload: Vec<String> = values.iter().map(|v| format!("{v}")).collect();
        let text = format!("1 1489817504.153848 {}\n", payload.join(" "));
        let log = strict(&text).unwrap();
        proptest::prop_assert_eq!(numbers(&log).1, &values[..]);
    }
}

fn streamed(bytes: &[u8], options: &ParseOptions) -> Result<DataLog, LineError> {
    match read_data_log(bytes, bytes.len(), false, options) {
        Ok(log) => Ok(log),
        Err(ReadError::Line(e)) => Err(e),
        Err(ReadError::Io(e)) => panic!("io error from a slice: {e}"),
    }
}

#[test]
fn streaming_equals_in_memory_on_the_features() {
    let text = "1 10.000000 1.0 2.0\n2 10.010000 1.1 x\n3 10.020000 1.2 2.2\r\n4 10.03";
    for lenient in [false, true] {
        // A tiny line limit forces many small chunks.
        let options = ParseOptions {
            lenient,
            max_line_bytes: 40,
        };
        assert_eq!(
            streamed(text.as_bytes(), &options),
            parse_data_log(text.as_bytes(), false, &options)
        );
    }
    let long = format!("1 10.000000 {}\n", vec!["1.0"; 40].join(" "));
    let options = ParseOptions {
        lenient: false,
        max_line_bytes: 64,
    };
    let err = streamed(long.as_bytes(), &options).unwrap_err();
    assert_eq!((err.line, err.problem), (1, Problem::TooLong { limit: 64 }));
    assert!(streamed(b"", &ParseOptions::default()).unwrap().is_empty());
}

proptest::proptest! {
    #[test]
    fn streaming_equals_in_memory(
        rows in proptest::collection::vec((0u8..4, proptest::collection::vec(-100.0f64..100.0, 1..4)), 0..60),
        cut in 0usize..20,
        limit in 24usize..200,
        lenient: bool,
    ) {
        let mut text = String::new();
        for (k, (kind, values)) in rows.iter().enumerate() {
            let stamp = format!("{}.{:06}", 100 + k, k);
            let payload: Vec<String> = values.iter().map(|v| format!("{v:.6}")).collect();
            match kind {
                0 => text += &format!("{k} {stamp} garbage\n"),
                _ => text += &format!("{k} {stamp} {}\n", payload.join(" ")),
            }
        }
        let bytes = &text.as_bytes()[..text.len().saturating_sub(cut)];
        let options = ParseOptions { lenient, max_line_bytes: limit };
        proptest::prop_assert_eq!(streamed(bytes, &options), parse_data_log(bytes, false, &options));
    }
}
