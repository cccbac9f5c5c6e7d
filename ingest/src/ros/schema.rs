//! ROS message definitions (`ros2msg` / `ros1msg` schema text, as MCAP files
//! and ROS1 bags carry them) parsed into a small type table the decoder walks.
//!
//! The text is the root message's fields, then each dependency after a line
//! of `=` and a `MSG: pkg/Name` line. Constants (`int32 X=1`) take no bytes
//! and are dropped; ROS2 default values (`int32 x 5`) are ignored.

/// A primitive field type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Prim {
    /// bool, byte, char, int8, uint8.
    B1,
    /// int16, uint16.
    B2,
    /// int32, uint32, float32.
    B4,
    /// int64, uint64.
    B8,
    /// float64.
    F64,
    /// string (bounded or not).
    Str,
    /// ROS1 `time` / `duration`: two 32-bit words, no alignment beyond 4.
    Ros1Time,
}

impl Prim {
    /// Size in bytes, and the CDR alignment; `None` for strings.
    pub fn size(self) -> Option<usize> {
        match self {
            Prim::B1 => Some(1),
            Prim::B2 => Some(2),
            Prim::B4 => Some(4),
            Prim::B8 | Prim::F64 => Some(8),
            Prim::Ros1Time => Some(8),
            Prim::Str => None,
        }
    }
}

/// A field's element type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ty {
    /// A primitive.
    Prim(Prim),
    /// A message, by index into [`Defs::msgs`].
    Msg(usize),
}

/// Scalar, fixed array or sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arity {
    /// One value.
    One,
    /// `T[N]`: N values, no length prefix.
    Fixed(usize),
    /// `T[]` or `T[<=N]`: a u32 count, then the values.
    Seq,
}

/// One field of a message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    /// The field name.
    pub name: String,
    /// Its element type.
    pub ty: Ty,
    /// Scalar, array or sequence.
    pub arity: Arity,
}

/// A message type: its normalised name (`pkg/Name`) and fields.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Msg {
    /// `pkg/Name` (ROS2's `pkg/msg/Name` is normalised to this).
    pub name: String,
    /// Fields in wire order.
    pub fields: Vec<Field>,
    /// Whether a value takes no bytes on the wire (a ROS1 message with no
    /// fields, or only empty ones), so arrays of it are skipped at once.
    pub zero_size: bool,
}

/// Deepest nesting of message types accepted. Real ROS messages nest a
/// few levels; the limit bounds the decoder's recursion (its stack).
pub const MAX_DEPTH: usize = 64;

/// The field rosidl gives a ROS2 structure without fields, so that it has
/// one byte on the wire (`std_msgs/msg/Empty` is one `uint8` in CDR).
const EMPTY_MEMBER: &str = "structure_needs_at_least_one_member";

/// All message types of one schema; `msgs[0]` is the root.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Defs {
    /// The root first, then its dependencies.
    pub msgs: Vec<Msg>,
}

/// `pkg/msg/Name` or `pkg/Name` to `pkg/Name`.
pub fn normalise(name: &str) -> String {
    let parts: Vec<&str> = name.split('/').collect();
    match parts.as_slice() {
        [pkg, "msg", leaf] => format!("{pkg}/{leaf}"),
        _ => name.to_string(),
    }
}

fn prim(name: &str, ros1: bool) -> Option<Prim> {
    Some(match name {
        "bool" | "byte" | "char" | "int8" | "uint8" => Prim::B1,
        "int16" | "uint16" => Prim::B2,
        "int32" | "uint32" | "float32" => Prim::B4,
        "int64" | "uint64" => Prim::B8,
        "float64" => Prim::F64,
        "string" => Prim::Str,
        "time" | "duration" if ros1 => Prim::Ros1Time,
        _ if name.starts_with("string<=") => Prim::Str,
        _ => return None,
    })
}

/// Raw field before type names are resolved to indices.
struct RawField {
    name: String,
    ty: String,
    arity: Arity,
}

