//! `metadata.yaml` of a ROS2 bag folder, read as far as the readers need it:
//! the storage, its files, the compression, and each topic's name, type and
//! message count (what the storage is checked against, so that messages a
//! reader fails to pair with their topic are an error, not a silent loss).
//!
//! The file is block-style YAML, written by rosbag2 (yaml-cpp) or by rosbags
//! (ruamel), with sequences indented or not. A small parser of that subset
//! (block maps and sequences; plain, quoted and multi-line quoted scalars;
//! block scalars; empty and one-line flow collections) saves a YAML
//! dependency; anything else is an error with its line number.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// One topic as metadata.yaml lists it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicCount {
    /// The topic.
    pub topic: String,
    /// Its type, `pkg/msg/Name`.
    pub msgtype: String,
    /// Messages.
    pub count: u64,
}

/// What the readers use of a bag folder's metadata.yaml.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Metadata {
    /// `storage_identifier`: `mcap` or `sqlite3`.
    pub storage: String,
    /// `relative_file_paths`.
    pub files: Vec<String>,
    /// `compression_mode`: empty (or `none`), `file` or `message`.
    pub compression_mode: String,
    /// `topics_with_message_count`.
    pub topics: Vec<TopicCount>,
}

impl Metadata {
    /// The storage files, in the folder (rosbag2 resolves them by file name).
    pub fn storage_files(&self, folder: &Path) -> Vec<PathBuf> {
        self.files
            .iter()
            .map(|f| {
                let name = Path::new(f)
                    .file_name()
                    .map_or_else(|| f.into(), PathBuf::from);
                folder.join(name)
            })
            .collect()
    }

    /// True when the storage files are compressed (whole files or each message).
    pub fn compressed(&self) -> bool {
        !matches!(
            self.compression_mode.to_ascii_lowercase().as_str(),
            "" | "none"
        )
    }
}

/// Reads `folder/metadata.yaml`.
pub fn read(folder: &Path) -> Result<Metadata> {
    let path = folder.join("metadata.yaml");
    let text = std::fs::read_to_string(&path).map_err(|error| Error::Io {
        path: path.clone(),
        error,
    })?;
    parse(&text).map_err(|problem| Error::Bag { path, problem })
}

/// Parses the text of a metadata.yaml.
pub fn parse(text: &str) -> std::result::Result<Metadata, String> {
    let root = Parser::new(text)?.document()?;
    let info = root
        .get("rosbag2_bagfile_information")
        .ok_or("no `rosbag2_bagfile_information` key (not a rosbag2 metadata.yaml)")?;
    let text_of = |node: &Node, key: &str| -> std::result::Result<String, String> {
        match node.get(key) {
            Some(Node::Scalar(s)) => Ok(s.clone()),
            Some(Node::Null) | None => Ok(String::new()),
            Some(_) => Err(format!("`{key}` is not a text")),
        }
    };
    let storage = text_of(info, "storage_identifier")?;
    let compression_mode = text_of(info, "compression_mode")?;
    let files = match info.get("relative_file_paths") {
        Some(Node::Seq(items)) => items
            .iter()
            .map(|n| match n {
                Node::Scalar(s) => Ok(s.clone()),
                _ => Err("`relative_file_paths` holds something other than file names".to_string()),
            })
            .collect::<std::result::Result<_, _>>()?,
        Some(Node::Null) | None => Vec::new(),
        Some(_) => return Err("`relative_file_paths` is not a list".into()),
    };
    let mut topics = Vec::new();
    match info.get("topics_with_message_count") {
        Some(Node::Seq(items)) => {
            for (k, item) in items.iter().enumerate() {
                let what = |key: &str| format!("topics_with_message_count entry {k} has no {key}");
                let meta = item
                    .get("topic_metadata")
                    .ok_or_else(|| what("topic_metadata"))?;
                let topic = text_of(meta, "name")?;
                let msgtype = text_of(meta, "type")?;
                if topic.is_empty() {
                    return Err(what("name"));
                }
                let count = match item.get("message_count") {
                    Some(Node::Scalar(s)) => s.parse::<u64>().map_err(|_| {
                        format!("message_count `{s}` of topic {topic} is not a count")
                    })?,
                    _ => return Err(what("message_count")),
                };
                topics.push(TopicCount {
                    topic,
                    msgtype,
                    count,
                });
            }
        }
        Some(Node::Null) | None => {}
        Some(_) => return Err("`topics_with_message_count` is not a list".into()),
    }
    Ok(Metadata {
        storage,
        files,
        compression_mode,
        topics,
    })
}

