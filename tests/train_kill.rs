#![allow(clippy::unwrap_used)]
//! `mtdata train` killed for real: SIGKILL mid-run (also at random instants,
//! many inside a checkpoint's writes) and SIGINT, each followed by `--resume`,
//! end with the same best and last weights, optimizer state, curve and
//! metrics as an uninterrupted run, bit for bit. Training is deterministic,
//! so nothing less is right. Only wall times may differ.
//!
//! The networks are small (F 10, S 2 on Case 1) and the learner is built
//! optimised even in the test profile (Cargo.toml), so a GD step takes well
//! under a millisecond. Each schedule is therefore given thousands of steps,
//! a second or two of training, so that a kill sent a fraction of a second
//! after the first checkpoint lands mid-run even on a loaded machine (which
//! slows the trainer at least as much as the test). A run too short for
//! that fails and says so.

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use mtdata_learner::{Checkpoint, CurveRow, Model};

use crate::common::{mtdata, ok, show};

const SIZES: [&str; 4] = ["--fast", "10", "--slow", "2"];

fn case1(dir: &Path) {
    ok(mtdata(&["synth", "case1", "-o", "c1.parquet"], dir));
}

fn spawn(dir: &Path, args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_mtdata"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// `train c1.parquet SETTING... EXTRA...`.
fn train_args<'a>(setting: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["train", "c1.parquet"];
    args.extend_from_slice(&SIZES);
    args.extend_from_slice(setting);
    args.extend_from_slice(extra);
    args
}

/// Waits until `path` exists, failing if the process ends first.
fn wait_for(path: &Path, child: &mut Child) {
    let start = Instant::now();
    while !path.exists() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("train ended ({status}) before {} existed", path.display());
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no {}",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// SIGKILL (what `Child::kill` sends on Unix), then reap.
fn kill9(child: &mut Child) -> ExitStatus {
    let _ = child.kill();
    child.wait().unwrap()
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn curve(run: &Path) -> Vec<CurveRow> {
    csv::Reader::from_path(run.join("curve.csv"))
        .unwrap()
        .deserialize()
        .map(Result::unwrap)
        .collect()
}

fn metrics(run: &Path) -> serde_json::Value {
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("metrics.json")).unwrap()).unwrap();
    let o = m.as_object_mut().unwrap();
    o.remove("wall_ms");
    o.remove("ms_per_gd_step");
    m
}

/// GD steps in the checkpoint of `run`.
fn checkpoint_step(run: &Path) -> u64 {
    Checkpoint::load(&run.join("last.safetensors"))
        .unwrap()
        .state
        .optimizer
        .step
}

/// Everything but wall time equal, bit for bit: the last weights, the best
/// weights and where they were reached, the optimizer, the position, the
/// model file of the best weights, the curve and the metrics.
fn assert_same_run(full: &Path, part: &Path) {
    let (a, b) = (
        Checkpoint::load(&full.join("last.safetensors")).unwrap(),
        Checkpoint::load(&part.join("last.safetensors")).unwrap(),
    );
    let (ma, mb) = (&a.model, &b.model);
    assert_eq!(
        bits(ma.network.params()),
        bits(mb.network.params()),
        "last weights"
    );
    assert_eq!(ma.network.spec(), mb.network.spec());
    assert_eq!(ma.alpha.to_bits(), mb.alpha.to_bits());
    assert_eq!(
        (&ma.channels, &ma.sequences, &ma.normalization),
        (&mb.channels, &mb.sequences, &mb.normalization)
    );
    let (sa, sb) = (&a.state, &b.state);
    assert_eq!(sa.optimizer.kind, sb.optimizer.kind);
    assert_eq!(sa.optimizer.step, sb.optimizer.step);
    assert_eq!(bits(&sa.optimizer.m), bits(&sb.optimizer.m), "adam m");
    assert_eq!(bits(&sa.optimizer.v), bits(&sb.optimizer.v), "adam v");
    assert_eq!(sa.position, sb.position);
    assert_eq!(sa.curve_rows, sb.curve_rows);
    let (ba, bb) = (sa.best.as_ref().unwrap(), sb.best.as_ref().unwrap());
    assert_eq!(ba.loss.to_bits(), bb.loss.to_bits(), "best loss");
    assert_eq!(
        (ba.step, ba.epoch),
        (bb.step, bb.epoch),
        "where the best was"
    );
    assert_eq!(bits(&ba.params), bits(&bb.params), "best weights");
    let (fa, fb) = (
        Model::load(&full.join("model.safetensors")).unwrap(),
        Model::load(&part.join("model.safetensors")).unwrap(),
    );
    assert_eq!(bits(fa.network.params()), bits(&ba.params));
    assert_eq!(bits(fb.network.params()), bits(&bb.params));
    let strip = |rows: Vec<CurveRow>| -> Vec<_> {
        rows.into_iter()
            .map(|r| {
                (
                    r.epoch,
                    r.sequence,
                    r.iterations,
                    r.loss.to_bits(),
                    r.rmse.to_bits(),
                )
            })
            .collect()
    };
    let (ca, cb) = (strip(curve(full)), strip(curve(part)));
    assert_eq!(ca.len() as u64, sa.curve_rows);
    assert_eq!(ca, cb, "curve.csv");
    assert_eq!(metrics(full), metrics(part), "metrics.json");
    assert_eq!(metrics(part)["finished"], true);
}

