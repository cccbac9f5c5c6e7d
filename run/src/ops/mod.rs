//! What a trained run does with data, one file per operation: evaluate and
//! predict ([`eval`]), generate in closed loop ([`generate`]), read the
//! command back ([`recognize`]), record the context layers
//! ([`activity`]) and leave mtdata as an ONNX step model ([`onnx`]). Each returns values or a [`Dataset`](mtdata_dataset::dataset::Dataset)
//! to write; printing is the caller's.

pub mod activity;
pub mod eval;
pub mod generate;
pub mod onnx;
pub mod recognize;

use std::path::{Path, PathBuf};

use mtdata_learner::Model;

use crate::analysis::source::{RunSource, Weights, model_file};
use crate::error::{Error, Result};

/// A trained run: its folder and the weights chosen from it.
pub struct Run {
    /// The run folder.
    pub dir: PathBuf,
    /// Which weights were loaded.
    pub weights: Weights,
    /// The weights, settings, channels and training sequence ids.
    pub model: Model,
}

impl Run {
    /// Loads the `weights` of the run in `dir`.
    pub fn open(dir: &Path, weights: Weights) -> Result<Run> {
        Error::unless_run(dir)?;
        let file = model_file(dir, weights);
        if !file.exists() {
            return Err(Error::folder(format!(
                "{} is not a trained run folder (no {}); give the folder `mtdata train -o` wrote",
                dir.display(),
                file.file_name()
                    .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
            )));
        }
        let model = Model::load(&file)?;
        Ok(Run {
            dir: dir.to_path_buf(),
            weights,
            model,
        })
    }

    /// The dataset it was trained on, as `source.json` records it.
    pub fn source(&self) -> Result<Option<RunSource>> {
        RunSource::load(&self.dir)
    }

    /// `given`, else the training dataset of `source.json`.
    pub fn dataset_or_source(&self, given: Option<&Path>) -> Result<PathBuf> {
        if let Some(p) = given {
            return Ok(p.to_path_buf());
        }
        match self.source()? {
            Some(s) => Ok(s.dataset),
            None => Err(Error::analysis(format!(
                "{} has no source.json naming its training dataset; give the dataset",
                self.dir.display()
            ))),
        }
    }

    /// "mtrnn" or "mtgru".
    pub fn kind(&self) -> &'static str {
        self.model.network.spec().kind.as_str()
    }
}