/// A YAML value.
#[derive(Debug, Clone, PartialEq)]
enum Node {
    Null,
    Scalar(String),
    Seq(Vec<Node>),
    Map(Vec<(String, Node)>),
}

impl Node {
    fn get(&self, key: &str) -> Option<&Node> {
        match self {
            Node::Map(entries) => entries.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }
}

/// One piece of a line: a `- ` item marker, a `key:` (with its value, when
/// on the same line), or a lone scalar, each at the column it starts.
#[derive(Debug, Clone)]
enum MetadataKind {
    Dash,
    Key(String, Option<Node>),
    Value(Node),
}

#[derive(Debug, Clone)]
struct Token {
    line: usize,
    column: usize,
    kind: MetadataKind,
}

struct Parser {
    tokens: Vec<Token>,
    at: usize,
}

impl Parser {
    fn new(text: &str) -> std::result::Result<Parser, String> {
        let lines: Vec<&str> = text.lines().collect();
        let mut tokens = Vec::new();
        let mut i = 0;
        while let Some(&raw) = lines.get(i) {
            let line = i + 1;
            i += 1;
            let body = raw.trim_start_matches(' ');
            let mut column = raw.len() - body.len();
            if body.starts_with('\t') {
                return Err(format!("line {line}: a tab in the indentation"));
            }
            let body = body.trim_end();
            if body.is_empty() || body.starts_with('#') || body == "---" {
                continue;
            }
            if body == "..." {
                break;
            }
            let mut rest = body;
            while rest == "-" || rest.starts_with("- ") {
                tokens.push(Token {
                    line,
                    column,
                    kind: MetadataKind::Dash,
                });
                let after = &rest[1..];
                let trimmed = after.trim_start_matches(' ');
                column += 1 + after.len() - trimmed.len();
                rest = trimmed;
            }
            if rest.is_empty() {
                continue;
            }
            let (key, value) = match split_key(rest) {
                Some((key, value)) => (Some(key), value),
                None => (None, rest),
            };
            let value = strip_comment(value);
            let node = if value.is_empty() {
                None
            } else if value.starts_with(['|', '>']) {
                // A block scalar: the more-indented lines that follow (their text is not needed).
                let mut text = Vec::new();
                while let Some(next) = lines.get(i) {
                    let ind = next.len() - next.trim_start_matches(' ').len();
                    if !next.trim().is_empty() && ind <= column {
                        break;
                    }
                    text.push(next.trim());
                    i += 1;
                }
                Some(Node::Scalar(text.join("\n")))
            } else if let Some(quote @ ('"' | '\'')) = value.chars().next() {
                // A quoted scalar may continue over the following lines.
                let mut joined = value.to_string();
                while closing_quote(&joined, quote).is_none() {
                    let Some(next) = lines.get(i) else {
                        return Err(format!(
                            "line {line}: a {quote}-quoted text is never closed"
                        ));
                    };
                    i += 1;
                    let next = next.trim();
                    if quote == '"' && joined.ends_with('\\') && !joined.ends_with("\\\\") {
                        joined.pop();
                    } else {
                        joined.push(' ');
                    }
                    joined.push_str(next);
                }
                let end = closing_quote(&joined, quote).unwrap_or(joined.len());
                let trailing = strip_comment(joined.get(end + 1..).unwrap_or(""));
                if !trailing.is_empty() {
                    return Err(format!(
                        "line {line}: text after a quoted value: `{trailing}`"
                    ));
                }
                Some(Node::Scalar(unquote(&joined[..=end], quote, line)?))
            } else {
                Some(scalar(value, line)?)
            };
            tokens.push(Token {
                line,
                column,
                kind: match (key, node) {
                    (Some(key), node) => MetadataKind::Key(key, node),
                    (None, Some(node)) => MetadataKind::Value(node),
                    (None, None) => continue,
                },
            });
        }
        Ok(Parser { tokens, at: 0 })
    }

    fn document(mut self) -> std::result::Result<Node, String> {
        let node = self.block()?;
        match self.tokens.get(self.at) {
            Some(t) => Err(format!("line {}: unexpected indentation", t.line)),
            None => Ok(node),
        }
    }

