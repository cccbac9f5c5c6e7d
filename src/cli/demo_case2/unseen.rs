//! The held-out-commands split of `demo --case2`: verb x noun pairs never
//! trained, chosen so that every verb and every noun keeps trained pairs;
//! their recognition scored for seen and unseen pairs apart; and their
//! generation scored against the nominal demonstration (`synth icub
//! --variation 0`) beside two baselines built from trained demonstrations.
//!
//! A nearest neighbour can only answer a command it has seen, so it scores
//! 0 on unseen pairs by construction; a network whose command inputs
//! combine can, in principle, name and perform them. This is the paper's
//! abstraction claim in a form that can fail.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::bail;
use mtdata_dataset::dataset::Dataset;
use mtdata_learner::recognize::resample;
use mtdata_learner::{GenerateRequest, SequenceData, generate};
use mtdata_plot::charts::{Line, Marked, Panel};
use mtdata_run::analysis::codec::CommandCodec;
use mtdata_run::learn::train_data_for;
use mtdata_run::ops::Run;
use nalgebra::DMatrix;
use serde_json::{Value, json};

/// A verb and a noun, canonical.
pub type Pair = (String, String);

/// What the split holds out, and where its truth is.
#[derive(Debug, Clone)]
pub struct Unseen {
    /// The pairs no training sequence shows.
    pub pairs: Vec<Pair>,
    /// The nominal demonstration of every unseen pair at every location.
    pub truth: PathBuf,
    /// Each sequence's pair and location, by id (training and truth).
    pub shown: HashMap<String, (Pair, usize)>,
}

impl Unseen {
    /// Whether `pair` is held out.
    pub fn holds(&self, verb: &str, noun: &str) -> bool {
        self.pairs.iter().any(|(v, n)| v == verb && n == noun)
    }

    /// The pairs as `"verb noun"`, for results.json.
    pub fn names(&self) -> Vec<String> {
        self.pairs.iter().map(|(v, n)| format!("{v} {n}")).collect()
    }
}

/// The pairs to hold out of `verbs` x `nouns`: those given by hand
/// (`"lift ball,push cup"`, read with Table III's aliases), or the
/// Latin-square choice: verb `i` holds out noun `j` when `j - i = 1`
/// (mod 3), a third of the grid, one pair in three per verb and per noun.
/// Refused when a verb or a noun would keep fewer than two trained pairs
/// (one by hand), since the network could learn nothing of it.
pub fn choose(
    verbs: &[String],
    nouns: &[String],
    by_hand: Option<&str>,
) -> anyhow::Result<Vec<Pair>> {
    let pairs: Vec<Pair> = match by_hand {
        Some(text) => {
            let vocab = mtdata_vocab::Vocab::table3();
            let mut out: Vec<Pair> = Vec::new();
            for said in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
                let e = vocab.encode(said).map_err(|e| {
                    anyhow::anyhow!("--heldout-commands {said:?}: {e}; give pairs as \"verb noun\", comma-separated")
                })?;
                let (verb, noun) = (e.verb().to_owned(), e.noun().to_owned());
                if !verbs.contains(&verb) || !nouns.contains(&noun) {
                    bail!(
                        "--heldout-commands {said:?} is {verb} {noun}, which is not a pair of the set (verbs {}; nouns {})",
                        verbs.join(", "),
                        nouns.join(", ")
                    );
                }
                let pair = (verb, noun);
                if !out.contains(&pair) {
                    out.push(pair);
                }
            }
            if out.is_empty() {
                bail!("--heldout-commands is empty; give pairs as \"verb noun\", comma-separated");
            }
            out
        }
        None => {
            if verbs.len() < 3 || nouns.len() < 3 {
                bail!(
                    "--split commands chooses a third of the pairs so that every verb and noun keeps two trained pairs, which needs at least 3 verbs and 3 nouns (the set has {} and {}); add words, or choose the pairs with --heldout-commands",
                    verbs.len(),
                    nouns.len()
                );
            }
            (0..verbs.len())
                .flat_map(|i| (0..nouns.len()).map(move |j| (i, j)))
                .filter(|&(i, j)| (j + 3 - i % 3) % 3 == 1)
                .map(|(i, j)| (verbs[i].clone(), nouns[j].clone()))
                .collect()
        }
    };
    let least = if by_hand.is_some() { 1 } else { 2 };
    let kept = |is: &dyn Fn(&Pair) -> bool| {
        verbs
            .iter()
            .flat_map(|v| nouns.iter().map(move |n| (v.clone(), n.clone())))
            .filter(|p| is(p) && !pairs.contains(p))
            .count()
    };
    for v in verbs {
        if kept(&|p| p.0 == *v) < least {
            bail!(
                "holding out {} leaves the verb {v:?} with too few trained pairs (at least {least}); hold out fewer of its pairs",
                names(&pairs)
            );
        }
    }
    for n in nouns {
        if kept(&|p| p.1 == *n) < least {
            bail!(
                "holding out {} leaves the noun {n:?} with too few trained pairs (at least {least}); hold out fewer of its pairs",
                names(&pairs)
            );
        }
    }
    Ok(pairs)
}

