//! Fuzz entry points: one `pub fn <target>(data: &[u8])` per fuzz target,
//! each driving a real parser of outside bytes through the library API.
//!
//! The same file is compiled twice: by each `fuzz_targets/<target>.rs`
//! (nightly, `cargo fuzz`) and by the stable test `tests/fuzz_corpus.rs`,
//! which replays every file of `fuzz/corpus/<target>/` through the matching
//! function, so a regression fails `cargo test` without nightly.
//!
//! An entry function returns normally on any input; an `Err` from the
//! parser is the expected outcome for most inputs. A panic, an abort, an
//! allocation past libFuzzer's `-malloc_limit_mb` or a hang is a bug.
//! Where an input needs options (strict or lenient, ROS1 or ROS2), its
//! first byte holds them as flag bits, documented per function.

#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};

use mtdata_dataset::frames::{FrameData, FrameSource, check_frames};
use mtdata_ingest::ros::batch::{BagRequest, Images, JointStates, RawImage, Strings};
use mtdata_ingest::ros::cdr::{Cursor, Wire};
use mtdata_ingest::ros::plan::{ImagePlan, JointPlan, TextPlan};
use mtdata_ingest::ros::schema::{self, Arity, Ty};
use mtdata_ingest::yarp::{self, ParseOptions};
use mtdata_vocab::embed::{EmbeddingFormat, Embeddings};

/// A target's entry function.
pub type Entry = fn(&[u8]);

/// Every target, with its entry function, in the order of `fuzz/README.md`.
pub const TARGETS: &[(&str, Entry)] = &[
    ("yarp_data_log", yarp_data_log),
    ("yarp_info_log", yarp_info_log),
    ("yarp_number", yarp_number),
    ("ros_schema", ros_schema),
    ("ros_cdr", ros_cdr),
    ("mcap", mcap),
    ("layout_toml", layout_toml),
    ("vocab_toml", vocab_toml),
    ("embeddings", embeddings),
    ("checkpoint", checkpoint),
    ("lerobot_import", lerobot_import),
    ("camera_frame", camera_frame),
    ("array_text", array_text),
    ("npy", npy),
];

/// `(flags, rest)`: the first byte and the bytes after it.
fn split_flags(data: &[u8]) -> (u8, &[u8]) {
    match data.split_first() {
        Some((&flags, rest)) => (flags, rest),
        None => (0, data),
    }
}

/// yarp `data.log`. Flags: bit 0 image port (frames), bit 1 lenient, bit 2
/// a 64-byte line limit (small buffers, so the streaming reader refills
/// and carries lines across its buffer ends). The rest is the file; both
/// the in-memory and the streaming parser read it.
pub fn yarp_data_log(data: &[u8]) {
    let (flags, body) = split_flags(data);
    let frames = flags & 1 != 0;
    let mut options = ParseOptions {
        lenient: flags & 2 != 0,
        ..ParseOptions::default()
    };
    if flags & 4 != 0 {
        options.max_line_bytes = 64;
    }
    if let Ok(log) = yarp::parse_data_log(body, frames, &options) {
        let _ = log.len();
    }
    let _ = yarp::read_data_log(body, body.len(), frames, &options);
}

/// yarp `info.log`, the whole input.
pub fn yarp_info_log(data: &[u8]) {
    if let Ok(info) = yarp::parse_info_log(data) {
        let _ = info.port();
        let _ = info.holes_ns();
        let _ = info.data_type.is_frames();
    }
}

/// The number parsers a data.log line starts with, on the whole input as
/// one token. `parse_plain_decimal` must agree exactly with Rust's own
/// correctly rounded `f64` parsing of the bytes it says it used.
pub fn yarp_number(data: &[u8]) {
    use yarp::number::{format_stamp, looks_like_stamp, parse_plain_decimal, parse_seq};
    if let Some(ns) = yarp::number::parse_stamp_ns(data) {
        let _ = format_stamp(ns);
    }
    let _ = looks_like_stamp(data);
    let _ = parse_seq(data);
    if let Some((value, used)) = parse_plain_decimal(data) {
        let text = data.get(..used).and_then(|b| std::str::from_utf8(b).ok());
        let reference = text.and_then(|t| t.parse::<f64>().ok());
        assert_eq!(
            Some(value),
            reference,
            "parse_plain_decimal({text:?}) used {used} bytes"
        );
    }
}

