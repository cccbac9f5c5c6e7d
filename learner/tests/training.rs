//! Training schedules, determinism, resume, checkpoints and evaluation, on
//! Case 1 with a small network so the tests run in seconds.
#![allow(clippy::unwrap_used)]

use std::ops::ControlFlow;
use std::path::Path;
use std::process::Command;

use mtdata_learner::{
    Checkpoint, Model, ModelKind, OptimizerKind, Preset, Schedule, TrainParams, Trainer, case1,
    evaluate,
};

fn small(kind: ModelKind, schedule: Schedule, optimizer: OptimizerKind) -> TrainParams {
    let mut p = Preset::Case1.params(kind);
    p.fast = 10;
    p.slow = 3;
    p.schedule = schedule;
    p.optimizer = optimizer;
    p.lr = 1e-3;
    p.epochs = 2;
    p.max_iter = 15;
    p.threshold = 0.0;
    p.steps = 30;
    p.log_every = 1;
    p
}

fn run_all(p: &TrainParams) -> (Vec<f32>, Vec<f64>) {
    let mut t = Trainer::new(p.check().unwrap(), &case1(), None).unwrap();
    let r = t.run(|_| ControlFlow::Continue(())).unwrap();
    assert!(r.finished);
    (
        t.network().params().to_vec(),
        r.curve.iter().map(|c| c.loss).collect(),
    )
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Training N updates equals training k, saving a checkpoint, loading it
/// and training the remaining N - k, bit for bit: the last weights, the
/// best weights and where they were reached, and the optimizer state.
#[test]
fn resume_continues_exactly() {
    let dir = tempfile::tempdir().unwrap();
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        for schedule in [Schedule::Algorithm1, Schedule::Batch] {
            for opt in [OptimizerKind::Sgd, OptimizerKind::Adam] {
                let p = small(kind, schedule, opt);
                let mut t = Trainer::new(p.check().unwrap(), &case1(), None).unwrap();
                let full_curve = t.run(|_| ControlFlow::Continue(())).unwrap().curve;
                let full = t.checkpoint();
                // Stop at update 23: mid-sequence for Algorithm 1 (15 per sequence).
                let mut t = Trainer::new(p.check().unwrap(), &case1(), None).unwrap();
                let r = t
                    .run(|s| {
                        if s.updates == 23 {
                            ControlFlow::Break(())
                        } else {
                            ControlFlow::Continue(())
                        }
                    })
                    .unwrap();
                assert!(!r.finished);
                let path = dir.path().join("last.safetensors");
                t.checkpoint().save(&path).unwrap();
                drop(t);
                let back = Checkpoint::load(&path).unwrap();
                assert_eq!(back.state.optimizer.step, 23);
                assert_eq!(back.state.curve_rows, r.curve.len() as u64);
                let mut t =
                    Trainer::resume(p.check().unwrap(), &case1(), back.model, back.state).unwrap();
                let r2 = t.run(|_| ControlFlow::Continue(())).unwrap();
                assert!(r2.finished);
                let ctx = format!("{kind:?} {schedule:?} {opt:?}");
                let resumed = t.checkpoint();
                assert_eq!(
                    bits(resumed.model.network.params()),
                    bits(full.model.network.params()),
                    "{ctx}"
                );
                let (a, b) = (
                    resumed.state.best.as_ref().unwrap(),
                    full.state.best.as_ref().unwrap(),
                );
                assert_eq!(bits(&a.params), bits(&b.params), "{ctx}");
                assert_eq!(a.mark(), b.mark(), "{ctx}");
                assert_eq!(
                    bits(&resumed.state.optimizer.m),
                    bits(&full.state.optimizer.m)
                );
                assert_eq!(
                    bits(&resumed.state.optimizer.v),
                    bits(&full.state.optimizer.v)
                );
                assert_eq!(resumed.state.position, full.state.position, "{ctx}");
                assert_eq!(resumed.state.curve_rows, full.state.curve_rows, "{ctx}");
                let last = r2.curve.last().unwrap().loss;
                assert_eq!(
                    last.to_bits(),
                    full_curve.last().unwrap().loss.to_bits(),
                    "{ctx}"
                );
            }
        }
    }
}

