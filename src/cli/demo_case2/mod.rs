//! `mtdata demo --case2`: the paper's Case 2 study on synthetic iCub
//! demonstrations, made of the library calls the subcommands a user would
//! type make (synth icub, ingest, train, eval, recognize, plot), so the demo
//! exercises exactly the tested paths and every intermediate file is there
//! to inspect.
//!
//! Two studies share the generated demonstrations:
//! - `heldout`: train on every repeat but the last, recognise the last one;
//! - `heldout_location`: train on the same repeats at every other location,
//!   recognise the demonstrations at one held-out location (what, not where);
//! - `heldout_commands` (`--split commands`): train on two thirds of the verb
//!   x noun pairs, recognise and generate the pairs never trained
//!   ([`unseen`]).
//!
//! A run that was stopped (Ctrl-C, kill, the end of a session) resumes when
//! the demo is run again with the same arguments: finished runs are kept,
//! unfinished ones continue from their last checkpoint.

mod claims;
mod plan;
mod status;
mod study;
mod table;
mod units;
mod unseen;

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use mtdata_dataset::pipeline::{self, IngestSettings};
use mtdata_synth::icub::{Format, SynthOptions, word_list, write_sessions};

pub use plan::Overrides;
use plan::{Plan, Split, plan};

/// A generated session: its folder, command, location and repeat.
struct Session {
    path: PathBuf,
    /// `VERB-NOUN`.
    command: String,
    /// Canonical verb and noun.
    pair: (String, String),
    location: usize,
    repeat: usize,
}

/// The sessions of `demos`, written under `dir`, in folder-name order.
fn sessions(dir: &Path, demos: &[mtdata_synth::icub::Demo]) -> Vec<Session> {
    let mut found: Vec<Session> = demos
        .iter()
        .map(|d| Session {
            path: dir.join(&d.name),
            command: format!("{}-{}", d.verb.replace(' ', "_"), d.noun.replace(' ', "_")),
            pair: (d.verb.clone(), d.noun.clone()),
            location: d.location,
            repeat: d.repeat,
        })
        .collect();
    found.sort_by(|a, b| a.path.cmp(&b.path));
    found
}

/// Ingests the sessions that `keep` selects into `out`, as `mtdata ingest`
/// does with its defaults and the plan's encoder; returns how many.
fn ingest(
    p: &Plan,
    all: &[Session],
    keep: impl Fn(&Session) -> bool,
    out: &Path,
) -> anyhow::Result<usize> {
    let chosen: Vec<PathBuf> = all
        .iter()
        .filter(|s| keep(s))
        .map(|s| s.path.clone())
        .collect();
    if chosen.is_empty() {
        bail!("no session selected for {}", out.display());
    }
    super::report::status(format!(
        "ingest {} sessions -> {}",
        chosen.len(),
        out.display()
    ));
    let settings = IngestSettings {
        encoder: p.encoder.clone(),
        ..IngestSettings::default()
    };
    let ingested = pipeline::ingest(&chosen, &settings, &mut |_| ControlFlow::Continue(()))?;
    ingested.dataset.write(out)?;
    Ok(chosen.len())
}

/// The demonstrations `synth icub` plans for the set, with `repeats` and
/// `variation`.
fn synth_plan(
    p: &Plan,
    repeats: usize,
    variation: f64,
) -> anyhow::Result<Vec<mtdata_synth::icub::Demo>> {
    let options = SynthOptions {
        verbs: word_list(&p.verbs),
        objects: word_list(&p.objects),
        locations: p.locations,
        repeats,
        seed: p.seed,
        variation,
    };
    Ok(mtdata_synth::icub::plan(
        &mtdata_vocab::Vocab::table3(),
        &options,
    )?)
}

/// Writes the synthetic demonstrations under `dir`, as `mtdata synth icub`;
/// with `truth`, one nominal demonstration (`--variation 0`) of each of
/// those pairs at every location.
fn synth(p: &Plan, dir: &Path, truth: Option<&[unseen::Pair]>) -> anyhow::Result<Vec<Session>> {
    let mut demos = match truth {
        Some(_) => synth_plan(p, 1, 0.0)?,
        None => synth_plan(p, p.repeats, 1.0)?,
    };
    if let Some(pairs) = truth {
        demos.retain(|d| pairs.iter().any(|(v, n)| *v == d.verb && *n == d.noun));
    }
    super::report::status(format!(
        "synth icub{}: {} demonstrations -> {}",
        if truth.is_some() {
            " --variation 0"
        } else {
            ""
        },
        demos.len(),
        dir.display()
    ));
    write_sessions(dir, &demos, Format::Yarp, false, true, None)?;
    Ok(sessions(dir, &demos))
}

