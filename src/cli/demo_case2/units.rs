//! The study as units that finish, with finished results that outlive the
//! machine. A unit is one model of one split (`heldout/mtrnn`,
//! `heldout_location/mtgru`, ...). Its training runs in segments of at most
//! `unit_steps` GD steps, each short enough for one session. After a
//! segment that leaves training unfinished, the unit folder gets that
//! segment's checkpoint (weights, optimiser state, best weights) and curve
//! once, named by the step (`checkpoint-2500.safetensors`), never
//! rewritten. A finished unit keeps `config.toml`, `curve.csv`,
//! `metrics.json`, `model.safetensors` and its recognition reports, and the
//! partial checkpoints are removed.
//!
//! The folder of units (`--units`, by default `docs/case2/paper` in a
//! checkout) is meant to be committed: a run on another machine adopts the
//! committed units whose recipe (the generated set, the split, the training
//! settings) is the study's, regenerates the synthetic data, and trains only
//! what is missing. `unit.json` records the recipe, the mtdata version and
//! each segment's steps, wall time and machine.

use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::{Deserialize, Serialize};

/// Where a unit stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Trained to its end and recognised.
    Done,
    /// Trained for some segments; `checkpoint-STEP.safetensors` continues it.
    Partial,
}

/// What makes a unit's results the study's: only a unit with the same
/// recipe is reused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recipe {
    /// The split: `heldout` (the last repeat) or `heldout_location`.
    pub split: String,
    /// The generated set: verbs, objects, locations, repeats, seed (the
    /// demonstrations are synthetic and deterministic, so this is how to
    /// regenerate them: `mtdata demo --case2` with these).
    pub set: serde_json::Value,
    /// The resolved training settings (config.toml), but for the cap of
    /// the segment in progress.
    pub train: String,
    /// The fraction of each held-out demonstration recognition observes.
    pub observed: f64,
}

/// One segment of training, as it ran.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// GD steps before and after.
    pub from_step: u64,
    /// GD steps after.
    pub to_step: u64,
    /// Its wall time, seconds.
    pub wall_s: f64,
    /// Its time per GD step, ms.
    pub ms_per_step: f64,
    /// The machine it ran on (CPU model, cores).
    pub machine: String,
}

/// `unit.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// What the results are of.
    pub recipe: Recipe,
    /// Where it stands.
    pub status: Status,
    /// GD steps trained.
    pub gd_steps: u64,
    /// The mtdata version of the last segment.
    pub version: String,
    /// Each segment, in order.
    pub segments: Vec<Segment>,
    /// A finished unit's evaluation, recognitions and plots after
    /// training: wall time, seconds (absent if not timed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub analysis_s: Option<f64>,
}

impl Record {
    /// A record of `recipe` at this mtdata version, without analysis time.
    fn new(recipe: &Recipe, status: Status, gd_steps: u64, segments: Vec<Segment>) -> Record {
        Record {
            recipe: recipe.clone(),
            status,
            gd_steps,
            version: mtdata_dataset::VERSION.to_owned(),
            segments,
            analysis_s: None,
        }
    }
}

/// What a finished unit commits besides its run files.
pub struct Finished<'a> {
    /// The run folder.
    pub run: &'a Path,
    /// Recognition reports, `(file name, path)`.
    pub recognitions: &'a [(String, PathBuf)],
    /// A folder of PNG figures.
    pub plots: Option<&'a Path>,
    /// The last segment (not committed yet).
    pub segment: Segment,
    /// Wall time of the analysis after training, seconds.
    pub analysis_s: Option<f64>,
}

/// The run folder's files a finished unit keeps.
const DONE_FILES: [&str; 4] = [
    "config.toml",
    "curve.csv",
    "metrics.json",
    "model.safetensors",
];

/// A folder of committed units.
#[derive(Debug, Clone)]
pub struct Units {
    /// The folder (`docs/case2/paper`).
    pub dir: PathBuf,
}

/// What adopting a committed unit gave.
#[derive(Debug, Clone, PartialEq)]
pub enum Adopted {
    /// No unit, or another recipe's (`why`): train from scratch.
    Nothing(Option<String>),
    /// A partial unit: the run folder continues from this step.
    Partial(u64),
    /// A finished unit: the run folder is its run, with its recognitions.
    Done,
}

/// This machine, for the record: the CPU model and the cores.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".to_owned());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{cpu}, {cores} cores")
}

fn copy(from: &Path, to: &Path) -> anyhow::Result<()> {
    let bytes = std::fs::read(from).with_context(|| format!("cannot read {}", from.display()))?;
    mtdata_output::write_atomic(to, &bytes)?;
    Ok(())
}