/// The checkpoint file holds the state exactly, and `model.safetensors`
/// (its best weights) loads as a model with those weights.
#[test]
fn checkpoint_round_trips_and_its_best_is_a_model_file() {
    let dir = tempfile::tempdir().unwrap();
    for opt in [OptimizerKind::Sgd, OptimizerKind::Adam] {
        let p = small(ModelKind::Mtgru, Schedule::Batch, opt);
        let mut t = Trainer::new(p.check().unwrap(), &case1(), None).unwrap();
        t.run(|_| ControlFlow::Continue(())).unwrap();
        let ck = t.checkpoint();
        let (last, best) = (
            dir.path().join("last.safetensors"),
            dir.path().join("model.safetensors"),
        );
        ck.save(&last).unwrap();
        ck.save_best(&best).unwrap();
        let back = Checkpoint::load(&last).unwrap();
        assert_eq!(back.state.wall_ms.to_bits(), ck.state.wall_ms.to_bits());
        assert_eq!(back, ck);
        assert_eq!(
            Model::load(&last).unwrap(),
            ck.model,
            "a model reader takes it"
        );
        assert_eq!(Model::load(&best).unwrap(), t.best_model());
        let err = Checkpoint::load(&best).unwrap_err().to_string();
        assert!(err.contains("not a training checkpoint"), "{err}");
    }
}

/// Batch: the best weights are those of the lowest forward-pass loss (the
/// loss of the weights before that step's update), found again by
/// evaluating them; here Adam at a high rate makes the last weights worse.
#[test]
fn batch_keeps_the_weights_of_the_lowest_loss() {
    let mut p = small(ModelKind::Mtrnn, Schedule::Batch, OptimizerKind::Adam);
    p.lr = 0.05;
    p.steps = 40;
    let mut t = Trainer::new(p.check().unwrap(), &case1(), None).unwrap();
    let r = t.run(|_| ControlFlow::Continue(())).unwrap();
    let best = t.state().best.clone().unwrap();
    let lowest = r.curve.iter().map(|c| c.loss).fold(f64::INFINITY, f64::min);
    let mean = |m: &Model| {
        let e = evaluate(m, &case1(), p.alpha).unwrap();
        e.iter().map(|s| s.loss).sum::<f64>() / e.len() as f64
    };
    let (best_loss, last_loss) = (mean(&t.best_model()), mean(&t.model()));
    println!("lowest curve loss {lowest}, best {best_loss}, last {last_loss}");
    assert!(best.loss <= lowest);
    assert!(
        (best_loss - best.loss).abs() <= 1e-6 * best.loss,
        "{best_loss} vs {best:?}"
    );
    assert!(
        last_loss > 1.2 * best_loss,
        "the setting must end worse than its best"
    );
    let at = r.curve.iter().position(|c| c.loss == best.loss).unwrap();
    assert_eq!(
        best.step, at as u64,
        "step k's loss is that of the weights after k updates"
    );
    assert_eq!(best.epoch, None);
}

/// Algorithm 1 scores the initial weights and each epoch end by the mean
/// loss over all sequences, and reports each epoch end to the callback.
#[test]
fn algorithm1_scores_epoch_ends() {
    let mut p = small(ModelKind::Mtrnn, Schedule::Algorithm1, OptimizerKind::Adam);
    p.epochs = 3;
    let mut t = Trainer::new(p.check().unwrap(), &case1(), None).unwrap();
    let mut ends = Vec::new();
    t.run(|s| {
        if s.epoch_end {
            ends.push((s.epoch, s.loss, s.updates));
        }
        ControlFlow::Continue(())
    })
    .unwrap();
    assert_eq!(ends.iter().map(|e| e.0).collect::<Vec<_>>(), [0, 1, 2]);
    let best = t.state().best.clone().unwrap();
    let (e, loss, step) = ends
        .iter()
        .copied()
        .fold((0, f64::INFINITY, 0), |a, b| if b.1 < a.1 { b } else { a });
    // Unless training made every epoch worse than the initial weights.
    assert_eq!(best.loss.to_bits(), loss.to_bits());
    assert_eq!(best.epoch, Some(e + 1));
    assert_eq!(best.step, step);
}

