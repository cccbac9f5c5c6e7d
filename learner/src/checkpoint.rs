//! A run's model files, written atomically: `model.safetensors` (the best
//! weights, for using the model) and `last.safetensors` (a [`Checkpoint`]:
//! the last weights and everything `--resume` needs).
//!
//! Tensors are f32, named as in the layout, row-major with shape
//! `[to, from]` (biases `[to]`, `slow_init` `[sequences, S]`). Metadata
//! (all strings): `format`, `model`, `tau_fast`, `tau_slow`, `alpha`,
//! `input`, `fast`, `slow`, `channels` and `sequences` (JSON lists; the
//! latter in `slow_init` row order) and `normalization` (JSON list of
//! `{channel, offset, scale}`, `model = (data - offset) * scale`).
//!
//! Both files also carry `weights` (`best` or `last`) and, once a finite
//! loss was seen, `best` (JSON `{loss, step, epoch}`, see
//! [`crate::state::Best`]). `last.safetensors` is a model file of the last
//! weights (any model reader takes it) plus the best weights as tensors
//! named `best.<name>`, Adam's `adam.m` and `adam.v` (flat, layout order),
//! and metadata `optimizer`, `step`, `position`, `wall_ms` and `curve_rows`,
//! and, when the run has `until_plateau`, `plateau` (JSON `{loss, step}`,
//! see [`crate::state::PlateauMark`]).
//!
//! Run folders written before `last.safetensors` existed hold the last
//! weights in `model.safetensors` and the rest in `optimizer.safetensors`
//! (tensors `adam.m`, `adam.v`; metadata `optimizer`, `step`, `position`,
//! `wall_ms`), which [`TrainState::load`] still reads.

use std::collections::HashMap;
use std::path::Path;

use safetensors::{Dtype, SafeTensors, tensor::TensorView};

use crate::error::{Error, Result};
use crate::layout::{Sizes, TensorLayout};
pub use crate::model::Model;
use crate::network::{NetSpec, Network};
use crate::normalize::Normalization;
use crate::optim::OptimizerState;
use crate::params::{ModelKind, OptimizerKind};
use crate::state::{Best, BestMark, PlateauMark, Position, TrainState};

/// Value of the `format` metadata key.
pub const FORMAT: &str = "mtdata-learner/1";

fn f32_bytes(v: impl Iterator<Item = f32>) -> Vec<u8> {
    v.flat_map(f32::to_le_bytes).collect()
}

fn json<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_default()
}

/// Serialises named tensors (shape, little-endian f32 bytes) and metadata.
fn to_safetensors(
    tensors: &[(String, Vec<usize>, Vec<u8>)],
    meta: HashMap<String, String>,
    path: &Path,
) -> Result<Vec<u8>> {
    let views = tensors
        .iter()
        .map(|(name, shape, bytes)| {
            Ok((
                name.as_str(),
                TensorView::new(Dtype::F32, shape.clone(), bytes)?,
            ))
        })
        .collect::<std::result::Result<Vec<_>, safetensors::SafeTensorError>>()
        .map_err(|e| bad(path, e.to_string()))?;
    let bytes = safetensors::serialize(views, Some(meta)).map_err(|e| bad(path, e.to_string()))?;
    sorted_header(bytes).map_err(|e| bad(path, e))
}

/// The same file with its JSON header's keys in sorted order. safetensors
/// writes the metadata in `HashMap` order, which differs from one process
/// to the next; sorted, the same weights give the same bytes in any process
/// (a resumed run's files equal an uninterrupted one's). The header keeps
/// its length (the same keys and values, compact, padded with spaces as
/// safetensors pads it), so the data offsets still hold.
fn sorted_header(mut bytes: Vec<u8>) -> std::result::Result<Vec<u8>, String> {
    use std::collections::BTreeMap;
    let len: [u8; 8] = bytes
        .get(..8)
        .and_then(|b| b.try_into().ok())
        .ok_or("no header")?;
    let n = usize::try_from(u64::from_le_bytes(len)).map_err(|e| e.to_string())?;
    let header = bytes.get(8..8 + n).ok_or("short header")?;
    let mut top: BTreeMap<String, serde_json::Value> =
        serde_json::from_slice(header).map_err(|e| e.to_string())?;
    if let Some(meta) = top.remove("__metadata__") {
        let meta: BTreeMap<String, String> =
            serde_json::from_value(meta).map_err(|e| e.to_string())?;
        top.insert(
            "__metadata__".into(),
            serde_json::to_value(meta).map_err(|e| e.to_string())?,
        );
    }
    let text = serde_json::to_string(&top).map_err(|e| e.to_string())?;
    if text.len() > n {
        return Err(format!("sorted header is {} bytes, not {n}", text.len()));
    }
    let slot = &mut bytes[8..8 + n];
    slot.fill(b' ');
    slot[..text.len()].copy_from_slice(text.as_bytes());
    Ok(bytes)
}

