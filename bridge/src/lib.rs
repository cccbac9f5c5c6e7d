//! The rosbags bridge: `rosbags.highlevel.AnyReader` in the CPython that
//! pyo3 embeds, driven by `bridge.py`, which hands each topic back as a few
//! numpy buffers (bytes) instead of one Python object per sample.
//!
//! It is `mtdata-ingest`'s reader of ROS1 `.bag`, ROS2 `.db3` and bag
//! folders, in a crate of its own so that only the programs that embed
//! Python depend on pyo3. A program calls [`install`] once at start-up;
//! from then on `mtdata_ingest::ros::read` and `inspect` use it. `setup`,
//! [`imports`] and [`fix_command`] are what `mtdata doctor` reports.
//!
//! The embedded interpreter is whichever libpython the dynamic loader finds
//! at run time, which need not be the `python3` on PATH that
//! `pip install rosbags` installed into (on machines with pyenv, the build
//! links against pyenv's libpython, but the loader then picks the system
//! one). So at start-up [`setup`] asks the `python3` on PATH (or
//! `$MTDATA_PYTHON`) for its site-packages and, when its major.minor version
//! matches the embedded one (extension modules are built per minor version),
//! adds them, and `$VIRTUAL_ENV`'s, to `sys.path` ahead of the system's.

use std::ffi::CString;
use std::path::Path;
use std::sync::OnceLock;

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyList};

use mtdata_ingest::error::{Error, Result};
use mtdata_ingest::ros::{
    BagData, BagRequest, ChannelSeen, ImageFrame, Images, JointStates, PythonReader, RawImage,
    Strings,
};

const BRIDGE: &str = include_str!("bridge.py");

/// The `python3` on PATH, as asked at start-up.
#[derive(Debug, Clone)]
pub struct HostPython {
    /// What was run (`python3` or `$MTDATA_PYTHON`).
    pub command: String,
    /// Its `sys.executable`.
    pub executable: String,
    /// Its (major, minor) version.
    pub version: (u32, u32),
    /// Its site-packages folders.
    pub site: Vec<String>,
}

/// What start-up found and did.
#[derive(Debug, Clone)]
pub struct Setup {
    /// `sys.version` of the embedded interpreter.
    pub version: String,
    /// Its (major, minor).
    pub version_info: (u32, u32),
    /// `sys.prefix`.
    pub prefix: String,
    /// The libpython mapped into this process (from /proc/self/maps).
    pub library: Option<String>,
    /// The python3 on PATH, if one ran.
    pub host: Option<HostPython>,
    /// Why the host's folders were not added, if they were not.
    pub host_note: Option<String>,
    /// Folders added to sys.path.
    pub added: Vec<String>,
    /// sys.path after set-up.
    pub sys_path: Vec<String>,
}

fn host_python() -> std::result::Result<HostPython, String> {
    let command = std::env::var("MTDATA_PYTHON").unwrap_or_else(|_| "python3".to_string());
    let script = "import sys, site\nprint(sys.version_info[0], sys.version_info[1])\nprint(sys.executable)\n\
        dirs = site.getsitepackages()\nif site.ENABLE_USER_SITE: dirs.append(site.getusersitepackages())\nprint('\\n'.join(dirs))\n";
    let output = std::process::Command::new(&command)
        .arg("-c")
        .arg(script)
        .output()
        .map_err(|e| format!("cannot run `{command}`: {e}"))?;
    if !output.status.success() {
        return Err(format!(
            "`{command}` failed: {}",
            String::from_utf8_lossy(&output.stderr).trim()
        ));
    }
    let text = String::from_utf8_lossy(&output.stdout);
    let mut lines = text.lines();
    let version = lines
        .next()
        .and_then(|l| {
            let mut it = l.split_whitespace().map(|x| x.parse::<u32>().ok());
            Some((it.next()??, it.next()??))
        })
        .ok_or_else(|| format!("`{command}` printed no version"))?;
    let executable = lines.next().unwrap_or_default().to_string();
    Ok(HostPython {
        command,
        executable,
        version,
        site: lines.map(str::to_string).collect(),
    })
}

fn mapped_libpython() -> Option<String> {
    let maps = std::fs::read_to_string("/proc/self/maps").ok()?;
    maps.lines()
        .filter_map(|l| l.split_whitespace().nth(5))
        .find(|p| p.contains("libpython"))
        .map(str::to_string)
}

/// The interpreter's version, (major, minor) and prefix.
fn interpreter(py: Python<'_>) -> PyResult<(String, (u32, u32), String)> {
    let sys = py.import("sys")?;
    let version: String = sys.getattr("version")?.extract()?;
    let vi = sys.getattr("version_info")?;
    let version_info: (u32, u32) = (
        vi.getattr("major")?.extract()?,
        vi.getattr("minor")?.extract()?,
    );
    let prefix: String = sys.getattr("prefix")?.extract()?;
    Ok((version, version_info, prefix))
}

