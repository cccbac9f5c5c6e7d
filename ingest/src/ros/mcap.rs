//! Native MCAP reading: the `mcap` crate's sans-io [`LinearReader`] fed from
//! the file in blocks (the file is never loaded whole), chunks decompressed
//! (lz4, zstd) and CRC-checked by the crate, messages of the wanted topics
//! decoded with plans built from each channel's `ros2msg`/`ros1msg` schema.

use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

use super::batch::{BagData, JointStates, Request, Strings, TopicInfo, rate_hz};
use super::cdr::Wire;
use super::mcap_records;
use super::plan::{JointPlan, TextPlan};
use super::schema;
use crate::error::{Error, Result};

/// The MCAP opcodes read here (the crate parses the others).
const OP_SCHEMA: u8 = 0x03;
const OP_CHANNEL: u8 = 0x04;
const OP_MESSAGE: u8 = 0x05;
const OP_CHUNK: u8 = 0x06;

/// JointState and String type names, normalised.
pub(crate) const JOINT_STATE: &str = "sensor_msgs/JointState";
pub(crate) const STRING: &str = "std_msgs/String";

#[derive(Debug, Clone)]
struct SchemaRec {
    name: String,
    encoding: String,
    text: String,
}

#[derive(Debug, Clone)]
struct ChannelRec {
    topic: String,
    schema_id: u16,
    encoding: String,
}

/// Streams every record of an MCAP file through `f(opcode, body, offset)`.
fn for_each_record(path: &Path, mut f: impl FnMut(u8, &[u8], u64) -> Result<()>) -> Result<()> {
    let mut file = std::fs::File::open(path).map_err(|error| Error::Io {
        path: path.to_path_buf(),
        error,
    })?;
    // A corrupt length must be an error, not an allocation of exabytes: no
    // record is longer than the file, nor a chunk's content than 64x it
    // (zstd and lz4 rarely compress recordings further). Chunk CRCs are
    // checked before any record of the chunk is parsed.
    let file_len = file.metadata().map_or(0, |m| m.len());
    let limit = usize::try_from(file_len.saturating_mul(64).max(1 << 26)).unwrap_or(usize::MAX);
    // Chunks come whole and are read by `mcap_records::for_each_in_chunk`,
    // which checks their inner record lengths first.
    let options = LinearReaderOptions::default()
        .with_emit_chunks(true)
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(limit);
    let mut reader = LinearReader::new_with_options(options);
    let mut offset: u64 = 0;
    while let Some(event) = reader.next_event() {
        let event = event.map_err(|e| Error::Bag {
            path: path.to_path_buf(),
            problem: format!("not a readable MCAP file (after byte {offset}: {e})"),
        })?;
        match event {
            LinearReadEvent::ReadRequest(n) => {
                let size = read_size(n, offset, file_len).map_err(|problem| Error::Bag {
                    path: path.to_path_buf(),
                    problem,
                })?;
                let buf = reader.insert(size);
                let read = file.read(buf).map_err(|error| Error::Io {
                    path: path.to_path_buf(),
                    error,
                })?;
                reader.notify_read(read);
                offset += read as u64;
            }
            LinearReadEvent::Record { data, opcode } if opcode == OP_CHUNK => {
                mcap_records::for_each_in_chunk(
                    data,
                    limit,
                    |op, body| f(op, body, offset),
                    |problem| Error::Bag {
                        path: path.to_path_buf(),
                        problem: format!("{problem} (in the chunk before byte {offset})"),
                    },
                )?;
            }
            LinearReadEvent::Record { data, opcode } => f(opcode, data, offset)?,
        }
    }
    Ok(())
}

/// How many bytes to read next when the reader asks for `wanted` more
/// after `offset` bytes of a `file_len`-byte file: at least 256 KiB, at
/// most what the file has left. The reader asks for exactly the bytes the
/// record (or chunk) it is in declares, so asking for more than the file
/// holds is a corrupt length or a cut file: an error before the buffer
/// grows to the declared size.
fn read_size(wanted: usize, offset: u64, file_len: u64) -> std::result::Result<usize, String> {
    // With the default options the reader asks for nothing once it has
    // the end magic, so any request past the end is a cut or corrupt file.
    let left = file_len.saturating_sub(offset);
    if wanted as u64 > left {
        return Err(format!(
            "after {offset} bytes the reader needs {wanted} more bytes for the record it is in, but the file has only {left} more bytes (a corrupt length, or the file is cut short)"
        ));
    }
    let size = (wanted.max(1 << 18) as u64).min(left).max(1);
    Ok(usize::try_from(size).unwrap_or(wanted))
}