/// Waits for the first checkpoint of `run` and returns its GD step, failing
/// if that is already the end (`total` steps): the run was too short to be
/// stopped mid-training.
fn wait_for_first_checkpoint(run: &Path, child: &mut Child, total: u64) -> u64 {
    wait_for(&run.join("last.safetensors"), child);
    let first = checkpoint_step(run);
    assert!(
        first < total,
        "the first checkpoint is the last (GD step {first} of {total}): lengthen the run"
    );
    first
}

/// Trains `setting` whole into `full`, then into `part` with a kill -9 a
/// little after its first checkpoint, resumes `part`, and compares. Returns
/// the folder holding both.
fn kill_then_resume(setting: &[&str]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    case1(d);
    let full = d.join("full");
    ok(mtdata(&train_args(setting, &["-o", "full"]), d));
    let total = checkpoint_step(&full);

    let part = d.join("part");
    let mut child = spawn(
        d,
        &train_args(setting, &["--checkpoint-every", "0.2", "-o", "part"]),
    );
    let first = wait_for_first_checkpoint(&part, &mut child, total);
    // Past the checkpoint, so that the kill loses work the resume redoes.
    std::thread::sleep(Duration::from_millis(150));
    let status = kill9(&mut child);
    assert_eq!(
        status.signal(),
        Some(9),
        "train must still run when killed ({status}; first checkpoint at GD step {first} of {total})"
    );
    let at = checkpoint_step(&part);
    println!(
        "{setting:?}: first checkpoint at GD step {first}, killed with one at {at} of {total}"
    );
    assert!(at > 0 && at < total, "{at} of {total}");

    let out = mtdata(&["train", "c1.parquet", "--resume", "part"], d);
    assert!(out.status.success(), "{}", show(&out));
    assert_same_run(&full, &part);
    dir
}

#[test]
fn kill_9_batch_mtrnn_adam() {
    kill_then_resume(&[
        "--model",
        "mtrnn",
        "--schedule",
        "batch",
        "--optimizer",
        "adam",
        "--lr",
        "0.01",
        "--steps",
        "4000",
    ]);
}

#[test]
fn kill_9_algorithm1_mtgru_adam() {
    // 4 epochs x 2 sequences x 100 steps, about 0.3 s an epoch: the first
    // checkpoint may be the clock's or an epoch end, and the kill lands
    // mid-epoch or at one.
    kill_then_resume(&[
        "--model",
        "mtgru",
        "--schedule",
        "algorithm1",
        "--optimizer",
        "adam",
        "--lr",
        "0.01",
        "--epochs",
        "4",
        "--max-iter",
        "100",
        "--threshold",
        "0",
    ]);
}

#[test]
fn kill_9_algorithm1_mtrnn_sgd() {
    kill_then_resume(&[
        "--model",
        "mtrnn",
        "--schedule",
        "algorithm1",
        "--optimizer",
        "sgd",
        "--lr",
        "0.01",
        "--epochs",
        "3",
        "--max-iter",
        "400",
        "--threshold",
        "0",
    ]);
}

#[test]
fn kill_9_batch_mtgru_sgd() {
    kill_then_resume(&[
        "--model",
        "mtgru",
        "--schedule",
        "batch",
        "--optimizer",
        "sgd",
        "--lr",
        "0.05",
        "--steps",
        "1200",
    ]);
}

/// `--until-plateau` stops the killed and resumed run at the step the
/// uninterrupted one stopped at, well before `--steps`: the resume takes
/// the setting from config.toml and the rule's memory from the checkpoint.
/// A patience of 1200 keeps the run going until step 5477, about 2 s with
/// the learner optimised in the test build, so the kill lands mid-run (a
/// patience of 1000 stops at step 1759, too soon for that).
#[test]
fn kill_9_batch_until_plateau_stops_at_the_same_step() {
    let dir = kill_then_resume(&[
        "--model",
        "mtrnn",
        "--schedule",
        "batch",
        "--optimizer",
        "adam",
        "--lr",
        "0.01",
        "--steps",
        "8000",
        "--until-plateau",
        "1200",
    ]);
    let (full, part) = (dir.path().join("full"), dir.path().join("part"));
    let stopped = &metrics(&part)["stopped"];
    assert_eq!(stopped["reason"], "plateau", "{stopped}");
    assert!(stopped["step"].as_u64().unwrap() < 8000, "{stopped}");
    let plateau = |run: &Path| {
        Checkpoint::load(&run.join("last.safetensors"))
            .unwrap()
            .state
            .plateau
    };
    assert!(plateau(&full).is_some());
    assert_eq!(plateau(&full), plateau(&part));
}

