//! `mtdata.ingest`, `mtdata.read_session`, `mtdata.read_dataset` and
//! `mtdata.inspect`: the CLI's `ingest` and `inspect`, as calls.

use std::ops::ControlFlow;
use std::path::PathBuf;

use mtdata_align::OnGap;
use mtdata_dataset::assembly::InputSummary;
use mtdata_dataset::dataset::Dataset;
use mtdata_dataset::pipeline::{IngestSettings, ingest as run_ingest};
use mtdata_ingest::ros::{ReaderChoice, StampSource};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{not_one_of, to_py};
use crate::table::PyTable;

/// Builds the library's settings from the keyword arguments.
#[allow(clippy::too_many_arguments)]
fn settings(
    layout: Option<String>,
    command: Option<String>,
    manifest: Option<PathBuf>,
    rate_hz: Option<f64>,
    on_gap: &str,
    lenient: bool,
    vocab: Option<PathBuf>,
    encoder: Option<String>,
    strict_words: bool,
    reader: &str,
    stamp: &str,
    embed_images: bool,
    split: Option<String>,
) -> PyResult<IngestSettings> {
    if command.is_some() && manifest.is_some() {
        return Err(crate::errors::SettingsError::new_err(
            "give command or manifest, not both",
        ));
    }
    Ok(IngestSettings {
        split,
        layout,
        rate_hz,
        on_gap: match on_gap {
            "split" => OnGap::Split,
            "error" => OnGap::Error,
            other => return Err(not_one_of("on_gap", other, &["split", "error"])),
        },
        lenient,
        command,
        manifest,
        vocab,
        encoder: encoder.unwrap_or_else(|| "table3".into()),
        strict_words,
        reader: match reader {
            "auto" => ReaderChoice::Auto,
            "native" => ReaderChoice::Native,
            "python" => ReaderChoice::Python,
            other => return Err(not_one_of("reader", other, &["auto", "native", "python"])),
        },
        stamp: match stamp {
            "header" => StampSource::Header,
            "log" => StampSource::Log,
            other => return Err(not_one_of("stamp", other, &["header", "log"])),
        },
        embed_images,
    })
}

/// Runs the pipeline without the GIL, checking for Ctrl-C between inputs.
fn run(py: Python<'_>, inputs: Vec<PathBuf>, settings: IngestSettings) -> PyResult<PyTable> {
    let mut interrupt: Option<PyErr> = None;
    let result = py.detach(|| {
        run_ingest(
            &inputs,
            &settings,
            &mut |_| match Python::attach(|py| py.check_signals()) {
                Ok(()) => ControlFlow::Continue(()),
                Err(e) => {
                    interrupt = Some(e);
                    ControlFlow::Break(())
                }
            },
        )
    });
    match (result, interrupt) {
        (Ok(ingested), _) => {
            warn_splits(py, &ingested.summaries)?;
            let mut read: Vec<PathBuf> = inputs.clone();
            read.extend(settings.files_read().into_iter().map(PathBuf::from));
            Ok(PyTable::new(ingested.dataset, read))
        }
        (Err(_), Some(interrupt)) => Err(interrupt),
        (Err(e), None) => Err(to_py(e)),
    }
}

/// A UserWarning per input that was split at gaps or lost a short part, as
/// the CLI prints them: nothing about the recording changes silently.
fn warn_splits(py: Python<'_>, summaries: &[InputSummary]) -> PyResult<()> {
    let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
    for s in summaries {
        if s.gaps.is_empty() && s.dropped_parts.is_empty() {
            continue;
        }
        let mut parts: Vec<String> = s
            .gaps
            .iter()
            .map(|g| {
                format!(
                    "gap in {} at {:.3} s into the recording: {:.3} s ({})",
                    g.stream, g.after_session_s, g.duration_s, g.cause
                )
            })
            .collect();
        parts.extend(s.dropped_parts.iter().map(|d| {
            format!(
                "dropped a part of {} steps from {:.3} to {:.3} s (shorter than 2 steps)",
                d.steps, d.start_session_s, d.end_session_s
            )
        }));
        let message = format!(
            "{}: {} kept; {}",
            s.input.display(),
            mtdata_output::message::plural(s.sequences.len(), "sequence", "sequences"),
            mtdata_output::message::list(&parts, mtdata_output::message::LIST_MAX)
        );
        let message = std::ffi::CString::new(message.replace('\0', " "))
            .unwrap_or_else(|_| c"an input was split at gaps".to_owned());
        PyErr::warn(py, category.as_any(), &message, 2)?;
    }
    Ok(())
}