/// The `optimizer` metadata of both checkpoint formats.
fn optimizer_kind(meta: &HashMap<String, String>, path: &Path) -> Result<OptimizerKind> {
    match meta_get(meta, "optimizer", path)? {
        "sgd" => Ok(OptimizerKind::Sgd),
        "adam" => Ok(OptimizerKind::Adam),
        other => Err(bad(
            path,
            format!("metadata `optimizer` = {other:?}, expected \"sgd\" or \"adam\""),
        )),
    }
}

/// Adam's moments as the tensors `adam.m` and `adam.v` (none for SGD), as
/// both checkpoint formats store them.
fn adam_tensors(o: &OptimizerState) -> Vec<(String, Vec<usize>, Vec<u8>)> {
    if o.kind != OptimizerKind::Adam {
        return Vec::new();
    }
    [("adam.m", &o.m), ("adam.v", &o.v)]
        .into_iter()
        .map(|(name, v)| {
            (
                name.to_string(),
                vec![v.len()],
                f32_bytes(v.iter().copied()),
            )
        })
        .collect()
}

fn bad(path: &Path, message: String) -> Error {
    Error::Checkpoint {
        message,
        path: path.to_path_buf(),
    }
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|error| Error::Io {
        action: "read checkpoint",
        error,
        path: path.to_path_buf(),
    })
}

fn meta_get<'a>(meta: &'a HashMap<String, String>, key: &str, path: &Path) -> Result<&'a str> {
    meta.get(key)
        .map(String::as_str)
        .ok_or_else(|| bad(path, format!("metadata key `{key}` is missing")))
}

fn meta_parse<T: std::str::FromStr>(
    meta: &HashMap<String, String>,
    key: &str,
    path: &Path,
) -> Result<T> {
    let v = meta_get(meta, key, path)?;
    v.parse().map_err(|_| {
        bad(
            path,
            format!("metadata `{key}` = {v:?} is not a valid number"),
        )
    })
}

fn meta_json<T: serde::de::DeserializeOwned>(
    meta: &HashMap<String, String>,
    key: &str,
    path: &Path,
) -> Result<T> {
    let v = meta_get(meta, key, path)?;
    serde_json::from_str(v).map_err(|e| {
        bad(
            path,
            format!("metadata `{key}` is not the expected JSON: {e}"),
        )
    })
}

/// Refuses layer sizes that no tensor of a `file_len`-byte file can hold,
/// before they size anything: each layer has a bias of that many f32s, and
/// 2^24 units bounds every tensor's element count well inside `usize`.
fn check_sizes(sizes: &Sizes, file_len: usize, path: &Path) -> Result<()> {
    let most = (file_len / 4).min(1 << 24);
    for (key, n) in [
        ("input", sizes.input),
        ("fast", sizes.fast),
        ("slow", sizes.slow),
    ] {
        if n == 0 || n > most {
            return Err(bad(
                path,
                format!(
                    "metadata `{key}` = {n} is not a layer size this {file_len}-byte file can hold (1 to {most})"
                ),
            ));
        }
    }
    Ok(())
}

/// Reads an f32 tensor with the expected shape.
fn tensor_f32(st: &SafeTensors, name: &str, shape: &[usize], path: &Path) -> Result<Vec<f32>> {
    let t = st
        .tensor(name)
        .map_err(|_| bad(path, format!("tensor `{name}` is missing")))?;
    if t.dtype() != Dtype::F32 || t.shape() != shape {
        return Err(bad(
            path,
            format!(
                "tensor `{name}` is {:?} {:?}, expected F32 {shape:?}",
                t.dtype(),
                t.shape()
            ),
        ));
    }
    Ok(t.data()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect())
}

impl Model {
    /// The weights as named row-major tensors, each name after `prefix`.
    fn tensors(&self, params: &[f32], prefix: &str) -> Vec<(String, Vec<usize>, Vec<u8>)> {
        self.row_major(params)
            .map(|(name, shape, v)| (format!("{prefix}{name}"), shape, f32_bytes(v)))
            .collect()
    }