/// A small deterministic generator for the kill delays (the real timing
/// varies anyway).
struct XorShift(u64);

impl XorShift {
    fn below(&mut self, n: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % n
    }
}

/// A checkpoint after every GD step, so the process spends most of its time
/// writing one, and kill -9 at random instants: many land inside the
/// writes. Every resume continues, and the end is the uninterrupted run's.
///
/// The kills come within about 2 s (the delays add up to 1.7 s), and the
/// 3000 steps take longer than that even where a checkpoint costs next to
/// nothing (3.7 s on tmpfs; about 9 s with a disk's fsync), so all of them
/// land mid-run. The last resume then finishes at the default checkpoint
/// interval, which changes no bits: the uninterrupted run takes only its
/// final checkpoint.
#[test]
fn kill_9_at_random_instants_including_checkpoint_writes() {
    let setting = [
        "--model",
        "mtrnn",
        "--schedule",
        "batch",
        "--optimizer",
        "adam",
        "--lr",
        "0.01",
        "--steps",
        "3000",
        "--seed",
        "3",
    ];
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    case1(d);
    // A curve row every step, so that kills also land between a
    // checkpoint's curve.csv and its last.safetensors.
    std::fs::write(d.join("log.toml"), "log_every = 1\n").unwrap();
    let setting = [&setting[..], &["--config", "log.toml"]].concat();
    let full = d.join("full");
    ok(mtdata(&train_args(&setting, &["-o", "full"]), d));
    let part: PathBuf = d.join("part");
    let every = ["--checkpoint-every", "0.001"];
    let mut child = spawn(
        d,
        &train_args(&setting, &[&every[..], &["-o", "part"]].concat()),
    );
    wait_for(&part.join("last.safetensors"), &mut child);
    let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
    let mut kills = Vec::new();
    let mut finished = false;
    const KILLS: usize = 12;
    for n in 1..=KILLS {
        let delay = 20 + rng.below(300);
        std::thread::sleep(Duration::from_millis(delay));
        let status = kill9(&mut child);
        if status.success() {
            finished = true;
            break;
        }
        assert_eq!(status.signal(), Some(9), "{status}");
        // Signs of a kill inside a checkpoint: a temporary file that was
        // never renamed, or curve rows past the checkpoint's.
        let temporaries = std::fs::read_dir(&part)
            .unwrap()
            .filter(|e| {
                let name = e.as_ref().unwrap().file_name();
                !name.to_string_lossy().ends_with(".csv")
                    && !name.to_string_lossy().ends_with(".json")
                    && !name.to_string_lossy().ends_with(".toml")
                    && !name.to_string_lossy().ends_with(".safetensors")
            })
            .count();
        let ck = Checkpoint::load(&part.join("last.safetensors")).unwrap();
        let ahead = curve(&part).len() as u64 - ck.state.curve_rows;
        kills.push((delay, ck.state.optimizer.step, temporaries, ahead));
        if n < KILLS {
            let mut resume = vec!["train", "c1.parquet", "--resume", "part"];
            resume.extend_from_slice(&every);
            child = spawn(d, &resume);
        }
    }
    if !finished {
        ok(mtdata(&["train", "c1.parquet", "--resume", "part"], d));
    }
    println!(
        "kills (delay ms, checkpoint step, temporary files so far, curve rows ahead): {kills:?}"
    );
    assert!(kills.len() >= 3, "too few kills landed: {kills:?}");
    assert_same_run(&full, &part);
}