/// Copies the PNG files of `from` into `to`.
fn copy_pngs(from: &Path, to: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(to)?;
    let entries =
        std::fs::read_dir(from).with_context(|| format!("cannot read {}", from.display()))?;
    for entry in entries {
        let path = entry?.path();
        if path.extension().is_some_and(|e| e == "png")
            && let Some(name) = path.file_name()
        {
            copy(&path, &to.join(name))?;
        }
    }
    Ok(())
}

impl Units {
    /// The unit folder of `split`'s `model`.
    pub fn unit(&self, split: &str, model: &str) -> PathBuf {
        self.dir.join(split).join(model)
    }

    /// The record of a unit, when it has one.
    pub fn record(&self, split: &str, model: &str) -> Option<Record> {
        let text = std::fs::read_to_string(self.unit(split, model).join("unit.json")).ok()?;
        serde_json::from_str(&text).ok()
    }

    /// The record of a unit of `recipe`; `None` when there is none, or it
    /// is another recipe's.
    fn own(&self, split: &str, model: &str, recipe: &Recipe) -> Option<Record> {
        self.record(split, model)
            .filter(|r| Self::stale(r, recipe).is_none())
    }

    /// The committed segments of the unit of `recipe` (none for another
    /// recipe's).
    fn committed_segments(&self, split: &str, model: &str, recipe: &Recipe) -> Vec<Segment> {
        self.own(split, model, recipe)
            .map(|r| r.segments)
            .unwrap_or_default()
    }

    /// Why a unit is not the study's, or `None` when it is.
    pub fn stale(record: &Record, recipe: &Recipe) -> Option<String> {
        let r = &record.recipe;
        let why = if r.split != recipe.split {
            format!("split {} instead of {}", r.split, recipe.split)
        } else if r.set != recipe.set {
            format!(
                "another generated set ({} instead of {})",
                r.set, recipe.set
            )
        } else if r.train != recipe.train {
            "other training settings (config.toml)".to_owned()
        } else if r.observed.to_bits() != recipe.observed.to_bits() {
            format!("observed {} instead of {}", r.observed, recipe.observed)
        } else {
            return None;
        };
        Some(why)
    }

    /// Copies the committed unit of `split`'s `model` into `run` when its
    /// recipe is `recipe`: a finished one's run files and recognition
    /// reports (into `rec_dir`, named `MODEL-METHOD.json`), or a partial
    /// one's last checkpoint and curve, unless the local run of the same
    /// settings is at `local_step` or further (a segment stopped midway
    /// here). `source` then says where the regenerated training data is.
    #[allow(clippy::too_many_arguments)]
    pub fn adopt(
        &self,
        split: &str,
        model: &str,
        recipe: &Recipe,
        run: &Path,
        rec_dir: &Path,
        local_step: Option<u64>,
        source: &dyn Fn(&Path) -> anyhow::Result<()>,
    ) -> anyhow::Result<Adopted> {
        let Some(record) = self.record(split, model) else {
            return Ok(Adopted::Nothing(None));
        };
        if let Some(why) = Self::stale(&record, recipe) {
            return Ok(Adopted::Nothing(Some(why)));
        }
        let unit = self.unit(split, model);
        std::fs::create_dir_all(run)?;
        match record.status {
            Status::Done => {
                for f in DONE_FILES {
                    copy(&unit.join(f), &run.join(f))?;
                }
                std::fs::create_dir_all(rec_dir)?;
                for entry in std::fs::read_dir(unit.join("recognition"))
                    .with_context(|| format!("cannot list {}/recognition", unit.display()))?
                {
                    let path = entry?.path();
                    if let Some(name) = path.file_name() {
                        copy(&path, &rec_dir.join(name))?;
                    }
                }
                // A finished run needs no checkpoint to be kept or read.
                let _ = std::fs::remove_file(run.join("last.safetensors"));
                source(run)?;
                Ok(Adopted::Done)
            }
            Status::Partial if local_step.is_some_and(|l| l >= record.gd_steps) => {
                Ok(Adopted::Nothing(None))
            }
            Status::Partial => {
                let step = record.gd_steps;
                copy(
                    &unit.join(format!("checkpoint-{step}.safetensors")),
                    &run.join("last.safetensors"),
                )?;
                copy(
                    &unit.join(format!("curve-{step}.csv")),
                    &run.join("curve.csv"),
                )?;
                copy(&unit.join("config.toml"), &run.join("config.toml"))?;
                let _ = std::fs::remove_file(run.join("metrics.json"));
                let _ = std::fs::remove_file(run.join("model.safetensors"));
                source(run)?;
                Ok(Adopted::Partial(step))
            }
        }
    }

