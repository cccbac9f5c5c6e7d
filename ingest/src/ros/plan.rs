//! Decoding plans: which fields of a JointState or String schema to read,
//! found once per channel from the schema text, then applied per message.

use super::batch::{ImageFrame, Images, JointStates, RawImage, Strings};
use super::cdr::{Cursor, Wire, strings};
use super::schema::{Arity, Defs, Prim, Ty};

/// Reads `header.stamp`, `name` and `position` of a JointState-shaped message.
#[derive(Debug, Clone)]
pub struct JointPlan {
    defs: Defs,
    wire: Wire,
    /// Root field index of `header`, and of `stamp` within the header.
    header: (usize, usize),
    name: usize,
    position: usize,
    /// The last message's raw names, to skip re-parsing identical lists.
    last_names: Vec<u8>,
    last_set: u32,
}

fn field(defs: &Defs, msg: usize, name: &str, ty: Ty, arity: Arity) -> Result<usize, String> {
    let m = defs
        .msgs
        .get(msg)
        .ok_or_else(|| "internal: no such message".to_string())?;
    m.fields
        .iter()
        .position(|f| f.name == name && f.ty == ty && f.arity == arity)
        .ok_or_else(|| {
            format!(
                "schema of {} has no field `{name}` of the expected type",
                m.name
            )
        })
}

impl JointPlan {
    /// A plan for the schema `defs`, whose root must look like sensor_msgs/JointState.
    pub fn new(defs: Defs, wire: Wire) -> Result<JointPlan, String> {
        let root = defs.msgs.first().ok_or("empty schema")?;
        let header = root
            .fields
            .iter()
            .position(|f| f.name == "header" && f.arity == Arity::One)
            .ok_or("schema has no `header` field")?;
        let Some(Ty::Msg(h)) = root.fields.get(header).map(|f| f.ty) else {
            return Err("`header` is not a message".into());
        };
        let stamp = defs
            .msgs
            .get(h)
            .and_then(|m| m.fields.iter().position(|f| f.name == "stamp"))
            .ok_or("schema's header has no `stamp`")?;
        let name = field(&defs, 0, "name", Ty::Prim(Prim::Str), Arity::Seq)?;
        let position = field(&defs, 0, "position", Ty::Prim(Prim::F64), Arity::Seq)?;
        Ok(JointPlan {
            defs,
            wire,
            header: (header, stamp),
            name,
            position,
            last_names: Vec::new(),
            last_set: u32::MAX,
        })
    }

    /// Decodes one message into `out`.
    pub fn decode(
        &mut self,
        data: &[u8],
        log_ns: i64,
        out: &mut JointStates,
    ) -> Result<(), String> {
        let mut c = Cursor::message(data, self.wire)?;
        let defs = &self.defs;
        let root = defs.msgs.first().ok_or("empty schema")?;
        let mut stamp_ns = None;
        let mut names: Option<(usize, usize, usize)> = None;
        let mut positions = None;
        for (i, f) in root.fields.iter().enumerate() {
            if i == self.header.0 {
                let Ty::Msg(h) = f.ty else { continue };
                let header = defs.msgs.get(h).ok_or("internal: header index")?;
                for (j, hf) in header.fields.iter().enumerate() {
                    if j == self.header.1 {
                        stamp_ns = Some(c.time_ns()?);
                    } else {
                        c.skip(defs, hf.ty, hf.arity)?;
                    }
                }
            } else if i == self.name {
                let count = c.u32()? as usize;
                let start = c.pos();
                c.skip(defs, f.ty, Arity::Fixed(count))?;
                names = Some((count, start, c.pos()));
            } else if i == self.position {
                let count = c.u32()? as usize;
                let before = out.positions.len();
                c.f64s(count, &mut out.positions)?;
                positions = Some((count, before));
            } else {
                c.skip(defs, f.ty, f.arity)?;
            }
            if i >= self.position && i >= self.name && stamp_ns.is_some() {
                break; // the rest (velocity, effort) is not needed
            }
        }
        let (Some(stamp_ns), Some((count, start, end)), Some((n_pos, before))) =
            (stamp_ns, names, positions)
        else {
            return Err("message lacks header, name or position".into());
        };
        if n_pos != count {
            out.positions.truncate(before);
            return Err(format!("message has {count} names but {n_pos} positions"));
        }
        let raw = data.get(start..end).ok_or("internal: names range")?;
        let set = if self.last_set != u32::MAX && raw == self.last_names.as_slice() {
            self.last_set
        } else {
            let set = out.intern(strings(raw, count, self.wire)?);
            self.last_names.clear();
            self.last_names.extend_from_slice(raw);
            self.last_set = set;
            set
        };
        out.name_set.push(set);
        out.header_ns.push(stamp_ns);
        out.log_ns.push(log_ns);
        Ok(())
    }
}