/// Says that this process is a Python program that loaded mtdata as an
/// extension module: the bridge then uses the interpreter as it is, and
/// never adds folders to the host's `sys.path`. Call it before the first
/// bag is read (the `mtdata` Python package does, when it is imported).
pub fn hosted(py: Python<'_>) -> PyResult<()> {
    let (version, version_info, prefix) = interpreter(py)?;
    let sys_path: Vec<String> = py.import("sys")?.getattr("path")?.extract()?;
    let _ = SETUP.set(Ok(Setup {
        version,
        version_info,
        prefix,
        library: mapped_libpython(),
        host: None,
        host_note: Some("mtdata runs inside this Python: its own sys.path is used".into()),
        added: Vec::new(),
        sys_path,
    }));
    Ok(())
}

fn init(py: Python<'_>) -> PyResult<Setup> {
    // numpy's OpenBLAS starts a thread per core when it loads, and they spin
    // for a while beside the reader although the bridge does no linear
    // algebra. This process is mtdata's own, so one thread is set unless
    // the user chose.
    py.import("os")?
        .getattr("environ")?
        .call_method1("setdefault", ("OPENBLAS_NUM_THREADS", "1"))?;
    let sys = py.import("sys")?;
    let (version, version_info, prefix) = interpreter(py)?;
    let before: Vec<String> = sys.getattr("path")?.extract()?;
    let mut candidates = Vec::new();
    if let Ok(venv) = std::env::var("VIRTUAL_ENV") {
        candidates.push(format!(
            "{venv}/lib/python{}.{}/site-packages",
            version_info.0, version_info.1
        ));
    }
    let (host, host_note) = match host_python() {
        Ok(h) if h.version == version_info => {
            candidates.extend(h.site.iter().cloned());
            (Some(h), None)
        }
        Ok(h) => {
            let note = format!(
                "{} is Python {}.{} but mtdata embeds {}.{}; its packages cannot load here",
                h.executable, h.version.0, h.version.1, version_info.0, version_info.1
            );
            (Some(h), Some(note))
        }
        Err(e) => (None, Some(e)),
    };
    let site = py.import("site")?;
    let mut added = Vec::new();
    for dir in candidates {
        if Path::new(&dir).is_dir() && !before.contains(&dir) && !added.contains(&dir) {
            // addsitedir also runs the folder's .pth files (editable installs).
            site.call_method1("addsitedir", (dir.as_str(),))?;
            added.push(dir);
        }
    }
    // addsitedir appends; put the new entries (and what their .pth files
    // added) before the system's site folders, so that the user's packages win.
    let after: Vec<String> = sys.getattr("path")?.extract()?;
    let new: Vec<String> = after
        .iter()
        .filter(|p| !before.contains(p))
        .cloned()
        .collect();
    let at = before
        .iter()
        .position(|p| p.ends_with("-packages"))
        .unwrap_or(before.len());
    let mut path: Vec<String> = before[..at].to_vec();
    path.extend(new);
    path.extend(before[at..].iter().cloned());
    sys.setattr("path", PyList::new(py, &path)?)?;
    Ok(Setup {
        version,
        version_info,
        prefix,
        library: mapped_libpython(),
        host,
        host_note,
        added,
        sys_path: path,
    })
}

static SETUP: OnceLock<std::result::Result<Setup, String>> = OnceLock::new();

/// Starts the embedded interpreter once and extends its sys.path (see the module docs).
pub fn setup() -> std::result::Result<&'static Setup, String> {
    SETUP
        .get_or_init(|| {
            Python::initialize();
            Python::attach(|py| init(py).map_err(|e| one_line(&e.to_string())))
        })
        .as_ref()
        .map_err(Clone::clone)
}

fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The command that makes rosbags importable for this embedded interpreter.
pub fn fix_command(setup: &Setup) -> String {
    let (major, minor) = setup.version_info;
    // An active virtual environment of the embedded Python's version is
    // where the user installs: its own pip, not that of the Python it was
    // made from (a venv's python3 resolves to pyenv's or the system's).
    if let Ok(venv) = std::env::var("VIRTUAL_ENV") {
        let venv = Path::new(&venv);
        if venv.join(format!("lib/python{major}.{minor}")).is_dir() {
            return format!(
                "{} -m pip install rosbags",
                venv.join("bin/python").display()
            );
        }
    }
    match &setup.host {
        Some(h) if h.version == setup.version_info => {
            format!("{} -m pip install rosbags", h.executable)
        }
        _ => format!(
            "python{major}.{minor} -m venv ~/.mtdata-venv && ~/.mtdata-venv/bin/pip install rosbags && export VIRTUAL_ENV=~/.mtdata-venv"
        ),
    }
}

