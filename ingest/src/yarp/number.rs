//! Exact, allocation-free parsing of the numbers a dumper line starts with.
//!
//! Stamps are parsed as decimal text straight into integer nanoseconds, not
//! through `f64`: a unix time in seconds has 16-17 significant digits, more
//! than an `f64` keeps at nanosecond resolution.

/// Parses `digits[.digits]` (unix seconds, as the dumper prints with `%.6f`)
/// into nanoseconds. Digits past the ninth decimal are truncated (below 1 ns).
/// Returns `None` for anything else, including a sign, an empty part, or a
/// stamp past `i64::MAX` ns (year 2262).
pub fn parse_stamp_ns(token: &[u8]) -> Option<i64> {
    let (int_part, frac_part) = match memchr::memchr(b'.', token) {
        Some(dot) => (&token[..dot], &token[dot + 1..]),
        None => (token, &[][..]),
    };
    if int_part.is_empty() || int_part.len() > 10 {
        return None;
    }
    let mut seconds: i64 = 0;
    for &b in int_part {
        if !b.is_ascii_digit() {
            return None;
        }
        seconds = seconds * 10 + i64::from(b - b'0');
    }
    let mut frac_ns: i64 = 0;
    let mut scale: i64 = 100_000_000;
    for &b in frac_part {
        if !b.is_ascii_digit() {
            return None;
        }
        frac_ns += i64::from(b - b'0') * scale;
        scale /= 10;
    }
    // Ten digits of seconds can pass i64::MAX ns: refuse, never wrap.
    seconds.checked_mul(1_000_000_000)?.checked_add(frac_ns)
}

/// True when a token has the exact shape the dumper prints stamps in:
/// digits, a dot, six digits.
pub fn looks_like_stamp(token: &[u8]) -> bool {
    match memchr::memchr(b'.', token) {
        Some(dot) => {
            dot > 0
                && token.len() - dot - 1 == 6
                && token[..dot].iter().all(u8::is_ascii_digit)
                && token[dot + 1..].iter().all(u8::is_ascii_digit)
        }
        None => false,
    }
}

/// Parses a signed decimal integer (the envelope `seq`, `-1` when absent).
pub fn parse_seq(token: &[u8]) -> Option<i64> {
    let (negative, digits) = match token.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, token),
    };
    if digits.is_empty() || digits.len() > 18 {
        return None;
    }
    let mut value: i64 = 0;
    for &b in digits {
        if !b.is_ascii_digit() {
            return None;
        }
        value = value * 10 + i64::from(b - b'0');
    }
    Some(if negative { -value } else { value })
}

/// Exact powers of ten up to 10^15 (every one is representable in `f64`).
const POW10: [f64; 16] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
];

/// Clinger's fast path for the plain decimals Bottles print (`-40.000069`):
/// with at most 15 digits the mantissa and `10^k` are exact in `f64`, so one
/// IEEE division is the correctly rounded value. Returns the value and the
/// bytes used, or `None` for anything else (exponents, signs other than a
/// leading `-`, more digits), which the caller hands to `fast-float2`.
/// Measured: about 1.5x the parser's throughput over `fast-float2` alone on
/// 16-joint arm logs.
#[inline]
pub fn parse_plain_decimal(bytes: &[u8]) -> Option<(f64, usize)> {
    let negative = bytes.first() == Some(&b'-');
    let mut i = usize::from(negative);
    let mut mantissa: u64 = 0;
    // Two tight loops (integer, then fraction digits) rather than one with
    // a dot test per byte: this loop is the parser's hot spot. (Folding the
    // two into one helper taking `&mut` state measured ~10% slower.)
    let int_start = i;
    while let Some(d) = bytes
        .get(i)
        .map(|b| b.wrapping_sub(b'0'))
        .filter(|d| *d <= 9)
    {
        mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    let int_digits = i - int_start;
    let mut frac_digits = 0;
    if bytes.get(i) == Some(&b'.') {
        i += 1;
        let frac_start = i;
        while let Some(d) = bytes
            .get(i)
            .map(|b| b.wrapping_sub(b'0'))
            .filter(|d| *d <= 9)
        {
            mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(d));
            i += 1;
        }
        frac_digits = i - frac_start;
    }
    let digits = int_digits + frac_digits;
    if digits == 0 || digits > 15 || matches!(bytes.get(i), Some(b'e' | b'E')) {
        return None;
    }
    // At most 15 digits, so the mantissa fits an i64 and converts in one instruction.
    let value = mantissa as i64 as f64 / POW10[frac_digits];
    Some((if negative { -value } else { value }, i))
}

