//! `mtdata.Run` and `mtdata.train`: a run folder's weights as NumPy arrays,
//! and the CLI's train, eval, generate, recognize and activity as calls.
//! Each call runs the library (`mtdata_run`) with the GIL released.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use mtdata_dataset::dataset::Dataset;
use mtdata_learner::{Preset, Progress, RecognizeParams, StopReason, TrainOverlay, TrainParams};
use mtdata_run::analysis::recognition::{CandidateSet, Method};
use mtdata_run::analysis::source::Weights;
use mtdata_run::ops::Run as LibRun;
use mtdata_run::ops::activity::ActivityRequest;
use mtdata_run::ops::generate::Rollout;
use mtdata_run::ops::recognize::Recognize;
use mtdata_run::train::{Job, Start, Watch, resolve_checked, resumed_params, train as run_train};
use nalgebra::DMatrix;
use numpy::{IntoPyArray, PyArray2, PyArrayDyn, PyReadonlyArray2};
use pyo3::exceptions::{PyKeyboardInterrupt, PySystemExit};
use pyo3::prelude::*;
use pyo3::types::{PyCFunction, PyDict, PyString, PyTuple};

use crate::errors::{SettingsError, not_one_of, run_to_py, to_py};
use crate::table::PyTable;

/// A table, or the path of a dataset file or folder.
pub fn data(py: Python<'_>, data: &Bound<'_, PyAny>) -> PyResult<(Dataset, PathBuf)> {
    if let Ok(table) = data.cast::<PyTable>() {
        let table = table.get();
        return Ok((table.dataset().clone(), table.label()));
    }
    let path: PathBuf = data
        .extract()
        .map_err(|_| SettingsError::new_err("give a mtdata.Table or the path of a dataset file"))?;
    let dataset = py.detach(|| Dataset::read_any(&path)).map_err(to_py)?;
    Ok((dataset, path))
}

/// JSON from the library as a Python dict.
pub fn dict<'py>(py: Python<'py>, json: &serde_json::Value) -> PyResult<Bound<'py, PyDict>> {
    py.import("json")?
        .call_method1("loads", (json.to_string(),))?
        .cast_into::<PyDict>()
        .map_err(Into::into)
}

/// A trained run: a folder written by `mtdata train` (or `mtdata.train`),
/// with the weights chosen from it loaded.
#[pyclass(frozen, module = "mtdata", name = "Run")]
pub struct PyRun {
    run: LibRun,
}

#[pymethods]
impl PyRun {
    /// Loads the run in `dir`: its best weights by training loss
    /// (`model.safetensors`), or with `last=True` those training ended with.
    #[staticmethod]
    #[pyo3(signature = (dir, *, last = false))]
    fn load(py: Python<'_>, dir: PathBuf, last: bool) -> PyResult<PyRun> {
        let weights = if last { Weights::Last } else { Weights::Best };
        let run = py
            .detach(|| LibRun::open(&dir, weights))
            .map_err(run_to_py)?;
        Ok(PyRun { run })
    }

    /// The run folder.
    #[getter]
    fn dir(&self) -> PathBuf {
        self.run.dir.clone()
    }