    /// Commits a segment that left training unfinished: the run's
    /// checkpoint and curve at `segment.to_step`, written once.
    pub fn commit_partial(
        &self,
        split: &str,
        model: &str,
        recipe: &Recipe,
        run: &Path,
        segment: Segment,
    ) -> anyhow::Result<()> {
        if !self.may_write(split, model, recipe) {
            return Ok(());
        }
        let unit = self.unit(split, model);
        std::fs::create_dir_all(&unit)?;
        let step = segment.to_step;
        copy(
            &run.join("last.safetensors"),
            &unit.join(format!("checkpoint-{step}.safetensors")),
        )?;
        copy(
            &run.join("curve.csv"),
            &unit.join(format!("curve-{step}.csv")),
        )?;
        copy(&run.join("config.toml"), &unit.join("config.toml"))?;
        let mut segments = self.committed_segments(split, model, recipe);
        segments.push(segment);
        self.write(
            split,
            model,
            &Record::new(recipe, Status::Partial, step, segments),
        )?;
        // The previous segment's checkpoint is superseded.
        self.remove_partials(&unit, Some(step))
    }

    /// Whether results of `recipe` may be written to the unit: it has none
    /// yet, or its own. A unit of another recipe (the paper's, when a
    /// smaller study runs in a checkout) is never overwritten.
    pub fn may_write(&self, split: &str, model: &str, recipe: &Recipe) -> bool {
        self.record(split, model)
            .is_none_or(|r| Self::stale(&r, recipe).is_none())
    }

    /// Whether the unit of `split`'s `model` is committed finished, with
    /// this recipe.
    pub fn is_done(&self, split: &str, model: &str, recipe: &Recipe) -> bool {
        self.own(split, model, recipe)
            .is_some_and(|r| r.status == Status::Done)
    }

    /// The training since the last committed segment, for a run now at GD
    /// step `to` after `wall_ms` of training in all: a segment stopped
    /// midway and resumed is one segment, its time counted once.
    pub fn since_commit(
        &self,
        split: &str,
        model: &str,
        recipe: &Recipe,
        to: u64,
        wall_ms: f64,
    ) -> Segment {
        let done = self.committed_segments(split, model, recipe);
        let from = done.last().map_or(0, |s| s.to_step).min(to);
        let wall_s = wall_ms / 1e3 - done.iter().map(|s| s.wall_s).sum::<f64>();
        Segment {
            from_step: from,
            to_step: to,
            wall_s,
            ms_per_step: wall_s * 1e3 / to.saturating_sub(from).max(1) as f64,
            machine: machine(),
        }
    }

    /// Commits a finished unit: its run files, recognition reports and
    /// figures, and drops its partial checkpoints.
    pub fn commit_done(
        &self,
        split: &str,
        model: &str,
        recipe: &Recipe,
        done: Finished<'_>,
    ) -> anyhow::Result<()> {
        if !self.may_write(split, model, recipe) {
            return Ok(());
        }
        let unit = self.unit(split, model);
        let rec = unit.join("recognition");
        std::fs::create_dir_all(&rec)?;
        for f in DONE_FILES {
            copy(&done.run.join(f), &unit.join(f))?;
        }
        for (name, path) in done.recognitions {
            copy(path, &rec.join(name))?;
        }
        if let Some(dir) = done.plots {
            copy_pngs(dir, &unit.join("plots"))?;
        }
        let metrics: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(done.run.join("metrics.json"))?)?;
        let steps = metrics["gd_steps"].as_u64().unwrap_or(0);
        let mut segments = self.committed_segments(split, model, recipe);
        segments.push(done.segment);
        let record = Record {
            analysis_s: done.analysis_s,
            ..Record::new(recipe, Status::Done, steps, segments)
        };
        self.write(split, model, &record)?;
        self.remove_partials(&unit, None)
    }

    fn write(&self, split: &str, model: &str, record: &Record) -> anyhow::Result<()> {
        let path = self.unit(split, model).join("unit.json");
        mtdata_output::write_atomic(&path, serde_json::to_string_pretty(record)?.as_bytes())?;
        Ok(())
    }

    /// Removes the partial checkpoints and curves of `unit`, but for
    /// those of step `keep`.
    fn remove_partials(&self, unit: &Path, keep: Option<u64>) -> anyhow::Result<()> {
        for entry in std::fs::read_dir(unit)? {
            let path = entry?.path();
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            let Some(name) = name else { continue };
            let step = name
                .strip_prefix("checkpoint-")
                .and_then(|r| r.strip_suffix(".safetensors"))
                .or_else(|| {
                    name.strip_prefix("curve-")
                        .and_then(|r| r.strip_suffix(".csv"))
                })
                .and_then(|s| s.parse::<u64>().ok());
            if let Some(s) = step
                && Some(s) != keep
            {
                std::fs::remove_file(&path)?;
            }
        }
        Ok(())
    }
}
