//! Writing demonstrations as ROS2 MCAP files (`--format ros2-mcap`): one
//! `<session>.mcap` per demonstration with a `sensor_msgs/msg/JointState`
//! topic per iCub part (`/icub/<part>/joint_states`, joints named as in the
//! icub43 layout) and the spoken command on `/command` (`std_msgs/msg/String`),
//! CDR-encoded with the `ros2msg` schema text ROS 2 tools write. The samples
//! are exactly those of the yarp format (same drops, jitter and noise), so
//! `data/layouts/icub43-ros.toml` ingests them into the same dataset. Positions
//! stay in degrees, as the iCub reports them, rather than ROS's radians. With
//! the camera, `/icub/cam/left/image_raw` (`sensor_msgs/msg/Image`, rgb8)
//! carries the frames the yarp format writes as PPM files
//! (`icub43-ros-cam` reads them).

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;

use super::Demo;
use super::write::{PORTS, START_US, samples};
use mtdata_dataset::error::{Error, Result};
use mtdata_dataset::layout::ChannelLayout;

/// The definitions a message with a `std_msgs/Header` appends, as ROS 2 writes them.
macro_rules! with_header {
    ($fields:expr) => {
        concat!(
            "std_msgs/Header header\n",
            $fields,
            "================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"
        )
    };
}

const JOINT_STATE: &str = with_header!(joint_state_fields!());

const STRING: &str = "string data\n";

const IMAGE: &str = with_header!(image_fields!());

/// Little-endian CDR with the encapsulation header; alignment counts from
/// after those 4 bytes, as the ROS 2 serialisers do.
struct Cdr(Vec<u8>);

impl Cdr {
    fn new() -> Cdr {
        Cdr(vec![0, 1, 0, 0])
    }
    fn align(&mut self, n: usize) {
        while !(self.0.len() - 4).is_multiple_of(n) {
            self.0.push(0);
        }
    }
    fn u32(&mut self, v: u32) {
        self.align(4);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn i32(&mut self, v: i32) {
        self.align(4);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.0.extend_from_slice(s.as_bytes());
        self.0.push(0);
    }
    fn bytes(&mut self, values: &[u8]) {
        self.u32(values.len() as u32);
        self.0.extend_from_slice(values);
    }
    fn f64s(&mut self, values: &[f64]) {
        self.u32(values.len() as u32);
        if !values.is_empty() {
            self.align(8);
        }
        for v in values {
            self.0.extend_from_slice(&v.to_le_bytes());
        }
    }
}

fn joint_state(stamp_ns: u64, names: &[String], positions: &[f64]) -> Vec<u8> {
    let mut c = Cdr::new();
    c.i32((stamp_ns / 1_000_000_000) as i32);
    c.u32((stamp_ns % 1_000_000_000) as u32);
    c.string("");
    c.u32(names.len() as u32);
    for n in names {
        c.string(n);
    }
    c.f64s(positions);
    c.f64s(&[]);
    c.f64s(&[]);
    c.0
}

fn image(stamp_ns: u64, rgb: &[u8]) -> Vec<u8> {
    use super::camera::{HEIGHT, WIDTH};
    let mut c = Cdr::new();
    c.i32((stamp_ns / 1_000_000_000) as i32);
    c.u32((stamp_ns % 1_000_000_000) as u32);
    c.string("left_eye");
    c.u32(HEIGHT as u32);
    c.u32(WIDTH as u32);
    c.string("rgb8");
    c.0.push(0);
    c.u32((WIDTH * 3) as u32);
    c.bytes(rgb);
    c.0
}

/// Joint names of each port, from the shipped icub43 layout's groups.
pub(super) fn joint_names() -> Result<Vec<Vec<String>>> {
    let layout = ChannelLayout::resolve("icub43")?;
    PORTS
        .iter()
        .map(|port| {
            let group = port.folder.split('/').next().unwrap_or_default();
            layout
                .groups
                .iter()
                .find(|g| g.name == group)
                .map(|g| g.channels.clone())
                .ok_or_else(|| Error::Synth {
                    problem: format!("the icub43 layout has no group {group}"),
                })
        })
        .collect()
}

/// Writes `tmp/<name>.mcap` for every demonstration, with the camera topic
/// when `camera`.
pub(super) fn write_mcap(tmp: &Path, demos: &[Demo], camera: bool) -> Result<()> {
    let names = joint_names()?;
    for (k, demo) in demos.iter().enumerate() {
        let path = tmp.join(format!("{}.mcap", demo.name));
        let fail = |e: mcap::McapError| Error::Synth {
            problem: format!("cannot write {}: {e}", path.display()),
        };
        let file = std::fs::File::create(&path).map_err(|error| Error::Io {
            path: path.clone(),
            error,
        })?;
        // The "ros2" profile says the channels are ROS 2 messages; rosbags insists on it.
        let options = mcap::WriteOptions::new()
            .profile("ros2")
            .library(format!("mtdata {}", mtdata_dataset::VERSION));
        let mut w = mcap::Writer::with_options(BufWriter::new(file), options).map_err(fail)?;
        let none = BTreeMap::new();
        let js = w
            .add_schema(
                "sensor_msgs/msg/JointState",
                "ros2msg",
                JOINT_STATE.as_bytes(),
            )
            .map_err(fail)?;
        let st = w
            .add_schema("std_msgs/msg/String", "ros2msg", STRING.as_bytes())
            .map_err(fail)?;
        let start_us = START_US + k as u64 * 10_000_000;
        let command = w.add_channel(st, "/command", "cdr", &none).map_err(fail)?;
        let mut c = Cdr::new();
        c.string(&demo.command);
        let t0 = start_us * 1_000;
        let header = |channel_id, sequence, ns| mcap::records::MessageHeader {
            channel_id,
            sequence,
            log_time: ns,
            publish_time: ns,
        };
        w.write_to_known_channel(&header(command, 0, t0), &c.0)
            .map_err(fail)?;
        for (p, port) in PORTS.iter().enumerate() {
            let part = port.name.split('/').nth(2).unwrap_or_default();
            let topic = format!("/icub/{part}/joint_states");
            let channel = w.add_channel(js, &topic, "cdr", &none).map_err(fail)?;
            for s in samples(demo, p, start_us) {
                let ns = s.stamp_us * 1_000;
                let data = joint_state(ns, &names[p], &s.values);
                // The bag receives each message a little after it was stamped.
                w.write_to_known_channel(&header(channel, s.seq as u32, ns + 300_000), &data)
                    .map_err(fail)?;
            }
        }
        if camera {
            let schema = w
                .add_schema("sensor_msgs/msg/Image", "ros2msg", IMAGE.as_bytes())
                .map_err(fail)?;
            let channel = w
                .add_channel(schema, super::camera::TOPIC, "cdr", &none)
                .map_err(fail)?;
            for grab in super::camera::grabs(demo, start_us) {
                let ns = grab.stamp_us * 1_000;
                let data = image(ns, &super::camera::render(demo, grab.s));
                w.write_to_known_channel(&header(channel, grab.seq as u32, ns + 300_000), &data)
                    .map_err(fail)?;
            }
        }
        w.finish().map_err(fail)?;
    }
    Ok(())
}