/// Reads `data` of a std_msgs/String-shaped message.
#[derive(Debug, Clone)]
pub struct TextPlan {
    defs: Defs,
    wire: Wire,
    data: usize,
}

impl TextPlan {
    /// A plan for the schema `defs`, whose root must look like std_msgs/String.
    pub fn new(defs: Defs, wire: Wire) -> Result<TextPlan, String> {
        let data = field(&defs, 0, "data", Ty::Prim(Prim::Str), Arity::One)?;
        Ok(TextPlan { defs, wire, data })
    }

    /// Decodes one message into `out`.
    pub fn decode(&self, bytes: &[u8], log_ns: i64, out: &mut Strings) -> Result<(), String> {
        let mut c = Cursor::message(bytes, self.wire)?;
        let root = self.defs.msgs.first().ok_or("empty schema")?;
        for (i, f) in root.fields.iter().enumerate() {
            if i == self.data {
                let text = String::from_utf8(c.string()?.to_vec())
                    .map_err(|_| "string data is not UTF-8".to_string())?;
                out.texts.push(text);
                out.log_ns.push(log_ns);
                return Ok(());
            }
            c.skip(&self.defs, f.ty, f.arity)?;
        }
        Err("message lacks `data`".into())
    }
}

/// Reads a `sensor_msgs/Image` (`header.stamp`, `height`, `width`,
/// `encoding`, `step`, `data`) or `sensor_msgs/CompressedImage`
/// (`header.stamp`, `format`, `data`) message, by field name.
#[derive(Debug, Clone)]
pub struct ImagePlan {
    defs: Defs,
    wire: Wire,
    /// A CompressedImage (else a raw Image).
    compressed: bool,
}

impl ImagePlan {
    /// A plan for the schema `defs`, whose root must look like an Image or a CompressedImage.
    pub fn new(defs: Defs, wire: Wire, compressed: bool) -> Result<ImagePlan, String> {
        let root = defs.msgs.first().ok_or("empty schema")?;
        let has = |name: &str| root.fields.iter().any(|f| f.name == name);
        field(&defs, 0, "data", Ty::Prim(Prim::B1), Arity::Seq)?;
        let needs: &[&str] = if compressed {
            &["header", "format"]
        } else {
            &["header", "height", "width", "encoding", "step"]
        };
        if let Some(missing) = needs.iter().find(|n| !has(n)) {
            return Err(format!("schema of {} has no field `{missing}`", root.name));
        }
        Ok(ImagePlan {
            defs,
            wire,
            compressed,
        })
    }

    /// Decodes one message into `out`.
    pub fn decode(&self, bytes: &[u8], log_ns: i64, out: &mut Images) -> Result<(), String> {
        let mut c = Cursor::message(bytes, self.wire)?;
        let defs = &self.defs;
        let root = defs.msgs.first().ok_or("empty schema")?;
        let (mut stamp_ns, mut data) = (None, None);
        let (mut height, mut width, mut step) = (0, 0, 0);
        let mut text = String::new();
        for f in &root.fields {
            match (f.name.as_str(), f.ty, f.arity) {
                ("header", Ty::Msg(h), Arity::One) => {
                    let header = defs.msgs.get(h).ok_or("internal: header index")?;
                    for hf in &header.fields {
                        if hf.name == "stamp" {
                            stamp_ns = Some(c.time_ns()?);
                        } else {
                            c.skip(defs, hf.ty, hf.arity)?;
                        }
                    }
                }
                ("height", Ty::Prim(Prim::B4), Arity::One) => height = c.u32()?,
                ("width", Ty::Prim(Prim::B4), Arity::One) => width = c.u32()?,
                ("step", Ty::Prim(Prim::B4), Arity::One) => step = c.u32()?,
                ("encoding" | "format", Ty::Prim(Prim::Str), Arity::One) => {
                    text = String::from_utf8_lossy(c.string()?).into_owned();
                }
                ("data", Ty::Prim(Prim::B1), Arity::Seq) => {
                    let count = c.u32()? as usize;
                    data = Some(c.bytes(count)?.to_vec());
                }
                _ => c.skip(defs, f.ty, f.arity)?,
            }
        }
        let (Some(stamp_ns), Some(data)) = (stamp_ns, data) else {
            return Err("message lacks header or data".into());
        };
        let raw = (!self.compressed).then(|| RawImage {
            width,
            height,
            encoding: text.clone(),
            step,
        });
        out.header_ns.push(stamp_ns);
        out.log_ns.push(log_ns);
        out.frames.push(ImageFrame {
            raw,
            format: if self.compressed { text } else { String::new() },
            data,
        });
        Ok(())
    }
}