    /// "mtrnn" or "mtgru".
    #[getter]
    fn kind(&self) -> &'static str {
        self.run.kind()
    }

    /// The mixing ratio it was trained at.
    #[getter]
    fn alpha(&self) -> f64 {
        self.run.model.alpha
    }

    /// Its channels, in input order.
    #[getter]
    fn channels(&self) -> Vec<String> {
        self.run.model.channels.clone()
    }

    /// Its training sequences, in the order of the rows of `slow_init`.
    #[getter]
    fn sequences(&self) -> Vec<String> {
        self.run.model.sequences.clone()
    }

    /// The weights as float32 arrays by name, as `model.safetensors` holds
    /// them (`fast.from_fast`, `fast.bias`, ..., `slow_init`).
    #[getter]
    fn model<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        for (name, shape, values) in self.run.model.weights() {
            let array = numpy::ndarray::ArrayD::from_shape_vec(shape, values)
                .map_err(|e| SettingsError::new_err(e.to_string()))?;
            let array: Bound<'py, PyArrayDyn<f32>> = array.into_pyarray(py);
            out.set_item(name, array)?;
        }
        Ok(out)
    }

    /// What `mtdata eval --json` prints: per-sequence RMSE at the trained
    /// alpha and in open loop, model and data units.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        table: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (dataset, path) = data(py, table)?;
        let json = py
            .detach(|| {
                self.run
                    .evaluate(&dataset, &path)
                    .map(|e| e.to_json(&self.run))
            })
            .map_err(run_to_py)?;
        dict(py, &json)
    }

    /// Writes the run's ONNX step model to `path`, as `mtdata export onnx`
    /// does (atomically; an existing file is replaced only with `force=True`);
    /// with `sequence=True` the whole-sequence model (`--sequence`).
    #[pyo3(signature = (path, *, sequence = false, force = false))]
    fn to_onnx(&self, py: Python<'_>, path: PathBuf, sequence: bool, force: bool) -> PyResult<()> {
        if path.exists() && !force {
            return Err(crate::errors::OutputError::new_err(format!(
                "{} already exists; pass force=True to replace it, or pick another name",
                path.display()
            )));
        }
        let bytes = py
            .detach(|| self.run.to_onnx(sequence))
            .map_err(run_to_py)?;
        mtdata_output::write_atomic(&path, &bytes).map_err(|e| {
            crate::errors::OutputError::new_err(format!("cannot write {}: {e}", path.display()))
        })
    }

    /// The predictions at the trained alpha as a table: what `mtdata eval
    /// --predictions` writes.
    fn predictions(&self, py: Python<'_>, table: &Bound<'_, PyAny>) -> PyResult<PyTable> {
        let (dataset, path) = data(py, table)?;
        let out = py
            .detach(|| {
                let eval = self.run.evaluate(&dataset, &path)?;
                Ok::<_, mtdata_run::Error>(eval.predictions(&self.run, &dataset, &path))
            })
            .map_err(run_to_py)?;
        Ok(PyTable::new(out, vec![path]))
    }

    /// Predictions for one sequence of frames, `array` of shape (steps,
    /// channels) in the run's channel order and data units. Row 0 of the
    /// result is the first frame, row t the prediction of frame t, as in
    /// `mtdata eval --predictions`. `sequence` names a training sequence
    /// whose learned slow state starts it (else 0); `alpha` defaults to the
    /// trained one (0 is open loop).
    #[pyo3(signature = (array, *, sequence = None, alpha = None))]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        array: PyReadonlyArray2<'py, f64>,
        sequence: Option<String>,
        alpha: Option<f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let view = array.as_array();
        let (rows, cols) = view.dim();
        if cols != self.run.model.channels.len() {
            return Err(SettingsError::new_err(format!(
                "the array has {cols} columns but the run has {} channels ({}); give one column per channel",
                self.run.model.channels.len(),
                self.run.model.channels.join(", ")
            )));
        }
        let values = DMatrix::from_fn(rows, cols, |r, c| view[(r, c)]);
        let out = py
            .detach(|| self.run.predict(values, sequence.as_deref(), alpha))
            .map_err(run_to_py)?;
        let rows_out: Vec<f64> = (0..out.nrows())
            .flat_map(|r| (0..out.ncols()).map(move |c| (r, c)))
            .map(|(r, c)| out[(r, c)])
            .collect();
        let array = numpy::ndarray::Array2::from_shape_vec((out.nrows(), out.ncols()), rows_out)
            .map_err(|e| SettingsError::new_err(e.to_string()))?;
        Ok(array.into_pyarray(py))
    }

    /// A closed-loop rollout from training sequence `sequence`'s learned
    /// slow state and first frame, as a table: what `mtdata generate`
    /// writes. `command` pins the command channels to that command's
    /// encoding; `dataset` defaults to the run's training dataset.
    #[pyo3(signature = (sequence, *, steps = None, alpha = 1.0, command = None, dataset = None))]
    fn generate(
        &self,
        py: Python<'_>,
        sequence: String,
        steps: Option<usize>,
        alpha: f64,
        command: Option<String>,
        dataset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyTable> {
        let (dataset, path) = match dataset {
            Some(d) => data(py, d)?,
            None => {
                let path = self.run.dataset_or_source(None).map_err(run_to_py)?;
                let dataset = py.detach(|| Dataset::read(&path)).map_err(to_py)?;
                (dataset, path)
            }
        };
        let rollout = Rollout {
            sequence,
            steps,
            alpha,
            command,
        };
        let out = py
            .detach(|| self.run.generate(&dataset, &path, &rollout))
            .map_err(run_to_py)?;
        Ok(PyTable::new(out, vec![path]))
    }

    /// Reads the command of each sequence of `table` back from the first
    /// `observed` fraction of its motion: what `mtdata recognize --json`
    /// prints. `method` is "candidates" (the default when the data has
    /// command channels), "nearest", "output" or "raw-nearest".
    #[pyo3(signature = (table, *, observed = 0.5, method = None, candidates = "train", iterations = 300, lr = 0.05, prior = 1.0))]
    #[allow(clippy::too_many_arguments)]
    fn recognize<'py>(
        &self,
        py: Python<'py>,
        table: &Bound<'py, PyAny>,
        observed: f64,
        method: Option<&str>,
        candidates: &str,
        iterations: usize,
        lr: f64,
        prior: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let names = [
            "candidates",
            "nearest",
            "output",
            "raw-nearest",
            "raw-per-slot",
        ];
        let method = match method {
            None => None,
            Some(m) => Some(
                Method::ALL
                    .into_iter()
                    .find(|x| x.as_str() == m)
                    .ok_or_else(|| not_one_of("method", m, &names))?,
            ),
        };
        let candidates = match candidates {
            "train" => CandidateSet::Train,
            "vocab" => CandidateSet::Vocab,
            "grid" => CandidateSet::Grid,
            other => return Err(not_one_of("candidates", other, &["train", "vocab", "grid"])),
        };
        let request = Recognize {
            method,
            candidates,
            params: RecognizeParams {
                observed,
                iterations,
                lr,
                hidden: Vec::new(),
                prior,
            },
        };
        let (dataset, path) = data(py, table)?;
        let json = py
            .detach(|| {
                self.run
                    .recognize(&dataset, &path, &request, &|| {})
                    .map(|r| r.to_json(&self.run))
            })
            .map_err(run_to_py)?;
        dict(py, &json)
    }

    /// The fast and slow context activations of `table`'s sequences and
    /// their principal components, as a table (`fast.i`, `slow.i`,
    /// `fast_pc.i`, `slow_pc.i`): what `mtdata activity` writes.
    #[pyo3(signature = (table, *, sequences = None, components = 3, alpha = None))]
    fn activity(
        &self,
        py: Python<'_>,
        table: &Bound<'_, PyAny>,
        sequences: Option<Vec<String>>,
        components: usize,
        alpha: Option<f64>,
    ) -> PyResult<PyTable> {
        let (dataset, path) = data(py, table)?;
        let request = ActivityRequest {
            sequences: sequences.unwrap_or_default(),
            components,
            alpha,
        };
        let out = py
            .detach(|| self.run.activity(&dataset, &path, &request))
            .map_err(run_to_py)?;
        Ok(PyTable::new(out.dataset, vec![path]))
    }

    /// `metrics.json` of the run, as a dict.
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let path = self.run.dir.join("metrics.json");
        let text = std::fs::read_to_string(&path).map_err(|e| {
            crate::errors::RunError::new_err(format!("cannot read {}: {e}", path.display()))
        })?;
        py.import("json")?
            .call_method1("loads", (text,))?
            .cast_into::<PyDict>()
            .map_err(Into::into)
    }

    fn __repr__(&self) -> String {
        let spec = self.run.model.network.spec();
        format!(
            "mtdata.Run: {} in {} (F {}, S {}, {} channels, {} training sequences, {} weights)",
            self.run.kind(),
            self.run.dir.display(),
            spec.sizes.fast,
            spec.sizes.slow,
            self.run.model.channels.len(),
            self.run.model.sequences.len(),
            match self.run.weights {
                Weights::Best => "best",
                Weights::Last => "last",
            }
        )
    }
}