fn names(pairs: &[Pair]) -> String {
    let all: Vec<String> = pairs.iter().map(|(v, n)| format!("{v} {n}")).collect();
    all.join(", ")
}

/// Accuracy of a `recognize --json` report for seen and unseen commands
/// apart: `{"command": {"seen", "unseen"}, "verb": ..., "noun": ...,
/// "judged": {"seen", "unseen"}}`. Every sequence with a recorded command
/// counts, whether or not the method could answer it.
pub fn accuracy(rec: &Value, unseen: &Unseen) -> Value {
    let items = rec["sequences"].as_array().cloned().unwrap_or_default();
    let mut n = [0usize; 2];
    let mut right = [[0usize; 3]; 2];
    for s in &items {
        let (Some(rv), Some(rn)) = (s["recorded_verb"].as_str(), s["recorded_noun"].as_str())
        else {
            continue;
        };
        let k = usize::from(unseen.holds(rv, rn));
        n[k] += 1;
        let (dv, dn) = (s["decoded_verb"].as_str(), s["decoded_noun"].as_str());
        let verb = dv == Some(rv);
        let noun = dn == Some(rn);
        right[k][0] += usize::from(verb && noun);
        right[k][1] += usize::from(verb);
        right[k][2] += usize::from(noun);
    }
    let frac = |k: usize, i: usize| (n[k] > 0).then(|| right[k][i] as f64 / n[k] as f64);
    let slot = |i: usize| json!({ "seen": frac(0, i), "unseen": frac(1, i) });
    json!({
        "command": slot(0),
        "verb": slot(1),
        "noun": slot(2),
        "judged": { "seen": n[0], "unseen": n[1] },
    })
}

/// The mean of `seqs`, each resampled to `t_len`; `None` when empty.
fn mean_of(seqs: &[&SequenceData], t_len: usize) -> Option<DMatrix<f64>> {
    let first = seqs.first()?;
    let mut sum = DMatrix::zeros(t_len, first.values.ncols());
    for s in seqs {
        sum += resample(s.values.as_view(), t_len);
    }
    Some(sum / seqs.len() as f64)
}

/// Squared error and count per joint group and over all joints.
#[derive(Debug, Clone, Default)]
struct Errors {
    groups: Vec<(String, f64, usize)>,
}

impl Errors {
    fn add(&mut self, group: &str, se: f64) {
        match self.groups.iter_mut().find(|g| g.0 == group) {
            Some(g) => {
                g.1 += se;
                g.2 += 1;
            }
            None => self.groups.push((group.to_owned(), se, 1)),
        }
    }

    fn json(&self) -> Value {
        let (se, n) = self
            .groups
            .iter()
            .fold((0.0, 0usize), |(s, k), g| (s + g.1, k + g.2));
        let rmse = |se: f64, n: usize| (n > 0).then(|| (se / n as f64).sqrt());
        let groups: serde_json::Map<String, Value> = self
            .groups
            .iter()
            .map(|g| (g.0.clone(), json!(rmse(g.1, g.2))))
            .collect();
        json!({ "all": rmse(se, n), "groups": groups })
    }
}

