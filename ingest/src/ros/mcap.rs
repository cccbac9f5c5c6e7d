//! Native MCAP reading: the `mcap` crate's sans-io [`LinearReader`] fed from
//! the file in blocks (the file is never loaded whole), chunks decompressed
//! (lz4, zstd) and CRC-checked by the crate, messages of the wanted topics
//! decoded with plans built from each channel's `ros2msg`/`ros1msg` schema.

use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};

use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

use super::batch::{
    BagData, BagRequest, ChannelSeen, Images, JointStates, Strings, TopicInfo, topic_rows,
};
use super::cdr::Wire;
use super::mcap_records;
use super::plan::{ImagePlan, JointPlan, TextPlan};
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
/// Image type names, normalised.
pub(crate) const IMAGE: &str = "sensor_msgs/Image";
pub(crate) const COMPRESSED_IMAGE: &str = "sensor_msgs/CompressedImage";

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

/// Streams every record of an MCAP file through `f(opcode, body, at)`;
/// `at()` is the byte where the record ends (its chunk, for a record in
/// one), for error messages: it costs a second pass (see [`scan`]).
fn for_each_record(
    path: &Path,
    mut f: impl FnMut(u8, &[u8], &dyn Fn() -> u64) -> Result<()>,
) -> Result<()> {
    let mut index = 0usize;
    let failed = scan(path, 1 << 18, |opcode, data| {
        let k = index;
        index += 1;
        f(opcode, data, &|| locate(path, Some(k)))
    })?;
    match failed {
        None => Ok(()),
        Some((e, file_len)) => Err(Error::Bag {
            path: path.to_path_buf(),
            problem: format!(
                "not a readable MCAP file (at byte {} of {file_len}: {e})",
                locate(path, None)
            ),
        }),
    }
}

/// Where record `k` (counted from 0) ends, or with None where reading fails:
/// the file read again, giving the reader exactly the bytes it asks for, so
/// that the bytes given so far are that offset. (Exact feeding is 5x slower,
/// so only errors take this pass.)
fn locate(path: &Path, k: Option<usize>) -> u64 {
    let mut offset = 0u64;
    let mut index = 0usize;
    let _ = scan_fed(path, 0, &mut offset, |_, _| {
        if Some(index) == k {
            // Stop here: an error ends the scan (its text is not used).
            return Err(Error::Bag {
                path: path.to_path_buf(),
                problem: String::new(),
            });
        }
        index += 1;
        Ok(())
    });
    offset
}

/// Reads every record through `f`, feeding the reader at least `block` bytes
/// at a time; a reader error is returned as `Some((error, file length))`.
fn scan(
    path: &Path,
    block: usize,
    f: impl FnMut(u8, &[u8]) -> Result<()>,
) -> Result<Option<(String, u64)>> {
    let mut offset = 0u64;
    scan_fed(path, block, &mut offset, f)
}

