//! Writing demonstrations as ROS1 bags (`--format ros1`), format 2.0: one
//! uncompressed chunk per bag holding the connection and message records,
//! its index records, then the connection and chunk-info records the bag
//! header points at. The same topics, names and samples as the MCAP output,
//! with the ROS1 encodings of `sensor_msgs/JointState` and `std_msgs/String`,
//! and with the camera the frames as `sensor_msgs/Image` (rgb8).

use std::path::Path;

use super::Demo;
use super::write::{PORTS, START_US, samples};
use mtdata_dataset::error::{Error, Result};

/// The definitions a message with a `std_msgs/Header` appends, as ROS 1 writes them.
macro_rules! with_header {
    ($fields:expr) => {
        concat!(
            "Header header\n",
            $fields,
            "
================================================================================
MSG: std_msgs/Header
uint32 seq
time stamp
string frame_id
"
        )
    };
}

const JOINT_STATE_DEF: &str = with_header!(joint_state_fields!());
const IMAGE_DEF: &str = with_header!(image_fields!());
/// The md5sums ROS computes for these definitions.
const JOINT_STATE_MD5: &str = "3066dcd76a6cfaef579bd0f34173e9fd";
const IMAGE_MD5: &str = "060021388200f6f0f447d0fcd9c64743";
const STRING_MD5: &str = "992ce8a1687cec8c8bd883ec73ca41d1";

/// A record header: `len name=value` fields.
fn header(fields: &[(&str, &[u8])]) -> Vec<u8> {
    let mut out = Vec::new();
    for (name, value) in fields {
        out.extend_from_slice(&((name.len() + 1 + value.len()) as u32).to_le_bytes());
        out.extend_from_slice(name.as_bytes());
        out.push(b'=');
        out.extend_from_slice(value);
    }
    out
}

fn record(out: &mut Vec<u8>, fields: &[(&str, &[u8])], data: &[u8]) {
    let h = header(fields);
    out.extend_from_slice(&(h.len() as u32).to_le_bytes());
    out.extend_from_slice(&h);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
}

fn time(ns: u64) -> [u8; 8] {
    let mut t = [0u8; 8];
    t[..4].copy_from_slice(&((ns / 1_000_000_000) as u32).to_le_bytes());
    t[4..].copy_from_slice(&((ns % 1_000_000_000) as u32).to_le_bytes());
    t
}

fn string(out: &mut Vec<u8>, s: &str) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s.as_bytes());
}

fn joint_state(seq: u32, ns: u64, names: &[String], positions: &[f64]) -> Vec<u8> {
    let mut m = Vec::new();
    m.extend_from_slice(&seq.to_le_bytes());
    m.extend_from_slice(&time(ns));
    string(&mut m, "");
    m.extend_from_slice(&(names.len() as u32).to_le_bytes());
    for n in names {
        string(&mut m, n);
    }
    m.extend_from_slice(&(positions.len() as u32).to_le_bytes());
    for v in positions {
        m.extend_from_slice(&v.to_le_bytes());
    }
    m.extend_from_slice(&0u32.to_le_bytes());
    m.extend_from_slice(&0u32.to_le_bytes());
    m
}

fn image(seq: u32, ns: u64, rgb: &[u8]) -> Vec<u8> {
    use super::camera::{HEIGHT, WIDTH};
    let mut m = Vec::with_capacity(rgb.len() + 64);
    m.extend_from_slice(&seq.to_le_bytes());
    m.extend_from_slice(&time(ns));
    string(&mut m, "left_eye");
    m.extend_from_slice(&(HEIGHT as u32).to_le_bytes());
    m.extend_from_slice(&(WIDTH as u32).to_le_bytes());
    string(&mut m, "rgb8");
    m.push(0);
    m.extend_from_slice(&((WIDTH * 3) as u32).to_le_bytes());
    m.extend_from_slice(&(rgb.len() as u32).to_le_bytes());
    m.extend_from_slice(rgb);
    m
}

/// One connection: its topic, type, md5 and definition.
struct Conn {
    topic: String,
    kind: &'static str,
    md5: &'static str,
    def: &'static str,
}

fn connection(out: &mut Vec<u8>, id: u32, c: &Conn) {
    let data = header(&[
        ("topic", c.topic.as_bytes()),
        ("type", c.kind.as_bytes()),
        ("md5sum", c.md5.as_bytes()),
        ("message_definition", c.def.as_bytes()),
    ]);
    record(
        out,
        &[
            ("op", &[0x07]),
            ("conn", &id.to_le_bytes()),
            ("topic", c.topic.as_bytes()),
        ],
        &data,
    );
}

