//! `mtdata.synth_case1`, `mtdata.synth_icub`, `mtdata.export_lerobot` and
//! `mtdata.import_lerobot`: the CLI's `synth`, `export` and `import`.

use std::path::PathBuf;

use mtdata_lerobot::{ActionSpec, ExportOptions};
use mtdata_synth::icub::{Format, SynthOptions, plan, write_sessions};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{DatasetError, InputError, OutputError, keywords, not_one_of, to_py};
use crate::table::PyTable;

/// The paper's Case 1 data (two sequences of 6 channels), as a table:
/// what `mtdata synth case1` writes.
#[pyfunction]
pub fn synth_case1() -> PyTable {
    PyTable::new(mtdata_run::learn::case1_dataset(), Vec::new())
}

/// Writes synthetic iCub demonstrations under `out`, as `mtdata synth
/// icub` does: one yarpdatadumper session folder per demonstration
/// (`format="yarp"`), or one ROS 2 `.mcap` (`"ros2-mcap"`) or ROS1 `.bag`
/// (`"ros1"`) each, with a `demos.csv` index. `verbs` and `objects` are
/// vocabulary words (default: all). Returns the recordings' paths.
#[pyfunction]
#[pyo3(signature = (out, *, verbs = None, objects = None, locations = 6, repeats = 1, seed = 0, vocab = None, format = "yarp", force = false, variation = 1.0))]
#[allow(clippy::too_many_arguments)]
pub fn synth_icub(
    py: Python<'_>,
    out: PathBuf,
    verbs: Option<Vec<String>>,
    objects: Option<Vec<String>>,
    locations: usize,
    repeats: usize,
    seed: u64,
    vocab: Option<PathBuf>,
    format: &str,
    force: bool,
    variation: f64,
) -> PyResult<Vec<PathBuf>> {
    let (format, ext) = match format {
        "yarp" => (Format::Yarp, ""),
        "ros2-mcap" => (Format::Ros2Mcap, ".mcap"),
        "ros1" => (Format::Ros1, ".bag"),
        other => return Err(not_one_of("format", other, &["yarp", "ros2-mcap", "ros1"])),
    };
    let given = vocab.is_some();
    let vocab =
        mtdata_vocab::Vocab::load_or_table3(vocab.as_deref()).map_err(|e| to_py(e.into()))?;
    let options = SynthOptions {
        verbs,
        objects,
        locations,
        repeats,
        seed,
        variation,
    };
    let demos = plan(&vocab, &options).map_err(to_py)?;
    py.detach(|| write_sessions(&out, &demos, format, false, force, given.then_some(&vocab)))
        .map_err(to_py)?;
    Ok(demos
        .iter()
        .map(|d| out.join(format!("{}{ext}", d.name)))
        .collect())
}

/// Exports a dataset (a table or a dataset path) as a LeRobot v3.0 dataset
/// in the folder `out`, as `mtdata export lerobot` does; returns what
/// `--json` prints. `action` is "next", "delta" or groups separated by
/// commas; `state` the groups of `observation.state` (default: every
/// non-command group); `task` "command" (the decoded command, the default)
/// or "transcript".
#[pyfunction]
#[pyo3(signature = (data, out, *, state = None, action = "next", robot_type = None, task = "command", fps = None, force = false))]
#[allow(clippy::too_many_arguments)]
pub fn export_lerobot<'py>(
    py: Python<'py>,
    data: &Bound<'py, PyAny>,
    out: PathBuf,
    state: Option<Vec<String>>,
    action: &str,
    robot_type: Option<String>,
    task: &str,
    fps: Option<f64>,
    force: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let task = match task {
        "command" => mtdata_lerobot::TaskSource::Command,
        "transcript" => mtdata_lerobot::TaskSource::Transcript,
        other => {
            return Err(crate::errors::not_one_of(
                "task",
                other,
                &["command", "transcript"],
            ));
        }
    };
    let (dataset, path) = crate::run::data(py, data)?;
    let options = ExportOptions {
        state_groups: state,
        action: ActionSpec::parse(action),
        robot_type,
        task,
        fps,
        force,
        ..ExportOptions::default()
    };
    let summary = py
        .detach(|| mtdata_lerobot::export(&dataset, &out, &options))
        .map_err(|e| {
            use mtdata_lerobot::Error as E;
            match e {
                E::Io { .. } | E::Output(_) | E::Parquet { .. } => {
                    OutputError::new_err(keywords(&e.to_string()))
                }
                e => DatasetError::new_err(keywords(&format!("{e}: {}", path.display()))),
            }
        })?;
    crate::run::dict(py, &summary.to_json())
}

/// A LeRobot v3.0 dataset folder as a table, as `mtdata import lerobot`
/// reads it; tasks are encoded with `vocab` (default: Table III).
#[pyfunction]
#[pyo3(signature = (path, *, vocab = None))]
pub fn import_lerobot(py: Python<'_>, path: PathBuf, vocab: Option<PathBuf>) -> PyResult<PyTable> {
    let vocab = vocab
        .as_deref()
        .map(mtdata_vocab::Vocab::load)
        .transpose()
        .map_err(|e| to_py(e.into()))?;
    let summary = py
        .detach(|| mtdata_lerobot::import(&path, vocab))
        .map_err(|e| InputError::new_err(keywords(&e.to_string())))?;
    Ok(PyTable::new(summary.dataset, vec![path]))
}