/// The joint channels (not the command's) of a model and their groups
/// (the part of the name before the first dot).
fn joints(channels: &[String], commands: &[usize]) -> Vec<(usize, String)> {
    (0..channels.len())
        .filter(|c| !commands.contains(c))
        .map(|c| (c, mtdata_dataset::layout::group_of(&channels[c]).to_owned()))
        .collect()
}

/// One unseen demonstration, generated and built every way, data units.
struct Attempt {
    id: String,
    pair: Pair,
    location: usize,
    truth: DMatrix<f64>,
    /// By name: network from p = 0, from the mean state, mean verb, additive.
    made: Vec<(&'static str, DMatrix<f64>)>,
}

/// The training and truth sequences, in the model's channels.
struct Sets<'a> {
    train: &'a [SequenceData],
    truth: &'a [SequenceData],
}

/// The baselines and the network's attempts at every truth sequence.
fn attempts(
    run: &Run,
    sets: &Sets<'_>,
    unseen: &Unseen,
    commands: &CommandCodec,
    command_idx: &[usize],
) -> anyhow::Result<Vec<Attempt>> {
    let (train, truth) = (sets.train, sets.truth);
    let model = &run.model;
    let row_of: HashMap<&str, usize> = model
        .sequences
        .iter()
        .enumerate()
        .map(|(r, id)| (id.as_str(), r))
        .collect();
    let mut out = Vec::new();
    for t in truth {
        let Some(((verb, noun), location)) = unseen.shown.get(&t.id).cloned() else {
            bail!("internal: truth sequence {} has no recorded pair", t.id);
        };
        let t_len = t.values.nrows();
        let at = |keep: &dyn Fn(&Pair) -> bool| -> Vec<&SequenceData> {
            train
                .iter()
                .filter(|s| {
                    unseen
                        .shown
                        .get(&s.id)
                        .is_some_and(|(p, l)| *l == location && keep(p))
                })
                .collect()
        };
        let same_verb = at(&|p| p.0 == verb);
        let same_noun = at(&|p| p.1 == noun);
        let everything = at(&|_| true);
        let (Some(mv), Some(mn), Some(all)) = (
            mean_of(&same_verb, t_len),
            mean_of(&same_noun, t_len),
            mean_of(&everything, t_len),
        ) else {
            bail!(
                "no trained demonstration at location {location} shares the verb or noun of {verb} {noun}"
            );
        };
        let additive = &mv + &mn - &all;
        let mut made = Vec::new();
        let pinned: Vec<(usize, f64)> = command_idx
            .iter()
            .copied()
            .zip(commands.encode(&format!("{verb} {noun}"))?)
            .collect();
        // The mean learned slow state of the training sequences at this
        // location that share the verb or the noun.
        let rows: Vec<usize> = same_verb
            .iter()
            .chain(&same_noun)
            .filter_map(|s| row_of.get(s.id.as_str()).copied())
            .collect();
        let slow = model.network.spec().sizes.slow;
        let mut mean = vec![0.0; slow];
        for &r in &rows {
            let p = mtdata_learner::recognize::learned_state(model, r);
            mean.iter_mut()
                .zip(p)
                .for_each(|(m, v)| *m += v / rows.len() as f64);
        }
        for (name, state) in [
            ("network_from_zero", None),
            ("network_from_mean_state", Some(mean)),
        ] {
            let req = GenerateRequest {
                slow_init_row: None,
                slow_state: state,
                recording: t.values.clone(),
                steps: t_len,
                alpha: 1.0,
                pinned: pinned.clone(),
            };
            made.push((name, generate(model, &req)?));
        }
        made.push(("mean_verb", mv));
        made.push(("additive", additive));
        out.push(Attempt {
            id: t.id.clone(),
            pair: (verb, noun),
            location,
            truth: t.values.clone(),
            made,
        });
    }
    Ok(out)
}

/// The data a generation needs, read once per model.
struct GenerationInput<'a> {
    train: (&'a Dataset, &'a Path),
    unseen: &'a Unseen,
    /// Where to draw a few unseen commands, generated against the truth.
    plots: Option<&'a Path>,
}

/// A model of the split, trained and recognised.
pub struct Trained<'a> {
    pub run: &'a Run,
    /// Its training dataset.
    pub train: &'a Path,
    /// Its `candidates` report on the held-out set.
    pub candidates: &'a Value,
    /// Where its figures go (after the run's own, which replace their folder).
    pub figures: Option<&'a Path>,
}