#[test]
fn same_seed_same_bits_and_thread_count_does_not_matter() {
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let mut p = small(kind, Schedule::Batch, OptimizerKind::Adam);
        p.threads = 1;
        let (a, _) = run_all(&p);
        let (b, _) = run_all(&p);
        p.threads = 2;
        let (c, _) = run_all(&p);
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(bits(&a), bits(&c), "{kind:?}: 1 vs 2 threads");
        p.seed = 1;
        let (d, _) = run_all(&p);
        assert_ne!(bits(&a), bits(&d), "another seed, other weights");
    }
}

/// The batch schedule over many sequences of unequal length (blocks of
/// columns, GEMM passes): the same bits on 1, 2 and 3 threads, and a
/// block partition that depends on the sequence count alone.
#[test]
fn many_sequences_in_blocks_give_the_same_bits_on_any_thread_count() {
    use mtdata_learner::bench::bench_data;
    use mtdata_learner::train::{Split, block_ranges};
    let ranges = block_ranges(100);
    assert_eq!(ranges.len(), 4);
    assert!(ranges.iter().all(|r| r.len() == 25));
    let mut data = bench_data(3, 100, 14);
    // Unequal lengths: sequence k keeps 6 + k % 9 of its 14 frames.
    for (k, s) in data.sequences.iter_mut().enumerate() {
        let keep = 6 + k % 9;
        s.values = s.values.rows(0, keep).into_owned();
    }
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let mut p = small(kind, Schedule::Batch, OptimizerKind::Adam);
        p.fast = 20;
        p.steps = 4;
        let mut runs = Vec::new();
        for threads in [1, 2, 3] {
            p.threads = threads;
            let mut t = Trainer::new(p.clone().check().unwrap(), &data, None).unwrap();
            let want = if threads == 1 {
                Split::One
            } else {
                Split::Blocks { blocks: 4, threads }
            };
            assert_eq!(t.split(), want);
            t.run(|_| ControlFlow::Continue(())).unwrap();
            runs.push(bits(t.network().params()));
        }
        assert_eq!(runs[0], runs[1], "{kind:?}: 1 vs 2 threads");
        assert_eq!(runs[0], runs[2], "{kind:?}: 1 vs 3 threads");
    }
}

/// The issue's "training on Case 1 lowers the loss monotonically on
/// average": over 300 batch steps, each 100-step window's mean loss is below
/// the previous one's.
#[test]
fn training_lowers_the_loss() {
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let mut p = small(kind, Schedule::Batch, OptimizerKind::Adam);
        p.fast = 20;
        p.steps = 300;
        let (_, curve) = run_all(&p);
        let means: Vec<f64> = curve
            .chunks(100)
            .map(|w| w.iter().sum::<f64>() / w.len() as f64)
            .collect();
        println!("{kind:?}: window means {means:?}");
        assert!(means.windows(2).all(|m| m[1] < m[0]), "{kind:?}: {means:?}");
        assert!(means[2] < 0.9 * means[0], "{kind:?}: {means:?}");
    }
}

#[test]
fn algorithm1_moves_on_at_the_threshold() {
    let mut p = small(ModelKind::Mtgru, Schedule::Algorithm1, OptimizerKind::Sgd);
    p.threshold = 100.0; // every loss is below it: no update at all
    let mut t = Trainer::new(p.check().unwrap(), &case1(), None).unwrap();
    let r = t.run(|_| ControlFlow::Continue(())).unwrap();
    assert_eq!(r.curve.len(), 4, "2 epochs x 2 sequences");
    assert!(r.curve.iter().all(|c| c.iterations == 0));
    assert_eq!(t.state().optimizer.step, 0);
    p.threshold = 0.0;
    let mut t = Trainer::new(p.check().unwrap(), &case1(), None).unwrap();
    let r = t.run(|_| ControlFlow::Continue(())).unwrap();
    assert!(
        r.curve.iter().all(|c| c.iterations == 15),
        "max_iter steps each"
    );
    assert_eq!(t.state().optimizer.step, 60);
    assert_eq!(r.curve[1].sequence, "seq2");
}