/// Checks for Ctrl-C between GD steps (with the GIL taken for a moment,
/// at most every 50 ms) and asks the training to stop when it comes.
struct Signals<'a> {
    stop: &'a AtomicBool,
    checked: Instant,
    interrupt: Option<PyErr>,
}

impl Watch for Signals<'_> {
    fn step(&mut self, _progress: &Progress) {
        if self.checked.elapsed() < Duration::from_millis(50) {
            return;
        }
        self.checked = Instant::now();
        if let Err(e) = Python::attach(|py| py.check_signals()) {
            self.interrupt = Some(e);
            self.stop.store(true, Ordering::SeqCst);
        }
    }
}

/// SIGTERM and SIGHUP as requests to stop while `train` runs: Python's
/// default for them ends the process without saving. The handlers raise
/// SystemExit(128 + the signal) at the next check between GD steps, which
/// stops the training, saves it and re-raises. The previous handlers come
/// back afterwards. Off the main thread Python allows no handlers, and the
/// signals keep their defaults.
struct TermAsExit {
    previous: Vec<(i32, Py<PyAny>)>,
}

impl TermAsExit {
    const SIGNALS: [(&'static str, i32); 2] = [("SIGTERM", 15), ("SIGHUP", 1)];

    fn install(py: Python<'_>) -> TermAsExit {
        let mut previous = Vec::new();
        let Ok(signal) = py.import("signal") else {
            return TermAsExit { previous };
        };
        let Ok(handler) = PyCFunction::new_closure(
            py,
            Some(c"mtdata_stop"),
            None,
            |args: &Bound<'_, PyTuple>, _kwargs: Option<&Bound<'_, PyDict>>| -> PyResult<()> {
                let sig: i32 = args.get_item(0)?.extract()?;
                Err(PySystemExit::new_err(128 + sig))
            },
        ) else {
            return TermAsExit { previous };
        };
        for (name, number) in Self::SIGNALS {
            let Ok(num) = signal.getattr(name) else {
                continue;
            };
            if let Ok(old) = signal.call_method1("signal", (num, &handler)) {
                previous.push((number, old.unbind()));
            }
        }
        TermAsExit { previous }
    }

    fn restore(self, py: Python<'_>) {
        if let Ok(signal) = py.import("signal") {
            for (number, old) in self.previous {
                let _ = signal.call_method1("signal", (number, old));
            }
        }
    }
}

/// The settings keywords as the library's overlay (the keys of config.toml).
fn overlay(py: Python<'_>, settings: Option<&Bound<'_, PyDict>>) -> PyResult<TrainOverlay> {
    let Some(settings) = settings else {
        return Ok(TrainOverlay::default());
    };
    let text: Bound<'_, PyString> = py
        .import("json")?
        .call_method1("dumps", (settings,))?
        .cast_into()?;
    serde_json::from_str(text.to_str()?).map_err(|e| {
        SettingsError::new_err(format!(
            "training settings: {e}; the keywords are config.toml's keys (model, optimizer, lr, schedule, steps, fast, slow, ...)"
        ))
    })
}

/// Trains an MTRNN or MTGRU on a dataset into the run folder `out`, as
/// `mtdata train` does, and returns the run. `settings` are config.toml's
/// keys (`model="mtgru"`, `optimizer="adam"`, `lr=1e-3`, `schedule="batch"`,
/// `steps=2000`, `fast=40`, ...) over the `preset` ("case1": Table I;
/// "case2": Table IV). `data` is a dataset path or a table that is in a
/// file (read with `read_dataset`, or written with `Table.write`): the run
/// records its dataset's path.
///
/// The GIL is released while it trains. Ctrl-C stops it after the GD step
/// in progress, saves the run and raises KeyboardInterrupt; SIGTERM and
/// SIGHUP do the same and raise SystemExit(128 + the signal), on the main
/// thread. `train(data, out, resume=True)` continues it to the same bits.
#[pyfunction]
#[pyo3(signature = (data, out, *, resume = false, force = false, preset = "case1", config = None, checkpoint_every = 60.0, channels = None, **settings))]
#[allow(clippy::too_many_arguments)]
pub fn train(
    py: Python<'_>,
    data: &Bound<'_, PyAny>,
    out: PathBuf,
    resume: bool,
    force: bool,
    preset: &str,
    config: Option<PathBuf>,
    checkpoint_every: f64,
    channels: Option<Vec<String>>,
    settings: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyRun> {
    let path: PathBuf = if let Ok(table) = data.cast::<PyTable>() {
        table.get().file().map(Path::to_path_buf).ok_or_else(|| {
            SettingsError::new_err(
                "this table is in no file yet; write it with table.write(PATH) and train on that (the run records its dataset's path)",
            )
        })?
    } else {
        data.extract()
            .map_err(|_| SettingsError::new_err("give a mtdata.Table or a dataset path"))?
    };
    if !(checkpoint_every.is_finite() && checkpoint_every > 0.0) {
        return Err(SettingsError::new_err(format!(
            "checkpoint_every {checkpoint_every}: give a number of seconds > 0, e.g. 60 or 0.5"
        )));
    }
    let flags = overlay(py, settings)?;
    let channels = channels.unwrap_or_default();
    let params: TrainParams = if resume {
        if config.is_some() || preset != "case1" {
            return Err(SettingsError::new_err(
                "resume=True continues with the run's config.toml; give no preset or config",
            ));
        }
        resumed_params(&out, &flags).map_err(run_to_py)?
    } else {
        let preset = match preset {
            "case1" => Preset::Case1,
            "case2" => Preset::Case2,
            other => return Err(not_one_of("preset", other, &["case1", "case2"])),
        };
        let config = match &config {
            Some(p) => {
                let text = std::fs::read_to_string(p).map_err(|e| {
                    SettingsError::new_err(format!("cannot read {}: {e}", p.display()))
                })?;
                Some(
                    TrainOverlay::from_toml(&text)
                        .map_err(|e| SettingsError::new_err(format!("{e}: {}", p.display())))?,
                )
            }
            None => None,
        };
        resolve_checked(preset, config.as_ref(), &flags).map_err(run_to_py)?
    };
    let start = if resume {
        Start::Resume { run: &out }
    } else {
        Start::Fresh {
            out: &out,
            force,
            channels: &channels,
        }
    };
    let job = Job {
        dataset: &path,
        start,
        params,
        checkpoint_every: Duration::from_secs_f64(checkpoint_every),
    };
    let stop = AtomicBool::new(false);
    let mut signals = Signals {
        stop: &stop,
        checked: Instant::now(),
        interrupt: None,
    };
    let handlers = TermAsExit::install(py);
    let trained = py.detach(|| run_train(&job, &mut signals, &stop));
    handlers.restore(py);
    let trained = trained.map_err(run_to_py)?;
    if trained.stopped == StopReason::Interrupted {
        let steps = trained.state.optimizer.step;
        let message = format!(
            "interrupted after {steps} GD steps; the run is saved in {}; continue with mtdata.train({:?}, {:?}, resume=True)",
            out.display(),
            path.display().to_string(),
            out.display().to_string()
        );
        return Err(match signals.interrupt {
            Some(e) if e.is_instance_of::<PySystemExit>(py) => {
                // SystemExit carries the exit status; the message goes to stderr.
                let _ = py
                    .import("sys")
                    .and_then(|sys| sys.getattr("stderr"))
                    .and_then(|err| err.call_method1("write", (format!("{message}\n"),)));
                e
            }
            Some(e) if !e.is_instance_of::<PyKeyboardInterrupt>(py) => e,
            _ => PyKeyboardInterrupt::new_err(message),
        });
    }
    let run = py
        .detach(|| LibRun::open(&out, Weights::Best))
        .map_err(run_to_py)?;
    Ok(PyRun { run })
}