/// Channel and schema bookkeeping shared by reading and inspecting.
#[derive(Default)]
struct Catalog {
    schemas: HashMap<u16, SchemaRec>,
    channels: HashMap<u16, ChannelRec>,
}

impl Catalog {
    /// Takes a schema or channel record; false for other opcodes.
    fn take(&mut self, path: &Path, opcode: u8, body: &[u8]) -> Result<bool> {
        if opcode != OP_SCHEMA && opcode != OP_CHANNEL {
            return Ok(false);
        }
        // Parsed by `mcap_records`, whose lengths are checked before any
        // allocation (the crate's `parse_record` reserves them unchecked).
        let bad = |problem: String| Error::Bag {
            path: path.to_path_buf(),
            problem: format!("bad MCAP {problem}"),
        };
        if opcode == OP_SCHEMA {
            let s = mcap_records::parse_schema(body).map_err(bad)?;
            let text = String::from_utf8_lossy(s.data).into_owned();
            let (name, encoding) = (s.name.to_string(), s.encoding.to_string());
            self.schemas.insert(
                s.id,
                SchemaRec {
                    name,
                    encoding,
                    text,
                },
            );
        } else {
            let c = mcap_records::parse_channel(body).map_err(bad)?;
            self.channels.insert(
                c.id,
                ChannelRec {
                    topic: c.topic.to_string(),
                    schema_id: c.schema_id,
                    encoding: c.message_encoding.to_string(),
                },
            );
        }
        Ok(true)
    }

    /// The schema of `channel`, parsed, with its wire format.
    fn defs(
        &self,
        channel: &ChannelRec,
    ) -> std::result::Result<(String, schema::Defs, Wire), String> {
        let s = self.schemas.get(&channel.schema_id).ok_or_else(|| {
            format!(
                "channel has schema id {}, which the file does not define",
                channel.schema_id
            )
        })?;
        let (wire, ros1) = match (s.encoding.as_str(), channel.encoding.as_str()) {
            ("ros2msg", "cdr") => (Wire::Cdr, false),
            ("ros1msg", "ros1") => (Wire::Ros1, true),
            (se, me) => {
                return Err(format!(
                    "schema encoding `{se}` with message encoding `{me}` is not supported (ros2msg+cdr or ros1msg+ros1)"
                ));
            }
        };
        let defs = schema::parse(&s.name, &s.text, ros1)?;
        Ok((schema::normalise(&s.name), defs, wire))
    }

    fn type_of(&self, channel: &ChannelRec) -> String {
        self.schemas
            .get(&channel.schema_id)
            .map_or_else(|| "?".to_string(), |s| s.name.clone())
    }
}

/// Splits a message record body: (channel id, log time ns, payload).
fn message_parts(body: &[u8]) -> Option<(u16, i64, &[u8])> {
    let channel = u16::from_le_bytes([*body.first()?, *body.get(1)?]);
    let log: [u8; 8] = body.get(6..14)?.try_into().ok()?;
    Some((channel, u64::from_le_bytes(log) as i64, body.get(22..)?))
}

enum Target {
    Joints(usize, Box<JointPlan>),
    Text(usize, TextPlan),
    Skip,
}

