//! Layouts: which streams make up a dataset's vector, in which order, at
//! what rate. A TOML file; `icub43` ships embedded in the binary.

use std::path::Path;

use serde::Deserialize;

use crate::error::{Error, Result};

/// The layouts embedded in the binary, by name: `mtdata layouts` lists
/// them and `mtdata layouts show NAME` prints one to start a custom layout
/// from. The files are `data/layouts/NAME.toml`.
pub const SHIPPED: &[(&str, &str)] = &[
    ("icub43", include_str!("../../data/layouts/icub43.toml")),
    (
        "icub43-cam",
        include_str!("../../data/layouts/icub43-cam.toml"),
    ),
    (
        "icub43-ros",
        include_str!("../../data/layouts/icub43-ros.toml"),
    ),
    (
        "icub43-ros-cam",
        include_str!("../../data/layouts/icub43-ros-cam.toml"),
    ),
    ("paired", include_str!("../../data/layouts/paired.toml")),
    ("stacked", include_str!("../../data/layouts/stacked.toml")),
    (
        "ros-example",
        include_str!("../../data/layouts/ros-example.toml"),
    ),
    (
        "ros-fixture",
        include_str!("../../data/layouts/ros-fixture.toml"),
    ),
];

/// The shipped layout for iCub yarpdatadumper sessions.
pub const DEFAULT_YARP: &str = "icub43";
/// The shipped layout for ROS recordings of the iCub, as `synth icub` writes them.
pub const DEFAULT_ROS: &str = "icub43-ros";
/// The shipped layout for paired per-sequence text folders (`target/<modality>_<split>/`).
pub const DEFAULT_PAIRED: &str = "paired";
/// The shipped layout for stacked `.npy` / `.npz` splits (N x T x D).
pub const DEFAULT_STACKED: &str = "stacked";

/// The shipped layouts' names, `icub43, icub43-ros, ...`, for messages.
pub fn shipped_names() -> String {
    SHIPPED
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

/// A shipped layout's TOML text by name.
pub fn shipped(name: &str) -> Option<&'static str> {
    SHIPPED.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// What a layout file is for: the first clause of its opening comment,
/// without the `# ` and the leading `name: `.
pub fn summary(text: &str) -> String {
    let lines: Vec<&str> = text
        .lines()
        .take_while(|l| l.starts_with('#') && l.trim() != "#")
        .map(|l| l.trim_start_matches('#').trim())
        .collect();
    let joined = lines.join(" ");
    let about = match joined.split_once(": ") {
        Some((head, rest)) if !head.contains(' ') => rest,
        _ => joined.as_str(),
    };
    // The first clause: up to a sentence end, a colon or a parenthesis.
    let end = [". ", ": ", " ("]
        .iter()
        .filter_map(|stop| about.find(stop))
        .min()
        .unwrap_or(about.len());
    about[..end].trim_end_matches('.').to_owned()
}

/// What fills a group's channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GroupKind {
    /// Joint positions from a recorded stream.
    Joints,
    /// The spoken command, encoded by the vocab (constant along a sequence).
    Command,
    /// A camera: frames picked whole (never interpolated), kept as each
    /// step's frame stamp and reference (`name.stamp_ns`, `name.frame`), or
    /// its encoded bytes (`name.image`) with `--embed-images`. No channels.
    Image,
}