    /// Each tensor of `params` (laid out as this model's), with its shape
    /// and its values in row-major order.
    fn row_major<'a>(
        &'a self,
        params: &'a [f32],
    ) -> impl Iterator<Item = (&'a str, Vec<usize>, impl Iterator<Item = f32> + 'a)> + 'a {
        self.network.layout().tensors.iter().map(move |t| {
            // Column-major storage to row-major file order.
            let v = (0..t.rows)
                .flat_map(move |r| (0..t.cols).map(move |c| params[t.offset + c * t.rows + r]));
            (t.name.as_str(), t.shape(), v)
        })
    }

    /// The weights as `model.safetensors` holds them: each tensor's name,
    /// shape and row-major values.
    pub fn weights(&self) -> Vec<(String, Vec<usize>, Vec<f32>)> {
        self.row_major(self.network.params())
            .map(|(name, shape, v)| (name.to_owned(), shape, v.collect()))
            .collect()
    }

    /// The metadata keys of the module docs.
    fn meta(&self) -> HashMap<String, String> {
        let spec = self.network.spec();
        [
            ("format", FORMAT.to_string()),
            ("model", spec.kind.as_str().to_string()),
            ("tau_fast", spec.tau_fast.to_string()),
            ("tau_slow", spec.tau_slow.to_string()),
            ("alpha", self.alpha.to_string()),
            ("input", spec.sizes.input.to_string()),
            ("fast", spec.sizes.fast.to_string()),
            ("slow", spec.sizes.slow.to_string()),
            ("channels", json(&self.channels)),
            ("sequences", json(&self.sequences)),
            ("normalization", json(&self.normalization)),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }

    /// The safetensors bytes of this model (`path` only names errors).
    pub fn to_bytes(&self, path: &Path) -> Result<Vec<u8>> {
        let tensors = self.tensors(self.network.params(), "");
        to_safetensors(&tensors, self.meta(), path)
    }

    /// Saves as `path` (normally `RUN/model.safetensors`), atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        Ok(mtdata_output::write_atomic(path, &self.to_bytes(path)?)?)
    }

    /// Loads a model saved by [`Self::save`].
    pub fn load(path: &Path) -> Result<Self> {
        Self::from_bytes(&read(path)?, path)
    }

    /// Parses safetensors bytes (`path` only names errors).
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self> {
        let st = SafeTensors::deserialize(bytes).map_err(|e| bad(path, e.to_string()))?;
        let (_, header) =
            SafeTensors::read_metadata(bytes).map_err(|e| bad(path, e.to_string()))?;
        let meta = header.metadata().clone().unwrap_or_default();
        let kind = match meta_get(&meta, "model", path)? {
            "mtrnn" => ModelKind::Mtrnn,
            "mtgru" => ModelKind::Mtgru,
            other => {
                return Err(bad(
                    path,
                    format!("metadata `model` = {other:?}, expected \"mtrnn\" or \"mtgru\""),
                ));
            }
        };
        let channels: Vec<String> = meta_json(&meta, "channels", path)?;
        let sequences: Vec<String> = meta_json(&meta, "sequences", path)?;
        let normalization: Normalization = meta_json(&meta, "normalization", path)?;
        if normalization.channels.len() != channels.len() {
            return Err(bad(
                path,
                "`normalization` and `channels` differ in length".into(),
            ));
        }
        let sizes = Sizes {
            input: meta_parse(&meta, "input", path)?,
            fast: meta_parse(&meta, "fast", path)?,
            slow: meta_parse(&meta, "slow", path)?,
            sequences: sequences.len(),
        };
        if sizes.input != channels.len() {
            return Err(bad(
                path,
                format!("`input` = {} but {} channels", sizes.input, channels.len()),
            ));
        }
        check_sizes(&sizes, bytes.len(), path)?;
        let spec = NetSpec {
            kind,
            sizes,
            tau_fast: meta_parse(&meta, "tau_fast", path)?,
            tau_slow: meta_parse(&meta, "tau_slow", path)?,
        };
        // Every tensor is read (and its shape checked against the layout)
        // before the network is allocated: the file's tensors are in
        // `bytes`, so what is allocated is bounded by the file.
        let layout = TensorLayout::new(kind, sizes);
        let values = layout
            .tensors
            .iter()
            .map(|t| tensor_f32(&st, &t.name, &t.shape(), path))
            .collect::<Result<Vec<_>>>()?;
        let mut network = Network::<f32>::zeros(spec);
        for (t, v) in layout.tensors.iter().zip(values) {
            let p = network.params_mut();
            for r in 0..t.rows {
                for c in 0..t.cols {
                    p[t.offset + c * t.rows + r] = v[r * t.cols + c];
                }
            }
        }
        Ok(Self {
            network,
            alpha: meta_parse(&meta, "alpha", path)?,
            channels,
            sequences,
            normalization,
        })
    }
}