/// Parses schema text for the root type `root` (`pkg/msg/Name` or
/// `pkg/Name`). `ros1` selects ROS1 builtins (`time`, `Header`).
pub fn parse(root: &str, text: &str, ros1: bool) -> Result<Defs, String> {
    let mut sections: Vec<(String, Vec<RawField>)> = vec![(normalise(root), Vec::new())];
    for (number, raw_line) in text.lines().enumerate() {
        let line = raw_line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        if line.len() >= 3 && line.bytes().all(|b| b == b'=') {
            sections.push((String::new(), Vec::new()));
            continue;
        }
        let Some(current) = sections.last_mut() else {
            continue;
        };
        if let Some(name) = line.strip_prefix("MSG:") {
            current.0 = normalise(name.trim());
            continue;
        }
        let mut tokens = line.split_whitespace();
        let (Some(ty), Some(name)) = (tokens.next(), tokens.next()) else {
            return Err(format!(
                "schema line {}: `{line}` is not `type name`",
                number + 1
            ));
        };
        // `TYPE NAME=VALUE` or `TYPE NAME = VALUE` is a constant: no bytes on the wire.
        let rest: String = tokens.collect::<Vec<_>>().join(" ");
        if name.contains('=') || rest.starts_with('=') {
            continue;
        }
        let (base, arity) = match ty.split_once('[') {
            None => (ty, Arity::One),
            Some((base, tail)) => {
                let inner = tail.trim_end_matches(']');
                if inner.is_empty() || inner.starts_with("<=") {
                    (base, Arity::Seq)
                } else {
                    let n = inner.parse().map_err(|_| {
                        format!("schema line {}: bad array size in `{ty}`", number + 1)
                    })?;
                    (base, Arity::Fixed(n))
                }
            }
        };
        current.1.push(RawField {
            name: name.to_string(),
            ty: base.to_string(),
            arity,
        });
    }
    resolve(sections, ros1)
}

fn resolve(sections: Vec<(String, Vec<RawField>)>, ros1: bool) -> Result<Defs, String> {
    let mut names: Vec<String> = sections.iter().map(|(n, _)| n.clone()).collect();
    // ROS2 schemas may leave out builtin_interfaces; their layout is fixed.
    let builtin = ["builtin_interfaces/Time", "builtin_interfaces/Duration"];
    for b in builtin {
        if !names.iter().any(|n| n == b) {
            names.push(b.to_string());
        }
    }
    let mut msgs = Vec::with_capacity(names.len());
    for (name, raw) in &sections {
        let package = name.split('/').next().unwrap_or("");
        let mut fields = Vec::with_capacity(raw.len());
        for f in raw {
            let ty = if let Some(p) = prim(&f.ty, ros1) {
                Ty::Prim(p)
            } else {
                let full = if f.ty == "Header" {
                    "std_msgs/Header".to_string()
                } else if f.ty.contains('/') {
                    normalise(&f.ty)
                } else {
                    format!("{package}/{}", f.ty)
                };
                let index = names.iter().position(|n| *n == full).ok_or_else(|| {
                    format!(
                        "the schema of {name} uses type `{}` but does not define it",
                        f.ty
                    )
                })?;
                Ty::Msg(index)
            };
            fields.push(Field {
                name: f.name.clone(),
                ty,
                arity: f.arity,
            });
        }
        if fields.is_empty() && !ros1 {
            fields.push(Field {
                name: EMPTY_MEMBER.to_string(),
                ty: Ty::Prim(Prim::B1),
                arity: Arity::One,
            });
        }
        msgs.push(Msg {
            name: name.clone(),
            fields,
            zero_size: false,
        });
    }
    for name in names.iter().skip(sections.len()) {
        let field = |n: &str, p| Field {
            name: n.to_string(),
            ty: Ty::Prim(p),
            arity: Arity::One,
        };
        msgs.push(Msg {
            name: name.clone(),
            fields: vec![field("sec", Prim::B4), field("nanosec", Prim::B4)],
            zero_size: false,
        });
    }
    let zero_size = check_nesting(&msgs)?;
    for (msg, zero) in msgs.iter_mut().zip(zero_size) {
        msg.zero_size = zero;
    }
    Ok(Defs { msgs })
}

