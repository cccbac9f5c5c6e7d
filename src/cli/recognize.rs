//! `mtdata recognize`: read the command of new demonstrations from their motion.

use std::io::Write;

use mtdata_learner::RecognizeParams;
use mtdata_run::analysis::recognition::{Answer, CandidateSet, Method};
use mtdata_run::ops::recognize::{self, Recognize};

use super::run_dir::RunOnData;

/// Recognise the command of each demonstration of DATASET from the first part of its motion,
/// with a trained run's weights frozen, and score it against the recorded command.
///
/// Methods (--method):
///   candidates   analysis by synthesis (default): for each candidate command, pin the
///                command channels to it, fit the slow initial state p to the observed
///                motion (Adam on p, from the best of 0 and the learned states of that
///                command's training sequences, held near its start by --prior), and
///                score by the remaining motion error; the best-scoring
///                candidate is the answer, and its margin to the runner-up
///                (1 - RMSE best / RMSE runner-up) a confidence. Candidates are the
///                training set's commands; with --candidates grid every verb x noun of
///                the training set's words (a pair never trained starts from the learned
///                states of the training sequences sharing its verb or noun); with
///                --candidates vocab every verb x noun of the vocab.
///   nearest      fit p with the command hidden, from p = 0 and from the best-fitting
///                learned training states, and answer the command of the nearest learned
///                state.
///   output       fit p from 0 with the command hidden (fed back from the network's own
///                predictions) and decode the mean predicted command. The reference: with
///                the command hidden its outputs drift to their training mean.
///   raw-nearest  no network: the nearest training sequence by the raw observed motion
///                (each joint resampled to 20 points and standardised). A baseline that
///                tells whether a failure is the data's or the model's.
///   raw-per-slot no network, slot by slot: the verb of the nearest training sequence,
///                and the noun of the nearest one among those with another verb; unlike
///                raw-nearest it can name a verb x noun pair no training sequence showed.
/// candidates, nearest, raw-nearest and raw-per-slot read the run's training dataset (RUN/source.json) for
/// its sequences' commands.
///
/// The model must have been trained on the dataset's command channels (its
/// mtdata.command_columns). Accuracy is over the sequences with a recorded command.
///
/// Examples:
///   mtdata recognize run heldout.parquet
///   mtdata recognize run heldout.parquet --method raw-nearest --observed 0.5 \
///       --json
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct RecognizeArgs {
    #[command(flatten)]
    on: RunOnData,
    /// How the command is read [default: candidates; output, which only fits the slow
    /// state, when the data has no command channels].
    #[arg(long, value_enum)]
    method: Option<MethodArg>,
    /// Commands the candidates method tries.
    #[arg(long, value_enum, default_value_t = CandidatesArg::Train)]
    candidates: CandidatesArg,
    /// Fraction of each sequence observed (fitted on).
    #[arg(long, default_value_t = 0.5, value_name = "FRACTION")]
    observed: f64,
    /// Gradient steps on p (per candidate finalist or start).
    #[arg(long, default_value_t = recognize::ITERATIONS, value_name = "N")]
    iterations: usize,
    /// Adam learning rate on p.
    #[arg(long, default_value_t = recognize::LR, value_name = "ETA")]
    lr: f64,
    /// candidates: weight W of the prior W |p - p0|^2 that keeps each candidate's fit near
    /// the learned state p0 it starts from (0: a free fit, which explains any motion).
    #[arg(long, default_value_t = recognize::PRIOR, value_name = "W")]
    prior: f64,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum MethodArg {
    Candidates,
    Nearest,
    Output,
    RawNearest,
    /// No model: the verb of the nearest training sequence, the noun of the nearest one
    /// with another verb (can name pairs never trained).
    RawPerSlot,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum CandidatesArg {
    /// The training set's commands.
    Train,
    /// Every verb x noun of the vocabulary.
    Vocab,
    /// Every verb x noun of the training set's words, trained together or not.
    Grid,
}

pub fn run(args: RecognizeArgs) -> anyhow::Result<()> {
    let (run, dataset, path) = args.on.open()?;
    let request = Recognize {
        method: args.method.map(|m| match m {
            MethodArg::Candidates => Method::Candidates,
            MethodArg::Nearest => Method::Nearest,
            MethodArg::Output => Method::Output,
            MethodArg::RawNearest => Method::RawNearest,
            MethodArg::RawPerSlot => Method::RawPerSlot,
        }),
        candidates: match args.candidates {
            CandidatesArg::Train => CandidateSet::Train,
            CandidatesArg::Vocab => CandidateSet::Vocab,
            CandidatesArg::Grid => CandidateSet::Grid,
        },
        params: RecognizeParams {
            observed: args.observed,
            iterations: args.iterations,
            lr: args.lr,
            hidden: Vec::new(),
            prior: args.prior,
        },
    };
    let bar = super::report::bar(
        dataset.sequences.len() as u64,
        "recognize {bar:30} {pos}/{len} sequences, {elapsed} (eta {eta})",
    );
    let found = run.recognize(&dataset, &path, &request, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{:#}", found.to_json(&run))?;
        return Ok(());
    }
    let (model, method, commands, answers) =
        (&run.model, found.method, &found.commands, &found.answers);
    writeln!(
        out,
        "{} on {}, method {}: the first {:.0}% of each sequence observed",
        model.network.spec().kind.as_str(),
        path.display(),
        method.as_str(),
        args.observed * 100.0,
    )?;
    match commands {
        Some(c) => writeln!(out, "  command channels hidden: {}", c.columns.join(", "))?,
        None => writeln!(
            out,
            "  no command channels: only the slow state is fitted (RMSE in model units)"
        )?,
    }
    for a in answers {
        writeln!(out, "  {}", line(a))?;
    }
    for note in found.judged.notes() {
        super::report::warning(note);
    }
    if let Some(acc) = &found.accuracy {
        let slots: Vec<String> = acc
            .slots
            .iter()
            .map(|(slot, right)| format!("{slot} {:.1}%", right * 100.0))
            .collect();
        writeln!(
            out,
            "command accuracy {:.0}/{} = {:.1}% ({})",
            acc.command * acc.judged as f64,
            acc.judged,
            acc.command * 100.0,
            slots.join(", ")
        )?;
    }
    Ok(())
}

fn line(a: &Answer) -> String {
    let words = |w: &Option<Vec<String>>| w.as_ref().map_or("-".to_owned(), |w| w.join(" "));
    let mut verdict = match (a.right(), &a.recorded) {
        (Some(true), _) => "right".to_owned(),
        (Some(false), Some(r)) => format!("WRONG, recorded {}", r.join(" ")),
        (_, Some(r)) => format!("not judgeable: recorded {} is no candidate", r.join(" ")),
        _ => "no recorded command".to_owned(),
    };
    if a.trained {
        verdict += "; trained on";
    }
    if a.far {
        verdict += "; FAR from the training data";
    }
    let mut s = format!("{}: {} ({verdict})", a.sequence, words(&a.decoded));
    if let Some(m) = a.margin {
        s += &format!(", margin {m:.3}");
    }
    if let Some(r) = a.rmse_observed {
        s += &format!(", observed RMSE {r:.4}");
    }
    if let Some((zero, _)) = a.zero_rmse {
        s += &format!(" (p = 0: {zero:.4})");
    }
    if let Some(r) = a.rmse_rest {
        s += &format!(", rest {r:.4}");
    }
    if let Some(p) = &a.state {
        let p: Vec<String> = p.iter().map(|v| format!("{v:.3}")).collect();
        s += &format!(", p = [{}]", p.join(", "));
    }
    if let Some(n) = &a.neighbour {
        s += &format!(", nearest {n}");
    }
    s
}
