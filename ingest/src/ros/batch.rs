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

    /// The joints `wanted`, by name, as a stream of `wanted.len()` values
    /// (see [`JointStates::select_counted`], strict).
    pub fn select(
        &self,
        wanted: &[String],
        stamp: StampSource,
        path: &Path,
    ) -> Result<NumericStream> {
        Ok(self.select_counted(wanted, stamp, false, path)?.stream)
    }

    /// The joints `wanted`, by name, as a stream of `wanted.len()` values.
    /// A missing name is an error listing the names the topic has. In a run
    /// of messages with the same stamp the last one is kept (a device that
    /// publishes twice within the stamp's resolution; the later value is the
    /// newer) and the others are counted. A stamp that goes backwards is an
    /// error that suggests `--stamp log` or `--lenient`, unless `lenient`:
    /// then the messages are sorted by stamp (stably) first.
    pub fn select_counted(
        &self,
        wanted: &[String],
        stamp: StampSource,
        lenient: bool,
        path: &Path,
    ) -> Result<Selected> {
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
                        mtdata_output::message::list(set, mtdata_output::message::LIST_MAX)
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
        let mut order: Vec<usize> = (0..stamps.len()).collect();
        let mut reordered = 0;
        if let Some(i) = stamps.windows(2).position(|w| w[1] < w[0]) {
            if !lenient {
                let (what, hint) = match stamp {
                    StampSource::Header => (
                        "header stamps",
                        "use setting `stamp=log` to use the bag's receive times, or setting `lenient` to sort by stamp",
                    ),
                    StampSource::Log => ("log times", "use setting `lenient` to sort by log time"),
                };
                return Err(fail(format!(
                    "{what} go backwards at message {} ({} ns after {} ns); {hint}",
                    i + 1,
                    stamps[i + 1],
                    stamps[i]
                )));
            }
            order.sort_by_key(|&i| stamps[i]);
            reordered = order.iter().enumerate().filter(|(k, i)| k != *i).count();
        }
        // Keep the last of each run of equal stamps.
        let mut keep: Vec<usize> = Vec::with_capacity(order.len());
        for &i in &order {
            match keep.last_mut() {
                Some(last) if stamps[*last] == stamps[i] => *last = i,
                _ => keep.push(i),
            }
        }
        let duplicates_dropped = order.len() - keep.len();
        // Where each message's positions start.
        let mut starts = Vec::with_capacity(self.len());
        let mut start = 0usize;
        for &set in &self.name_set {
            starts.push(start);
            start += self.name_sets.get(set as usize).map_or(0, Vec::len);
        }
        let mut values = Vec::with_capacity(keep.len() * wanted.len());
        for &i in &keep {
            let set = self.name_set.get(i).map_or(usize::MAX, |&s| s as usize);
            let (Some(cols), Some(names), Some(&start)) =
                (columns.get(set), self.name_sets.get(set), starts.get(i))
            else {
                return Err(fail("internal: name set index out of range".into()));
            };
            let Some(row) = self.positions.get(start..start + names.len()) else {
                return Err(fail("internal: fewer positions than names".into()));
            };
            values.extend(cols.iter().map(|&c| row[c]));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(fail(format!(
                "non-finite position in message {} (joint `{}`)",
                keep[i / wanted.len()],
                wanted[i % wanted.len()]
            )));
        }
        Ok(Selected {
            stream: NumericStream {
                source: self.topic.clone(),
                stamp_ns: keep.iter().map(|&i| stamps[i]).collect(),
                width: wanted.len(),
                values,
                holes_ns: Vec::new(),
            },
            reordered,
            duplicates_dropped,
        })
    }

    /// Sorts the messages by log time (stably), as the MCAP spec allows a
    /// file to hold them in another order.
    pub fn sort_by_log_time(&mut self) {
        if self.log_ns.is_sorted() {
            return;
        }
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_by_key(|&i| self.log_ns[i]);
        let mut starts = Vec::with_capacity(self.len());
        let mut start = 0usize;
        for &set in &self.name_set {
            starts.push(start);
            start += self.name_sets.get(set as usize).map_or(0, Vec::len);
        }
        let mut positions = Vec::with_capacity(self.positions.len());
        for &i in &order {
            let n = self
                .name_sets
                .get(self.name_set[i] as usize)
                .map_or(0, Vec::len);
            if let Some(row) = self.positions.get(starts[i]..starts[i] + n) {
                positions.extend_from_slice(row);
            }
        }
        self.positions = positions;
        self.header_ns = order.iter().map(|&i| self.header_ns[i]).collect();
        self.log_ns = order.iter().map(|&i| self.log_ns[i]).collect();
        self.name_set = order.iter().map(|&i| self.name_set[i]).collect();
    }
}