/// The unseen pairs of one model, after its recognitions: the fitted slow
/// states of seen and unseen pairs drawn, and the generation scored. The
/// model-free baselines go once into `baseline.generation`; the model's
/// figures are returned, for its `generation` key.
pub fn generate_and_draw(
    on: &Trained<'_>,
    u: &Unseen,
    baseline: &mut serde_json::Map<String, Value>,
) -> anyhow::Result<Value> {
    let name = on.run.kind();
    if let Some(dir) = on.figures {
        let title = format!(
            "{}: fitted slow states of held-out demonstrations (candidates), seen and unseen pairs",
            name.to_uppercase()
        );
        state_plot(on.candidates, u, dir, &title)?;
    }
    crate::cli::report::status(format!(
        "generate the {} unseen commands with {}",
        u.pairs.len(),
        on.run.dir.display()
    ));
    let dataset = Dataset::read(on.train)?;
    let input = GenerationInput {
        train: (&dataset, on.train),
        unseen: u,
        plots: on.figures,
    };
    let mut g = generation(on.run, &input)?;
    if !baseline.contains_key("generation") {
        baseline.insert(
            "generation".to_owned(),
            json!({ "mean_verb": g["mean_verb"], "additive": g["additive"] }),
        );
    }
    if let Some(o) = g.as_object_mut() {
        o.remove("mean_verb");
        o.remove("additive");
    }
    Ok(g)
}

/// Generation of every unseen command at every location by `run`, scored
/// by RMSE (degrees, frames 1.., the joints) against its nominal
/// demonstration, beside the baselines: `network_from_zero`,
/// `network_from_mean_state`, `mean_verb` and `additive`, each `{"all",
/// "groups": {...}}`, `demonstrations`, and `trained_from_own_state` (the
/// reference: trained sequences generated from their own states).
fn generation(run: &Run, input: &GenerationInput<'_>) -> anyhow::Result<Value> {
    let model = &run.model;
    let truth_set = Dataset::read(&input.unseen.truth)?;
    let Some(commands) = CommandCodec::of_dataset(&truth_set, &input.unseen.truth)? else {
        bail!("{} has no command channels", input.unseen.truth.display());
    };
    let Some(command_idx) = commands.indices(&model.channels) else {
        bail!(
            "the model was not trained on the command channels {}",
            commands.columns.join(", ")
        );
    };
    let train = train_data_for(input.train.0, input.train.1, &model.channels)?.sequences;
    let truth = train_data_for(&truth_set, &input.unseen.truth, &model.channels)?.sequences;
    let sets = Sets {
        train: &train,
        truth: &truth,
    };
    let tried = attempts(run, &sets, input.unseen, &commands, &command_idx)?;
    let joints = joints(&model.channels, &command_idx);
    let mut errors: Vec<(&str, Errors)> = Vec::new();
    for a in &tried {
        for (name, m) in &a.made {
            let e = match errors.iter_mut().find(|e| e.0 == *name) {
                Some(e) => &mut e.1,
                None => {
                    errors.push((name, Errors::default()));
                    &mut errors.last_mut().expect("just pushed").1
                }
            };
            for t in 1..a.truth.nrows() {
                for (c, g) in &joints {
                    e.add(g, (m[(t, *c)] - a.truth[(t, *c)]).powi(2));
                }
            }
        }
    }
    if let Some(dir) = input.plots {
        plot(dir, run, &tried, &joints)?;
    }
    let mut out = serde_json::Map::new();
    for (name, e) in &errors {
        out.insert((*name).to_owned(), e.json());
    }
    out.insert(
        "trained_from_own_state".to_owned(),
        own_states(run, &train, &joints, &command_idx)?,
    );
    out.insert("demonstrations".to_owned(), json!(tried.len()));
    Ok(Value::Object(out))
}

