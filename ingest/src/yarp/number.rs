//! Exact, allocation-free parsing of the numbers a dumper line starts with.
//!
//! Stamps are parsed as decimal text straight into integer nanoseconds, not
//! through `f64`: a unix time in seconds has 16-17 significant digits, more
//! than an `f64` keeps at nanosecond resolution.

/// Parses `digits[.digits]` (unix seconds, as the dumper prints with `%.6f`)
/// into nanoseconds. Digits past the ninth decimal are truncated (below 1 ns).
/// Returns `None` for anything else, including a sign or an empty part.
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
    Some(seconds * 1_000_000_000 + frac_ns)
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

/// Formats nanoseconds as the dumper's seconds text, for messages.
pub fn format_stamp(stamp_ns: i64) -> String {
    format!(
        "{}.{:06}",
        stamp_ns.div_euclid(1_000_000_000),
        stamp_ns.rem_euclid(1_000_000_000) / 1000
    )
}

#[cfg(test)]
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
    fn format_round_trips_microseconds() {
        assert_eq!(format_stamp(1_489_817_504_153_848_000), "1489817504.153848");
    }
}