/// Reads the requested topics of a plain MCAP file.
pub fn read(path: &Path, request: &Request) -> Result<BagData> {
    let mut data = BagData {
        reader: format!("native mcap {}", env!("CARGO_PKG_VERSION")),
        joints: request
            .joint_topics
            .iter()
            .map(|t| JointStates::new(t))
            .collect(),
        strings: request
            .string_topics
            .iter()
            .map(|t| Strings {
                topic: t.clone(),
                ..Strings::default()
            })
            .collect(),
    };
    let mut catalog = Catalog::default();
    let mut targets: HashMap<u16, Target> = HashMap::new();
    let topic_error = |topic: &str, problem: String| Error::RosTopic {
        path: path.to_path_buf(),
        topic: topic.to_string(),
        problem,
    };
    for_each_record(path, |opcode, body, offset| {
        if catalog.take(path, opcode, body)? || opcode != OP_MESSAGE {
            return Ok(());
        }
        let (channel_id, log_ns, payload) = message_parts(body).ok_or_else(|| Error::Bag {
            path: path.to_path_buf(),
            problem: format!(
                "message record of {} bytes is too short (before byte {offset})",
                body.len()
            ),
        })?;
        if let std::collections::hash_map::Entry::Vacant(slot) = targets.entry(channel_id) {
            let channel = catalog.channels.get(&channel_id).ok_or_else(|| Error::Bag {
                path: path.to_path_buf(),
                problem: format!("message on channel {channel_id}, which the file does not define (before byte {offset})"),
            })?;
            let joint = request
                .joint_topics
                .iter()
                .position(|t| *t == channel.topic);
            let text = request
                .string_topics
                .iter()
                .position(|t| *t == channel.topic);
            let target = if joint.is_none() && text.is_none() {
                Target::Skip
            } else {
                let (name, defs, wire) = catalog
                    .defs(channel)
                    .map_err(|p| topic_error(&channel.topic, p))?;
                let want = if joint.is_some() { JOINT_STATE } else { STRING };
                if name != want {
                    return Err(topic_error(
                        &channel.topic,
                        format!(
                            "the topic has type {}, but the layout reads {want} from it",
                            catalog.type_of(channel)
                        ),
                    ));
                }
                match (joint, text) {
                    (Some(j), _) => Target::Joints(
                        j,
                        Box::new(
                            JointPlan::new(defs, wire)
                                .map_err(|p| topic_error(&channel.topic, p))?,
                        ),
                    ),
                    (None, Some(t)) => Target::Text(
                        t,
                        TextPlan::new(defs, wire).map_err(|p| topic_error(&channel.topic, p))?,
                    ),
                    (None, None) => Target::Skip,
                }
            };
            slot.insert(target);
        }
        let problem = match targets.get_mut(&channel_id) {
            Some(Target::Joints(j, plan)) => match data.joints.get_mut(*j) {
                Some(out) => plan
                    .decode(payload, log_ns, out)
                    .err()
                    .map(|p| (out.topic.clone(), format!("message {}: {p}", out.len()))),
                None => None,
            },
            Some(Target::Text(t, plan)) => match data.strings.get_mut(*t) {
                Some(out) => plan.decode(payload, log_ns, out).err().map(|p| {
                    (
                        out.topic.clone(),
                        format!("message {}: {p}", out.texts.len()),
                    )
                }),
                None => None,
            },
            _ => None,
        };
        match problem {
            Some((topic, p)) => Err(topic_error(&topic, format!("{p} (before byte {offset})"))),
            None => Ok(()),
        }
    })?;
    let seen: Vec<&str> = catalog
        .channels
        .values()
        .map(|c| c.topic.as_str())
        .collect();
    let wanted = request.joint_topics.iter().chain(&request.string_topics);
    for topic in wanted {
        if !seen.contains(&topic.as_str()) {
            let mut topics: Vec<String> = catalog
                .channels
                .values()
                .map(|c| format!("{} ({})", c.topic, catalog.type_of(c)))
                .collect();
            topics.sort();
            return Err(topic_error(
                topic,
                format!("the file has no such topic; it has: {}", topics.join(", ")),
            ));
        }
    }
    Ok(data)
}

/// Every topic of an MCAP file with its type, count, rate and joint names.
pub fn inspect(path: &Path) -> Result<Vec<TopicInfo>> {
    let mut catalog = Catalog::default();
    let mut stamps: HashMap<u16, Vec<i64>> = HashMap::new();
    let mut names: HashMap<u16, Vec<String>> = HashMap::new();
    for_each_record(path, |opcode, body, _| {
        if catalog.take(path, opcode, body)? || opcode != OP_MESSAGE {
            return Ok(());
        }
        let Some((channel_id, log_ns, payload)) = message_parts(body) else {
            return Ok(());
        };
        let list = stamps.entry(channel_id).or_default();
        list.push(log_ns);
        if list.len() == 1
            && let Some(channel) = catalog.channels.get(&channel_id)
            && let Ok((name, defs, wire)) = catalog.defs(channel)
            && name == JOINT_STATE
            && let Ok(mut plan) = JointPlan::new(defs, wire)
        {
            let mut out = JointStates::new(&channel.topic);
            if plan.decode(payload, log_ns, &mut out).is_ok()
                && let Some(first) = out.name_sets.into_iter().next()
            {
                names.insert(channel_id, first);
            }
        }
        Ok(())
    })?;
    let mut rows: Vec<TopicInfo> = catalog
        .channels
        .iter()
        .map(|(id, c)| {
            let s = stamps.remove(id).unwrap_or_default();
            TopicInfo {
                topic: c.topic.clone(),
                msgtype: catalog.type_of(c),
                count: s.len() as u64,
                rate_hz: rate_hz(&s),
                duration_s: match (s.first(), s.last()) {
                    (Some(a), Some(b)) => b.saturating_sub(*a) as f64 * 1e-9,
                    _ => 0.0,
                },
                joint_names: names.remove(id),
            }
        })
        .collect();
    rows.sort_by(|a, b| a.topic.cmp(&b.topic));
    Ok(rows)
}
