//! Times GD steps and trains the paper's Case 1, for measuring the learner.
//!
//! ```text
//! cargo run --release -p mtdata-learner --example case1 -- bench [--case case1|case2] \
//!     [--model mtrnn|mtgru] [--threads N] [--steps N]
//! cargo run --release -p mtdata-learner --example case1 -- fit --model mtgru --schedule batch \
//!     --optimizer adam --lr 1e-3 [--steps 5000] [--epochs 30] [--threads 2]
//! ```
#![allow(clippy::unwrap_used)]

use std::ops::ControlFlow;
use std::time::Instant;

use mtdata_learner::bench::{BenchSpec, GdStep};
use mtdata_learner::{ModelKind, Preset, TrainOverlay, Trainer, case1, evaluate};

fn arg<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(String::as_str)
}

fn bench(args: &[String]) {
    let case = arg(args, "--case").unwrap_or("case1");
    let preset = if case == "case2" {
        Preset::Case2
    } else {
        Preset::Case1
    };
    let steps: usize = arg(args, "--steps").map_or(300, |s| s.parse().unwrap());
    let threads: usize = arg(args, "--threads").map_or(1, |s| s.parse().unwrap());
    let kinds = match arg(args, "--model") {
        Some("mtrnn") => vec![ModelKind::Mtrnn],
        Some("mtgru") => vec![ModelKind::Mtgru],
        _ => vec![ModelKind::Mtrnn, ModelKind::Mtgru],
    };
    for kind in kinds {
        let mut spec = BenchSpec::paper(preset, kind, steps);
        spec.threads = threads;
        let mut step = GdStep::new(&spec).unwrap();
        let mut times = Vec::new();
        let mut phases = [Vec::new(), Vec::new(), Vec::new()];
        for i in 0..steps + 20 {
            let t0 = Instant::now();
            step.forward().unwrap();
            let t1 = Instant::now();
            step.backward().unwrap();
            let t2 = Instant::now();
            step.update();
            if i >= 20 {
                times.push(t0.elapsed().as_secs_f64() * 1e3);
                phases[0].push((t1 - t0).as_secs_f64() * 1e3);
                phases[1].push((t2 - t1).as_secs_f64() * 1e3);
                phases[2].push(t2.elapsed().as_secs_f64() * 1e3);
            }
        }
        for p in &mut phases {
            p.sort_by(f64::total_cmp);
        }
        let mid = |p: &Vec<f64>| p[p.len() / 2];
        println!(
            "  medians: forward {:.4}, backward (with weight GEMMs) {:.4}, update {:.4} ms",
            mid(&phases[0]),
            mid(&phases[1]),
            mid(&phases[2])
        );
        times.sort_by(f64::total_cmp);
        println!(
            "{case} {}: ms per GD step median {:.4} min {:.4} max {:.4} ({} steps, T = 100)",
            kind.as_str(),
            times[times.len() / 2],
            times[0],
            times[times.len() - 1],
            times.len()
        );
    }
}

fn fit(args: &[String]) {
    let kind = match arg(args, "--model").unwrap_or("mtgru") {
        "mtrnn" => ModelKind::Mtrnn,
        _ => ModelKind::Mtgru,
    };
    let mut p = Preset::Case1.params(kind);
    let mut toml = String::new();
    for key in ["schedule", "optimizer"] {
        if let Some(v) = arg(args, &format!("--{key}")) {
            toml += &format!("{key} = \"{v}\"\n");
        }
    }
    for key in [
        "lr", "steps", "epochs", "threads", "seed", "alpha", "clip", "max_iter",
    ] {
        if let Some(v) = arg(args, &format!("--{key}")) {
            toml += &format!("{key} = {v}\n");
        }
    }
    p.apply(&TrainOverlay::from_toml(&toml).unwrap());
    let params = p.check().unwrap();
    let data = case1();
    let mut trainer = Trainer::new(params.clone(), &data, None).unwrap();
    let t0 = Instant::now();
    let report = trainer.run(|_| ControlFlow::Continue(())).unwrap();
    let secs = t0.elapsed().as_secs_f64();
    let every = (report.curve.len() / 20).max(1);
    for (i, r) in report.curve.iter().enumerate() {
        if i % every == 0 || i + 1 == report.curve.len() || r.epoch < 1 {
            println!(
                "epoch {:5} {:4} iters {:5} loss {:.6} rmse {:.5}",
                r.epoch, r.sequence, r.iterations, r.loss, r.rmse
            );
        }
    }
    if let Some(b) = &trainer.state().best {
        println!("best: loss {:.6} after {} updates", b.loss, b.step);
    }
    for (which, model) in [("last", trainer.model()), ("best", trainer.best_model())] {
        for alpha in [params.alpha, 0.0] {
            for e in evaluate(&model, &data, alpha).unwrap() {
                println!(
                    "eval {which} alpha {alpha}: {} loss {:.6} rmse {:.5}",
                    e.sequence, e.loss, e.rmse
                );
            }
        }
    }
    println!("{} updates in {secs:.2} s", trainer.state().optimizer.step);
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    match args.get(1).map(String::as_str) {
        Some("bench") => bench(&args),
        Some("fit") => fit(&args),
        _ => eprintln!(
            "usage: case1 bench [--case case1|case2] | fit [--model ..] [--schedule ..] ..."
        ),
    }
}