/// A selected stream and what making it in stamp order took.
#[derive(Debug, Clone, PartialEq)]
pub struct Selected {
    /// The stream.
    pub stream: NumericStream,
    /// Messages moved to sort by stamp (lenient only).
    pub reordered: usize,
    /// Messages dropped for a stamp equal to the next one's.
    pub duplicates_dropped: usize,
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

impl Strings {
    /// Sorts the messages by log time (stably).
    pub fn sort_by_log_time(&mut self) {
        if self.log_ns.is_sorted() {
            return;
        }
        let mut pairs: Vec<(i64, String)> =
            self.log_ns.drain(..).zip(self.texts.drain(..)).collect();
        pairs.sort_by_key(|p| p.0);
        (self.log_ns, self.texts) = pairs.into_iter().unzip();
    }
}

/// A raw `sensor_msgs/Image`'s geometry.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawImage {
    /// Columns, pixels.
    pub width: u32,
    /// Rows, pixels.
    pub height: u32,
    /// Pixel encoding: `rgb8`, `bgr8`, `mono8`, `rgba8`, ...
    pub encoding: String,
    /// Bytes per row.
    pub step: u32,
}

/// One image message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImageFrame {
    /// For a raw `sensor_msgs/Image`, its geometry; `None` for a `CompressedImage`.
    pub raw: Option<RawImage>,
    /// A CompressedImage's `format` (`jpeg`, `png`, `rgb8; jpeg compressed bgr8`).
    pub format: String,
    /// The pixels (raw) or the encoded file (compressed).
    pub data: Vec<u8>,
}

/// All image messages of one topic.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Images {
    /// The topic.
    pub topic: String,
    /// `header.stamp` per message, unix ns.
    pub header_ns: Vec<i64>,
    /// Log time per message, unix ns.
    pub log_ns: Vec<i64>,
    /// The messages.
    pub frames: Vec<ImageFrame>,
}

impl Images {
    /// An empty batch for `topic`.
    pub fn new(topic: &str) -> Images {
        Images {
            topic: topic.to_owned(),
            ..Images::default()
        }
    }

    /// Sorts the messages by log time (stably), so that a message's index
    /// is its place in the topic in log-time order.
    pub fn sort_by_log_time(&mut self) {
        if self.log_ns.is_sorted() {
            return;
        }
        let mut order: Vec<usize> = (0..self.log_ns.len()).collect();
        order.sort_by_key(|&i| self.log_ns[i]);
        self.header_ns = order.iter().map(|&i| self.header_ns[i]).collect();
        self.log_ns = order.iter().map(|&i| self.log_ns[i]).collect();
        let mut frames: Vec<Option<ImageFrame>> = self.frames.drain(..).map(Some).collect();
        self.frames = order.iter().filter_map(|&i| frames[i].take()).collect();
    }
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
    /// Per requested image topic, in request order.
    pub images: Vec<Images>,
}

impl BagData {
    /// Sorts every topic's messages by log time.
    pub fn sort_by_log_time(&mut self) {
        self.joints
            .iter_mut()
            .for_each(JointStates::sort_by_log_time);
        self.strings.iter_mut().for_each(Strings::sort_by_log_time);
        self.images.iter_mut().for_each(Images::sort_by_log_time);
    }
}

/// The topics to read.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct BagRequest {
    /// Topics of `sensor_msgs/JointState`.
    pub joint_topics: Vec<String>,
    /// Topics of `std_msgs/String`.
    pub string_topics: Vec<String>,
    /// Topics of `sensor_msgs/Image` or `sensor_msgs/CompressedImage`.
    pub image_topics: Vec<String>,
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

/// What a reader saw of one channel (an MCAP channel, a bag connection), for
/// [`topic_rows`].
#[derive(Debug, Clone, Default)]
pub struct ChannelSeen {
    /// The topic it carries.
    pub topic: String,
    /// Its message type, as the recording names it.
    pub msgtype: String,
    /// Log times, in the order read.
    pub log_ns: Vec<i64>,
    /// The joint names of its first JointState message, for JointState topics.
    pub joint_names: Option<Vec<String>>,
}