/// One group of channels.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Group {
    /// Group name, the prefix of its columns.
    pub name: String,
    /// Joints (default), command or image.
    #[serde(default = "default_kind")]
    pub kind: GroupKind,
    /// For yarp sessions: glob on the port name in info.log (`*` stays within one `/` level).
    #[serde(default)]
    pub yarp_port: Option<String>,
    /// Channel names, in the order the stream carries them (none for an image group).
    #[serde(default)]
    pub channels: Vec<String>,
    /// For ROS bags: the topic, `sensor_msgs/JointState` for a joint group,
    /// `std_msgs/String` for the command group, `sensor_msgs/Image` or
    /// `sensor_msgs/CompressedImage` for an image group.
    #[serde(default)]
    pub ros_topic: Option<String>,
    /// For ROS bags: the JointState joint name of each channel, in channel
    /// order (default: the channel names themselves).
    #[serde(default)]
    pub ros_joints: Option<Vec<String>>,
    /// For the command group's ros_topic: which message is the command.
    #[serde(default)]
    pub ros_pick: RosPick,
    /// How the group's stream meets the steps: interpolated (`linear`, the
    /// default for joints) or picked whole (`nearest`, the default for
    /// images, or `previous`). Read it through [`Group::align`].
    #[serde(default, rename = "align")]
    pub align_setting: Option<AlignPolicy>,
    /// For `nearest` and `previous`: a sample further than this from a step
    /// does not count, seconds (default: the layout's `max_gap_s`). A step
    /// without one is handled as a gap is.
    #[serde(default)]
    pub tolerance_s: Option<f64>,
    /// The unit of the group's values (`deg`, `rad`, `m`), when the layout
    /// knows it: plots label their axes with it.
    #[serde(default)]
    pub unit: Option<String>,
    /// For array datasets: the modality folder (`<array>_<split>/`, paired)
    /// or the array (`<array>.npy`, or the `.npz` member, stacked) that
    /// fills the group. Its channels may be left out: they are then named
    /// by index (`group.0`, `group.1`, ...), as many as the arrays have.
    #[serde(default)]
    pub array: Option<String>,
    /// For an image group: also give each step the mean red, green and
    /// blue (0 to 1) of each cell of a `features x features` split of its
    /// frame, as channels (`group.r`, `group.g`, `group.b` for 1; `group.r_0_0`
    /// ... for more), so the learner sees what the camera sees: a colour
    /// that only the camera shows. Every chosen frame is decoded.
    #[serde(default)]
    pub features: Option<usize>,
}

/// The group of a column named `group.channel` (the whole name when it
/// has no dot): how plots and reports gather channels.
pub fn group_of(column: &str) -> &str {
    column.split_once('.').map_or(column, |(g, _)| g)
}

impl ChannelLayout {
    /// The unit of `column` (`group.channel`), when its group names one.
    pub fn unit_of(&self, column: &str) -> Option<&str> {
        let group = group_of(column);
        self.groups
            .iter()
            .find(|g| g.name == group)
            .and_then(|g| g.unit.as_deref())
    }
}

/// How an array dataset is laid out on disk.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArrayForm {
    /// One text file per sequence and modality, paired by relative name:
    /// `INPUT/target/<modality>_<split>/<session>/<name>.txt`.
    Paired,
    /// Each split's sequences stacked in one array per group, `N x T x D`:
    /// `INPUT/<split>/<array>.npy` (or a member of a `.npz` there).
    Stacked,
}

/// The `[arrays]` table of a layout for array datasets.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArraysSpec {
    /// `paired` or `stacked`.
    pub form: ArrayForm,
    /// Paired: the modality whose files hold the descriptions as one-hot
    /// token rows (default `language`).
    #[serde(default)]
    pub language: Option<String>,
    /// The index of the token that opens and closes each sentence; found
    /// when not given (the token that opens and closes every file).
    #[serde(default)]
    pub bos_eos: Option<usize>,
    /// Paired: the token names, one per line (line k names index k),
    /// relative to INPUT (default `vocabulary.txt`, when there is one;
    /// without it, token k is named `wk`).
    #[serde(default)]
    pub vocabulary: Option<String>,
    /// Stacked: each split's descriptions, relative to its folder: a text
    /// file with one line per sequence, or a CSV with a header and columns
    /// `index,description` (default `descriptions.txt`).
    #[serde(default)]
    pub descriptions: Option<String>,
    /// The slots of the descriptions, in word order: a built vocab gives
    /// word k of every sentence to slot k. Left out: `verb`, `noun` for
    /// two-word sentences, else `slot1`, `slot2`, ...
    #[serde(default)]
    pub slots: Option<Vec<String>>,
}

impl ArraysSpec {
    /// The language modality of a paired dataset.
    pub fn language(&self) -> &str {
        self.language.as_deref().unwrap_or("language")
    }

    /// The description slots the layout names, in word order (none when
    /// it leaves them to the sentences' length).
    pub fn slots(&self) -> Vec<String> {
        self.slots.clone().unwrap_or_default()
    }
}

