//! `until_plateau`: the batch schedule stops when the best loss stalls, a
//! resumed run stops at the same step, and the setting is checked.
#![allow(clippy::unwrap_used)]

use std::ops::ControlFlow;

use mtdata_learner::{
    Checkpoint, Error, ModelKind, OptimizerKind, PLATEAU_FALL, Preset, Schedule, StopReason,
    TrainParams, Trainer, case1,
};

/// Case 1, F 10, S 3, Adam 0.01: the loss falls fast, then stalls well
/// before 3000 steps.
fn stalling(kind: ModelKind, patience: usize) -> TrainParams {
    let mut p = Preset::Case1.params(kind);
    p.fast = 10;
    p.slow = 3;
    p.schedule = Schedule::Batch;
    p.optimizer = OptimizerKind::Adam;
    p.lr = 0.01;
    p.steps = 3000;
    p.log_every = 7;
    p.until_plateau = Some(patience);
    p
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The stop is where the rule says: the forward losses, replayed through
/// the rule by hand, first go `patience` steps without a 1% fall there.
#[test]
fn stops_before_the_cap_where_the_losses_say() {
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let p = stalling(kind, 20);
        let mut t = Trainer::new(p.check().unwrap(), &case1(), None).unwrap();
        let mut losses = Vec::new();
        let r = t
            .run(|s| {
                losses.push(s.loss);
                ControlFlow::Continue(())
            })
            .unwrap();
        let stop = t.state().position.batch_step;
        println!("{kind:?}: stopped at step {stop} of {}", p.steps);
        assert_eq!(r.stopped, StopReason::Plateau, "{kind:?}");
        assert!(r.finished);
        assert!(stop < p.steps, "{kind:?}: {stop}");
        assert_eq!(losses.len(), stop);
        // Replay: step k (from 1) has losses[k - 1].
        let (mut ref_loss, mut ref_step) = (f64::INFINITY, 0);
        let mut first = None;
        for (i, &l) in losses.iter().enumerate() {
            if l < ref_loss * (1.0 - PLATEAU_FALL) {
                (ref_loss, ref_step) = (l, i + 1);
            }
            if i + 1 - ref_step >= 20 {
                first = Some(i + 1);
                break;
            }
        }
        assert_eq!(first, Some(stop), "{kind:?}");
        let mark = t.state().plateau.unwrap();
        assert_eq!((mark.loss, mark.step), (Some(ref_loss), stop - 20));
        // The last step has a curve row though 7 does not divide it.
        assert_eq!(r.curve.last().unwrap().iterations, stop, "{kind:?}");
    }
}

/// Stopped after k steps (mid-run, the step before the stop, and at the
/// stop itself), saved, loaded and resumed: the same stop, weights, best
/// and rule memory as an uninterrupted run, bit for bit.
#[test]
fn a_resumed_run_stops_at_the_same_step() {
    let dir = tempfile::tempdir().unwrap();
    let p = stalling(ModelKind::Mtrnn, 20);
    let mut t = Trainer::new(p.check().unwrap(), &case1(), None).unwrap();
    let full_report = t.run(|_| ControlFlow::Continue(())).unwrap();
    let full = t.checkpoint();
    let stop = full.state.position.batch_step as u64;
    assert_eq!(full_report.stopped, StopReason::Plateau);
    for k in [1, stop / 2, stop - 1, stop] {
        let mut t = Trainer::new(p.check().unwrap(), &case1(), None).unwrap();
        let r = t
            .run(|s| {
                if s.updates == k {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            })
            .unwrap();
        assert_eq!(r.stopped, StopReason::Interrupted, "k {k}");
        assert!(!r.finished);
        let path = dir.path().join("last.safetensors");
        t.checkpoint().save(&path).unwrap();
        let back = Checkpoint::load(&path).unwrap();
        assert_eq!(back.state.plateau, t.state().plateau, "k {k}");
        let mut t = Trainer::resume(p.check().unwrap(), &case1(), back.model, back.state).unwrap();
        let r2 = t.run(|_| ControlFlow::Continue(())).unwrap();
        assert_eq!(r2.stopped, StopReason::Plateau, "k {k}");
        let resumed = t.checkpoint();
        assert_eq!(resumed.state.position, full.state.position, "k {k}");
        assert_eq!(resumed.state.optimizer.step, stop, "k {k}");
        assert_eq!(resumed.state.plateau, full.state.plateau, "k {k}");
        assert_eq!(
            bits(resumed.model.network.params()),
            bits(full.model.network.params()),
            "k {k}"
        );
        let (a, b) = (
            resumed.state.best.as_ref().unwrap(),
            full.state.best.as_ref().unwrap(),
        );
        assert_eq!(a.mark(), b.mark(), "k {k}");
        assert_eq!(bits(&a.params), bits(&b.params), "k {k}");
        assert_eq!(resumed.state.curve_rows, full.state.curve_rows, "k {k}");
    }
    // A run resumed after it stopped stops again at once.
    let mut t = Trainer::resume(p.check().unwrap(), &case1(), full.model, full.state).unwrap();
    let r = t.run(|_| ControlFlow::Continue(())).unwrap();
    assert_eq!(r.stopped, StopReason::Plateau);
    assert!(r.curve.is_empty());
    assert_eq!(t.state().optimizer.step, stop);
}

/// Without the setting nothing changes: no rule memory, all steps.
#[test]
fn without_it_the_schedule_runs_every_step() {
    let mut p = stalling(ModelKind::Mtrnn, 20);
    p.until_plateau = None;
    p.steps = 150;
    let mut t = Trainer::new(p.check().unwrap(), &case1(), None).unwrap();
    let r = t.run(|_| ControlFlow::Continue(())).unwrap();
    assert_eq!(r.stopped, StopReason::Steps);
    assert_eq!(t.state().position.batch_step, 150);
    assert_eq!(t.state().plateau, None);
}

#[test]
fn bad_settings_are_named() {
    let mut p = stalling(ModelKind::Mtrnn, 0);
    let Err(Error::InvalidParam { field, value, .. }) = p.check() else {
        panic!("0 accepted");
    };
    assert_eq!((field, value.as_str()), ("until_plateau", "0"));
    p.until_plateau = Some(50);
    p.schedule = Schedule::Algorithm1;
    let e = p.check().unwrap_err().to_string();
    assert!(
        e.contains("until_plateau") && e.contains("batch") && e.contains("algorithm1"),
        "{e}"
    );
    // It round-trips through config.toml, and an old config.toml without
    // it reads as off.
    p.schedule = Schedule::Batch;
    let text = p.to_toml();
    assert!(text.contains("until_plateau = 50"), "{text}");
    assert_eq!(TrainParams::from_toml(&text).unwrap(), p);
    p.until_plateau = None;
    let text = p.to_toml();
    assert!(!text.contains("until_plateau"), "{text}");
    assert_eq!(TrainParams::from_toml(&text).unwrap().until_plateau, None);
}