fn scan_fed(
    path: &Path,
    block: usize,
    offset: &mut u64,
    mut f: impl FnMut(u8, &[u8]) -> Result<()>,
) -> Result<Option<(String, u64)>> {
    let file = std::fs::File::open(path).map_err(|error| Error::Io {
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
    let mut file = std::io::BufReader::with_capacity(1 << 18, file);
    while let Some(event) = reader.next_event() {
        let event = match event {
            Ok(event) => event,
            Err(e) => return Ok(Some((e.to_string(), file_len))),
        };
        match event {
            LinearReadEvent::ReadRequest(n) => {
                let size = match read_size(n, block, *offset, file_len) {
                    Ok(size) => size,
                    Err(problem) => return Ok(Some((problem, file_len))),
                };
                let buf = reader.insert(size);
                let read = file.read(buf).map_err(|error| Error::Io {
                    path: path.to_path_buf(),
                    error,
                })?;
                reader.notify_read(read);
                *offset += read as u64;
            }
            LinearReadEvent::Record { data, opcode } if opcode == OP_CHUNK => {
                // A malformed chunk is a reading failure like the reader's
                // own (its byte is found by the exact pass); an error of `f`
                // is passed on as it is.
                let bad = std::cell::RefCell::new(None);
                let walked = mcap_records::for_each_in_chunk(
                    data,
                    limit,
                    |op, body| f(op, body).map_err(Some),
                    |problem| {
                        *bad.borrow_mut() = Some(problem);
                        None
                    },
                );
                match walked {
                    Ok(()) => {}
                    Err(Some(error)) => return Err(error),
                    Err(None) => {
                        let problem = bad.take().unwrap_or_default();
                        return Ok(Some((format!("{problem}, in a chunk"), file_len)));
                    }
                }
            }
            LinearReadEvent::Record { data, opcode } => f(opcode, data)?,
        }
    }
    Ok(None)
}

/// How many bytes to read next when the reader asks for `wanted` more
/// after `offset` bytes of a `file_len`-byte file: at least `block`, at
/// most what the file has left. The reader asks for exactly the bytes the
/// record (or chunk) it is in declares, so asking for more than the file
/// holds is a corrupt length or a cut file: an error before the buffer
/// grows to the declared size.
fn read_size(
    wanted: usize,
    block: usize,
    offset: u64,
    file_len: u64,
) -> std::result::Result<usize, String> {
    // With the default options the reader asks for nothing once it has
    // the end magic, so any request past the end is a cut or corrupt file.
    let left = file_len.saturating_sub(offset);
    if wanted as u64 > left {
        return Err(format!(
            "the reader needs {wanted} more bytes for the record it is in, but the file has only {left} more bytes (a corrupt length, or the file is cut short)"
        ));
    }
    let size = (wanted.max(block) as u64).min(left).max(1);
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

/// [`message_parts`], or an error naming the record's end (`at`).
fn message_of<'a>(
    path: &Path,
    body: &'a [u8],
    at: &dyn Fn() -> u64,
) -> Result<(u16, i64, &'a [u8])> {
    message_parts(body).ok_or_else(|| Error::Bag {
        path: path.to_path_buf(),
        problem: format!(
            "message record of {} bytes is too short (before byte {})",
            body.len(),
            at()
        ),
    })
}

/// Splits a message record body: (channel id, log time ns, payload).
fn message_parts(body: &[u8]) -> Option<(u16, i64, &[u8])> {
    let channel = u16::from_le_bytes([*body.first()?, *body.get(1)?]);
    let log: [u8; 8] = body.get(6..14)?.try_into().ok()?;
    Some((channel, u64::from_le_bytes(log) as i64, body.get(22..)?))
}

enum McapTarget {
    Joints(usize, Box<JointPlan>),
    Text(usize, TextPlan),
    Image(usize, ImagePlan),
    Skip,
}

/// Reads the requested topics of a plain MCAP file.
pub fn read(path: &Path, request: &BagRequest) -> Result<BagData> {
    read_files(&[path.to_path_buf()], path, request)
}

/// Reads the requested topics of MCAP files (a bag folder's, named `shown`
/// in topic errors), each topic's messages in log-time order, which the
/// files need not keep (the spec allows any order; sorting what was read
/// costs no more memory than holding it).
pub(crate) fn read_files(files: &[PathBuf], shown: &Path, request: &BagRequest) -> Result<BagData> {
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
        images: request
            .image_topics
            .iter()
            .map(|t| Images::new(t))
            .collect(),
    };
    let mut topics: Vec<(String, String)> = Vec::new();
    for path in files {
        for t in read_into(path, request, &mut data)? {
            if !topics.contains(&t) {
                topics.push(t);
            }
        }
    }
    let wanted = request
        .joint_topics
        .iter()
        .chain(&request.string_topics)
        .chain(&request.image_topics);
    for topic in wanted {
        if !topics.iter().any(|(t, _)| t == topic) {
            return Err(Error::RosTopic {
                path: shown.to_path_buf(),
                topic: topic.clone(),
                problem: format!("the file has no such topic; {}", topic_list(&topics)),
            });
        }
    }
    data.sort_by_log_time();
    Ok(data)
}

/// Adds the requested topics of one MCAP file to `data`; returns its
/// topics and their types.
fn read_into(
    path: &Path,
    request: &BagRequest,
    data: &mut BagData,
) -> Result<Vec<(String, String)>> {
    let mut catalog = Catalog::default();
    let mut targets: HashMap<u16, McapTarget> = HashMap::new();
    let topic_error = |topic: &str, problem: String| Error::RosTopic {
        path: path.to_path_buf(),
        topic: topic.to_string(),
        problem,
    };
    for_each_record(path, |opcode, body, at| {
        if catalog.take(path, opcode, body)? || opcode != OP_MESSAGE {
            return Ok(());
        }
        let (channel_id, log_ns, payload) = message_of(path, body, at)?;
        if let std::collections::hash_map::Entry::Vacant(slot) = targets.entry(channel_id) {
            let channel = catalog.channels.get(&channel_id).ok_or_else(|| Error::Bag {
                path: path.to_path_buf(),
                problem: format!("message on channel {channel_id}, which the file does not define (before byte {})", at()),
            })?;
            let find = |topics: &[String]| topics.iter().position(|t| *t == channel.topic);
            let joint = find(&request.joint_topics);
            let text = find(&request.string_topics);
            let image = find(&request.image_topics);
            let target = if joint.is_none() && text.is_none() && image.is_none() {
                McapTarget::Skip
            } else {
                let (name, defs, wire) = catalog
                    .defs(channel)
                    .map_err(|p| topic_error(&channel.topic, p))?;
                // A topic asked for as an image must be one, whatever else it is asked for as.
                let is_image = name == IMAGE || name == COMPRESSED_IMAGE;
                let want = match (joint, text, image) {
                    (_, _, Some(_)) if is_image => name.as_str(),
                    (_, _, Some(_)) => IMAGE,
                    (Some(_), _, _) => JOINT_STATE,
                    (None, Some(_), _) => STRING,
                    (None, None, _) => IMAGE,
                };
                if name != want {
                    let want = if want == IMAGE {
                        "sensor_msgs/Image or sensor_msgs/CompressedImage"
                    } else {
                        want
                    };
                    return Err(topic_error(
                        &channel.topic,
                        format!(
                            "the topic has type {}, but the layout reads {want} from it",
                            catalog.type_of(channel)
                        ),
                    ));
                }
                let plan_error = |p| topic_error(&channel.topic, p);
                match (joint, text, image) {
                    (_, _, Some(i)) => McapTarget::Image(
                        i,
                        ImagePlan::new(defs, wire, name == COMPRESSED_IMAGE).map_err(plan_error)?,
                    ),
                    (Some(j), _, _) => McapTarget::Joints(
                        j,
                        Box::new(JointPlan::new(defs, wire).map_err(plan_error)?),
                    ),
                    (None, Some(t), _) => {
                        McapTarget::Text(t, TextPlan::new(defs, wire).map_err(plan_error)?)
                    }
                    (None, None, None) => McapTarget::Skip,
                }
            };
            slot.insert(target);
        }
        let problem = match targets.get_mut(&channel_id) {
            Some(McapTarget::Joints(j, plan)) => match data.joints.get_mut(*j) {
                Some(out) => plan
                    .decode(payload, log_ns, out)
                    .err()
                    .map(|p| (out.topic.clone(), format!("message {}: {p}", out.len()))),
                None => None,
            },
            Some(McapTarget::Text(t, plan)) => match data.strings.get_mut(*t) {
                Some(out) => plan.decode(payload, log_ns, out).err().map(|p| {
                    (
                        out.topic.clone(),
                        format!("message {}: {p}", out.texts.len()),
                    )
                }),
                None => None,
            },
            Some(McapTarget::Image(i, plan)) => match data.images.get_mut(*i) {
                Some(out) => plan.decode(payload, log_ns, out).err().map(|p| {
                    (
                        out.topic.clone(),
                        format!("message {}: {p}", out.frames.len()),
                    )
                }),
                None => None,
            },
            _ => None,
        };
        match problem {
            Some((topic, p)) => Err(topic_error(&topic, format!("{p} (before byte {})", at()))),
            None => Ok(()),
        }
    })?;
    Ok(catalog
        .channels
        .values()
        .map(|c| (c.topic.clone(), catalog.type_of(c)))
        .collect())
}

/// Every topic of an MCAP file with its type, count, rate and joint names.
pub fn inspect(path: &Path) -> Result<Vec<TopicInfo>> {
    inspect_files(&[path.to_path_buf()])
}

/// Every topic of MCAP files (a bag folder's): one row per topic.
pub(crate) fn inspect_files(files: &[PathBuf]) -> Result<Vec<TopicInfo>> {
    let mut seen = Vec::new();
    for path in files {
        seen.extend(inspect_file(path)?);
    }
    Ok(topic_rows(seen))
}

fn inspect_file(path: &Path) -> Result<Vec<ChannelSeen>> {
    let mut catalog = Catalog::default();
    let mut stamps: HashMap<u16, Vec<i64>> = HashMap::new();
    let mut names: HashMap<u16, Vec<String>> = HashMap::new();
    for_each_record(path, |opcode, body, at| {
        if catalog.take(path, opcode, body)? || opcode != OP_MESSAGE {
            return Ok(());
        }
        let (channel_id, log_ns, payload) = message_of(path, body, at)?;
        if !catalog.channels.contains_key(&channel_id) {
            return Err(Error::Bag {
                path: path.to_path_buf(),
                problem: format!(
                    "message on channel {channel_id}, which the file does not define (before byte {})",
                    at()
                ),
            });
        }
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
    Ok(catalog
        .channels
        .iter()
        .map(|(id, c)| ChannelSeen {
            topic: c.topic.clone(),
            msgtype: catalog.type_of(c),
            log_ns: stamps.remove(id).unwrap_or_default(),
            joint_names: names.remove(id),
        })
        .collect())
}

/// The topics of a recording for a message: how many, the JointState ones
/// first, names only, at most ten.
pub(crate) fn topic_list(topics: &[(String, String)]) -> String {
    if topics.is_empty() {
        return "it has no topics".to_owned();
    }
    let joint = |m: &str| m.ends_with("JointState");
    // Types too when they fit; names only for a long list.
    let few = topics.len() <= mtdata_output::message::LIST_MAX;
    let mut names: Vec<(bool, String)> = topics
        .iter()
        .map(|(t, m)| {
            (
                !joint(m),
                if few { format!("{t} ({m})") } else { t.clone() },
            )
        })
        .collect();
    names.sort();
    let shown: Vec<&str> = names.iter().map(|(_, t)| t.as_str()).collect();
    let joints = names.iter().filter(|(other, _)| !other).count();
    format!(
        "it has {} ({joints} of type sensor_msgs/JointState, listed first): {}; `mtdata inspect` lists them with their types",
        mtdata_output::message::plural(topics.len(), "topic", "topics"),
        mtdata_output::message::list(&shown, mtdata_output::message::LIST_MAX)
    )
}
