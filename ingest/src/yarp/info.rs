//! `info.log`: the port's data type, its stamp declaration and its
//! connection history.

use super::number::parse_stamp_ns;
use crate::error::{Problem, shorten};

/// What a port carries, from info.log's `Type:` line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DataType {
    /// `Type: Bottle;`: text payloads with numbers, lists and vocabs.
    Bottle,
    /// `Type: Image;`, `Image:ppm;`, `Image:jpg;`, `Image:png;`: frame files.
    Image {
        /// The file format after the colon, if given.
        format: Option<String>,
    },
    /// `Type: Depth;`: depth frame files.
    Depth,
    /// `Type: DepthCompressed;`: compressed depth frame files.
    DepthCompressed,
}

impl DataType {
    /// True for the types whose data.log lines reference frame files.
    pub fn is_frames(&self) -> bool {
        !matches!(self, DataType::Bottle)
    }
}

impl std::fmt::Display for DataType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DataType::Bottle => f.write_str("Bottle"),
            DataType::Image { format: None } => f.write_str("Image"),
            DataType::Image { format: Some(x) } => write!(f, "Image:{x}"),
            DataType::Depth => f.write_str("Depth"),
            DataType::DepthCompressed => f.write_str("DepthCompressed"),
        }
    }
}

/// One `[time] port [connected]` / `[disconnected]` line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConnectionEvent {
    /// Local unix time of the change, ns.
    pub stamp_ns: i64,
    /// The source port, e.g. `/icubSim/head/state:o`.
    pub port: String,
    /// `true` for `[connected]`.
    pub connected: bool,
}

/// A parsed info.log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InfoLog {
    /// The port's data type.
    pub data_type: DataType,
    /// Other items of the type line, e.g. `Video:mkv(huffyuv)`.
    pub type_extras: Vec<String>,
    /// The `Stamp:` line of newer dumpers (`tx`, `rx` or `tx+rx`). Not
    /// trusted for the column count; see [`super::data`].
    pub stamp_decl: Option<String>,
    /// Connection changes in file order.
    pub events: Vec<ConnectionEvent>,
}

impl InfoLog {
    /// The recorded source port: the port of the first connection event.
    pub fn port(&self) -> Option<&str> {
        self.events.first().map(|e| e.port.as_str())
    }

    /// Holes in the recording: each `[disconnected]` up to the next
    /// `[connected]`, as `(start_ns, end_ns)`. A final disconnect with no
    /// reconnect is the end of the recording, not a hole.
    pub fn holes_ns(&self) -> Vec<(i64, i64)> {
        let mut holes = Vec::new();
        let mut down_since: Option<i64> = None;
        for event in &self.events {
            match (event.connected, down_since) {
                (false, None) => down_since = Some(event.stamp_ns),
                (true, Some(start)) => {
                    holes.push((start, event.stamp_ns));
                    down_since = None;
                }
                _ => {}
            }
        }
        holes
    }
}

/// Parses info.log text. Errors are `(line, column, problem)`, 1-based.
pub fn parse_info_log(text: &[u8]) -> Result<InfoLog, (usize, usize, Problem)> {
    let mut lines = text
        .split(|&b| b == b'\n')
        .map(|l| l.strip_suffix(b"\r").unwrap_or(l))
        .enumerate()
        .filter(|(_, l)| !l.iter().all(u8::is_ascii_whitespace));
    let Some((first_index, first)) = lines.next() else {
        return Err((
            1,
            1,
            Problem::Missing {
                what: "a `Type:` line",
            },
        ));
    };
    let (data_type, type_extras) = parse_type_line(first).map_err(|p| (first_index + 1, 1, p))?;
    let mut info = InfoLog {
        data_type,
        type_extras,
        stamp_decl: None,
        events: Vec::new(),
    };
    for (index, line) in lines {
        let line = trim(line);
        if let Some(rest) = line.strip_prefix(b"Stamp:") {
            let decl = String::from_utf8_lossy(trim(rest))
                .trim_end_matches(';')
                .to_string();
            info.stamp_decl = Some(decl);
            continue;
        }
        let event = parse_event(line).ok_or_else(|| {
            (
                index + 1,
                1,
                Problem::InfoLine {
                    found: shorten(line),
                },
            )
        })?;
        info.events.push(event);
    }
    Ok(info)
}