/// Recordings to one dataset table, as `mtdata ingest` makes it.
///
/// `paths` are iCub yarpdatadumper session folders and ROS recordings (a
/// ROS1 .bag, a ROS2 bag folder, a .db3 or a .mcap), in any mix. Each gives
/// one sequence, split at gaps unless `on_gap="error"`. The keywords are
/// the CLI's flags; see `mtdata ingest --help`.
#[pyfunction]
#[pyo3(signature = (paths, *, layout = None, command = None, manifest = None,
    rate_hz = None, on_gap = "split", lenient = false, vocab = None, encoder = None,
    strict_words = false, reader = "auto", stamp = "header", embed_images = false, split = None))]
#[allow(clippy::too_many_arguments)]
pub fn ingest(
    py: Python<'_>,
    paths: Bound<'_, PyAny>,
    layout: Option<String>,
    command: Option<String>,
    manifest: Option<PathBuf>,
    rate_hz: Option<f64>,
    on_gap: &str,
    lenient: bool,
    vocab: Option<PathBuf>,
    encoder: Option<String>,
    strict_words: bool,
    reader: &str,
    stamp: &str,
    embed_images: bool,
    split: Option<String>,
) -> PyResult<PyTable> {
    // One path or a list of them.
    let inputs: Vec<PathBuf> = match paths.extract::<PathBuf>() {
        Ok(one) => vec![one],
        Err(_) => paths.extract()?,
    };
    let settings = settings(
        layout,
        command,
        manifest,
        rate_hz,
        on_gap,
        lenient,
        vocab,
        encoder,
        strict_words,
        reader,
        stamp,
        embed_images,
        split,
    )?;
    run(py, inputs, settings)
}

/// One recording in, its sequences out: the per-file reader that a Ray or
/// Spark data source calls. Same keywords as `ingest`.
#[pyfunction]
#[pyo3(signature = (path, *, layout = None, command = None, manifest = None,
    rate_hz = None, on_gap = "split", lenient = false, vocab = None, encoder = None,
    strict_words = false, reader = "auto", stamp = "header", embed_images = false, split = None))]
#[allow(clippy::too_many_arguments)]
pub fn read_session(
    py: Python<'_>,
    path: PathBuf,
    layout: Option<String>,
    command: Option<String>,
    manifest: Option<PathBuf>,
    rate_hz: Option<f64>,
    on_gap: &str,
    lenient: bool,
    vocab: Option<PathBuf>,
    encoder: Option<String>,
    strict_words: bool,
    reader: &str,
    stamp: &str,
    embed_images: bool,
    split: Option<String>,
) -> PyResult<PyTable> {
    let settings = settings(
        layout,
        command,
        manifest,
        rate_hz,
        on_gap,
        lenient,
        vocab,
        encoder,
        strict_words,
        reader,
        stamp,
        embed_images,
        split,
    )?;
    run(py, vec![path], settings)
}

/// A dataset file (written by `mtdata ingest`, `Table.write` or any
/// Parquet writer with the same columns) as a table; or a folder of them,
/// such as Ray's `write_parquet` leaves, read as one dataset.
#[pyfunction]
pub fn read_dataset(py: Python<'_>, path: PathBuf) -> PyResult<PyTable> {
    if path.is_dir() {
        let dataset = py.detach(|| Dataset::read(&path)).map_err(to_py)?;
        return Ok(PyTable::new(dataset, vec![path]));
    }
    let dataset = py.detach(|| Dataset::read(&path)).map_err(to_py)?;
    Ok(PyTable::of_file(dataset, path))
}

/// What `mtdata inspect --json` prints, as a dict: a dataset's sequences
/// and channels, a session's ports, or a bag's topics.
#[pyfunction]
#[pyo3(signature = (path, *, lenient = false, max_gap_s = 0.5))]
pub fn inspect<'py>(
    py: Python<'py>,
    path: PathBuf,
    lenient: bool,
    max_gap_s: f64,
) -> PyResult<Bound<'py, PyDict>> {
    use mtdata_dataset::inspect::{InspectOptions, inspect as run_inspect};
    let options = InspectOptions {
        parse: mtdata_ingest::yarp::ParseOptions {
            lenient,
            ..Default::default()
        },
        max_gap_s,
        reader: ReaderChoice::Auto,
    };
    let json = py.detach(|| run_inspect(&path, &options).map(|found| found.to_json(&path)));
    let json = json.map_err(to_py)?;
    py.import("json")?
        .call_method1("loads", (json.to_string(),))?
        .cast_into::<PyDict>()
        .map_err(Into::into)
}