/// Where the study keeps its units and how it trains them, from the flags.
#[derive(Debug, Clone, Default)]
pub struct UnitFlags {
    /// `--units DIR`: the committed units (default: docs/case2/paper in a
    /// checkout, for the paper budget).
    pub units: Option<PathBuf>,
    /// `--unit-steps N`: the most GD steps per segment (paper 2500).
    pub unit_steps: Option<u64>,
    /// `--max-units N`: train at most N segments now, then stop.
    pub max_units: Option<usize>,
}

/// The committed units' folder: the flag's, else `docs/case2/paper` when
/// the paper budget runs in a checkout of mtdata.
fn units_dir(quick: bool, flags: &UnitFlags) -> Option<PathBuf> {
    flags.units.clone().or_else(|| {
        let here = Path::new("docs/case2");
        (!quick && here.is_dir() && Path::new("Cargo.toml").is_file()).then(|| here.join("paper"))
    })
}

/// `demo --case2 --status`: what each unit of the study has done and costs.
pub fn status(quick: bool, overrides: &Overrides, flags: &UnitFlags) -> anyhow::Result<()> {
    let p: Plan = plan(quick, overrides)?;
    let Some(dir) = units_dir(quick, flags) else {
        bail!(
            "no folder of units: give --units DIR (the paper budget uses docs/case2/paper in a checkout)"
        );
    };
    print!("{}", status::report(&p, &units::Units { dir }));
    Ok(())
}

/// Runs the study into `out`.
pub fn run(
    quick: bool,
    overrides: &Overrides,
    flags: &UnitFlags,
    out: &Path,
) -> anyhow::Result<()> {
    let p: Plan = plan(quick, overrides)?;
    // A split that cannot be made is refused before anything is written.
    if p.splits.contains(&Split::Commands) {
        held_out_pairs(&p)?;
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let units = study::UnitPlan {
        units: units_dir(quick, flags).map(|dir| units::Units { dir }),
        unit_steps: flags.unit_steps.or(p.unit_steps),
        budget: std::cell::Cell::new(flags.max_units),
    };
    match run_studies(&p, quick, out, &units) {
        Err(e) if e.is::<study::Paused>() => {
            let u = units.units.as_ref();
            super::report::status(format!(
                "stopped after the {} segment(s) --max-units allowed; run the demo again to continue",
                flags.max_units.unwrap_or(0)
            ));
            if let Some(u) = u {
                print!("{}", status::report(&p, u));
            }
            Ok(())
        }
        other => other,
    }
}

fn run_studies(p: &Plan, quick: bool, out: &Path, units: &study::UnitPlan) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let demos = out.join("demos");
    let all = synth(p, &demos, None)?;
    let last = p.repeats - 1;
    let held_loc = p.locations / 2;
    let mut results = serde_json::json!({
        "synthetic": true,
        "budget": if quick { "quick" } else { "paper" },
        "set": p.set_json(),
        "splits": p.splits.iter().map(|s| s.key()).collect::<Vec<_>>(),
        "observed": study::OBSERVED,
        "train_settings": p.settings_json(),
    });
    let stop = super::stop::Stop::on_signals(format!(
        "the runs in {} keep their last checkpoints; run the demo again with the same arguments to resume",
        out.display()
    ));
    let env = Env {
        plan: p,
        all: &all,
        out,
        stop: &stop,
        units,
    };
    for split in &p.splits {
        // Written after each split, so a long run's first studies are not
        // lost if a later one is stopped.
        match split {
            Split::Repeats => {
                let json = repeats(&env)?;
                if let (Some(o), Some(m)) = (results.as_object_mut(), json.as_object()) {
                    o.extend(m.clone());
                }
            }
            Split::Locations if p.locations > 1 => {
                let loc_dir = out.join("heldout_location");
                std::fs::create_dir_all(&loc_dir)?;
                let tr = loc_dir.join("train.parquet");
                let he = loc_dir.join("heldout.parquet");
                let n_tr = ingest(p, &all, |x| x.repeat < last && x.location != held_loc, &tr)?;
                let n_he = ingest(p, &all, |x| x.repeat < last && x.location == held_loc, &he)?;
                let loc = study::Study {
                    name: "heldout_location",
                    dir: loc_dir,
                    train: tr,
                    heldout: he,
                    sizes: (n_tr, n_he),
                    plots: true,
                    train_recognition: None,
                    unseen: None,
                };
                let mut loc_json = study::run(&loc, p, &stop, units)?;
                loc_json["location"] = serde_json::json!(held_loc);
                results["heldout_location"] = loc_json;
            }
            Split::Locations => {
                super::report::warning(
                    "--split locations needs at least 2 locations; skipped".to_owned(),
                );
            }
            Split::Commands => {
                results["heldout_commands"] = commands(&env)?;
            }
        }
        results["wall_s"] = serde_json::json!(started.elapsed().as_secs_f64());
        write_results(out, &results)?;
    }
    let md = write_results(out, &results)?;
    println!("\n{md}");
    super::report::done(format!(
        "wrote {} and {}",
        out.join("results.json").display(),
        out.join("table.md").display()
    ));
    Ok(())
}