/// Schema text: flags bit 0 selects ROS1 builtins; the rest is the text
/// (lossy UTF-8, as the MCAP reader takes it). Parsed defs go on to build
/// the JointState and String plans.
pub fn ros_schema(data: &[u8]) {
    let (flags, text) = split_flags(data);
    let text = String::from_utf8_lossy(text);
    if let Ok(defs) = schema::parse("fuzz_pkg/msg/Root", &text, flags & 1 != 0) {
        let wire = if flags & 1 != 0 {
            Wire::Ros1
        } else {
            Wire::Cdr
        };
        let _ = JointPlan::new(defs.clone(), wire);
        let _ = TextPlan::new(defs, wire);
    }
}

/// A message decoded with a schema. Flags: bit 0 ROS1 (builtins and wire
/// format); bits 1-2 the schema: 1 sensor_msgs/JointState, 2
/// std_msgs/String, 3 sensor_msgs/Image (fixed texts, the rest of the input
/// is the message), 0 picked by the input: the schema text up to the first
/// NUL byte, then the message. The message is walked field by field (every field
/// skipped by length, as the plans skip the ones they do not read), then
/// decoded by the JointState and String plans where the schema has their
/// shape.
pub fn ros_cdr(data: &[u8]) {
    let (flags, rest) = split_flags(data);
    let ros1 = flags & 1 != 0;
    let wire = if ros1 { Wire::Ros1 } else { Wire::Cdr };
    let (root, text, message) = match (flags >> 1) & 3 {
        1 if ros1 => ("sensor_msgs/JointState", JOINT_STATE_ROS1.into(), rest),
        1 => ("sensor_msgs/msg/JointState", JOINT_STATE_ROS2.into(), rest),
        2 => ("std_msgs/msg/String", "string data\n".into(), rest),
        3 if ros1 => ("sensor_msgs/Image", IMAGE_ROS1.into(), rest),
        3 => ("sensor_msgs/msg/Image", IMAGE_ROS2.into(), rest),
        _ => {
            let (text, message) = match rest.iter().position(|&b| b == 0) {
                Some(nul) => (&rest[..nul], &rest[nul + 1..]),
                None => (rest, &[][..]),
            };
            ("fuzz_pkg/msg/Root", String::from_utf8_lossy(text), message)
        }
    };
    let Ok(defs) = schema::parse(root, &text, ros1) else {
        return;
    };
    if let Ok(mut cursor) = Cursor::message(message, wire) {
        let _ = cursor.skip(&defs, Ty::Msg(0), Arity::One);
    }
    decode_with(defs, wire, message);
}

/// Decodes `message` twice (the second time through the plans' cache of
/// the last name list) with the JointState and String plans of `defs`, and
/// with the Image and CompressedImage plans; a raw image it gives is turned
/// into pixels as ingest does.
fn decode_with(defs: schema::Defs, wire: Wire, message: &[u8]) {
    for compressed in [false, true] {
        if let Ok(plan) = ImagePlan::new(defs.clone(), wire, compressed) {
            let mut out = Images::new("/fuzz");
            if plan.decode(message, 0, &mut out).is_ok()
                && let Some(frame) = out.frames.first()
                && let Some(raw) = &frame.raw
            {
                let _ = mtdata_dataset::frames::raw_pixels(raw, &frame.data);
            }
        }
    }
    if let Ok(mut plan) = JointPlan::new(defs.clone(), wire) {
        let mut out = JointStates::new("/fuzz");
        for _ in 0..2 {
            let _ = plan.decode(message, 0, &mut out);
        }
    }
    if let Ok(plan) = TextPlan::new(defs, wire) {
        let mut out = Strings::default();
        let _ = plan.decode(message, 0, &mut out);
    }
}

/// sensor_msgs/JointState as rosbag2 writes its ROS2 schema (with
/// dependencies) and as ROS1 bags carry it.
const JOINT_STATE_ROS2: &str = "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n\
================================================================================\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
================================================================================\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
const JOINT_STATE_ROS1: &str = "Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n\
================================================================================\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n";