fn parse_type_line(line: &[u8]) -> Result<(DataType, Vec<String>), Problem> {
    let line = trim(line);
    let Some(rest) = line.strip_prefix(b"Type:") else {
        return Err(Problem::Expected {
            what: "a `Type:` line",
            found: shorten(line),
        });
    };
    let text = String::from_utf8_lossy(rest);
    let mut items = text.split(';').map(str::trim).filter(|s| !s.is_empty());
    let kind = items.next().unwrap_or("");
    let data_type = match kind.split_once(':') {
        None if kind == "Bottle" => DataType::Bottle,
        None if kind == "Image" => DataType::Image { format: None },
        None if kind == "Depth" => DataType::Depth,
        None if kind == "DepthCompressed" => DataType::DepthCompressed,
        Some(("Image", format)) => DataType::Image {
            format: Some(format.to_string()),
        },
        _ => {
            return Err(Problem::DataType {
                found: kind.to_string(),
            });
        }
    };
    Ok((data_type, items.map(str::to_string).collect()))
}

fn parse_event(line: &[u8]) -> Option<ConnectionEvent> {
    let rest = line.strip_prefix(b"[")?;
    let close = memchr::memchr(b']', rest)?;
    let stamp_ns = parse_stamp_ns(&rest[..close])?;
    let rest = trim(&rest[close + 1..]);
    let (port, status) = if let Some(port) = rest.strip_suffix(b"[connected]") {
        (port, true)
    } else {
        (rest.strip_suffix(b"[disconnected]")?, false)
    };
    let port = std::str::from_utf8(trim(port)).ok()?;
    if port.is_empty() || port.contains(char::is_whitespace) {
        return None;
    }
    Some(ConnectionEvent {
        stamp_ns,
        port: port.to_string(),
        connected: status,
    })
}

fn trim(bytes: &[u8]) -> &[u8] {
    bytes.trim_ascii()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    const FIXTURE_HEAD: &str = "Type: Bottle;\n\
        [1489817504.137543] /icubSim/head/state:o [connected]\n\
        [1489817508.121895] /icubSim/head/state:o [disconnected]\n\
        [1489817520.971869] /icubSim/head/state:o [connected]\n\
        [1489817560.430881] /icubSim/head/state:o [disconnected]\n";

    #[test]
    fn reads_type_events_and_holes() {
        let info = parse_info_log(FIXTURE_HEAD.as_bytes()).unwrap();
        assert_eq!(info.data_type, DataType::Bottle);
        assert_eq!(info.port(), Some("/icubSim/head/state:o"));
        assert_eq!(info.events.len(), 4);
        assert_eq!(
            info.holes_ns(),
            vec![(1_489_817_508_121_895_000, 1_489_817_520_971_869_000)]
        );
    }

    #[test]
    fn reads_stamp_line_and_image_types() {
        let text =
            "Type: Image:ppm; Video:mkv(huffyuv);\r\nStamp: tx+rx;\r\n[1.5] /cam [connected]\r\n";
        let info = parse_info_log(text.as_bytes()).unwrap();
        assert_eq!(
            info.data_type,
            DataType::Image {
                format: Some("ppm".into())
            }
        );
        assert_eq!(info.type_extras, vec!["Video:mkv(huffyuv)".to_string()]);
        assert_eq!(info.stamp_decl.as_deref(), Some("tx+rx"));
        assert!(info.data_type.is_frames());
        for (t, want) in [
            ("Type: Image;", DataType::Image { format: None }),
            ("Type: Depth;", DataType::Depth),
            ("Type: DepthCompressed;", DataType::DepthCompressed),
        ] {
            assert_eq!(parse_info_log(t.as_bytes()).unwrap().data_type, want);
        }
    }

    #[test]
    fn bad_lines_name_their_line() {
        let err = parse_info_log(b"Type: Sound;\n").unwrap_err();
        assert!(matches!(err, (1, 1, Problem::DataType { .. })));
        let err = parse_info_log(b"Type: Bottle;\n[12.0] /p [connected]\nhello\n").unwrap_err();
        assert!(matches!(err, (3, 1, Problem::InfoLine { .. })));
        let err = parse_info_log(b"").unwrap_err();
        assert!(matches!(err, (1, 1, Problem::Missing { .. })));
        let err = parse_info_log(b"no type here\n").unwrap_err();
        assert!(matches!(err, (1, 1, Problem::Expected { .. })));
    }

    #[test]
    fn reconnect_without_disconnect_is_no_hole() {
        let text =
            b"Type: Bottle;\n[1.0] /p [connected]\n[2.0] /p [connected]\n[3.0] /p [disconnected]\n";
        assert!(parse_info_log(text).unwrap().holes_ns().is_empty());
    }
}