/// What every study of a run shares.
struct Env<'a> {
    plan: &'a Plan,
    /// Every generated session.
    all: &'a [Session],
    out: &'a Path,
    stop: &'a super::stop::Stop,
    units: &'a study::UnitPlan,
}

/// The held-out-repeat study: train on every repeat but the last, recognise
/// the last one (one per command, at rotating locations, when the budget
/// cannot recognise them all).
fn repeats(env: &Env<'_>) -> anyhow::Result<serde_json::Value> {
    let (p, all, out) = (env.plan, env.all, env.out);
    let last = p.repeats - 1;
    let paths = |name: &str| out.join(format!("{name}.parquet"));
    let mut commands: Vec<&str> = all.iter().map(|x| x.command.as_str()).collect();
    commands.sort_unstable();
    commands.dedup();
    let sampled = |x: &Session| {
        !p.one_per_command
            || commands
                .iter()
                .position(|c| *c == x.command)
                .is_some_and(|k| k % p.locations == x.location)
    };
    let n_train = ingest(p, all, |x| x.repeat < last, &paths("train"))?;
    let n_held = ingest(
        p,
        all,
        |x| x.repeat == last && sampled(x),
        &paths("heldout"),
    )?;
    let train_recognition = if p.one_per_command {
        ingest(
            p,
            all,
            |x| x.repeat == 0 && sampled(x),
            &paths("train_sample"),
        )?;
        paths("train_sample")
    } else {
        paths("train")
    };
    let main = study::Study {
        name: "heldout",
        dir: out.to_path_buf(),
        train: paths("train"),
        heldout: paths("heldout"),
        sizes: (n_train, n_held),
        plots: true,
        train_recognition: Some(train_recognition),
        unseen: None,
    };
    study::run(&main, p, env.stop, env.units)
}

/// The pairs the commands split holds out, from the verbs and nouns in
/// the order given (Table III's for `all`).
fn held_out_pairs(p: &Plan) -> anyhow::Result<Vec<unseen::Pair>> {
    let mut verbs: Vec<String> = Vec::new();
    let mut nouns: Vec<String> = Vec::new();
    for d in synth_plan(p, 1, 1.0)? {
        if !verbs.contains(&d.verb) {
            verbs.push(d.verb.clone());
        }
        if !nouns.contains(&d.noun) {
            nouns.push(d.noun.clone());
        }
    }
    unseen::choose(&verbs, &nouns, p.heldout_commands.as_deref())
}

/// The held-out-commands study: train on the pairs not held out (every
/// repeat but the last), recognise the last repeat of every pair, seen
/// and unseen, and generate the unseen ones against their nominal
/// demonstrations.
fn commands(env: &Env<'_>) -> anyhow::Result<serde_json::Value> {
    let (p, all, out) = (env.plan, env.all, env.out);
    let last = p.repeats - 1;
    let pairs = held_out_pairs(p)?;
    let dir = out.join("heldout_commands");
    std::fs::create_dir_all(&dir)?;
    let held = |x: &Session| pairs.contains(&x.pair);
    let tr = dir.join("train.parquet");
    let he = dir.join("heldout.parquet");
    let n_tr = ingest(p, all, |x| !held(x) && x.repeat < last, &tr)?;
    let n_he = ingest(p, all, |x| x.repeat == last, &he)?;
    let nominal = synth(p, &dir.join("truth"), Some(&pairs))?;
    let truth = dir.join("truth.parquet");
    ingest(p, &nominal, |_| true, &truth)?;
    let name = |s: &Session| {
        s.path
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let shown = all
        .iter()
        .chain(&nominal)
        .map(|s| (name(s), (s.pair.clone(), s.location)))
        .collect();
    let unseen = unseen::Unseen {
        pairs,
        truth,
        shown,
    };
    let names = unseen.names();
    let st = study::Study {
        name: "heldout_commands",
        dir,
        train: tr,
        heldout: he,
        sizes: (n_tr, n_he),
        plots: true,
        train_recognition: None,
        unseen: Some(unseen),
    };
    let mut json = study::run(&st, p, env.stop, env.units)?;
    json["unseen"] = serde_json::json!(names);
    Ok(json)
}

/// Writes results.json and table.md; returns the table.
fn write_results(out: &Path, results: &serde_json::Value) -> anyhow::Result<String> {
    let text = serde_json::to_string_pretty(results)?;
    mtdata_output::write_atomic(&out.join("results.json"), text.as_bytes())?;
    let md = table::render(results);
    mtdata_output::write_atomic(&out.join("table.md"), md.as_bytes())?;
    Ok(md)
}