/// A stop signal and what follows: `signals` is a shell snippet run once
/// the first checkpoint exists, with `$P` the trainer's pid. The trainer
/// must save, say so and how to continue, exit `code` (128 + the signal),
/// and the saved run must resume to the uninterrupted run's bits.
fn signalled_saves_and_resumes(signals: &str, name: &str, code: i32) {
    const STEPS: u64 = 4000;
    let steps = STEPS.to_string();
    let setting = [
        "--model",
        "mtrnn",
        "--schedule",
        "batch",
        "--optimizer",
        "adam",
        "--lr",
        "0.01",
        "--steps",
        &steps,
    ];
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    case1(d);
    let mut child = spawn(
        d,
        &train_args(&setting, &["--checkpoint-every", "0.2", "-o", "part"]),
    );
    let part = d.join("part");
    // The handlers are installed before training, so before any checkpoint.
    wait_for_first_checkpoint(&part, &mut child, STEPS);
    let sent = Command::new("sh")
        .args(["-c", signals])
        .env("P", child.id().to_string())
        .status()
        .unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    let (stdout, stderr) = (crate::common::stdout(&out), crate::common::stderr(&out));
    assert_eq!(out.status.code(), Some(code), "{}", show(&out));
    assert!(stdout.contains(&format!("stopped by {name}")), "{stdout}");
    assert!(
        stderr.contains(&format!("interrupted by {name} after"))
            && stderr.contains("--resume part"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("error:") && !stderr.contains("exiting now"),
        "{stderr}"
    );
    assert_eq!(metrics(&part)["finished"], false);
    let at = checkpoint_step(&part);
    assert!(at > 0 && at < STEPS, "{at}");

    ok(mtdata(&train_args(&setting, &["-o", "full"]), d));
    ok(mtdata(&["train", "c1.parquet", "--resume", "part"], d));
    assert_same_run(&d.join("full"), &part);
}

/// Ctrl-C in a terminal, and `timeout -s INT`, send SIGINT to the process
/// and to its group: two signals about 1 ms apart are one request. Before,
/// the second one made train exit 130 before the first had saved.
#[test]
fn sigint_twice_1_ms_apart_saves_and_exits_130() {
    signalled_saves_and_resumes("kill -INT $P; sleep 0.001; kill -INT $P", "SIGINT", 130);
}

/// SIGTERM is what SLURM, Kubernetes, systemd, Ray and `timeout` send.
/// Before, it ended train at once, with no checkpoint.
#[test]
fn sigterm_saves_and_exits_143() {
    signalled_saves_and_resumes("kill -TERM $P", "SIGTERM", 143);
}

/// SIGHUP: the terminal or SSH session closed.
#[test]
fn sighup_saves_and_exits_129() {
    signalled_saves_and_resumes("kill -HUP $P", "SIGHUP", 129);
}

/// A dataset whose one batch GD step takes seconds at F 1024: 48
/// sequences of 2000 steps. Written with the library's writer. (16 took
/// about 2 s on an AVX-512 machine: the step could end, and its checkpoint
/// be written, just as the test's second signal came.)
fn slow_step_dataset(path: &Path) {
    use mtdata_dataset::dataset::{Dataset, Sequence};
    let (n, t_len) = (48, 2000);
    let sequences = (0..n)
        .map(|k| Sequence {
            id: format!("s{k}"),
            command: None,
            split: None,
            stamp_ns: (0..t_len as i64).map(|t| t * 10_000_000).collect(),
            values: (0..t_len)
                .flat_map(|t| {
                    let x = (t as f64 * 0.01 + k as f64).sin();
                    [x, 0.5 * x]
                })
                .collect(),
            frames: Vec::new(),
        })
        .collect();
    Dataset {
        channels: vec!["a".into(), "b".into()],
        sequences,
        meta: mtdata_dataset::meta::Meta::new(),
    }
    .write(path)
    .unwrap();
}

/// A second signal more than a second after the first means "now": train
/// exits at once with 128 + the signal, says that it did not save, and
/// leaves no checkpoint it did not finish. The first GD step here takes
/// seconds (F 1024, 48 x 2000 steps: about 300 G multiply-adds), so both
/// signals come inside it.
#[test]
fn second_sigint_2_s_later_exits_without_saving() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    slow_step_dataset(&d.join("long.parquet"));
    let mut child = spawn(
        d,
        &[
            "train",
            "long.parquet",
            "--schedule",
            "batch",
            "--steps",
            "3",
            "--fast",
            "1024",
            "--slow",
            "4",
            "-o",
            "run",
        ],
    );
    let run = d.join("run");
    wait_for(&run.join("config.toml"), &mut child);
    let sent = Command::new("sh")
        .args(["-c", "kill -INT $P; sleep 2; kill -INT $P"])
        .env("P", child.id().to_string())
        .status()
        .unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    let stderr = crate::common::stderr(&out);
    assert!(
        !stderr.contains("interrupted by SIGINT after"),
        "the first GD step ended within 2 s, so the second signal found the run saved: lengthen the step\n{}",
        show(&out)
    );
    assert_eq!(out.status.code(), Some(130), "{}", show(&out));
    assert!(
        stderr.contains("SIGINT: stopping after the GD step in progress and saving"),
        "{stderr}"
    );
    assert!(
        stderr.contains("exiting now, without saving; run keeps its last checkpoint"),
        "{stderr}"
    );
    assert!(!run.join("last.safetensors").exists());
}