/// Refuses a type that contains itself (the decoder would recurse without
/// end) or nests deeper than [`MAX_DEPTH`]; returns which types take no
/// bytes on the wire.
fn check_nesting(msgs: &[Msg]) -> Result<Vec<bool>, String> {
    #[derive(Clone, Copy, PartialEq)]
    enum State {
        New,
        Open,
        Done(bool),
    }
    fn visit(msgs: &[Msg], i: usize, depth: usize, state: &mut [State]) -> Result<bool, String> {
        let name = msgs.get(i).map_or("?", |m| m.name.as_str());
        match state.get(i).copied() {
            Some(State::Done(zero)) => return Ok(zero),
            Some(State::Open) => {
                return Err(format!(
                    "the schema's type {name} contains itself, which no ROS message can"
                ));
            }
            Some(State::New) => {}
            None => return Err("internal: message type index out of range".into()),
        }
        if depth > MAX_DEPTH {
            return Err(format!(
                "the schema's types nest more than {MAX_DEPTH} levels deep (at {name})"
            ));
        }
        state[i] = State::Open;
        let mut zero = true;
        for f in msgs.get(i).map_or(&[][..], |m| &m.fields) {
            let inner_zero = match f.ty {
                Ty::Msg(m) => visit(msgs, m, depth + 1, state)?,
                Ty::Prim(_) => false,
            };
            zero &= match f.arity {
                Arity::Fixed(0) => true,
                Arity::Seq => false,
                Arity::One | Arity::Fixed(_) => inner_zero,
            };
        }
        state[i] = State::Done(zero);
        Ok(zero)
    }
    let mut state = vec![State::New; msgs.len()];
    (0..msgs.len())
        .map(|i| visit(msgs, i, 0, &mut state))
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn joint_state_ros2_with_dependencies() {
        let text = "std_msgs/Header header\nstring[] name\nfloat64[] position # rad\nfloat64[<=3] velocity\nfloat64[2] effort\nint32 X=3\n\
            ================================================================================\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n";
        let defs = parse("sensor_msgs/msg/JointState", text, false).unwrap();
        let root = &defs.msgs[0];
        assert_eq!(root.name, "sensor_msgs/JointState");
        let names: Vec<&str> = root.fields.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["header", "name", "position", "velocity", "effort"]);
        assert_eq!(root.fields[1].ty, Ty::Prim(Prim::Str));
        assert_eq!(root.fields[3].arity, Arity::Seq);
        assert_eq!(root.fields[4].arity, Arity::Fixed(2));
        let Ty::Msg(h) = root.fields[0].ty else {
            panic!()
        };
        let Ty::Msg(t) = defs.msgs[h].fields[0].ty else {
            panic!()
        };
        assert_eq!(defs.msgs[t].name, "builtin_interfaces/Time");
    }

    #[test]
    fn ros1_header_and_time() {
        let text = "Header header\nstring[] name\nfloat64[] position\n===\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n";
        let defs = parse("sensor_msgs/JointState", text, true).unwrap();
        let Ty::Msg(h) = defs.msgs[0].fields[0].ty else {
            panic!()
        };
        assert_eq!(defs.msgs[h].fields[1].ty, Ty::Prim(Prim::Ros1Time));
    }

    #[test]
    fn a_type_that_contains_itself_is_an_error() {
        // Decoding one recursed until the stack overflowed.
        for text in [
            "Node[] children\n",
            "a/B b\n===\nMSG: a/B\nNode n\n===\nMSG: a/Node\n",
        ] {
            let err = parse("a/Node", text, false).unwrap_err();
            assert!(err.contains("contains itself"), "{err}");
        }
    }

    #[test]
    fn nesting_deeper_than_the_limit_is_an_error() {
        let mut text = String::from("a/T0 x\n");
        for i in 0..=MAX_DEPTH {
            text.push_str(&format!("===\nMSG: a/T{i}\na/T{} x\n", i + 1));
        }
        text.push_str(&format!("===\nMSG: a/T{}\nint32 y\n", MAX_DEPTH + 1));
        let err = parse("a/Root", &text, true).unwrap_err();
        assert!(err.contains("nest"), "{err}");
    }

    #[test]
    fn ros2_empty_messages_get_rosidl_s_placeholder_byte() {
        // rosidl gives an empty structure one uint8 member; CDR carries it.
        let defs = parse("a/Root", "a/Empty e\nint32 x\n===\nMSG: a/Empty\n", false).unwrap();
        let empty = &defs.msgs[1];
        assert_eq!(empty.fields.len(), 1);
        assert_eq!(empty.fields[0].name, "structure_needs_at_least_one_member");
        assert!(!empty.zero_size);
        // ROS1 serialises an empty message as no bytes.
        let defs = parse("a/Root", "a/Empty e\nint32 x\n===\nMSG: a/Empty\n", true).unwrap();
        assert!(defs.msgs[1].fields.is_empty());
        assert!(defs.msgs[1].zero_size);
        assert!(!defs.msgs[0].zero_size);
    }

    #[test]
    fn undefined_type_is_an_error() {
        let err = parse("a/B", "foo/Bar x\n", false).unwrap_err();
        assert!(err.contains("foo/Bar"), "{err}");
    }
}