    /// The node that starts at the next token.
    fn block(&mut self) -> std::result::Result<Node, String> {
        let Some(first) = self.tokens.get(self.at).cloned() else {
            return Ok(Node::Null);
        };
        match first.kind {
            MetadataKind::Dash => {
                let mut items = Vec::new();
                while let Some(t) = self.tokens.get(self.at)
                    && matches!(t.kind, MetadataKind::Dash)
                    && t.column == first.column
                {
                    self.at += 1;
                    match self.tokens.get(self.at) {
                        Some(next) if next.column > first.column => items.push(self.block()?),
                        _ => items.push(Node::Null),
                    }
                }
                Ok(Node::Seq(items))
            }
            MetadataKind::Key(..) => {
                let mut entries = Vec::new();
                while let Some(t) = self.tokens.get(self.at).cloned()
                    && t.column == first.column
                {
                    let MetadataKind::Key(key, value) = t.kind else {
                        return Err(format!("line {}: a list item among keys", t.line));
                    };
                    self.at += 1;
                    let value = match value {
                        Some(v) => v,
                        None => match self.tokens.get(self.at) {
                            Some(next)
                                if next.column > t.column
                                    || (next.column == t.column
                                        && matches!(next.kind, MetadataKind::Dash)) =>
                            {
                                self.block()?
                            }
                            _ => Node::Null,
                        },
                    };
                    entries.push((key, value));
                    if let Some(next) = self.tokens.get(self.at)
                        && next.column > first.column
                    {
                        return Err(format!("line {}: unexpected indentation", next.line));
                    }
                }
                Ok(Node::Map(entries))
            }
            MetadataKind::Value(node) => {
                self.at += 1;
                // A plain text may continue over more-indented lines (ruamel wraps long ones).
                let Node::Scalar(mut text) = node else {
                    return Ok(node);
                };
                while let Some(Token {
                    kind: MetadataKind::Value(Node::Scalar(more)),
                    column,
                    ..
                }) = self.tokens.get(self.at)
                    && *column >= first.column
                {
                    text.push(' ');
                    text.push_str(more);
                    self.at += 1;
                }
                Ok(Node::Scalar(text))
            }
        }
    }
}

/// `key: value` (or `key:`), the key unquoted; None when `text` is no key.
fn split_key(text: &str) -> Option<(String, &str)> {
    let (key, after) = match text.chars().next()? {
        quote @ ('"' | '\'') => {
            let end = closing_quote(text, quote)?;
            let key = unquote(&text[..=end], quote, 0).ok()?;
            (key, text.get(end + 1..)?)
        }
        _ => {
            let colon = text
                .match_indices(':')
                .map(|(i, _)| i)
                .find(|&i| text[i + 1..].is_empty() || text[i + 1..].starts_with(' '))?;
            if text.starts_with(['[', '{']) {
                return None;
            }
            (text[..colon].trim_end().to_string(), &text[colon..])
        }
    };
    let value = after.strip_prefix(':')?;
    if !(value.is_empty() || value.starts_with(' ')) {
        return None;
    }
    Some((key, value.trim()))
}

/// The byte index of the quote that closes the quoted text at the start of `text`.
fn closing_quote(text: &str, quote: char) -> Option<usize> {
    let bytes = text.as_bytes();
    let mut i = 1;
    while let Some(&b) = bytes.get(i) {
        if quote == '"' && b == b'\\' {
            i += 2;
            continue;
        }
        if b == quote as u8 {
            if quote == '\'' && bytes.get(i + 1) == Some(&b'\'') {
                i += 2;
                continue;
            }
            return Some(i);
        }
        i += 1;
    }
    None
}

/// The text of a quoted scalar (quotes included in `text`).
fn unquote(text: &str, quote: char, line: usize) -> std::result::Result<String, String> {
    let inner = &text[1..text.len() - 1];
    if quote == '\'' {
        return Ok(inner.replace("''", "'"));
    }
    let mut out = String::with_capacity(inner.len());
    let mut chars = inner.chars();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        match chars.next() {
            Some('n') => out.push('\n'),
            Some('t') => out.push('\t'),
            Some('r') => out.push('\r'),
            Some('0') => out.push('\0'),
            Some(' ') => out.push(' '),
            Some('"') => out.push('"'),
            Some('/') => out.push('/'),
            Some('\\') => out.push('\\'),
            Some(other) => {
                // \x, \u and \U escapes: kept as written (no value read here needs them).
                out.push('\\');
                out.push(other);
            }
            None => return Err(format!("line {line}: a quoted text ends in `\\`")),
        }
    }
    Ok(out)
}

/// `text` without a ` #` comment (outside quotes, which callers strip first).
fn strip_comment(text: &str) -> &str {
    if text.starts_with(['"', '\'']) {
        return text.trim();
    }
    match text.find(" #") {
        Some(i) => text[..i].trim(),
        None => text.trim(),
    }
}

