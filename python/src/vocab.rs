//! `mtdata.Vocab`: the command vocabulary (the paper's Table III by
//! default), as `mtdata vocab` shows, edits, encodes and decodes it.

use std::path::PathBuf;

use mtdata_vocab::edit::{Edit, edit_file};
use mtdata_vocab::{TABLE3_TOML, Vocab as LibVocab};
use pyo3::prelude::*;

use crate::errors::{OutputError, SettingsError, not_one_of, to_py};

fn vocab_err(e: mtdata_vocab::Error) -> PyErr {
    to_py(e.into())
}

/// A command vocabulary: the slots of a description (verb and noun for
/// Table III, or the file's `[slots.<name>]`) with the values the network sees.
///
/// `Vocab.table3()` is the shipped Table III; `Vocab.init(path)` writes an
/// editable copy and `Vocab.load(path)` reads one. Edits (`add`, `set`,
/// `remove`, `rename`, `alias`) change the file, keeping its comments and
/// order, and are refused (file unchanged) when they would break the table.
#[pyclass(module = "mtdata", name = "Vocab")]
pub struct PyVocab {
    vocab: LibVocab,
    path: Option<PathBuf>,
}

impl PyVocab {
    fn edit(&mut self, edit: Edit) -> PyResult<String> {
        let Some(path) = &self.path else {
            return Err(SettingsError::new_err(
                "the built-in Table III cannot be edited; make an editable copy with mtdata.Vocab.init(PATH)",
            ));
        };
        let edited = edit_file(path, &edit).map_err(vocab_err)?;
        self.vocab = edited.vocab;
        Ok(edited.summary)
    }
}

impl PyVocab {
    /// The slot of this vocab called `name`, or the error listing them.
    fn slot(&self, name: &str) -> PyResult<&mtdata_vocab::Slot> {
        let index = self
            .vocab
            .slot_index(name)
            .ok_or_else(|| not_one_of("slot", name, &self.vocab.slot_names()))?;
        Ok(&self.vocab.slots()[index])
    }
}

#[pymethods]
impl PyVocab {
    /// The paper's Table III, built in.
    #[staticmethod]
    fn table3() -> PyVocab {
        PyVocab {
            vocab: LibVocab::table3(),
            path: None,
        }
    }

    /// A vocab TOML file (as `Vocab.init` writes and `mtdata vocab` edits).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyVocab> {
        let vocab = py.detach(|| LibVocab::load(&path)).map_err(vocab_err)?;
        Ok(PyVocab {
            vocab,
            path: Some(path),
        })
    }

    /// Writes an editable copy of Table III to `path` and loads it. An
    /// existing file is replaced only with `force=True`.
    #[staticmethod]
    #[pyo3(signature = (path, *, force = false))]
    fn init(path: PathBuf, force: bool) -> PyResult<PyVocab> {
        if path.exists() && !force {
            return Err(OutputError::new_err(format!(
                "{} already exists; pass force=True to replace it, or pick another name",
                path.display()
            )));
        }
        mtdata_output::write_atomic(&path, TABLE3_TOML.as_bytes())
            .map_err(|e| OutputError::new_err(format!("cannot write {}: {e}", path.display())))?;
        PyVocab::load_path(path)
    }

    /// The file it was loaded from (None for the built-in Table III).
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.path.clone()
    }

    /// Its name.
    #[getter]
    fn name(&self) -> String {
        self.vocab.name().to_owned()
    }

    /// The slots' names, in description order: ["verb", "noun"] for Table III.
    #[getter]
    fn slots(&self) -> Vec<String> {
        self.vocab
            .slot_names()
            .into_iter()
            .map(str::to_owned)
            .collect()
    }

    /// The words of slot `slot` and their values, in file order.
    fn words(&self, slot: &str) -> PyResult<Vec<(String, f64)>> {
        Ok(self
            .slot(slot)?
            .entries
            .iter()
            .map(|e| (e.phrase.clone(), e.value))
            .collect())
    }

    /// Verbs and their values (slot 0).
    #[getter]
    fn verbs(&self) -> Vec<(String, f64)> {
        self.vocab
            .verbs()
            .iter()
            .map(|e| (e.phrase.clone(), e.value))
            .collect()
    }

    /// Nouns and their values (slot 1).
    #[getter]
    fn nouns(&self) -> Vec<(String, f64)> {
        self.vocab
            .nouns()
            .iter()
            .map(|e| (e.phrase.clone(), e.value))
            .collect()
    }

    /// A spoken command as one value per slot, as `mtdata vocab encode`
    /// prints: "grasp the ball" is (0.7, 0.2) in Table III. With
    /// `strict=True` a word that is neither a stopword nor in the table is
    /// an error instead of being ignored.
    #[pyo3(signature = (text, *, strict = false))]
    fn encode<'py>(
        &self,
        py: Python<'py>,
        text: &str,
        strict: bool,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let enc = if strict {
            self.vocab.encode_strict(text)
        } else {
            self.vocab.encode(text)
        }
        .map_err(vocab_err)?;
        pyo3::types::PyTuple::new(py, enc.values())
    }

    /// The nearest word of each slot to its value (one value per slot), as
    /// "verb noun": `decode(0.7, 0.2)` is "grasp ball" in Table III.
    #[pyo3(signature = (*values))]
    fn decode(&self, values: Vec<f64>) -> PyResult<String> {
        let decoding = self.vocab.decode_values(&values).map_err(vocab_err)?;
        Ok(decoding.words())
    }

    /// Adds a word to slot `slot` ("verb", "noun", or a slot of the file);
    /// returns what changed.
    fn add(&mut self, slot: &str, phrase: String, value: f64) -> PyResult<String> {
        let slot = self.slot(slot)?.name.clone();
        self.edit(Edit::Add {
            slot,
            phrase,
            value,
        })
    }

    /// Changes the value of a verb or noun.
    fn set(&mut self, phrase: String, value: f64) -> PyResult<String> {
        self.edit(Edit::Set { phrase, value })
    }

    /// Removes a verb, noun or alias.
    fn remove(&mut self, phrase: String) -> PyResult<String> {
        self.edit(Edit::Remove { phrase })
    }

    /// Renames a verb, noun or alias (aliases follow a renamed entry).
    #[pyo3(name = "rename")]
    fn rename_phrase(&mut self, old: String, new: String) -> PyResult<String> {
        self.edit(Edit::Rename { from: old, to: new })
    }

    /// Adds an alias for a verb or noun.
    fn alias(&mut self, alias: String, target: String) -> PyResult<String> {
        self.edit(Edit::Alias { alias, target })
    }

    fn __repr__(&self) -> String {
        let slots: Vec<String> = self
            .vocab
            .slots()
            .iter()
            .map(|s| format!("{} {}s", s.entries.len(), s.name))
            .collect();
        format!(
            "mtdata.Vocab: {} ({}){}",
            self.vocab.name(),
            slots.join(", "),
            self.path
                .as_ref()
                .map(|p| format!(" from {}", p.display()))
                .unwrap_or_default()
        )
    }
}

impl PyVocab {
    fn load_path(path: PathBuf) -> PyResult<PyVocab> {
        let vocab = LibVocab::load(&path).map_err(vocab_err)?;
        Ok(PyVocab {
            vocab,
            path: Some(path),
        })
    }
}