/// sensor_msgs/Image, ROS2 and ROS1.
const IMAGE_ROS2: &str = concat!(
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n",
    "================================================================================\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n",
    "================================================================================\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
);
const IMAGE_ROS1: &str = concat!(
    "Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n",
    "================================================================================\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n"
);

/// A camera frame's bytes (a yarp frame file, a CompressedImage's data):
/// checked from its header as ingest does, and with flag bit 0 decoded and
/// encoded for `--embed-images`. Flag bit 1: the bytes are a raw rgb8 image
/// whose width is the next byte (the rest its rows), made into pixels as a
/// raw sensor_msgs/Image is. Flag bit 3 (not raw): the frame is also decoded
/// to its 2 x 2 feature cells, as an image group with `features = 2`.
pub fn camera_frame(data: &[u8]) {
    let (flags, rest) = split_flags(data);
    if flags & 2 != 0 {
        let (width, pixels) = split_flags(rest);
        let width = u32::from(width);
        let row = (width as usize * 3).max(1);
        let raw = RawImage {
            width,
            height: (pixels.len() / row) as u32,
            encoding: ["rgb8", "bgr8", "mono8", "rgba8", "16UC1"][usize::from(flags >> 2) % 5]
                .into(),
            step: row as u32,
        };
        let _ = mtdata_dataset::frames::raw_pixels(&raw, pixels);
        return;
    }
    let source = FrameSource {
        reference: "fuzz#0".into(),
        named_at: "fuzz".into(),
        data: FrameData::Encoded(rest),
    };
    let _ = check_frames(
        &[0],
        std::iter::once(source),
        flags & 1 != 0,
        true,
        (flags & 8 != 0).then_some(2),
    );
}

/// A scratch file per thread, rewritten for each input: the MCAP reader
/// and the LeRobot import read from paths.
fn scratch(name: &str, bytes: &[u8]) -> Option<PathBuf> {
    thread_local! {
        static DIR: Option<tempfile::TempDir> = tempfile::Builder::new()
            .prefix("mtdata-fuzz-")
            .tempdir()
            .ok();
    }
    DIR.with(|dir| {
        let path = dir.as_ref()?.path().join(name);
        let mut file = std::fs::File::create(&path).ok()?;
        file.write_all(bytes).ok()?;
        Some(path)
    })
}

/// A whole MCAP file: `inspect`, then `read` of every topic `inspect` saw
/// with a JointState or String type, which decodes their messages.
pub fn mcap(data: &[u8]) {
    let Some(path) = scratch("fuzz.mcap", data) else {
        return;
    };
    use mtdata_ingest::ros::mcap as native;
    let Ok(topics) = native::inspect(&path) else {
        return;
    };
    let mut request = BagRequest::default();
    for t in topics {
        match schema::normalise(&t.msgtype).as_str() {
            "sensor_msgs/JointState" => request.joint_topics.push(t.topic),
            "std_msgs/String" => request.string_topics.push(t.topic),
            _ => {}
        }
    }
    let _ = native::read(&path, &request);
}

/// A layout TOML file.
pub fn layout_toml(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = mtdata_dataset::layout::ChannelLayout::from_toml(text, "fuzz.toml");
    }
}

/// A vocab TOML file. One that parses must write back to TOML that
/// parses to the same vocab: vocab edits rewrite the file.
pub fn vocab_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(vocab) = mtdata_vocab::Vocab::from_toml_str(text, "fuzz.toml") {
        let written = vocab.to_toml_string();
        let again = mtdata_vocab::Vocab::from_toml_str(&written, "fuzz.toml");
        assert!(
            again.as_ref().is_ok_and(|v| *v == vocab),
            "vocab did not survive a write and read: {again:?}\n{written}"
        );
    }
}

/// An embedding file. Flags: 0 word2vec text, 1 word2vec binary, 2 GloVe
/// text (the flag byte modulo 3).
pub fn embeddings(data: &[u8]) {
    let (flags, file) = split_flags(data);
    let format = match flags % 3 {
        0 => EmbeddingFormat::Word2VecText,
        1 => EmbeddingFormat::Word2VecBinary,
        _ => EmbeddingFormat::GloveText,
    };
    let _ = EmbeddingFormat::detect_word2vec(file);
    let _ = Embeddings::from_reader(file, format, "fuzz.vec", &|_| true);
}

