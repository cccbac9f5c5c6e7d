//! Criterion benches of one GD step (forward, full BPTT backward, SGD update)
//! at the paper's sizes, so kernel regressions show up in `cargo bench`.
//! `mtdata bench train` times the same through the training loop.
#![allow(missing_docs, clippy::unwrap_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use mtdata_learner::bench::{BenchSpec, GdStep};
use mtdata_learner::{ModelKind, Preset};

fn gd_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("gd_step");
    group.sample_size(20);
    let cases = [
        ("case1", Preset::Case1, 1),
        ("case2", Preset::Case2, 1),
        ("case2_2threads", Preset::Case2, 2),
    ];
    for (name, preset, threads) in cases {
        for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
            let mut spec = BenchSpec::paper(preset, kind, 0);
            spec.threads = threads;
            let mut step = GdStep::new(&spec).unwrap();
            group.bench_function(format!("{name}/{}", kind.as_str()), |b| {
                b.iter(|| step.step().unwrap())
            });
        }
    }
    group.finish();
}

criterion_group!(benches, gd_step);
criterion_main!(benches);