/// How a group's samples become values at the steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AlignPolicy {
    /// Linear interpolation between the samples around each step.
    Linear,
    /// The sample nearest each step (of two equally near, the earlier).
    Nearest,
    /// The latest sample at or before each step.
    Previous,
}

/// Which `std_msgs/String` message of a command topic is a sequence's command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RosPick {
    /// The first message of the topic.
    #[default]
    First,
    /// The message whose log time is nearest the sequence's first step.
    Nearest,
}

impl Group {
    /// A joint group filled by array (modality) `name`, its channels named
    /// once the arrays are read.
    pub fn array_group(name: &str) -> Group {
        Group {
            name: name.to_owned(),
            kind: GroupKind::Joints,
            yarp_port: None,
            channels: Vec::new(),
            ros_topic: None,
            ros_joints: None,
            ros_pick: RosPick::First,
            align_setting: None,
            tolerance_s: None,
            unit: None,
            array: Some(name.to_owned()),
            features: None,
        }
    }

    /// How the group meets the steps: the layout's `align`, or the kind's default.
    pub fn align(&self) -> AlignPolicy {
        self.align_setting.unwrap_or(match self.kind {
            GroupKind::Image => AlignPolicy::Nearest,
            GroupKind::Joints | GroupKind::Command => AlignPolicy::Linear,
        })
    }

    /// The JointState names this group reads, one per channel.
    pub fn joint_names(&self) -> &[String] {
        self.ros_joints.as_deref().unwrap_or(&self.channels)
    }
}

fn default_kind() -> GroupKind {
    GroupKind::Joints
}

/// A dataset layout, checked: names unique, rates positive, one command group at most.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelLayout {
    /// Layout name, recorded in the dataset.
    pub name: String,
    /// The robot the layout describes (a LeRobot export's `robot_type`), e.g. `icub`.
    #[serde(default)]
    pub robot: Option<String>,
    /// Output steps per second.
    pub rate_hz: f64,
    /// Samples further apart than this are a gap, seconds.
    pub max_gap_s: f64,
    /// The groups, in column order (an array layout may have none: its
    /// modalities are found in the data).
    #[serde(rename = "group", default)]
    pub groups: Vec<Group>,
    /// For array datasets (no clock: `rate_hz` gives the steps): how the
    /// arrays are laid out and where the descriptions are.
    #[serde(default)]
    pub arrays: Option<ArraysSpec>,
    /// The TOML text it was read from, for the dataset metadata.
    #[serde(skip)]
    pub source_text: String,
    /// Where it came from: a path or `<shipped icub43>`.
    #[serde(skip)]
    pub source: String,
}

impl ChannelLayout {
    /// A shipped layout by name, or a layout file by path.
    pub fn resolve(name_or_path: &str) -> Result<ChannelLayout> {
        if let Some(text) = shipped(name_or_path) {
            return ChannelLayout::from_toml(text, &format!("<shipped {name_or_path}>"));
        }
        let path = Path::new(name_or_path);
        if !path.exists() {
            return Err(Error::Layout {
                source_name: name_or_path.to_string(),
                problem: format!(
                    "no such file, and not a shipped layout ({})",
                    shipped_names()
                ),
            });
        }
        let text = std::fs::read_to_string(path).map_err(|error| Error::Io {
            path: path.to_path_buf(),
            error,
        })?;
        ChannelLayout::from_toml(&text, &path.display().to_string())
    }

