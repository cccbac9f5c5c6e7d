//! The exceptions: `mtdata.Error` and one subclass per kind of problem,
//! each carrying the one-line message the CLI prints after `error:`.

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyKeyboardInterrupt};
use pyo3::prelude::*;

create_exception!(
    mtdata,
    Error,
    PyException,
    "Base class of every mtdata error. Its message is the CLI's one line: what is wrong, where, and how to fix it."
);
create_exception!(
    mtdata,
    InputError,
    Error,
    "A recording that cannot be read or aligned, or a command, manifest or path that does not fit it."
);
create_exception!(
    mtdata,
    LayoutError,
    Error,
    "A layout that does not parse, or that does not match the recording's ports or topics."
);
create_exception!(
    mtdata,
    VocabError,
    Error,
    "A vocab or encoder that cannot be loaded, or a command it cannot encode."
);
create_exception!(
    mtdata,
    DatasetError,
    Error,
    "A dataset file that cannot be read: not Parquet, missing columns, or a bad footer."
);
create_exception!(
    mtdata,
    OutputError,
    Error,
    "An output that is refused (it exists, or it would overwrite an input) or cannot be written."
);
create_exception!(
    mtdata,
    SettingsError,
    Error,
    "An argument out of range or not one of the choices."
);

create_exception!(
    mtdata,
    RunError,
    Error,
    "A run folder that cannot be used as asked (it holds another run, has no checkpoint, is no run folder), or a model and data that do not fit."
);

/// A library message in Python's words: each setting it names (see
/// `mtdata_output::setting`) as the keyword that sets it.
pub fn keywords(message: &str) -> String {
    mtdata_output::setting::render(message, &|name, value| {
        let key = if name == "output" { "out" } else { name };
        match value {
            None if matches!(name, "lenient" | "force" | "strict_words" | "embed_images") => {
                format!("{key}=True")
            }
            None => key.to_owned(),
            Some(_) if name == "resume" => "resume=True".to_owned(),
            Some("false") => format!("{key}=False"),
            Some(v) if v.parse::<f64>().is_ok() => format!("{key}={v}"),
            Some(v) => format!("{key}={v:?}"),
        }
    })
}

/// The Python exception for an error of runs, training and the analyses.
pub fn run_to_py(error: mtdata_run::Error) -> PyErr {
    use mtdata_learner::Error as L;
    use mtdata_run::Error as E;
    let message = keywords(&error.to_string());
    match error {
        E::Data(e) => to_py(e),
        E::Learner(L::InvalidParam { .. } | L::Config { .. }) => SettingsError::new_err(message),
        E::Learner(L::Checkpoint { .. }) => RunError::new_err(message),
        E::Learner(L::Io { action, .. }) if action.starts_with("read") => {
            RunError::new_err(message)
        }
        E::Io { action: "read", .. } => RunError::new_err(message),
        E::Learner(L::Io { .. }) | E::Io { .. } => OutputError::new_err(message),
        E::Folder { .. } | E::Curve { .. } => RunError::new_err(message),
        E::Learner(_) => DatasetError::new_err(message),
        E::Analysis { .. } => SettingsError::new_err(message),
    }
}

/// The Python exception for a library error.
pub fn to_py(error: mtdata_dataset::Error) -> PyErr {
    use mtdata_dataset::Error as E;
    let message = keywords(&error.to_string());
    match error {
        E::Layout { .. }
        | E::MissingPort { .. }
        | E::AmbiguousPort { .. }
        | E::TooFewValues { .. } => LayoutError::new_err(message),
        E::Vocab(_) | E::Command { .. } => VocabError::new_err(message),
        E::Output(_) => OutputError::new_err(message),
        E::Dataset { .. } | E::Channels { .. } => DatasetError::new_err(message),
        E::WrongKind {
            wants: mtdata_dataset::kind::Wants::Dataset,
            ..
        } => DatasetError::new_err(message),
        E::Rate { .. } => SettingsError::new_err(message),
        E::Cancelled => PyKeyboardInterrupt::new_err(message),
        _ => InputError::new_err(message),
    }
}

/// The exception for an output the overwrite policy refuses; an existing
/// output names the keyword that replaces it, as the CLI names `--force`.
pub fn refused(error: mtdata_output::Error) -> PyErr {
    match error {
        mtdata_output::Error::Exists { path } => OutputError::new_err(format!(
            "the output already exists; replace it with force=True, or choose another output: {}",
            path.display()
        )),
        e => OutputError::new_err(keywords(&e.to_string())),
    }
}

/// A settings error: `what` is not one of `choices`.
pub fn not_one_of(what: &str, value: &str, choices: &[&str]) -> PyErr {
    SettingsError::new_err(format!(
        "{what} must be one of {}, not {value:?}",
        choices.join(", ")
    ))
}
