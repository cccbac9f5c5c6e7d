//! `mtdata.Vocab`: the command vocabulary (the paper's Table III by
//! default), as `mtdata vocab` shows, edits, encodes and decodes it.

use std::path::PathBuf;

use mtdata_vocab::edit::{Edit, edit_file};
use mtdata_vocab::{Kind, TABLE3_TOML, Vocab as LibVocab};
use pyo3::prelude::*;

use crate::errors::{OutputError, SettingsError, not_one_of, to_py};

fn vocab_err(e: mtdata_vocab::Error) -> PyErr {
    to_py(e.into())
}

/// A command vocabulary: verbs and nouns with the values the network sees.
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

fn kind(text: &str) -> PyResult<Kind> {
    match text {
        "verb" => Ok(Kind::Verb),
        "noun" => Ok(Kind::Noun),
        other => Err(not_one_of("kind", other, &["verb", "noun"])),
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

    /// Verbs and their values.
    #[getter]
    fn verbs(&self) -> Vec<(String, f64)> {
        self.vocab
            .verbs()
            .iter()
            .map(|e| (e.phrase.clone(), e.value))
            .collect()
    }

    /// Nouns and their values.
    #[getter]
    fn nouns(&self) -> Vec<(String, f64)> {
        self.vocab
            .nouns()
            .iter()
            .map(|e| (e.phrase.clone(), e.value))
            .collect()
    }

    /// A spoken command as its (verb value, noun value), as `mtdata vocab
    /// encode` prints: "grasp the ball" is (0.7, 0.2) in Table III. With
    /// `strict=True` a word that is neither a stopword nor in the table is
    /// an error instead of being ignored.
    #[pyo3(signature = (text, *, strict = false))]
    fn encode(&self, text: &str, strict: bool) -> PyResult<(f64, f64)> {
        let enc = if strict {
            self.vocab.encode_strict(text)
        } else {
            self.vocab.encode(text)
        }
        .map_err(vocab_err)?;
        Ok((enc.verb_value, enc.noun_value))
    }

    /// The nearest verb and noun to a pair of values, as "verb noun".
    fn decode(&self, verb_value: f64, noun_value: f64) -> PyResult<String> {
        let decoding = self
            .vocab
            .decode(verb_value, noun_value)
            .map_err(vocab_err)?;
        Ok(decoding.words())
    }

    /// Adds a verb or noun (`kind` "verb" or "noun"); returns what changed.
    fn add(&mut self, kind_name: &str, phrase: String, value: f64) -> PyResult<String> {
        let kind = kind(kind_name)?;
        self.edit(Edit::Add {
            kind,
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
        format!(
            "mtdata.Vocab: {} ({} verbs, {} nouns){}",
            self.vocab.name(),
            self.vocab.verbs().len(),
            self.vocab.nouns().len(),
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