/// Writes `tmp/<name>.bag` for every demonstration, with the camera topic
/// when `camera`.
pub(super) fn write_bags(
    tmp: &Path,
    demos: &[Demo],
    names: &[Vec<String>],
    camera: bool,
) -> Result<()> {
    for (k, demo) in demos.iter().enumerate() {
        let start_us = START_US + k as u64 * 10_000_000;
        let mut conns = vec![Conn {
            topic: "/command".to_owned(),
            kind: "std_msgs/String",
            md5: STRING_MD5,
            def: "string data\n",
        }];
        // (log time ns, connection, message bytes), sorted by time as a recorder writes them.
        let mut cmd = Vec::new();
        string(&mut cmd, &demo.command);
        let mut messages: Vec<(u64, u32, Vec<u8>)> = vec![(start_us * 1_000, 0, cmd)];
        for (p, port) in PORTS.iter().enumerate() {
            let part = port.name.split('/').nth(2).unwrap_or_default();
            conns.push(Conn {
                topic: format!("/icub/{part}/joint_states"),
                kind: "sensor_msgs/JointState",
                md5: JOINT_STATE_MD5,
                def: JOINT_STATE_DEF,
            });
            let id = conns.len() as u32 - 1;
            let Some(names) = names.get(p) else { continue };
            for s in samples(demo, p, start_us) {
                let ns = s.stamp_us * 1_000;
                let msg = joint_state(s.seq as u32, ns, names, &s.values);
                messages.push((ns + 300_000, id, msg));
            }
        }
        if camera {
            conns.push(Conn {
                topic: super::camera::TOPIC.to_owned(),
                kind: "sensor_msgs/Image",
                md5: IMAGE_MD5,
                def: IMAGE_DEF,
            });
            let id = conns.len() as u32 - 1;
            for grab in super::camera::grabs(demo, start_us) {
                let ns = grab.stamp_us * 1_000;
                let msg = image(grab.seq as u32, ns, &super::camera::render(demo, grab.s));
                messages.push((ns + 300_000, id, msg));
            }
        }
        messages.sort_by_key(|m| m.0);

        let mut chunk = Vec::new();
        for (id, c) in conns.iter().enumerate() {
            connection(&mut chunk, id as u32, c);
        }
        let mut index: Vec<Vec<(u64, u32)>> = vec![Vec::new(); conns.len()];
        for (ns, id, msg) in &messages {
            index[*id as usize].push((*ns, chunk.len() as u32));
            record(
                &mut chunk,
                &[
                    ("op", &[0x02]),
                    ("conn", &id.to_le_bytes()),
                    ("time", &time(*ns)),
                ],
                msg,
            );
        }
        let (first, last) = (
            messages.first().map_or(0, |m| m.0),
            messages.last().map_or(0, |m| m.0),
        );

        let mut bag = b"#ROSBAG V2.0\n".to_vec();
        let header_pos = bag.len();
        bag.resize(header_pos + 4096, b' ');
        let chunk_pos = bag.len() as u64;
        record(
            &mut bag,
            &[
                ("op", &[0x05]),
                ("compression", b"none"),
                ("size", &(chunk.len() as u32).to_le_bytes()),
            ],
            &chunk,
        );
        for (id, entries) in index.iter().enumerate() {
            let mut data = Vec::new();
            for (ns, offset) in entries {
                data.extend_from_slice(&time(*ns));
                data.extend_from_slice(&offset.to_le_bytes());
            }
            let fields: [(&str, &[u8]); 4] = [
                ("op", &[0x04]),
                ("ver", &1u32.to_le_bytes()),
                ("conn", &(id as u32).to_le_bytes()),
                ("count", &(entries.len() as u32).to_le_bytes()),
            ];
            record(&mut bag, &fields, &data);
        }
        let index_pos = bag.len() as u64;
        for (id, c) in conns.iter().enumerate() {
            connection(&mut bag, id as u32, c);
        }
        let mut counts = Vec::new();
        for (id, entries) in index.iter().enumerate() {
            counts.extend_from_slice(&(id as u32).to_le_bytes());
            counts.extend_from_slice(&(entries.len() as u32).to_le_bytes());
        }
        let fields: [(&str, &[u8]); 6] = [
            ("op", &[0x06]),
            ("ver", &1u32.to_le_bytes()),
            ("chunk_pos", &chunk_pos.to_le_bytes()),
            ("start_time", &time(first)),
            ("end_time", &time(last)),
            ("count", &(conns.len() as u32).to_le_bytes()),
        ];
        record(&mut bag, &fields, &counts);

        // The bag header record fills exactly 4096 bytes, padded with spaces.
        let mut head = Vec::new();
        let fields: [(&str, &[u8]); 4] = [
            ("op", &[0x03]),
            ("index_pos", &index_pos.to_le_bytes()),
            ("conn_count", &(conns.len() as u32).to_le_bytes()),
            ("chunk_count", &1u32.to_le_bytes()),
        ];
        let h = header(&fields);
        let pad = 4096 - 8 - h.len();
        record(&mut head, &fields, &vec![b' '; pad]);
        bag[header_pos..header_pos + 4096].copy_from_slice(&head);

        let path = tmp.join(format!("{}.bag", demo.name));
        std::fs::write(&path, &bag).map_err(|error| Error::Io { path, error })?;
    }
    Ok(())
}