    /// Parses and checks layout TOML; `source` names it in errors.
    pub fn from_toml(text: &str, source: &str) -> Result<ChannelLayout> {
        let mut layout: ChannelLayout = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map_or((0, 0), |s| line_column(text, s.start));
            Error::Layout {
                source_name: source.to_string(),
                problem: format!("line {line}, column {column}: {}", e.message()),
            }
        })?;
        layout.source_text = text.to_string();
        layout.source = source.to_string();
        layout.check().map_err(|problem| Error::Layout {
            source_name: source.to_string(),
            problem,
        })?;
        // An image group's feature channels are named by its grid.
        for group in &mut layout.groups {
            if let Some(grid) = group.features {
                group.channels = crate::frames::feature_names(grid);
            }
        }
        Ok(layout)
    }

    fn check(&self) -> std::result::Result<(), String> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(format!(
                "rate_hz must be a positive number, found {}",
                self.rate_hz
            ));
        }
        if !(self.max_gap_s.is_finite() && self.max_gap_s > 0.0) {
            return Err(format!(
                "max_gap_s must be a positive number, found {}",
                self.max_gap_s
            ));
        }
        if self.groups.is_empty() && self.arrays.is_none() {
            return Err("a layout needs at least one [[group]]".into());
        }
        let mut names = std::collections::HashSet::new();
        for group in &self.groups {
            if group.name.is_empty() || group.name.contains(['.', ' ']) {
                return Err(format!(
                    "group name `{}` must be non-empty, without dots or spaces",
                    group.name
                ));
            }
            if !names.insert(&group.name) {
                return Err(format!("group `{}` appears twice", group.name));
            }
            match (group.kind, group.channels.is_empty()) {
                (GroupKind::Image, false) => {
                    return Err(format!(
                        "image group `{}` takes no channels: its columns are `{0}.stamp_ns` and `{0}.frame`",
                        group.name
                    ));
                }
                (GroupKind::Joints, true) if group.array.is_some() => {}
                (GroupKind::Joints | GroupKind::Command, true) => {
                    return Err(format!("group `{}` has no channels", group.name));
                }
                _ => {}
            }
            let mut channels = std::collections::HashSet::new();
            for channel in &group.channels {
                if channel.is_empty() || !channels.insert(channel) {
                    return Err(format!(
                        "group `{}`: channel `{channel}` is empty or repeated",
                        group.name
                    ));
                }
            }
            if group.kind == GroupKind::Image && group.align() == AlignPolicy::Linear {
                return Err(format!(
                    "image group `{}`: a frame is picked, never interpolated; use align = \"nearest\" (the default) or \"previous\"",
                    group.name
                ));
            }
            match (group.align(), group.tolerance_s) {
                (AlignPolicy::Linear, Some(_)) => {
                    return Err(format!(
                        "group `{}`: tolerance_s applies to align = \"nearest\" or \"previous\" only",
                        group.name
                    ));
                }
                (_, Some(t)) if !(t.is_finite() && t >= 0.0) => {
                    return Err(format!(
                        "group `{}`: tolerance_s must be a number of seconds >= 0, found {t}",
                        group.name
                    ));
                }
                _ => {}
            }
            match (group.kind, group.features) {
                (GroupKind::Image, Some(n)) if !(1..=8).contains(&n) => {
                    return Err(format!(
                        "image group `{}`: features = {n}, but the grid is 1 (the whole frame) to 8 cells a side",
                        group.name
                    ));
                }
                (GroupKind::Joints | GroupKind::Command, Some(_)) => {
                    return Err(format!(
                        "group `{}`: features applies to image groups only",
                        group.name
                    ));
                }
                _ => {}
            }
            if group.kind == GroupKind::Command && group.align_setting.is_some() {
                return Err(format!(
                    "command group `{}` takes no align: its value is constant along a sequence",
                    group.name
                ));
            }
            match group.kind {
                GroupKind::Command if group.yarp_port.is_some() => {
                    return Err(format!("command group `{}` takes no yarp_port", group.name));
                }
                GroupKind::Command if group.ros_joints.is_some() => {
                    return Err(format!(
                        "command group `{}` takes no ros_joints",
                        group.name
                    ));
                }
                GroupKind::Joints | GroupKind::Image
                    if group.yarp_port.is_none()
                        && group.ros_topic.is_none()
                        && group.array.is_none() =>
                {
                    return Err(format!(
                        "{} group `{}` needs a yarp_port glob (yarp sessions), a ros_topic (ROS bags) or an array (array datasets)",
                        if group.kind == GroupKind::Image {
                            "image"
                        } else {
                            "joint"
                        },
                        group.name
                    ));
                }
                GroupKind::Image if group.ros_joints.is_some() => {
                    return Err(format!("image group `{}` takes no ros_joints", group.name));
                }
                GroupKind::Joints | GroupKind::Image => {
                    if let Some(glob) = group.yarp_port.as_deref() {
                        port_glob(glob).map_err(|e| {
                            format!("group `{}`: bad yarp_port glob `{glob}`: {e}", group.name)
                        })?;
                    }
                    if let Some(names) = &group.ros_joints
                        && names.len() != group.channels.len()
                    {
                        return Err(format!(
                            "group `{}`: ros_joints has {} names but the group has {} channels",
                            group.name,
                            names.len(),
                            group.channels.len()
                        ));
                    }
                }
                GroupKind::Command => {}
            }
        }
        if self
            .groups
            .iter()
            .filter(|g| g.kind == GroupKind::Command)
            .count()
            > 1
        {
            return Err("a layout has at most one command group".into());
        }
        if let Some(group) = self.groups.iter().find(|g| g.array.is_some())
            && self.arrays.is_none()
        {
            return Err(format!(
                "group `{}` names an array, but the layout has no [arrays] table (form = \"paired\" or \"stacked\")",
                group.name
            ));
        }
        if let Some(arrays) = &self.arrays {
            let slots = arrays.slots();
            let bad = |s: &String| {
                !s.starts_with(|c: char| c.is_ascii_lowercase())
                    || !s
                        .chars()
                        .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
            };
            if self.arrays.as_ref().is_some_and(|a| a.slots.is_some()) && slots.is_empty() {
                return Err("[arrays] slots is empty; name one slot per word of the sentences, e.g. slots = [\"verb\", \"colour\", \"manner\"], or leave it out".into());
            }
            if let Some(s) = slots.iter().find(|s| bad(s)) {
                return Err(format!(
                    "[arrays] slots: {s:?} cannot name a column (`command.<slot>`); use lowercase letters, digits and `_`, starting with a letter"
                ));
            }
            if let Some(group) = self
                .groups
                .iter()
                .find(|g| g.kind != GroupKind::Command && g.array.is_none())
            {
                return Err(format!(
                    "group `{}` of an array layout needs `array = \"NAME\"` (the modality folder or array that fills it)",
                    group.name
                ));
            }
        }
        Ok(())
    }

    /// The command group, if the layout has one.
    pub fn command_group(&self) -> Option<&Group> {
        self.groups.iter().find(|g| g.kind == GroupKind::Command)
    }

    /// Fits the command group to the encoder. With the lookup table and a
    /// verb/noun vocab the layout's own two channel names stay. Otherwise the
    /// channels become the encoder's: one per slot of a vocab of named slots
    /// (`verb`, `colour`, `manner`), and `verb.0` .. `noun.{k-1}` for an
    /// encoder with more than one value per word.
    pub fn for_encoder(mut self, encoder: &dyn mtdata_vocab::encoder::Encoder) -> ChannelLayout {
        for group in &mut self.groups {
            let keep = encoder.dims_per_word() == 1
                && encoder.vocab().is_verb_noun()
                && group.channels.len() == 2;
            if group.kind == GroupKind::Command && !keep {
                group.channels = encoder.channel_names();
            }
        }
        self
    }

    /// Column names of the command group, `group.channel`, in order.
    pub fn command_columns(&self) -> Vec<String> {
        self.command_group()
            .map(|g| {
                g.channels
                    .iter()
                    .map(|c| format!("{}.{c}", g.name))
                    .collect()
            })
            .unwrap_or_default()
    }

    /// The joint groups in order.
    pub fn joint_groups(&self) -> impl Iterator<Item = &Group> {
        self.groups.iter().filter(|g| g.kind == GroupKind::Joints)
    }

    /// The image groups in order.
    pub fn image_groups(&self) -> impl Iterator<Item = &Group> {
        self.groups.iter().filter(|g| g.kind == GroupKind::Image)
    }

    /// Column names `group.channel`, in layout order.
    pub fn column_names(&self) -> Vec<String> {
        self.groups
            .iter()
            .flat_map(|g| g.channels.iter().map(move |c| format!("{}.{c}", g.name)))
            .collect()
    }
}

