//! What each budget of `demo --case2` runs, and the user's overrides.

use anyhow::bail;
use mtdata_learner::{ModelKind, OptimizerKind, Preset, Schedule, TrainOverlay, TrainParams};

/// `demo --case2` flags that change the generated set or the training.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// `synth icub --verbs`.
    pub verbs: Option<String>,
    /// `synth icub --objects`.
    pub objects: Option<String>,
    /// `synth icub --locations`.
    pub locations: Option<usize>,
    /// `synth icub --repeats` (the last repeat is held out).
    pub repeats: Option<usize>,
    /// `synth icub --seed`.
    pub seed: Option<u64>,
    /// Most batch steps (training still stops earlier at a plateau).
    pub steps: Option<usize>,
    /// Fast context units, instead of the budget's.
    pub fast: Option<usize>,
    /// Slow context units, instead of the budget's.
    pub slow: Option<usize>,
    /// `--split`: which held-out tests run.
    pub split: Option<String>,
    /// `--heldout-commands`: the pairs the commands split holds out.
    pub heldout_commands: Option<String>,
    /// `--encoder`: how commands become numbers.
    pub encoder: Option<String>,
    /// `--models`: which models train.
    pub models: Option<String>,
    /// `--slow-init-decay`: decay of the learned slow initial states.
    pub slow_init_decay: Option<f64>,
}

/// A held-out test of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Split {
    /// The last repeat of every command (`heldout`).
    Repeats,
    /// Every demonstration at one location (`heldout_location`).
    Locations,
    /// Verb x noun pairs never trained (`heldout_commands`).
    Commands,
}

impl Split {
    /// Its key in results.json and its units' folder.
    pub fn key(self) -> &'static str {
        match self {
            Split::Repeats => "heldout",
            Split::Locations => "heldout_location",
            Split::Commands => "heldout_commands",
        }
    }
}

/// One budget, after the overrides.
#[derive(Debug, Clone)]
pub struct Plan {
    pub verbs: String,
    pub objects: String,
    pub locations: usize,
    pub repeats: usize,
    pub seed: u64,
    /// The training preset (the model kind is set per run).
    pub preset: Preset,
    /// The settings over the preset, as `mtdata train` flags would give them.
    pub train: TrainOverlay,
    /// Settings over `train` for MTGRU runs only (the quick budget's, from its sweep).
    pub mtgru: TrainOverlay,
    /// Recognise one demonstration per command (at rotating locations)
    /// rather than all: the paper budget's 486 held-out demonstrations at
    /// 81 candidates each would take many hours.
    pub one_per_command: bool,
    /// The most GD steps per unit of training, so that each finishes
    /// within a session (`None`: one unit per model).
    pub unit_steps: Option<u64>,
    /// The held-out tests, in the order they run.
    pub splits: Vec<Split>,
    /// The pairs the commands split holds out, by hand (`None`: chosen).
    pub heldout_commands: Option<String>,
    /// How commands become numbers (`table3` by default).
    pub encoder: String,
    /// The models to train, in order.
    pub models: Vec<ModelKind>,
}

/// A comma-separated `--FLAG` list of the `known` names, each once, in
/// the order given; an unknown or empty list is refused with the names.
fn list_of<T: PartialEq + Copy>(
    flag: &str,
    text: &str,
    known: &[(&str, T)],
) -> anyhow::Result<Vec<T>> {
    let names: Vec<&str> = known.iter().map(|k| k.0).collect();
    let mut out = Vec::new();
    for word in text.split(',').map(str::trim).filter(|w| !w.is_empty()) {
        let Some(&(_, value)) = known.iter().find(|k| k.0 == word) else {
            bail!(
                "--{flag} {word:?} is not one of {}; give any of them, comma-separated",
                names.join(", ")
            );
        };
        if !out.contains(&value) {
            out.push(value);
        }
    }
    if out.is_empty() {
        bail!(
            "--{flag} is empty; give any of {}, comma-separated",
            names.join(", ")
        );
    }
    Ok(out)
}