fn trained(kind: ModelKind) -> Model {
    let p = small(kind, Schedule::Batch, OptimizerKind::Adam);
    let mut t = Trainer::new(p.check().unwrap(), &case1(), None).unwrap();
    t.run(|_| ControlFlow::Continue(())).unwrap();
    t.model()
}

#[test]
fn saved_model_loads_back_with_identical_predictions() {
    let dir = tempfile::tempdir().unwrap();
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let model = trained(kind);
        let path = dir.path().join("model.safetensors");
        model.save(&path).unwrap();
        let back = Model::load(&path).unwrap();
        assert_eq!(back, model);
        for alpha in [0.0, 0.9] {
            let (a, b) = (
                evaluate(&model, &case1(), alpha).unwrap(),
                evaluate(&back, &case1(), alpha).unwrap(),
            );
            assert_eq!(a, b);
            assert_eq!(a[0].predictions.shape(), (99, 2));
            assert_eq!(a[1].slow_init_row, Some(1));
        }
        // No temporary file is left beside it.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}

#[test]
fn eval_reports_model_and_data_units() {
    let mut data = case1();
    for s in &mut data.sequences {
        s.values *= 10.0; // leaves [-1, 1], so it is normalised
    }
    let p = small(ModelKind::Mtgru, Schedule::Batch, OptimizerKind::Adam);
    let mut t = Trainer::new(p.check().unwrap(), &data, None).unwrap();
    t.run(|_| ControlFlow::Continue(())).unwrap();
    let model = t.model();
    assert!((model.normalization.channels[0].scale - 0.09).abs() < 1e-3);
    let e = evaluate(&model, &data, 0.9).unwrap();
    for s in &e {
        // Scale ~0.09 per channel: data-unit RMSE ~ model-unit RMSE / 0.09.
        let ratio = s.rmse_data / s.rmse;
        assert!((9.0..13.0).contains(&ratio), "{ratio}");
        assert!(
            (s.predictions_data[(3, 0)]
                - s.predictions[(3, 0)] / model.normalization.channels[0].scale
                - model.normalization.channels[0].offset)
                .abs()
                < 1e-9
        );
    }
    let open = evaluate(&model, &data, 0.0).unwrap();
    assert_ne!(open[0].loss, e[0].loss);
}

/// The checkpoint as Python's `safetensors.numpy` sees it: the issue's
/// names, `to x from` shapes, float32, and the metadata keys.
#[test]
fn python_reads_the_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/py/check_safetensors.py"
    );
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let model = trained(kind);
        let path = dir.path().join("model.safetensors");
        model.save(&path).unwrap();
        let out = Command::new("python3")
            .arg(script)
            .arg(&path)
            .output()
            .expect("python3 must be on PATH");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let tensors = json["tensors"].as_object().unwrap();
        let expected: Vec<(&str, Vec<u64>)> = match kind {
            ModelKind::Mtrnn => vec![
                ("fast.from_input", vec![10, 2]),
                ("fast.from_fast", vec![10, 10]),
                ("fast.from_slow", vec![10, 3]),
                ("fast.bias", vec![10]),
                ("slow.from_fast", vec![3, 10]),
                ("slow.from_slow", vec![3, 3]),
                ("slow.bias", vec![3]),
                ("output.from_fast", vec![2, 10]),
                ("output.bias", vec![2]),
                ("slow_init", vec![2, 3]),
            ],
            ModelKind::Mtgru => {
                let mut v = Vec::new();
                for g in ["reset", "update", "candidate"] {
                    v.push((format!("fast.{g}.from_input"), vec![10, 2]));
                    v.push((format!("fast.{g}.from_slow"), vec![10, 3]));
                    v.push((format!("fast.{g}.from_fast"), vec![10, 10]));
                    v.push((format!("fast.{g}.bias"), vec![10]));
                    v.push((format!("slow.{g}.from_fast"), vec![3, 10]));
                    v.push((format!("slow.{g}.from_slow"), vec![3, 3]));
                    v.push((format!("slow.{g}.bias"), vec![3]));
                }
                v.push(("output.from_fast".into(), vec![2, 10]));
                v.push(("output.bias".into(), vec![2]));
                v.push(("slow_init".into(), vec![2, 3]));
                let leaked: Vec<(&str, Vec<u64>)> =
                    v.into_iter().map(|(n, s)| (&*n.leak(), s)).collect();
                leaked
            }
        };
        assert_eq!(
            tensors.len(),
            expected.len(),
            "{kind:?}: {:?}",
            tensors.keys()
        );
        for (name, shape) in expected {
            let t = &tensors[name];
            assert_eq!(t["dtype"], "float32", "{name}");
            let got: Vec<u64> = t["shape"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_u64().unwrap())
                .collect();
            assert_eq!(got, shape, "{kind:?} {name}");
        }
        let meta = &json["metadata"];
        assert_eq!(meta["model"], kind.as_str());
        assert_eq!(meta["tau_slow"], "20");
        assert_eq!(meta["alpha"], "0.9");
        let channels: Vec<String> =
            serde_json::from_str(meta["channels"].as_str().unwrap()).unwrap();
        assert_eq!(channels, ["case1.x1", "case1.x2"]);
        let seqs: Vec<String> = serde_json::from_str(meta["sequences"].as_str().unwrap()).unwrap();
        assert_eq!(seqs, ["seq1", "seq2"]);
        let norm: serde_json::Value =
            serde_json::from_str(meta["normalization"].as_str().unwrap()).unwrap();
        assert_eq!(norm[1]["channel"], "case1.x2");
        assert!(norm[0]["offset"].is_number() && norm[0]["scale"].is_number());
    }
    let _ = Path::new(script);
}

