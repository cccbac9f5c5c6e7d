//! `mtdata export onnx`: a trained run as an ONNX step model.

use std::path::PathBuf;

use super::outputs::{self, Force};
use super::run_dir::WeightsArg;

/// Write a trained run as an ONNX step model, for a robot's control loop
///
/// The model is one time step of the network (opset 17), in data units at both ends:
///   inputs   x, y_prev   batch x D   the observed step, and the previous call's y
///                                    (on the first call, x)
///            fast, slow  batch x F, batch x S   the states (MTRNN: pre-activations u,
///                                    MTGRU: activations h); start with fast = 0 and slow =
///                                    a row of the initializer slow_init
///            alpha       scalar      the mixing ratio; leave it out for the run's
///   outputs  y           batch x D   the prediction of the next step
///            fast_next, slow_next    the states to pass back
/// Closed loop (generate): feed y back as y_prev with alpha = 1. Open loop (predict): pass
/// each observed step as x with the run's alpha. The normalisation of the channels is inside,
/// so raw joint values go in and come out. The metadata (mtdata.* keys) names the channels,
/// the training sequences (the rows of slow_init), the model's settings, the rate, the vocab
/// and the command channels.
///
/// With --sequence the file is the whole-sequence model instead, for offline use: the step
/// inside an ONNX Scan. Its input x is batch x steps x D, with fast, slow and alpha as above;
/// its output y is batch x steps x D, y[:, t] the prediction of step t + 1 (closed loop from
/// x[:, 0] with alpha = 1), and fast_next, slow_next the states after the last step.
///
/// Example: mtdata export onnx run/ -o model.onnx
///          python: onnxruntime.InferenceSession("model.onnx").run(None, {...})
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct ExportOnnxArgs {
    /// A run folder written by `mtdata train` or `mtdata demo`.
    #[arg(value_name = "RUN")]
    run: PathBuf,
    /// The .onnx file to write.
    #[arg(short, long, value_name = "FILE.onnx")]
    output: PathBuf,
    /// Write the whole-sequence model (an ONNX Scan of the step) instead of the step model.
    #[arg(long)]
    sequence: bool,
    #[command(flatten)]
    weights: WeightsArg,
    #[command(flatten)]
    force: Force,
}

pub fn run(args: ExportOnnxArgs) -> anyhow::Result<()> {
    let out = outputs::file(&args.output, &[&args.run], args.force)?;
    let run = mtdata_run::ops::Run::open(&args.run, args.weights.weights())?;
    let bytes = run.to_onnx(args.sequence)?;
    mtdata_output::write_atomic(&out, &bytes)
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", out.display()))?;
    let spec = run.model.network.spec();
    super::report::done(format!(
        "wrote {}: the {} {} model of {} ({} channels, F {}, S {}, {} training sequences in slow_init), {} bytes",
        out.display(),
        run.kind().to_uppercase(),
        if args.sequence {
            "whole-sequence"
        } else {
            "step"
        },
        args.run.display(),
        spec.sizes.input,
        spec.sizes.fast,
        spec.sizes.slow,
        spec.sizes.sequences,
        bytes.len()
    ));
    Ok(())
}