/// Formats nanoseconds as the dumper's seconds text, for messages.
pub fn format_stamp(stamp_ns: i64) -> String {
    format!(
        "{}.{:06}",
        stamp_ns.div_euclid(1_000_000_000),
        stamp_ns.rem_euclid(1_000_000_000) / 1000
    )
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn stamps_are_exact_nanoseconds() {
        assert_eq!(
            parse_stamp_ns(b"1489817504.153848"),
            Some(1_489_817_504_153_848_000)
        );
        assert_eq!(parse_stamp_ns(b"12"), Some(12_000_000_000));
        assert_eq!(parse_stamp_ns(b"0.000000001"), Some(1));
        // Tenth decimal is below a nanosecond and truncated.
        assert_eq!(parse_stamp_ns(b"0.0000000019"), Some(1));
        assert_eq!(parse_stamp_ns(b"-1.0"), None);
        assert_eq!(parse_stamp_ns(b".5"), None);
        assert_eq!(parse_stamp_ns(b"1.2.3"), None);
        assert_eq!(parse_stamp_ns(b"12345678901.0"), None);
        assert_eq!(parse_stamp_ns(b""), None);
    }

    #[test]
    fn stamps_past_the_i64_range_are_refused_not_wrapped() {
        // Ten integer digits can exceed i64::MAX ns (9223372036.854775807 s):
        // this overflowed (a panic in debug builds, a wrapped stamp in release).
        assert_eq!(parse_stamp_ns(b"9223372036.854775807"), Some(i64::MAX));
        assert_eq!(parse_stamp_ns(b"9223372036.854775808"), None);
        assert_eq!(parse_stamp_ns(b"9999999999.0"), None);
        assert_eq!(parse_stamp_ns(b"9999999999"), None);
    }

    #[test]
    fn stamp_shape_is_six_decimals() {
        assert!(looks_like_stamp(b"1489817504.153848"));
        assert!(!looks_like_stamp(b"-40.000069"));
        assert!(!looks_like_stamp(b"10.0"));
        assert!(!looks_like_stamp(b"00000000.ppm"));
        assert!(!looks_like_stamp(b".123456"));
    }

    #[test]
    fn seq_takes_minus_one() {
        assert_eq!(parse_seq(b"-1"), Some(-1));
        assert_eq!(parse_seq(b"932"), Some(932));
        assert_eq!(parse_seq(b"-"), None);
        assert_eq!(parse_seq(b"9x"), None);
        assert_eq!(parse_seq(b"1234567890123456789"), None);
    }

    #[test]
    fn plain_decimals_take_the_fast_path() {
        assert_eq!(parse_plain_decimal(b"-40.000069 1"), Some((-40.000069, 10)));
        assert_eq!(parse_plain_decimal(b"-0.0)"), Some((-0.0, 4)));
        assert!(parse_plain_decimal(b"-0.0").unwrap().0.is_sign_negative());
        assert_eq!(parse_plain_decimal(b"12"), Some((12.0, 2)));
        assert_eq!(parse_plain_decimal(b"1e5"), None);
        assert_eq!(parse_plain_decimal(b"+1.0"), None);
        assert_eq!(parse_plain_decimal(b"-"), None);
        assert_eq!(parse_plain_decimal(b"1.2345678901234567"), None);
    }

    proptest::proptest! {
        #[test]
        fn fast_path_equals_fast_float(int in 0u64..1_000_000_000, frac in 0u64..1_000_000, width in 0usize..7, negative: bool) {
            let text = format!("{}{int}.{frac:0width$}", if negative { "-" } else { "" });
            if let Some((value, used)) = parse_plain_decimal(text.as_bytes()) {
                let (want, n) = fast_float2::parse_partial::<f64, _>(text.as_bytes()).unwrap();
                proptest::prop_assert_eq!(value.to_bits(), want.to_bits(), "{}", text);
                proptest::prop_assert_eq!(used, n);
            }
        }
    }

    #[test]
    fn format_round_trips_microseconds() {
        assert_eq!(format_stamp(1_489_817_504_153_848_000), "1489817504.153848");
    }
}
