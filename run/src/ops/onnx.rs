//! A trained run as an ONNX step model (`mtdata export onnx`,
//! `Run.to_onnx`): the network from `mtdata-onnx`, with what the run's
//! `source.json` and training dataset record as metadata (the rate, the
//! vocab, the command channels and encoder, the dataset).

use mtdata_dataset::dataset::Dataset;

use super::Run;
use crate::error::Result;

impl Run {
    /// The `.onnx` bytes of this run's step model. The metadata adds, when
    /// the run's `source.json` has them, `mtdata.dataset`,
    /// `mtdata.command_columns`, `mtdata.vocab` and `mtdata.encoder_record`,
    /// and `mtdata.rate_hz` and `mtdata.layout` from the training dataset's
    /// footer when it can still be read.
    /// With `sequence`, the whole-sequence model (an ONNX `Scan` of the step).
    pub fn to_onnx(&self, sequence: bool) -> Result<Vec<u8>> {
        let mut extra: Vec<(String, String)> = Vec::new();
        if let Some(source) = self.source()? {
            extra.push((
                "mtdata.dataset".into(),
                source.dataset.display().to_string(),
            ));
            for (key, value) in [
                ("mtdata.command_columns", &source.command_columns),
                ("mtdata.vocab", &source.vocab),
                ("mtdata.encoder_record", &source.encoder_record),
            ] {
                if let Some(v) = value {
                    extra.push((key.into(), v.clone()));
                }
            }
            if let Ok(dataset) = Dataset::read(&source.dataset) {
                if let Some(rate) = dataset.meta.rate_hz {
                    extra.push(("mtdata.rate_hz".into(), rate.to_string()));
                }
                if let Some(layout) = &dataset.meta.layout_name {
                    extra.push(("mtdata.layout".into(), layout.clone()));
                }
            }
        }
        Ok(if sequence {
            mtdata_onnx::sequence_model(&self.model, &extra)
        } else {
            mtdata_onnx::step_model(&self.model, &extra)
        })
    }
}