/// The reference for the unseen figures: every training sequence generated
/// the same way (closed loop from its first frame, its command pinned) from
/// its own learned slow state, against its own recording. What the network
/// reaches on commands it was trained on; its gap to the unseen figures is
/// what composition costs.
fn own_states(
    run: &Run,
    train: &[SequenceData],
    joints: &[(usize, String)],
    command_idx: &[usize],
) -> anyhow::Result<Value> {
    let model = &run.model;
    let mut e = Errors::default();
    for (row, id) in model.sequences.iter().enumerate() {
        let Some(seq) = train.iter().find(|s| s.id == *id) else {
            continue;
        };
        let t_len = seq.values.nrows();
        let req = GenerateRequest {
            slow_init_row: Some(row),
            slow_state: None,
            recording: seq.values.clone(),
            steps: t_len,
            alpha: 1.0,
            pinned: command_idx
                .iter()
                .map(|&c| (c, seq.values[(0, c)]))
                .collect(),
        };
        let made = generate(model, &req)?;
        for t in 1..t_len {
            for (c, g) in joints {
                e.add(g, (made[(t, *c)] - seq.values[(t, *c)]).powi(2));
            }
        }
    }
    Ok(e.json())
}

/// Generated against truth for the first three unseen demonstrations: the
/// four joints that move most in the truth, one panel each.
fn plot(
    dir: &Path,
    run: &Run,
    tried: &[Attempt],
    joints: &[(usize, String)],
) -> anyhow::Result<()> {
    let model = &run.model;
    let kind = model.network.spec().kind.as_str().to_uppercase();
    for a in tried.iter().take(3) {
        let spread = |c: usize| {
            let col = a.truth.column(c);
            col.max() - col.min()
        };
        let mut chosen: Vec<usize> = joints.iter().map(|(c, _)| *c).collect();
        chosen.sort_by(|&x, &y| spread(y).total_cmp(&spread(x)));
        chosen.truncate(4);
        let line = |label: &str, m: &DMatrix<f64>, c: usize| Line {
            label: label.to_owned(),
            points: (0..m.nrows()).map(|t| (t as f64, m[(t, c)])).collect(),
        };
        let panels: Vec<Panel> = chosen
            .iter()
            .map(|&c| {
                let mut lines = vec![line("truth (nominal)", &a.truth, c)];
                for (name, m) in &a.made {
                    lines.push(line(&name.replace('_', " "), m, c));
                }
                Panel {
                    title: model.channels[c].clone(),
                    y_desc: "deg".to_owned(),
                    lines,
                    under: Vec::new(),
                }
            })
            .collect();
        let title = format!(
            "{kind}: the unseen command \"{} {}\" at location {}, generated (closed loop) against its nominal demonstration",
            a.pair.0, a.pair.1, a.location
        );
        mtdata_plot::figure::panels(
            dir,
            &format!("generated-{}", a.id.replace(['#', '+'], "_")),
            &title,
            "step",
            &panels,
            2,
        )?;
    }
    Ok(())
}