/// One row per topic, however many channels (connections) carry it, sorted
/// by topic; rates and durations from the log times in time order.
pub fn topic_rows(channels: Vec<ChannelSeen>) -> Vec<TopicInfo> {
    let mut by_topic: std::collections::BTreeMap<String, ChannelSeen> = Default::default();
    for c in channels {
        match by_topic.entry(c.topic.clone()) {
            std::collections::btree_map::Entry::Vacant(slot) => {
                slot.insert(c);
            }
            std::collections::btree_map::Entry::Occupied(mut slot) => {
                let row = slot.get_mut();
                row.log_ns.extend(c.log_ns);
                if !row.msgtype.split(" | ").any(|t| t == c.msgtype) {
                    row.msgtype = format!("{} | {}", row.msgtype, c.msgtype);
                }
                if row.joint_names.is_none() {
                    row.joint_names = c.joint_names;
                }
            }
        }
    }
    by_topic
        .into_values()
        .map(|mut c| {
            c.log_ns.sort_unstable();
            TopicInfo {
                count: c.log_ns.len() as u64,
                rate_hz: rate_hz(&c.log_ns),
                duration_s: match (c.log_ns.first(), c.log_ns.last()) {
                    (Some(a), Some(b)) => b.saturating_sub(*a) as f64 * 1e-9,
                    _ => 0.0,
                },
                topic: c.topic,
                msgtype: c.msgtype,
                joint_names: c.joint_names,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// One joint `j`, message k at header stamp `stamps[k]`, position k.
    fn batch(stamps: &[i64]) -> JointStates {
        let mut b = JointStates::new("/t");
        for (k, &s) in stamps.iter().enumerate() {
            b.header_ns.push(s);
            b.log_ns.push(100 + k as i64);
            let set = b.intern(vec!["j".into()]);
            b.name_set.push(set);
            b.positions.push(k as f64);
        }
        b
    }

    fn pick(b: &JointStates, lenient: bool) -> Result<Selected> {
        b.select_counted(
            &["j".into()],
            StampSource::Header,
            lenient,
            Path::new("x.mcap"),
        )
    }

    #[test]
    fn equal_stamps_keep_the_last_of_each_run() {
        // Stamps 1 1 2 3 3 3 4: messages 1, 2, 5 and 6 stay (the last of each run).
        let s = pick(&batch(&[1, 1, 2, 3, 3, 3, 4]), false).unwrap();
        assert_eq!(s.stream.stamp_ns, [1, 2, 3, 4]);
        assert_eq!(s.stream.values, [1.0, 2.0, 5.0, 6.0]);
        assert_eq!((s.reordered, s.duplicates_dropped), (0, 3));
    }

    #[test]
    fn backwards_stamps_need_lenient() {
        let b = batch(&[1, 3, 2, 4]);
        let err = pick(&b, false).unwrap_err().to_string();
        assert!(
            err.contains("header stamps go backwards at message 2")
                && err.contains("setting `lenient`"),
            "{err}"
        );
        // Sorted stably: 1 2 3 4 from messages 0 2 1 3 (two moved).
        let s = pick(&b, true).unwrap();
        assert_eq!(s.stream.stamp_ns, [1, 2, 3, 4]);
        assert_eq!(s.stream.values, [0.0, 2.0, 1.0, 3.0]);
        assert_eq!((s.reordered, s.duplicates_dropped), (2, 0));
        // Sorting can make a run: 2 1 2 -> 1 2 2, keeping the later 2 (message 2).
        let s = pick(&batch(&[2, 1, 2]), true).unwrap();
        assert_eq!(s.stream.values, [1.0, 2.0]);
        assert_eq!(s.duplicates_dropped, 1);
    }

    #[test]
    fn sort_by_log_time_moves_positions_with_their_message() {
        // Two name sets of different widths, so the positions' offsets matter.
        let mut b = JointStates::new("/t");
        for (log, names, pos) in [
            (30, vec!["a", "b"], vec![3.0, 3.5]),
            (10, vec!["a"], vec![1.0]),
            (20, vec!["a", "b"], vec![2.0, 2.5]),
        ] {
            b.header_ns.push(log - 1);
            b.log_ns.push(log);
            let set = b.intern(names.into_iter().map(String::from).collect());
            b.name_set.push(set);
            b.positions.extend(pos);
        }
        b.sort_by_log_time();
        assert_eq!(b.log_ns, [10, 20, 30]);
        assert_eq!(b.header_ns, [9, 19, 29]);
        assert_eq!(b.name_set, [1, 0, 0]);
        assert_eq!(b.positions, [1.0, 2.0, 2.5, 3.0, 3.5]);
        let mut s = Strings {
            topic: "/c".into(),
            log_ns: vec![2, 1, 2],
            texts: vec!["b".into(), "a".into(), "c".into()],
        };
        s.sort_by_log_time();
        assert_eq!(s.texts, ["a", "b", "c"]);
    }

    #[test]
    fn one_row_per_topic_over_connections() {
        let seen = |topic: &str, log_ns: Vec<i64>| ChannelSeen {
            topic: topic.into(),
            msgtype: "rosgraph_msgs/msg/Log".into(),
            log_ns,
            joint_names: None,
        };
        let rows = topic_rows(vec![
            seen("/rosout", vec![3_000_000_000]),
            seen("/b", vec![]),
            seen("/rosout", vec![1_000_000_000, 2_000_000_000]),
        ]);
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[1].topic, "/rosout");
        assert_eq!(rows[1].count, 3);
        assert_eq!(rows[1].msgtype, "rosgraph_msgs/msg/Log");
        assert_eq!(rows[1].duration_s, 2.0);
        assert_eq!(rows[1].rate_hz, Some(1.0));
    }
}