impl TrainState {
    /// Saves as `path` in the format of an older run folder's
    /// `optimizer.safetensors`, atomically: tensors `adam.m`, `adam.v` (flat,
    /// layout order; Adam only) and the counters as metadata, without the
    /// best weights. Runs now save a [`Checkpoint`]; this stays so tests can
    /// make an old run folder.
    pub fn save(&self, path: &Path) -> Result<()> {
        let o = &self.optimizer;
        let tensors = adam_tensors(o);
        let meta: HashMap<String, String> = [
            ("format", FORMAT.to_string()),
            ("optimizer", json(&o.kind).trim_matches('"').to_string()),
            ("step", o.step.to_string()),
            ("position", json(&self.position)),
            ("wall_ms", self.wall_ms.to_string()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        Ok(mtdata_output::write_atomic(
            path,
            &to_safetensors(&tensors, meta, path)?,
        )?)
    }

    /// Loads a state saved by [`Self::save`].
    pub fn load(path: &Path) -> Result<Self> {
        Self::from_bytes(&read(path)?, path)
    }

    /// Parses the safetensors bytes of an optimizer state (`path` only
    /// names errors); the bytes-level twin of [`Self::load`], which the
    /// fuzz target `checkpoint_optimizer` drives.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self> {
        let st = SafeTensors::deserialize(bytes).map_err(|e| bad(path, e.to_string()))?;
        let (_, header) =
            SafeTensors::read_metadata(bytes).map_err(|e| bad(path, e.to_string()))?;
        let meta = header.metadata().clone().unwrap_or_default();
        let kind = optimizer_kind(&meta, path)?;
        let (m, v) = if kind == OptimizerKind::Adam {
            let len = st
                .tensor("adam.m")
                .map(|t| t.shape().iter().product())
                .unwrap_or(0);
            (
                tensor_f32(&st, "adam.m", &[len], path)?,
                tensor_f32(&st, "adam.v", &[len], path)?,
            )
        } else {
            (Vec::new(), Vec::new())
        };
        let position: Position = meta_json(&meta, "position", path)?;
        Ok(Self {
            optimizer: OptimizerState {
                kind,
                step: meta_parse(&meta, "step", path)?,
                m,
                v,
            },
            position,
            wall_ms: meta_parse(&meta, "wall_ms", path)?,
            best: None,
            curve_rows: 0,
            plateau: None,
        })
    }
}

/// Metadata key naming which weights a file holds: `best` or `last`.
const WEIGHTS: &str = "weights";
/// Metadata key of the `until_plateau` rule's memory (absent without it).
const PLATEAU: &str = "plateau";
/// Prefix of the best weights' tensor names in a checkpoint.
const BEST_PREFIX: &str = "best.";

/// Everything `--resume` needs, in one file (`RUN/last.safetensors`): the
/// last model, the optimizer, the schedule position and the best weights.
/// One file, replaced atomically, so a kill at any instant leaves either
/// the previous checkpoint or this one, never a mix.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// The model with the last weights.
    pub model: Model,
    /// Optimizer, position, best weights and curve rows.
    pub state: TrainState,
}

/// Reads the layout's tensors named `prefix` + name into a flat vector.
fn read_params(
    st: &SafeTensors,
    network: &Network<f32>,
    prefix: &str,
    path: &Path,
) -> Result<Vec<f32>> {
    let mut params = vec![0.0; network.params().len()];
    for t in &network.layout().tensors {
        let v = tensor_f32(st, &format!("{prefix}{}", t.name), &t.shape(), path)?;
        for r in 0..t.rows {
            for c in 0..t.cols {
                params[t.offset + c * t.rows + r] = v[r * t.cols + c];
            }
        }
    }
    Ok(params)
}

impl Checkpoint {
    /// The weights that `model.safetensors` holds: the best ones, or the
    /// last before any finite loss was seen.
    fn best_params(&self) -> &[f32] {
        match &self.state.best {
            Some(best) => &best.params,
            None => self.model.network.params(),
        }
    }

    fn check_best(&self, path: &Path) -> Result<()> {
        let (n, m) = (self.model.network.params().len(), self.best_params().len());
        if n == m {
            Ok(())
        } else {
            Err(bad(
                path,
                format!("the best weights have {m} values, the model {n}"),
            ))
        }
    }