/// `slow_init_decay` is AdamW's decoupled decay on the slow initial states
/// only: one batch update with it equals the update without it, then each
/// state times `1 - lr * decay`, and every other weight unchanged; over a
/// run the states end smaller.
#[test]
fn slow_init_decay_shrinks_only_the_slow_states() {
    let mut p = small(ModelKind::Mtgru, Schedule::Batch, OptimizerKind::Adam);
    p.steps = 1;
    p.lr = 0.01;
    let (free, _) = run_all(&p);
    p.slow_init_decay = 5.0;
    let (decayed, _) = run_all(&p);
    let t = Trainer::new(p.check().unwrap(), &case1(), None).unwrap();
    let si = t
        .network()
        .layout()
        .tensors
        .iter()
        .find(|t| t.name == "slow_init")
        .unwrap()
        .clone();
    let states = si.offset..si.offset + si.rows * si.cols;
    let keep = (1.0 - 0.01 * 5.0) as f32;
    let mut moved = 0;
    for (i, (a, b)) in free.iter().zip(&decayed).enumerate() {
        if states.contains(&i) {
            assert_eq!(*b, a * keep, "slow_init value {i}");
            moved += usize::from(*a != 0.0);
        } else {
            assert_eq!(a.to_bits(), b.to_bits(), "weight {i} is not decayed");
        }
    }
    assert!(moved > 0, "the first update moves the states");
    let norm = |v: &[f32]| v[states.clone()].iter().map(|x| x * x).sum::<f32>();
    p.steps = 30;
    let (long_decayed, _) = run_all(&p);
    p.slow_init_decay = 0.0;
    let (long_free, _) = run_all(&p);
    assert!(norm(&long_decayed) < norm(&long_free));
    // Negative or non-finite decay is refused by name.
    p.slow_init_decay = -1.0;
    let err = p.check().unwrap_err().to_string();
    assert!(err.contains("slow_init_decay"), "{err}");
}
