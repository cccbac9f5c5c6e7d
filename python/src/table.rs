//! `mtdata.Table`: a dataset in memory, handed to Arrow readers through the
//! Arrow PyCapsule stream interface (`__arrow_c_stream__`) without a copy.
//!
//! The table keeps the [`Dataset`] (what `.write` writes, byte for byte as
//! `mtdata ingest`) and builds its polars frame once, on the first export.
//! Every export then hands out the same column buffers: pyarrow, polars and
//! DuckDB read them where they are.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use mtdata_dataset::dataset::Dataset;
use numpy::{IntoPyArray, PyArray2};
use polars::prelude::{CompatLevel, DataFrame, SchemaExt};
use polars_arrow::array::StructArray;
use polars_arrow::datatypes::{ArrowDataType, Field};
use polars_arrow::ffi::export_iterator;
use pyo3::prelude::*;
use pyo3::types::{PyCapsule, PyDict};

use crate::errors::{DatasetError, refused, to_py};

/// A dataset: one row per aligned step, columns `sequence`, `step`,
/// `stamp_ns`, `time_s`, `command`, then one float column per channel.
///
/// Pass it to `pyarrow.table(t)`, `polars.DataFrame(t)` or DuckDB as it is:
/// it implements `__arrow_c_stream__`, and the columns are not copied.
#[pyclass(frozen, module = "mtdata", name = "Table")]
pub struct PyTable {
    dataset: Dataset,
    /// What it was read from: `write` may not replace any of it.
    inputs: Vec<PathBuf>,
    frame: OnceLock<DataFrame>,
    /// The dataset file that holds exactly this table: the one it was read
    /// from, or the first it was written to.
    file: OnceLock<PathBuf>,
}

impl PyTable {
    /// Wraps a dataset read from `inputs`.
    pub fn new(dataset: Dataset, inputs: Vec<PathBuf>) -> PyTable {
        PyTable {
            dataset,
            inputs,
            frame: OnceLock::new(),
            file: OnceLock::new(),
        }
    }

    /// Wraps a dataset read from the dataset file `path`.
    pub fn of_file(dataset: Dataset, path: PathBuf) -> PyTable {
        let table = PyTable::new(dataset, vec![path.clone()]);
        let _ = table.file.set(path);
        table
    }

    /// The dataset.
    pub fn dataset(&self) -> &Dataset {
        &self.dataset
    }

    /// The dataset file that holds exactly this table, if there is one.
    pub fn file(&self) -> Option<&Path> {
        self.file.get().map(PathBuf::as_path)
    }

    /// What names this table in messages: its file, else its first input.
    pub fn label(&self) -> PathBuf {
        self.file()
            .or(self.inputs.first().map(PathBuf::as_path))
            .map_or_else(|| PathBuf::from("<table>"), Path::to_path_buf)
    }

    fn frame(&self) -> PyResult<&DataFrame> {
        if let Some(frame) = self.frame.get() {
            return Ok(frame);
        }
        let frame = self
            .dataset
            .to_frame()
            .map_err(|e| DatasetError::new_err(e.to_string()))?;
        Ok(self.frame.get_or_init(|| frame))
    }

    fn rows(&self) -> usize {
        self.dataset.sequences.iter().map(|s| s.len()).sum()
    }
}

#[pymethods]
impl PyTable {
    /// The Arrow PyCapsule stream interface: one stream of record batches
    /// over this table's buffers. `requested_schema` is ignored (allowed by
    /// the protocol): the table's own schema is given.
    #[pyo3(signature = (requested_schema = None))]
    fn __arrow_c_stream__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyCapsule>> {
        let _ = requested_schema;
        let frame = self.frame()?;
        let compat = CompatLevel::newest();
        let dtype =
            ArrowDataType::Struct(frame.schema().to_arrow(compat).into_iter_values().collect());
        // The `mtdata.*` footer travels as the schema's metadata, so a
        // writer such as Ray's write_parquet keeps it in its files.
        let metadata = self
            .dataset
            .meta
            .to_pairs()
            .into_iter()
            .map(|(k, v)| (k.into(), v.into()))
            .collect();
        let field = Field::new("".into(), dtype.clone(), false).with_metadata(metadata);
        // The batches share the frame's buffers (reference-counted).
        let batches: Vec<_> = frame.iter_chunks(compat, false).collect();
        let arrays = batches.into_iter().map(move |batch| {
            let len = batch.height();
            Ok(StructArray::new(dtype.clone(), len, batch.into_arrays(), None).boxed())
        });
        let stream = export_iterator(Box::new(arrays), field);
        PyCapsule::new_with_value(py, stream, c"arrow_array_stream")
    }