    /// The bytes of `last.safetensors` (`path` only names errors).
    pub fn to_bytes(&self, path: &Path) -> Result<Vec<u8>> {
        self.check_best(path)?;
        let (model, state) = (&self.model, &self.state);
        let o = &state.optimizer;
        let mut tensors = model.tensors(model.network.params(), "");
        if let Some(best) = &state.best {
            tensors.extend(model.tensors(&best.params, BEST_PREFIX));
        }
        tensors.extend(adam_tensors(o));
        let mut meta = model.meta();
        meta.extend(
            [
                (WEIGHTS, "last".to_string()),
                ("optimizer", json(&o.kind).trim_matches('"').to_string()),
                ("step", o.step.to_string()),
                ("position", json(&state.position)),
                ("wall_ms", state.wall_ms.to_string()),
                ("curve_rows", state.curve_rows.to_string()),
            ]
            .map(|(k, v)| (k.to_string(), v)),
        );
        if let Some(best) = &state.best {
            meta.insert("best".into(), json(&best.mark()));
        }
        if let Some(plateau) = &state.plateau {
            meta.insert(PLATEAU.into(), json(plateau));
        }
        to_safetensors(&tensors, meta, path)
    }

    /// Saves as `path` (normally `RUN/last.safetensors`), atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        Ok(mtdata_output::write_atomic(path, &self.to_bytes(path)?)?)
    }

    /// The bytes of `model.safetensors`: a model file of the best weights
    /// (the last ones before any finite loss was seen), with `weights` and
    /// `best` in its metadata.
    pub fn best_bytes(&self, path: &Path) -> Result<Vec<u8>> {
        self.check_best(path)?;
        let model = &self.model;
        let mut meta = model.meta();
        match &self.state.best {
            Some(best) => {
                meta.insert(WEIGHTS.into(), "best".into());
                meta.insert("best".into(), json(&best.mark()));
            }
            None => {
                meta.insert(WEIGHTS.into(), "last".into());
            }
        }
        to_safetensors(&model.tensors(self.best_params(), ""), meta, path)
    }

    /// Saves [`Self::best_bytes`] as `path` (normally
    /// `RUN/model.safetensors`), atomically.
    pub fn save_best(&self, path: &Path) -> Result<()> {
        Ok(mtdata_output::write_atomic(path, &self.best_bytes(path)?)?)
    }

    /// Loads a checkpoint saved by [`Self::save`].
    pub fn load(path: &Path) -> Result<Self> {
        Self::from_bytes(&read(path)?, path)
    }

    /// Parses the bytes of `last.safetensors` (`path` only names errors).
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self> {
        let model = Model::from_bytes(bytes, path)?;
        let st = SafeTensors::deserialize(bytes).map_err(|e| bad(path, e.to_string()))?;
        let (_, header) =
            SafeTensors::read_metadata(bytes).map_err(|e| bad(path, e.to_string()))?;
        let meta = header.metadata().clone().unwrap_or_default();
        match meta.get(WEIGHTS).map(String::as_str) {
            Some("last") => {}
            other => {
                return Err(bad(
                    path,
                    format!(
                        "metadata `{WEIGHTS}` = {other:?}, expected \"last\": this is a model file, not a training checkpoint (RUN/last.safetensors)"
                    ),
                ));
            }
        }
        let kind = optimizer_kind(&meta, path)?;
        let len = model.network.params().len();
        let (m, v) = if kind == OptimizerKind::Adam {
            (
                tensor_f32(&st, "adam.m", &[len], path)?,
                tensor_f32(&st, "adam.v", &[len], path)?,
            )
        } else {
            (Vec::new(), Vec::new())
        };
        let best = match meta.get("best") {
            Some(_) => {
                let mark: BestMark = meta_json(&meta, "best", path)?;
                Some(Best {
                    loss: mark.loss,
                    step: mark.step,
                    epoch: mark.epoch,
                    params: read_params(&st, &model.network, BEST_PREFIX, path)?,
                })
            }
            None => None,
        };
        let plateau: Option<PlateauMark> = match meta.get(PLATEAU) {
            Some(_) => Some(meta_json(&meta, PLATEAU, path)?),
            None => None,
        };
        let state = TrainState {
            optimizer: OptimizerState {
                kind,
                step: meta_parse(&meta, "step", path)?,
                m,
                v,
            },
            position: meta_json(&meta, "position", path)?,
            wall_ms: meta_parse(&meta, "wall_ms", path)?,
            best,
            curve_rows: meta_parse(&meta, "curve_rows", path)?,
            plateau,
        };
        Ok(Self { model, state })
    }
}
