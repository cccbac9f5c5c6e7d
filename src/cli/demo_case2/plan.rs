//! What each budget of `demo --case2` runs, and the user's overrides.

use anyhow::bail;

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
}

/// One budget, after the overrides.
#[derive(Debug, Clone)]
pub struct Plan {
    pub verbs: String,
    pub objects: String,
    pub locations: usize,
    pub repeats: usize,
    pub seed: u64,
    /// `mtdata train` flags (besides dataset, model and output).
    pub train: Vec<String>,
    /// Recognise one demonstration per command (at rotating locations)
    /// rather than all: the paper budget's 486 held-out demonstrations at
    /// 81 candidates each would take many hours.
    pub one_per_command: bool,
}

pub fn plan(quick: bool, o: &Overrides) -> anyhow::Result<Plan> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (verbs, objects, locations, repeats, steps, mut train) = if quick {
        // 3 x 3 commands at 3 locations, 4 demonstrations each: 3 to train, 1 held out.
        // Three locations, so that the held-out location (the middle one) lies between
        // trained ones: with two, holding one out means the other arm.
        (
            "lift,push,point",
            "ball,cup,car",
            3,
            4,
            4000,
            vec!["--fast", "40", "--slow", "6", "--until-plateau", "300"],
        )
    } else {
        // The paper's 9 x 9 commands at 6 locations, one demonstration each to train as in
        // the paper (486) and one held out; Table IV's sizes (F 450, S 8).
        (
            "all",
            "all",
            6,
            2,
            5000,
            vec!["--preset", "case2", "--until-plateau", "200"],
        )
    };
    train.extend([
        "--optimizer",
        "adam",
        "--lr",
        "1e-3",
        "--schedule",
        "batch",
        "--clip",
        "1",
    ]);
    let mut train: Vec<String> = train.into_iter().map(str::to_owned).collect();
    // Sizes given on the command line replace the budget's (the preset's for paper).
    for (flag, value) in [("--fast", o.fast), ("--slow", o.slow)] {
        let Some(v) = value else { continue };
        match train.iter().position(|f| f == flag) {
            Some(i) => train[i + 1] = v.to_string(),
            None => train.extend([flag.to_owned(), v.to_string()]),
        }
    }
    train.extend([
        "--steps".to_owned(),
        o.steps.unwrap_or(steps).to_string(),
        "--threads".to_owned(),
        threads.to_string(),
    ]);
    let plan = Plan {
        verbs: o.verbs.clone().unwrap_or_else(|| verbs.to_owned()),
        objects: o.objects.clone().unwrap_or_else(|| objects.to_owned()),
        locations: o.locations.unwrap_or(locations),
        repeats: o.repeats.unwrap_or(repeats),
        seed: o.seed.unwrap_or(0),
        train,
        one_per_command: !quick,
    };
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