/// The fitted slow states of a `candidates` report in the plane of their
/// first two principal components, coloured seen or unseen and marked by
/// verb: whether the states of unseen pairs land among their verb's.
pub fn state_plot(rec: &Value, unseen: &Unseen, dir: &Path, title: &str) -> anyhow::Result<()> {
    let items = rec["sequences"].as_array().cloned().unwrap_or_default();
    let mut states: Vec<Vec<f64>> = Vec::new();
    let mut who: Vec<(bool, String, String)> = Vec::new();
    for s in &items {
        let (Some(v), Some(n), Some(p)) = (
            s["recorded_verb"].as_str(),
            s["recorded_noun"].as_str(),
            s["state"].as_array(),
        ) else {
            continue;
        };
        states.push(p.iter().filter_map(Value::as_f64).collect());
        who.push((unseen.holds(v, n), v.to_owned(), n.to_owned()));
    }
    if states.len() < 3 || states[0].len() < 2 {
        return Ok(());
    }
    let x = DMatrix::from_fn(states.len(), states[0].len(), |i, k| states[i][k]);
    let pca = mtdata_learner::Pca::fit(&x, 2)?;
    let proj = pca.transform(&x)?;
    let mut verbs: Vec<String> = Vec::new();
    let points: Vec<Marked> = who
        .iter()
        .enumerate()
        .map(|(i, (u, v, n))| {
            let marker = match verbs.iter().position(|w| w == v) {
                Some(k) => k,
                None => {
                    verbs.push(v.clone());
                    verbs.len() - 1
                }
            };
            Marked {
                label: if *u {
                    format!("{v} {n}")
                } else {
                    String::new()
                },
                at: (proj[(i, 0)], proj[(i, 1)]),
                colour: usize::from(*u),
                marker,
            }
        })
        .collect();
    let colours = ["seen pair".to_owned(), "unseen pair".to_owned()];
    let verbs: Vec<String> = verbs.iter().map(|v| format!("verb: {v}")).collect();
    mtdata_plot::figure::scatter(
        dir,
        "slow-states-seen-unseen",
        title,
        ("PC1", "PC2"),
        &points,
        (&colours, &verbs),
    )?;
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn words(n: usize, stem: &str) -> Vec<String> {
        (0..n).map(|i| format!("{stem}{i}")).collect()
    }

    #[test]
    fn the_latin_square_holds_out_a_third_and_keeps_two_pairs_per_word() {
        for (v, n) in [(3, 3), (9, 9), (4, 5), (5, 3)] {
            let (verbs, nouns) = (words(v, "v"), words(n, "n"));
            let held = choose(&verbs, &nouns, None).unwrap();
            let kept = |is: &dyn Fn(&Pair) -> bool| {
                verbs
                    .iter()
                    .flat_map(|a| nouns.iter().map(move |b| (a.clone(), b.clone())))
                    .filter(|p| is(p) && !held.contains(p))
                    .count()
            };
            for w in &verbs {
                assert!(kept(&|p| p.0 == *w) >= 2, "{v}x{n}: {w}");
                assert!(held.iter().any(|p| p.0 == *w), "{v}x{n}: {w} holds one out");
            }
            for w in &nouns {
                assert!(kept(&|p| p.1 == *w) >= 2, "{v}x{n}: {w}");
            }
            let third = (v * n) as f64 / 3.0;
            assert!(
                (held.len() as f64 - third).abs() <= v as f64 / 3.0 + 1.0,
                "{v}x{n}: {}",
                held.len()
            );
        }
        let nine = choose(&words(9, "v"), &words(9, "n"), None).unwrap();
        assert_eq!(nine.len(), 27);
        assert!(choose(&words(2, "v"), &words(9, "n"), None).is_err());
    }

    #[test]
    fn hand_chosen_pairs_are_read_with_aliases_and_checked() {
        let verbs = vec!["lift".to_owned(), "push".to_owned()];
        let nouns = vec!["ball".to_owned(), "cup".to_owned()];
        let held = choose(&verbs, &nouns, Some("lift the ball, push cup")).unwrap();
        assert_eq!(
            held,
            [
                ("lift".to_owned(), "ball".to_owned()),
                ("push".to_owned(), "cup".to_owned())
            ]
        );
        let err = choose(&verbs, &nouns, Some("lift ball,lift cup"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("\"lift\""), "{err}");
        assert!(choose(&verbs, &nouns, Some("lift hammer")).is_err());
        assert!(choose(&verbs, &nouns, Some(" , ")).is_err());
    }

    #[test]
    fn accuracy_counts_seen_and_unseen_pairs_apart() {
        let unseen = Unseen {
            pairs: vec![("lift".to_owned(), "cup".to_owned())],
            truth: PathBuf::new(),
            shown: HashMap::new(),
        };
        let item = |rv: &str, rn: &str, dv: &str, dn: &str| json!({"recorded_verb": rv, "recorded_noun": rn, "decoded_verb": dv, "decoded_noun": dn});
        let rec = json!({"sequences": [
            item("lift", "cup", "lift", "ball"),
            item("lift", "cup", "lift", "cup"),
            item("lift", "ball", "lift", "ball"),
            item("push", "cup", "lift", "cup"),
        ]});
        let acc = accuracy(&rec, &unseen);
        assert_eq!(acc["judged"], json!({"seen": 2, "unseen": 2}));
        assert_eq!(acc["command"], json!({"seen": 0.5, "unseen": 0.5}));
        assert_eq!(acc["verb"], json!({"seen": 0.5, "unseen": 1.0}));
        assert_eq!(acc["noun"], json!({"seen": 1.0, "unseen": 0.5}));
    }
}