    /// Rows (aligned steps) in all sequences.
    fn __len__(&self) -> usize {
        self.rows()
    }

    /// Rows (aligned steps) in all sequences.
    #[getter]
    fn num_rows(&self) -> usize {
        self.rows()
    }

    /// Columns: the five fixed ones, `split` where sequences have one, one
    /// per channel, and two per image group (three with embedded images).
    #[getter]
    fn num_columns(&self) -> usize {
        self.dataset.column_count()
    }

    /// The column names, in file order.
    #[getter]
    fn column_names(&self) -> Vec<String> {
        self.dataset.column_names()
    }

    /// The sequence ids, in file order.
    #[getter]
    fn sequences(&self) -> Vec<String> {
        self.dataset
            .sequences
            .iter()
            .map(|s| s.id.clone())
            .collect()
    }

    /// What the file says about itself (the typed `mtdata.*` footer), as a
    /// dict: `version`, `layout_name`, `rate_hz`, `command_columns`,
    /// `sources`, ... Only the fields the dataset has are present.
    #[getter]
    fn metadata<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let text = self.dataset.meta.to_json().to_string();
        py.import("json")?
            .call_method1("loads", (text,))?
            .cast_into::<PyDict>()
            .map_err(Into::into)
    }

    /// Writes the table as a Parquet dataset: the same file `mtdata ingest`
    /// writes, atomically (a failure leaves no partial file), under the
    /// CLI's overwrite policy: an existing Parquet file is replaced only with
    /// `force=True`, and never a file of another kind or one it was read from.
    #[pyo3(signature = (path, *, force = false))]
    fn write(&self, py: Python<'_>, path: PathBuf, force: bool) -> PyResult<()> {
        let inputs: Vec<&Path> = self.inputs.iter().map(PathBuf::as_path).collect();
        let target = mtdata_output::Target::file_of_kind(&path, b"PAR1")
            .check(&inputs, force)
            .map_err(refused)?;
        py.detach(|| self.dataset.write(target.path()))
            .map_err(to_py)?;
        let _ = self.file.set(target.path().to_path_buf());
        Ok(())
    }

    /// One sequence's channel values as a float64 array of shape (steps,
    /// channels), in `column_names` order after the five fixed columns:
    /// what `Run.predict` takes.
    fn values<'py>(&self, py: Python<'py>, sequence: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let Some(seq) = self.dataset.sequences.iter().find(|s| s.id == sequence) else {
            return Err(crate::errors::SettingsError::new_err(format!(
                "no sequence `{sequence}` in this table; it has {}",
                self.sequences().join(", ")
            )));
        };
        let shape = (seq.len(), self.dataset.channels.len());
        let array = numpy::ndarray::Array2::from_shape_vec(shape, seq.values.clone())
            .map_err(|e| DatasetError::new_err(e.to_string()))?;
        Ok(array.into_pyarray(py))
    }

    fn __repr__(&self) -> String {
        let meta = &self.dataset.meta;
        let sequences = self.dataset.sequences.len();
        let mut text = format!(
            "mtdata.Table: {} rows x {} columns, {sequences} sequence{}",
            self.rows(),
            self.num_columns(),
            if sequences == 1 { "" } else { "s" }
        );
        if let Some(rate_hz) = meta.rate_hz {
            text.push_str(&format!(" at {rate_hz} Hz"));
        }
        if let Some(layout) = &meta.layout_name {
            text.push_str(&format!(", layout {layout}"));
        }
        let names = self.column_names();
        let shown = names.len().min(8);
        text.push_str(&format!("\ncolumns: {}", names[..shown].join(", ")));
        if names.len() > shown {
            text.push_str(&format!(", ... ({} more)", names.len() - shown));
        }
        for seq in self.dataset.sequences.iter().take(5) {
            text.push_str(&format!(
                "\n  {}: {} steps, {:.2} s{}",
                seq.id,
                seq.len(),
                seq.duration_s(),
                seq.command
                    .as_deref()
                    .map(|c| format!(", \"{c}\""))
                    .unwrap_or_default()
            ));
        }
        if sequences > 5 {
            text.push_str(&format!("\n  ... ({} more)", sequences - 5));
        }
        text
    }
}