pub fn plan(quick: bool, o: &Overrides) -> anyhow::Result<Plan> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let adam = TrainOverlay {
        optimizer: Some(OptimizerKind::Adam),
        lr: Some(1e-3),
        schedule: Some(Schedule::Batch),
        clip: Some(1.0),
        threads: Some(threads),
        ..TrainOverlay::default()
    };
    // The quick budget's MTGRU settings come from a 16-trial Ray Tune sweep over F, tau_s and
    // the learning rate on its own data (bench/sweep_case2.py, docs/guide/python.md): F 60,
    // tau_s 5 and lr 8e-4 recognise 92.6% of the held-out commands (mean of 3 seeds) where F 40,
    // tau_s 20 and lr 1e-3 recognise 88.9%. For MTRNN the same settings fell to 74.1% from
    // 87.7%, so MTRNN keeps the budget's own. The sweep chose them for the quick set as it is,
    // so a run that changes the set, the sizes, the encoder or the slow-state decay keeps the
    // budget's own settings (and the runs documented with such changes stay reproducible).
    let as_swept = o.verbs.is_none()
        && o.objects.is_none()
        && o.locations.is_none()
        && o.repeats.is_none()
        && o.fast.is_none()
        && o.slow.is_none()
        && o.encoder.is_none()
        && o.slow_init_decay.is_none();
    let mtgru = if quick && as_swept {
        TrainOverlay {
            fast: Some(60),
            tau_slow: Some(5.0),
            lr: Some(8e-4),
            ..TrainOverlay::default()
        }
    } else {
        TrainOverlay::default()
    };
    let (verbs, objects, locations, repeats, steps, preset, train) = if quick {
        // 3 x 3 commands at 3 locations, 4 demonstrations each: 3 to train, 1 held out.
        // Three locations, so that the held-out location (the middle one) lies between
        // trained ones: with two, holding one out means the other arm.
        let train = TrainOverlay {
            fast: Some(40),
            slow: Some(6),
            until_plateau: Some(300),
            ..adam
        };
        (
            "lift,push,point",
            "ball,cup,car",
            3,
            4,
            4000,
            Preset::Case1,
            train,
        )
    } else {
        // The paper's 9 x 9 commands at 6 locations, one demonstration each to train as in
        // the paper (486) and one held out; Table IV's sizes (F 450, S 8).
        let train = TrainOverlay {
            until_plateau: Some(200),
            ..adam
        };
        ("all", "all", 6, 2, 5000, Preset::Case2, train)
    };
    // Sizes given on the command line replace the budget's (the preset's for paper).
    let train = TrainOverlay {
        fast: o.fast.or(train.fast),
        slow: o.slow.or(train.slow),
        slow_init_decay: o.slow_init_decay.or(train.slow_init_decay),
        steps: Some(o.steps.unwrap_or(steps)),
        ..train
    };
    let plan = Plan {
        verbs: o.verbs.clone().unwrap_or_else(|| verbs.to_owned()),
        objects: o.objects.clone().unwrap_or_else(|| objects.to_owned()),
        locations: o.locations.unwrap_or(locations),
        repeats: o.repeats.unwrap_or(repeats),
        seed: o.seed.unwrap_or(0),
        preset,
        train,
        mtgru,
        one_per_command: !quick,
        // On this 2-core machine a batch step of the paper's 486 demonstrations
        // took 263 ms (MTRNN) and about 750 ms (MTGRU): 2500 steps are about 11
        // and 31 minutes, well within a session.
        unit_steps: (!quick).then_some(2500),
        splits: list_of(
            "split",
            o.split.as_deref().unwrap_or("repeats,locations"),
            &[
                ("repeats", Split::Repeats),
                ("locations", Split::Locations),
                ("commands", Split::Commands),
            ],
        )?,
        heldout_commands: o.heldout_commands.clone(),
        encoder: o.encoder.clone().unwrap_or_else(|| "table3".to_owned()),
        models: list_of(
            "models",
            o.models.as_deref().unwrap_or("mtrnn,mtgru"),
            &[("mtrnn", ModelKind::Mtrnn), ("mtgru", ModelKind::Mtgru)],
        )?,
    };
    if plan.heldout_commands.is_some() && !plan.splits.contains(&Split::Commands) {
        bail!(
            "--heldout-commands chooses the pairs of the commands split; add commands to --split (e.g. --split repeats,commands)"
        );
    }
    plan.encoder
        .parse::<mtdata_vocab::encoder::EncoderChoice>()
        .map_err(|e| anyhow::anyhow!("--encoder: {e}"))?;
    if plan.repeats < 2 {
        bail!(
            "--repeats {}: the study trains on every repeat but the last and holds the last one out, so it needs at least 2",
            plan.repeats
        );
    }
    if plan.locations == 0 {
        bail!("--locations must be at least 1");
    }
    Ok(plan)
}

impl Plan {
    /// The settings of one model's run.
    pub fn params(&self, kind: ModelKind) -> TrainParams {
        let flags = TrainOverlay {
            model: Some(kind),
            ..self.train.clone()
        };
        let mut params = mtdata_run::train::resolve(self.preset, None, &flags);
        if kind == ModelKind::Mtgru {
            params.apply(&self.mtgru);
        }
        params
    }

    /// The generated set, for results.json and the units' recipes. The
    /// encoder and the hand-chosen held-out pairs are there only when not
    /// the defaults, so that recipes written before them stay the same.
    pub fn set_json(&self) -> serde_json::Value {
        let mut set = serde_json::json!({
            "verbs": self.verbs, "objects": self.objects, "locations": self.locations,
            "repeats": self.repeats, "seed": self.seed,
        });
        if self.encoder != "table3" {
            set["encoder"] = serde_json::json!(self.encoder);
        }
        if let Some(h) = &self.heldout_commands {
            set["heldout_commands"] = serde_json::json!(h);
        }
        set
    }

    /// The settings over the preset, for results.json: only those set.
    /// MTGRU's own settings over these are under `mtgru`, when it has any.
    pub fn settings_json(&self) -> serde_json::Value {
        let set = |overlay: &TrainOverlay| {
            let mut json = serde_json::to_value(overlay).unwrap_or_default();
            if let Some(map) = json.as_object_mut() {
                map.retain(|_, v| !v.is_null());
            }
            json
        };
        let mut json = set(&self.train);
        if let Some(map) = json.as_object_mut() {
            map.insert("preset".into(), serde_json::json!(self.preset));
            let mtgru = set(&self.mtgru);
            if mtgru.as_object().is_some_and(|m| !m.is_empty()) {
                map.insert("mtgru".into(), mtgru);
            }
        }
        json
    }
}
