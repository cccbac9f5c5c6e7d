//! What a bag reader hands over: per topic, all JointState or String
//! messages in columns, the same whichever reader (native MCAP or rosbags)
//! filled them, and the name-based joint selection that makes a
//! [`NumericStream`].

use std::path::Path;

use crate::error::{Error, Result};
use crate::stream::NumericStream;

/// Which stamp a sample gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StampSource {
    /// The message's `header.stamp` (when the robot measured it).
    #[default]
    Header,
    /// The bag's receive (log) time.
    Log,
}

/// All `sensor_msgs/JointState` messages of one topic, in bag order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JointStates {
    /// The topic.
    pub topic: String,
    /// `header.stamp` per message, unix ns.
    pub header_ns: Vec<i64>,
    /// Log (receive) time per message, unix ns.
    pub log_ns: Vec<i64>,
    /// The distinct `name` lists seen.
    pub name_sets: Vec<Vec<String>>,
    /// Per message, its index into `name_sets`.
    pub name_set: Vec<u32>,
    /// All positions, message after message (each has as many as its names).
    pub positions: Vec<f64>,
}

impl JointStates {
    /// An empty batch for `topic`.
    pub fn new(topic: &str) -> JointStates {
        JointStates {
            topic: topic.to_string(),
            ..JointStates::default()
        }
    }

    /// Number of messages.
    pub fn len(&self) -> usize {
        self.log_ns.len()
    }

    /// True when there is no message.
    pub fn is_empty(&self) -> bool {
        self.log_ns.is_empty()
    }

    /// The index of `names` in `name_sets`, adding it when new.
    pub fn intern(&mut self, names: Vec<String>) -> u32 {
        if let Some(i) = self.name_sets.iter().position(|s| *s == names) {
            return i as u32;
        }
        self.name_sets.push(names);
        (self.name_sets.len() - 1) as u32
    }

    /// The joints `wanted`, by name, as a stream of `wanted.len()` values.
    /// A missing name is an error listing the names the topic has; stamps
    /// that do not increase are an error that suggests `--stamp log`.
    pub fn select(
        &self,
        wanted: &[String],
        stamp: StampSource,
        path: &Path,
    ) -> Result<NumericStream> {
        let fail = |problem: String| Error::RosTopic {
            path: path.to_path_buf(),
            topic: self.topic.clone(),
            problem,
        };
        if self.is_empty() {
            return Err(fail("the topic has no messages".into()));
        }
        // Column of each wanted joint, per name set.
        let mut columns: Vec<Vec<usize>> = Vec::with_capacity(self.name_sets.len());
        for (k, set) in self.name_sets.iter().enumerate() {
            let mut cols = Vec::with_capacity(wanted.len());
            for w in wanted {
                let Some(c) = set.iter().position(|n| n == w) else {
                    let first = self
                        .name_set
                        .iter()
                        .position(|&s| s as usize == k)
                        .unwrap_or(0);
                    return Err(fail(format!(
                        "joint `{w}` is not among the names of message {first} ({}); fix the group's channels or map them with ros_joints = [...]",
                        set.join(", ")
                    )));
                };
                cols.push(c);
            }
            columns.push(cols);
        }
        let stamps = match stamp {
            StampSource::Header => &self.header_ns,
            StampSource::Log => &self.log_ns,
        };
        if let Some(i) = stamps.windows(2).position(|w| w[1] <= w[0]) {
            let what = match stamp {
                StampSource::Header => "header stamps",
                StampSource::Log => "log times",
            };
            let hint = match stamp {
                StampSource::Header => "; use --stamp log to use the bag's receive times",
                StampSource::Log => "",
            };
            return Err(fail(format!(
                "{what} do not increase at message {} ({} ns after {} ns){hint}",
                i + 1,
                stamps[i + 1],
                stamps[i]
            )));
        }
        let mut values = Vec::with_capacity(self.len() * wanted.len());
        let mut start = 0usize;
        for &set in &self.name_set {
            let set = set as usize;
            let (Some(cols), Some(names)) = (columns.get(set), self.name_sets.get(set)) else {
                return Err(fail("internal: name set index out of range".into()));
            };
            let Some(row) = self.positions.get(start..start + names.len()) else {
                return Err(fail("internal: fewer positions than names".into()));
            };
            values.extend(cols.iter().map(|&c| row[c]));
            start += names.len();
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(fail(format!(
                "non-finite position in message {} (joint `{}`)",
                i / wanted.len(),
                wanted[i % wanted.len()]
            )));
        }
        Ok(NumericStream {
            source: self.topic.clone(),
            stamp_ns: stamps.clone(),
            width: wanted.len(),
            values,
            holes_ns: Vec::new(),
        })
    }
}

/// All `std_msgs/String` messages of one topic.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Strings {
    /// The topic.
    pub topic: String,
    /// Log time per message, unix ns (String has no header).
    pub log_ns: Vec<i64>,
    /// The texts.
    pub texts: Vec<String>,
}

/// The topics a layout uses, read from one bag.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BagData {
    /// Which reader read it, e.g. `native mcap` or `rosbags 0.11.9`.
    pub reader: String,
    /// Per requested joint topic, in request order.
    pub joints: Vec<JointStates>,
    /// Per requested string topic, in request order.
    pub strings: Vec<Strings>,
}

/// The topics to read.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Request {
    /// Topics of `sensor_msgs/JointState`.
    pub joint_topics: Vec<String>,
    /// Topics of `std_msgs/String`.
    pub string_topics: Vec<String>,
}

/// One topic of a bag, for `mtdata inspect` (and its `--json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TopicInfo {
    /// The topic.
    pub topic: String,
    /// The message type, `pkg/msg/Name`.
    pub msgtype: String,
    /// Messages.
    pub count: u64,
    /// 1 / median log-time interval, Hz.
    pub rate_hz: Option<f64>,
    /// First to last log time, s.
    pub duration_s: f64,
    /// Joint names of the first message, for JointState topics.
    pub joint_names: Option<Vec<String>>,
}

/// `1 / median interval` of sorted stamps, Hz.
pub fn rate_hz(stamps_ns: &[i64]) -> Option<f64> {
    // Saturating: a corrupt log time near the ends of i64 must not overflow.
    let mut d: Vec<i64> = stamps_ns
        .windows(2)
        .map(|w| w[1].saturating_sub(w[0]))
        .collect();
    d.sort_unstable();
    d.get(d.len() / 2)
        .filter(|&&x| x > 0)
        .map(|&x| 1e9 / x as f64)
}
