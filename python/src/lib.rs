//! The `mtdata` Python package's compiled part, `mtdata._mtdata`: a thin
//! layer over the mtdata crates. Each function turns its arguments into the
//! library's settings, runs the library with the GIL released, and turns
//! its errors into `mtdata.Error` subclasses ([`errors`]). Tables cross to
//! Python as Arrow streams without a copy ([`table`]).
//!
//! The Python side (`python/mtdata/`) re-exports these names, and adds the
//! type stubs and the Ray reader.

pub mod errors;
pub mod ingest;
pub mod run;
pub mod table;
pub mod tools;
pub mod vocab;

use pyo3::prelude::*;

#[pymodule(name = "_mtdata")]
mod mtdata_ext {
    use pyo3::prelude::*;

    #[pymodule_export]
    use crate::errors::{
        DatasetError, Error, InputError, LayoutError, OutputError, RunError, SettingsError,
        VocabError,
    };
    #[pymodule_export]
    use crate::ingest::{ingest, inspect, read_dataset, read_session};
    #[pymodule_export]
    use crate::run::{PyRun, train};
    #[pymodule_export]
    use crate::table::PyTable;
    #[pymodule_export]
    use crate::tools::{export_lerobot, import_lerobot, synth_case1, synth_icub};
    #[pymodule_export]
    use crate::vocab::PyVocab;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        // ROS bags are read by rosbags in this very interpreter: use its
        // sys.path as it is (the CLI, which embeds Python, extends its own).
        mtdata_bridge::hosted(m.py())?;
        mtdata_bridge::install();
        m.add("__version__", mtdata_dataset::VERSION)?;
        Ok(())
    }
}