/// Whether rosbags (and numpy) import: their versions and where from.
#[derive(Debug, Clone)]
pub struct Imports {
    /// rosbags version and location, or the import error.
    pub rosbags: std::result::Result<(String, String), String>,
    /// numpy version, or the import error.
    pub numpy: std::result::Result<String, String>,
}

/// Tries to import rosbags and numpy in the embedded interpreter.
pub fn imports() -> std::result::Result<Imports, String> {
    setup()?;
    Ok(Python::attach(|py| {
        let rosbags = (|| -> PyResult<(String, String)> {
            py.import("rosbags.highlevel")?;
            let metadata = py.import("importlib.metadata")?;
            let version: String = metadata.call_method1("version", ("rosbags",))?.extract()?;
            let module = py.import("rosbags")?;
            let location: Vec<String> = module.getattr("__path__")?.extract().unwrap_or_default();
            Ok((version, location.join(", ")))
        })()
        .map_err(|e| one_line(&e.to_string()));
        let numpy =
            (|| -> PyResult<String> { py.import("numpy")?.getattr("__version__")?.extract() })()
                .map_err(|e| one_line(&e.to_string()));
        Imports { rosbags, numpy }
    }))
}

/// Set-up plus a working rosbags, or the error that says how to get one.
fn ready() -> Result<()> {
    let setup = setup().map_err(|problem| Error::Python {
        problem: format!("the embedded Python does not start: {problem}"),
        fix: "reinstall Python's shared library (libpython)".into(),
    })?;
    let imports = imports().map_err(|problem| Error::Python {
        problem,
        fix: fix_command(setup),
    })?;
    let missing = imports
        .rosbags
        .err()
        .or_else(|| imports.numpy.err().map(|e| format!("numpy: {e}")));
    match missing {
        None => Ok(()),
        Some(e) => Err(Error::Python {
            problem: format!(
                "the embedded Python {}.{} ({}) cannot import rosbags ({e})",
                setup.version_info.0,
                setup.version_info.1,
                setup.library.as_deref().unwrap_or(&setup.prefix)
            ),
            fix: fix_command(setup),
        }),
    }
}

fn bridge(py: Python<'_>) -> PyResult<Bound<'_, PyModule>> {
    let code =
        CString::new(BRIDGE).map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    PyModule::from_code(py, &code, c"mtdata_bridge.py", c"mtdata_bridge")
}

/// A Python exception as a one-line error naming the file (and topic).
fn translate(py: Python<'_>, err: PyErr, path: &Path, bridge: &Bound<'_, PyModule>) -> Error {
    let value = err.value(py);
    if let Ok(class) = bridge.getattr("MtdataError")
        && err.is_instance(py, &class)
    {
        let topic: Option<String> = value
            .getattr("topic")
            .and_then(|t| t.extract())
            .ok()
            .flatten();
        let message: String = value
            .getattr("message")
            .and_then(|m| m.extract())
            .unwrap_or_else(|_| value.to_string());
        return match topic {
            Some(topic) => Error::RosTopic {
                path: path.to_path_buf(),
                topic,
                problem: one_line(&message),
            },
            None => Error::Bag {
                path: path.to_path_buf(),
                problem: one_line(&message),
            },
        };
    }
    let kind = err
        .get_type(py)
        .name()
        .map_or_else(|_| "error".to_string(), |n| n.to_string());
    // rosbags quotes whole message definitions in its errors: keep the start.
    let mut text = one_line(&value.to_string());
    if let Some((cut, _)) = text.char_indices().nth(MAX_ERROR_CHARS) {
        text.truncate(cut);
        text.push_str("...");
    }
    let hint = match path.extension() {
        Some(e) if e == "mcap" => "; the native reader (setting `reader=native`) may read it",
        _ if path.is_dir() => {
            "; if its storage is MCAP, the native reader (setting `reader=native`) may read it"
        }
        _ => "",
    };
    Error::Bag {
        path: path.to_path_buf(),
        problem: format!("rosbags cannot read it ({kind}: {text}){hint}"),
    }
}

/// How much of a rosbags error message is kept.
const MAX_ERROR_CHARS: usize = 200;

fn buffer<'py>(item: &Bound<'py, PyAny>, key: &str) -> PyResult<Bound<'py, PyBytes>> {
    Ok(item.get_item(key)?.cast_into::<PyBytes>()?)
}

