//! `mtdata recognize`: error regression, the slow state of new sequences.

use std::io::Write;
use std::path::PathBuf;

use mtdata::analysis::commands::Commands;
use mtdata::analysis::source::RunSource;
use mtdata::dataset::Dataset;
use mtdata::learn::train_data_for;
use mtdata_learner::{Model, RecognizeParams, recognize};

use super::run_dir::WeightsArg;

/// Infer each sequence's slow initial state with the weights frozen ("error
/// regression"), and the command it shows.
///
/// For every sequence of DATASET, only the slow initial state p is fitted, by gradient
/// descent (Adam on p) on the prediction error of the first --observed fraction of its
/// frames. The rest is then predicted in closed loop from the fitted state. Reported: p,
/// RMSE (model units, channels that are not hidden) on the observed part and on the rest,
/// and the same from p = 0 as a baseline.
///
/// When the model was trained on the dataset's command channels (its mtdata.command_columns
/// metadata), those channels are hidden: they are left out of the loss and the network's
/// own predictions replace them as inputs from the first step, so the command comes from
/// the motion alone. The mean predicted command is decoded by the dataset's vocab and
/// compared with the recorded one; the accuracy is over the sequences with a command.
///
/// Example: mtdata recognize run held-out.parquet --observed 0.5
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// A run folder.
    #[arg(value_name = "RUN")]
    run: PathBuf,
    /// Sequences to recognise (any, usually held out from training).
    #[arg(value_name = "DATASET")]
    dataset: PathBuf,
    /// Fraction of each sequence observed (fitted on).
    #[arg(long, default_value_t = 0.5, value_name = "FRACTION")]
    observed: f64,
    /// Gradient steps on p.
    #[arg(long, default_value_t = 300, value_name = "N")]
    iterations: usize,
    /// Adam learning rate on p.
    #[arg(long, default_value_t = 0.05, value_name = "ETA")]
    lr: f64,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    weights: WeightsArg,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let model = Model::load(&args.weights.model_file(&args.run))?;
    let dataset = Dataset::read(&args.dataset)?;
    let data = train_data_for(&dataset, &args.dataset, &model.channels)?;
    let commands = match Commands::of_dataset(&dataset, &args.dataset)? {
        Some(c) => Some(c),
        None => match RunSource::load(&args.run)? {
            Some(s) => Commands::of_source(&s, &args.run)?,
            None => None,
        },
    };
    let hidden = commands
        .as_ref()
        .and_then(|c| c.indices(&model.channels))
        .unwrap_or_default();
    let params = RecognizeParams {
        observed: args.observed,
        iterations: args.iterations,
        lr: args.lr,
        hidden: hidden.clone(),
    };
    let mut rows = Vec::new();
    let (mut judged, mut right, mut verbs, mut nouns) = (0usize, 0usize, 0usize, 0usize);
    for seq in &data.sequences {
        let r = recognize(&model, seq, &params)?;
        let mut decoded = None;
        let mut recorded = None;
        if let (Some(c), false) = (&commands, hidden.is_empty()) {
            let d = c.decode(&r.hidden_mean_data)?;
            let text = dataset
                .sequences
                .iter()
                .find(|s| s.id == seq.id)
                .and_then(|s| s.command.clone());
            recorded = text.as_deref().and_then(|t| c.canonical(t));
            if let Some((v, n)) = &recorded {
                judged += 1;
                verbs += usize::from(d.verb().phrase == *v);
                nouns += usize::from(d.noun().phrase == *n);
                right += usize::from(d.verb().phrase == *v && d.noun().phrase == *n);
            }
            decoded = Some(d);
        }
        rows.push((r, decoded, recorded));
    }
    let ratio = |k: usize| {
        if judged > 0 {
            Some(k as f64 / judged as f64)
        } else {
            None
        }
    };
    let mut out = std::io::stdout().lock();
    if args.json {
        let items: Vec<serde_json::Value> = rows
            .iter()
            .map(|(r, d, rec)| {
                serde_json::json!({
                    "sequence": r.sequence,
                    "trained_sequence": model.sequences.contains(&r.sequence),
                    "state": r.state,
                    "observed_frames": r.observed_frames,
                    "rmse_observed": r.rmse_observed,
                    "rmse_rest": r.rmse_rest,
                    "rmse_observed_data": r.rmse_observed_data,
                    "rmse_rest_data": r.rmse_rest_data,
                    "zero_state_rmse_observed": r.zero_rmse_observed,
                    "zero_state_rmse_rest": r.zero_rmse_rest,
                    "command_values": r.hidden_mean_data,
                    "decoded": d.as_ref().map(|d| d.words()),
                    "recorded": rec.as_ref().map(|(v, n)| format!("{v} {n}")),
                    "matches": match (d, rec) {
                        (Some(d), Some((v, n))) => Some(d.verb().phrase == *v && d.noun().phrase == *n),
                        _ => None,
                    },
                })
            })
            .collect();
        let json = serde_json::json!({
            "model": model.network.spec().kind.as_str(),
            "observed": args.observed,
            "iterations": args.iterations,
            "hidden_channels": hidden.iter().map(|&i| &model.channels[i]).collect::<Vec<_>>(),
            "sequences": items,
            "commands_judged": judged,
            "accuracy": ratio(right),
            "verb_accuracy": ratio(verbs),
            "noun_accuracy": ratio(nouns),
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&json)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "{} on {}: slow state fitted to the first {:.0}% of each sequence ({} steps); RMSE in model units",
        model.network.spec().kind.as_str(),
        args.dataset.display(),
        args.observed * 100.0,
        args.iterations
    )?;
    if !hidden.is_empty() {
        writeln!(
            out,
            "  hidden (predicted, never read): {}",
            hidden
                .iter()
                .map(|&i| model.channels[i].as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )?;
    }
    for (r, d, rec) in &rows {
        let state: Vec<String> = r.state.iter().map(|v| format!("{v:.3}")).collect();
        let rest = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{v:.4}"));
        writeln!(
            out,
            "  {}: observed {:.4} (p = 0: {:.4}), rest {} (p = 0: {})  p = [{}]",
            r.sequence,
            r.rmse_observed,
            r.zero_rmse_observed,
            rest(r.rmse_rest),
            rest(r.zero_rmse_rest),
            state.join(", ")
        )?;
        if let Some(d) = d {
            let verdict = match rec {
                Some((v, n)) if d.verb().phrase == *v && d.noun().phrase == *n => {
                    "right".to_owned()
                }
                Some((v, n)) => format!("WRONG, recorded {v} {n}"),
                None => "no recorded command".to_owned(),
            };
            writeln!(out, "      command: {} ({verdict})", d.words())?;
        }
    }
    if let Some(acc) = ratio(right) {
        writeln!(
            out,
            "command accuracy {right}/{judged} = {:.1}% (verb {:.1}%, noun {:.1}%)",
            acc * 100.0,
            ratio(verbs).unwrap_or(0.0) * 100.0,
            ratio(nouns).unwrap_or(0.0) * 100.0
        )?;
    }
    Ok(())
}