/// A plain scalar, or a one-line flow collection.
fn scalar(text: &str, line: usize) -> std::result::Result<Node, String> {
    match text {
        "~" | "null" | "Null" | "NULL" => return Ok(Node::Null),
        _ => {}
    }
    if let Some(inner) = text.strip_prefix('[') {
        let inner = inner
            .strip_suffix(']')
            .ok_or_else(|| format!("line {line}: a `[` list must close on its line"))?;
        return Ok(Node::Seq(
            inner
                .split(',')
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(|s| match s.chars().next() {
                    Some(q @ ('"' | '\'')) if s.len() >= 2 && s.ends_with(q) => {
                        unquote(s, q, line).map(Node::Scalar)
                    }
                    _ => Ok(Node::Scalar(s.to_string())),
                })
                .collect::<std::result::Result<_, _>>()?,
        ));
    }
    if text.starts_with('{') {
        return match text {
            "{}" => Ok(Node::Map(Vec::new())),
            _ => Err(format!(
                "line {line}: a `{{...}}` map is not supported here; write it in block style"
            )),
        };
    }
    Ok(Node::Scalar(text.to_string()))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    // The two styles seen in the rosbag2 test resources: yaml-cpp with
    // unindented sequences and folded double-quoted QoS text, and the
    // rosbag2 (Iron) writer with indented sequences.
    const YAML_CPP: &str = r#"rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  duration:
    nanoseconds: 4531096768
  message_count: 20
  relative_file_paths:
  - talker.mcap
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 10
    topic_metadata:
      name: /topic
      offered_qos_profiles: "- history: 3\n  depth: 0\n  reliability: 1\n  durability:\
        \ 2\n  deadline:\n    sec: 0\n  avoid_ros_namespace_conventions: false"
      serialization_format: cdr
      type: std_msgs/msg/String
  - message_count: 0
    topic_metadata:
      name: /parameter_events
      offered_qos_profiles: ''
      serialization_format: cdr
      type: rcl_interfaces/msg/ParameterEvent
  version: 4
"#;

    const INDENTED: &str = r#"rosbag2_bagfile_information:
  version: 8
  storage_identifier: sqlite3
  topics_with_message_count:
    - topic_metadata:
        name: "/events/write_split"
        type: rosbag2_interfaces/msg/WriteSplitEvent
        type_description_hash: RIHS01_5ef5
      message_count: 0
    - topic_metadata:
        name: /test_topic1   # a comment
        type: 'test_msgs/msg/Strings'
      message_count: 1
  compression_format: ""
  compression_mode: FILE
  relative_file_paths:
    - sub/bag_0.db3
    - bag_1.db3
  files: []
  custom_data: ~
"#;

    #[test]
    fn reads_both_styles() {
        let m = parse(YAML_CPP).unwrap();
        assert_eq!(m.storage, "mcap");
        assert_eq!(m.files, ["talker.mcap"]);
        assert!(!m.compressed());
        assert_eq!(
            m.topics,
            [
                TopicCount {
                    topic: "/topic".into(),
                    msgtype: "std_msgs/msg/String".into(),
                    count: 10
                },
                TopicCount {
                    topic: "/parameter_events".into(),
                    msgtype: "rcl_interfaces/msg/ParameterEvent".into(),
                    count: 0
                },
            ]
        );
        let m = parse(INDENTED).unwrap();
        assert_eq!(m.storage, "sqlite3");
        assert!(m.compressed());
        assert_eq!(
            m.storage_files(Path::new("f")),
            [PathBuf::from("f/bag_0.db3"), PathBuf::from("f/bag_1.db3")]
        );
        assert_eq!(m.topics[0].topic, "/events/write_split");
        assert_eq!(m.topics[1].topic, "/test_topic1");
        assert_eq!(m.topics[1].msgtype, "test_msgs/msg/Strings");
        assert_eq!(m.topics[1].count, 1);
    }

    #[test]
    fn folded_quoted_text() {
        let root = Parser::new("a: \"x\\n  y:\\\n  \\ 2 z\"\nb: 'it''s'\n")
            .unwrap()
            .document()
            .unwrap();
        assert_eq!(root.get("a"), Some(&Node::Scalar("x\n  y: 2 z".into())));
        assert_eq!(root.get("b"), Some(&Node::Scalar("it's".into())));
    }

    #[test]
    fn bad_input_names_the_line() {
        for (text, want) in [
            ("a: 1\n   b: 2\n", "line 2"),
            ("a: \"open\n", "never closed"),
            ("x: 1\n", "rosbag2_bagfile_information"),
            (
                "rosbag2_bagfile_information:\n  topics_with_message_count:\n  - message_count: many\n    topic_metadata:\n      name: /t\n      type: a/msg/B\n",
                "message_count `many`",
            ),
            ("a:\n\t- 1\n", "tab"),
        ] {
            let err = parse(text).unwrap_err();
            assert!(err.contains(want), "{text:?}: {err}");
        }
    }
}