fn i64s(bytes: &[u8]) -> Vec<i64> {
    bytes
        .chunks_exact(8)
        .map(|c| i64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
        .collect()
}

fn convert(py: Python<'_>, out: &Bound<'_, PyAny>) -> PyResult<BagData> {
    let reader: String = out.get_item("reader")?.extract()?;
    let mut data = BagData {
        reader,
        ..BagData::default()
    };
    for item in out.get_item("joints")?.try_iter()? {
        let item = item?;
        let topic: String = item.get_item("topic")?.extract()?;
        let mut j = JointStates::new(&topic);
        j.header_ns = i64s(buffer(&item, "header_ns")?.as_bytes());
        j.log_ns = i64s(buffer(&item, "log_ns")?.as_bytes());
        j.name_sets = item.get_item("name_sets")?.extract()?;
        j.name_set = buffer(&item, "name_set")?
            .as_bytes()
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        j.positions = buffer(&item, "positions")?
            .as_bytes()
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
            .collect();
        data.joints.push(j);
    }
    for item in out.get_item("strings")?.try_iter()? {
        let item = item?;
        data.strings.push(Strings {
            topic: item.get_item("topic")?.extract()?,
            log_ns: i64s(buffer(&item, "log_ns")?.as_bytes()),
            texts: item.get_item("texts")?.extract()?,
        });
    }
    for item in out.get_item("images")?.try_iter()? {
        let item = item?;
        let topic: String = item.get_item("topic")?.extract()?;
        let mut images = Images::new(&topic);
        images.header_ns = i64s(buffer(&item, "header_ns")?.as_bytes());
        images.log_ns = i64s(buffer(&item, "log_ns")?.as_bytes());
        for frame in item.get_item("frames")?.try_iter()? {
            let frame = frame?;
            let raw = match frame.get_item("width")?.extract::<Option<u32>>()? {
                Some(width) => Some(RawImage {
                    width,
                    height: frame.get_item("height")?.extract()?,
                    encoding: frame.get_item("encoding")?.extract()?,
                    step: frame.get_item("step")?.extract()?,
                }),
                None => None,
            };
            images.frames.push(ImageFrame {
                raw,
                format: frame.get_item("format")?.extract()?,
                data: buffer(&frame, "data")?.as_bytes().to_vec(),
            });
        }
        data.images.push(images);
    }
    let _ = py;
    Ok(data)
}

/// The bridge as `mtdata-ingest`'s Python reader.
struct Rosbags;

/// Makes `mtdata_ingest::ros::read` and `inspect` read through this bridge
/// wherever they need Python. Cheap and idempotent: the interpreter starts
/// at the first bag that needs it, not here.
pub fn install() {
    mtdata_ingest::ros::install_python_reader(&Rosbags);
}

impl PythonReader for Rosbags {
    /// Reads the requested topics with rosbags' AnyReader.
    fn read(&self, path: &Path, request: &BagRequest) -> Result<BagData> {
        ready()?;
        Python::attach(|py| {
            let bridge = bridge(py).map_err(|e| internal(py, e))?;
            let out = bridge
                .call_method1(
                    "read",
                    (
                        path.to_string_lossy().into_owned(),
                        request.joint_topics.clone(),
                        request.string_topics.clone(),
                        request.image_topics.clone(),
                    ),
                )
                .map_err(|e| translate(py, e, path, &bridge))?;
            convert(py, &out).map_err(|e| internal(py, e))
        })
    }

    /// What every connection of a bag holds, read with rosbags' AnyReader.
    fn inspect(&self, path: &Path) -> Result<Vec<ChannelSeen>> {
        ready()?;
        Python::attach(|py| {
            let bridge = bridge(py).map_err(|e| internal(py, e))?;
            let rows = bridge
                .call_method1("inspect", (path.to_string_lossy().into_owned(),))
                .map_err(|e| translate(py, e, path, &bridge))?;
            let mut seen = Vec::new();
            for row in rows.try_iter().map_err(|e| internal(py, e))? {
                let row = (|| -> PyResult<ChannelSeen> {
                    let row = row?;
                    Ok(ChannelSeen {
                        topic: row.get_item("topic")?.extract()?,
                        msgtype: row.get_item("msgtype")?.extract()?,
                        log_ns: i64s(buffer(&row, "log_ns")?.as_bytes()),
                        joint_names: row.get_item("joint_names")?.extract()?,
                    })
                })()
                .map_err(|e| internal(py, e))?;
                seen.push(row);
            }
            Ok(seen)
        })
    }
}

fn internal(py: Python<'_>, err: PyErr) -> Error {
    let kind = err
        .get_type(py)
        .name()
        .map_or_else(|_| "error".to_string(), |n| n.to_string());
    Error::Python {
        problem: format!(
            "the rosbags bridge failed ({kind}: {})",
            one_line(&err.value(py).to_string())
        ),
        fix: "run `mtdata doctor` and report this with its output".into(),
    }
}