/// Compiles a port glob: `*` does not cross `/`, so `/icub*/head/state*`
/// matches `/icubSim/head/state:o` but not `/icub/x/head/state:o`.
pub fn port_glob(glob: &str) -> std::result::Result<globset::GlobMatcher, globset::Error> {
    Ok(globset::GlobBuilder::new(glob)
        .literal_separator(true)
        .build()?
        .compile_matcher())
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rfind('\n')
        .map_or(before.len(), |i| before.len() - i - 1)
        + 1;
    (line, column)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn icub43_has_43_channels() {
        let layout = ChannelLayout::resolve("icub43").unwrap();
        assert_eq!(layout.column_names().len(), 43);
        assert_eq!(layout.column_names()[0], "command.verb");
        assert_eq!(layout.column_names()[2], "head.neck_pitch");
        assert_eq!(layout.column_names()[42], "right_arm.r_pinky");
        assert_eq!(layout.joint_groups().count(), 4);
    }

    #[test]
    fn glob_stays_within_a_level() {
        let glob = port_glob("/icub*/head/state*").unwrap();
        assert!(glob.is_match("/icubSim/head/state:o"));
        assert!(glob.is_match("/icub/head/state:o"));
        assert!(glob.is_match("/icub/head/stateExt:o"));
        assert!(!glob.is_match("/icub/x/head/state:o"));
        assert!(!glob.is_match("/icub/torso/state:o"));
    }

    #[test]
    fn bad_layouts_say_what_to_fix() {
        let cases = [
            (
                "name = \"x\"\nrate_hz = 10.0\nmax_gap_s = 0.5\n[[group]]\nname = \"a\"\nchannels = [\"x\"]\nport = \"/p\"\n",
                "line 7",
            ),
            (
                "name = \"x\"\nrate_hz = 0.0\nmax_gap_s = 0.5\n[[group]]\nname = \"a\"\nyarp_port = \"/p\"\nchannels = [\"x\"]\n",
                "rate_hz",
            ),
            (
                "name = \"x\"\nrate_hz = 1.0\nmax_gap_s = 0.5\n[[group]]\nname = \"a\"\nchannels = [\"x\"]\n",
                "needs a yarp_port",
            ),
            (
                "name = \"x\"\nrate_hz = 1.0\nmax_gap_s = 0.5\n[[group]]\nname = \"c\"\nkind = \"command\"\nchannels = []\n",
                "has no channels",
            ),
            (
                "name = \"x\"\nrate_hz = 1.0\nmax_gap_s = 0.5\n[arrays]\nform = \"paired\"\nslots = [\"verb\", \"Colour\"]\n",
                "\"Colour\" cannot name a column",
            ),
            (
                "name = \"x\"\nrate_hz = 1.0\nmax_gap_s = 0.5\n[[group]]\nname = \"a\"\nyarp_port = \"/p\"\nchannels = [\"x\", \"x\"]\n",
                "repeated",
            ),
            (
                "name = \"x\"\nrate_hz = 1.0\nmax_gap_s = 0.5\n[[group]]\nname = \"a\"\nyarp_port = \"/p[\"\nchannels = [\"x\"]\n",
                "bad yarp_port",
            ),
            (
                "name = \"x\"\nrate_hz = 1.0\nmax_gap_s = 0.5\n[[group]]\nname = \"cam\"\nkind = \"image\"\nyarp_port = \"/c\"\nfeatures = 9\n",
                "1 (the whole frame) to 8",
            ),
            (
                "name = \"x\"\nrate_hz = 1.0\nmax_gap_s = 0.5\n[[group]]\nname = \"a\"\nyarp_port = \"/p\"\nchannels = [\"x\"]\nfeatures = 1\n",
                "image groups only",
            ),
            (
                "name = \"x\"\nrate_hz = 1.0\nmax_gap_s = 0.5\n[[group]]\nname = \"a\"\narray = \"a\"\n",
                "no [arrays] table",
            ),
        ];
        for (text, want) in cases {
            let err = ChannelLayout::from_toml(text, "my.toml")
                .unwrap_err()
                .to_string();
            assert!(err.contains(want) && err.contains("my.toml"), "{err}");
        }
        let err = ChannelLayout::resolve("icub44").unwrap_err().to_string();
        assert!(
            err.contains("not a shipped layout (icub43, icub43-cam, icub43-ros, icub43-ros-cam, paired, stacked, ros-example, ros-fixture)"),
            "{err}"
        );
    }
}