/// A checkpoint file. Flags: bit 0 clear `model.safetensors`
/// (`Model::from_bytes`), set `optimizer.safetensors` (`TrainState::from_bytes`).
pub fn checkpoint(data: &[u8]) {
    let (flags, file) = split_flags(data);
    if flags & 1 == 0 {
        let _ = mtdata_learner::Model::from_bytes(file, Path::new("fuzz/model.safetensors"));
    } else {
        let _ =
            mtdata_learner::TrainState::from_bytes(file, Path::new("fuzz/optimizer.safetensors"));
    }
}

/// A LeRobot v3.0 folder: the input is its `meta/info.json`; the Parquet
/// files beside it are a small real export (made once per thread by
/// `mtdata_lerobot::export`), so the import gets past info.json to the
/// data it describes.
pub fn lerobot_import(data: &[u8]) {
    thread_local! {
        static EXPORT: Option<(tempfile::TempDir, PathBuf)> = small_export();
    }
    EXPORT.with(|export| {
        let Some((_root, dir)) = export else {
            return;
        };
        if std::fs::write(dir.join("meta/info.json"), data).is_ok() {
            let _ = mtdata_lerobot::import(dir, None);
        }
    });
}

/// Two 6-step sequences of two joints with Table III commands, exported
/// into a temporary folder (kept with the export's path).
pub fn small_export() -> Option<(tempfile::TempDir, PathBuf)> {
    use mtdata_dataset::dataset::{Dataset, Sequence};
    let sequence = |id: &str, command: &str, phase: f64| Sequence {
        id: id.to_string(),
        command: Some(command.to_string()),
        split: None,
        stamp_ns: (0..6).map(|k| 1_000_000_000 + k * 100_000_000).collect(),
        values: (0..12).map(|k| (k as f64 * 0.3 + phase).sin()).collect(),
        frames: Vec::new(),
    };
    let dataset = Dataset {
        channels: vec!["arm.j0".to_string(), "arm.j1".to_string()],
        sequences: vec![
            sequence("a", "touch the ball", 0.0),
            sequence("b", "push the box", 1.0),
        ],
        meta: mtdata_dataset::meta::Meta {
            rate_hz: Some(10.0),
            ..Default::default()
        },
    };
    let root = tempfile::Builder::new()
        .prefix("mtdata-fuzz-lerobot-")
        .tempdir()
        .ok()?;
    let dir = root.path().join("lr");
    mtdata_lerobot::export(&dataset, &dir, &mtdata_lerobot::ExportOptions::default()).ok()?;
    Some((root, dir))
}

/// Numeric text (`numpy.savetxt`, CSV) through `array::parse_text`. Flags:
/// bit 0 a header row, bits 1-2 the delimiter (0 auto, 1 whitespace, 2
/// comma). A text that parses has `rows x cols` finite values.
pub fn array_text(data: &[u8]) {
    use mtdata_ingest::array::{Delimiter, TextOptions, parse_text};
    let (flags, body) = split_flags(data);
    let options = TextOptions {
        header: flags & 1 != 0,
        delimiter: match (flags >> 1) & 3 {
            1 => Delimiter::Whitespace,
            2 => Delimiter::Comma,
            _ => Delimiter::Auto,
        },
        ..TextOptions::default()
    };
    if let Ok(a) = parse_text(body, &options) {
        assert_eq!(a.rows * a.cols, a.values.len());
        assert!(a.values.iter().all(|v| v.is_finite()));
    }
}

/// A `.npy` file (flag bit 0 clear) through `array::parse_npy`, or a `.npz`
/// archive (bit 0 set) through `array::parse_npz`. An array that parses has
/// as many values as its shape says.
pub fn npy(data: &[u8]) {
    use mtdata_ingest::array::{parse_npy, parse_npz};
    let (flags, body) = split_flags(data);
    let arrays = if flags & 1 == 0 {
        parse_npy(body).map(|a| vec![(String::new(), a)])
    } else {
        parse_npz(body)
    };
    for (_, a) in arrays.unwrap_or_default() {
        assert_eq!(a.shape.iter().product::<usize>(), a.values.len());
    }
}
