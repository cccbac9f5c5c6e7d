//! Criterion benches of one GD step (forward, full BPTT backward, SGD update)
//! at the paper's sizes, so kernel regressions show up in `cargo bench`.
//! `mtdata bench train` times the same through the training loop.
#![allow(missing_docs, clippy::unwrap_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use mtdata_learner::{ModelKind, NetSpec, Network, OptimizerKind, OptimizerState, Preset, Sizes};
use nalgebra::DMatrix;

fn gd_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("gd_step");
    group.sample_size(20);
    let cases = [
        ("case1", 2, 100, 5, 1),
        ("case2", 43, 450, 8, 1),
        ("case2_2threads", 43, 450, 8, 2),
    ];
    for (name, d, f, s, threads) in cases {
        for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
            let spec = NetSpec {
                kind,
                sizes: Sizes {
                    input: d,
                    fast: f,
                    slow: s,
                    sequences: 1,
                },
                tau_fast: 1.0,
                tau_slow: 20.0,
            };
            let mut net = Network::<f32>::init(spec, 0);
            let x = DMatrix::from_fn(d, 100, |c, t| 0.9 * ((t as f32) * 0.1 + c as f32).sin());
            let params = Preset::Case1.params(kind).check().unwrap();
            let mut opt = OptimizerState::new(OptimizerKind::Sgd, net.params().len());
            let mut ws = net.workspace_threads(100, threads);
            let mut grad = vec![0.0f32; net.params().len()];
            group.bench_function(format!("{name}/{}", kind.as_str()), |b| {
                b.iter(|| {
                    net.forward(&mut ws, &x, Some(0), 0.9).unwrap();
                    grad.fill(0.0);
                    net.backward(&mut ws, &x, Some(0), 0.9, true, &mut grad)
                        .unwrap();
                    opt.update(&params, net.params_mut(), &mut grad);
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, gd_step);
criterion_main!(benches);
