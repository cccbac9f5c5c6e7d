//! PCA on hand-computable cases, activity, generation against `evaluate`,
//! and recognition against the zero-state baseline on a trained Case 1
//! model.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

use mtdata_learner::masks::{Masks, SlowStart};
use mtdata_learner::{
    GenerateRequest, Model, ModelKind, OptimizerKind, Pca, Preset, RecognizeParams, Schedule,
    Trainer, activity, case1, evaluate, generate, recognize,
};
use nalgebra::DMatrix;

/// Points a + s u on a line in 3-D (u = (1, 2, 2) / 3, unit length, s =
/// 0, 1, 2, 3, 4): all variance lies along u, so the ratio is (1, 0, 0),
/// the first component is u (its largest loading, 2/3, made positive), the
/// variance is var(s) = sum (s - 2)^2 / 4 = 10 / 4 = 2.5, and the scores
/// are s - 2.
#[test]
fn pca_of_points_on_a_line() {
    let u = [1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0];
    let a = [0.5, -1.0, 3.0];
    let data = DMatrix::from_fn(5, 3, |r, c| a[c] - r as f64 * u[c]);
    let pca = Pca::fit(&data, 3).unwrap();
    assert!((pca.explained_variance_ratio[0] - 1.0).abs() < 1e-12);
    assert!(
        pca.explained_variance_ratio[1..]
            .iter()
            .all(|r| r.abs() < 1e-12)
    );
    assert!((pca.explained_variance[0] - 2.5).abs() < 1e-12);
    for c in 0..3 {
        assert!((pca.components[(0, c)] - u[c]).abs() < 1e-12);
    }
    // Rows go along -u, so scores are -(r - 2).
    let scores = pca.transform(&data).unwrap();
    for r in 0..5 {
        assert!((scores[(r, 0)] + (r as f64 - 2.0)).abs() < 1e-12);
    }
}

/// (+-1, 0) and (0, +-2): variances 2/3 along x and 8/3 along y (n - 1 = 3),
/// so the components come out y first, with ratios 0.8 and 0.2.
#[test]
fn pca_orders_components_by_variance() {
    let data = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, -1.0, 0.0, 0.0, 2.0, 0.0, -2.0]);
    let pca = Pca::fit(&data, 5).unwrap();
    assert_eq!(pca.len(), 2);
    assert!((pca.explained_variance_ratio[0] - 0.8).abs() < 1e-12);
    assert!((pca.explained_variance_ratio[1] - 0.2).abs() < 1e-12);
    assert!((pca.explained_variance[0] - 8.0 / 3.0).abs() < 1e-12);
    assert!((pca.components[(0, 1)] - 1.0).abs() < 1e-12);
    assert!(Pca::fit(&DMatrix::zeros(0, 2), 1).is_err());
}

/// A small MTRNN trained with Adam on the full batch until its two slow
/// states differ (a few seconds in a debug build).
fn trained(kind: ModelKind) -> Model {
    let mut p = Preset::Case1.params(kind);
    p.fast = 12;
    p.slow = 3;
    p.optimizer = OptimizerKind::Adam;
    p.lr = 1e-2;
    p.schedule = Schedule::Batch;
    p.steps = 400;
    let data = case1();
    let mut t = Trainer::new(p.check().unwrap(), &data, None).unwrap();
    t.run(|_| std::ops::ControlFlow::Continue(())).unwrap();
    t.model()
}

#[test]
fn generation_at_alpha_0_is_the_open_loop_prediction() {
    let model = trained(ModelKind::Mtgru);
    let data = case1();
    let open = evaluate(&model, &data, 0.0).unwrap();
    for (i, s) in data.sequences.iter().enumerate() {
        let req = GenerateRequest {
            slow_init_row: Some(i),
            slow_state: None,
            recording: s.values.clone(),
            steps: s.values.nrows(),
            alpha: 0.0,
            pinned: Vec::new(),
        };
        let g = generate(&model, &req).unwrap();
        assert_eq!(g.row(0), s.values.row(0));
        for t in 1..g.nrows() {
            assert_eq!(g.row(t), open[i].predictions_data.row(t - 1), "step {t}");
        }
        // Closed loop past the recording's end, pinned channel held.
        let req = GenerateRequest {
            steps: 150,
            alpha: 1.0,
            pinned: vec![(1, 0.25)],
            ..req
        };
        let g = generate(&model, &req).unwrap();
        assert_eq!(g.nrows(), 150);
        assert!(g.column(1).iter().all(|&v| v == 0.25));
        assert!(g.iter().all(|v| v.is_finite()));
        // The row's learned state, given as a state, is the same start; p = 0 is not.
        let given = GenerateRequest {
            slow_init_row: None,
            slow_state: Some(mtdata_learner::recognize::learned_state(&model, i)),
            ..req.clone()
        };
        assert_eq!(generate(&model, &given).unwrap(), g);
        let zero = GenerateRequest {
            slow_init_row: None,
            ..req.clone()
        };
        assert_ne!(generate(&model, &zero).unwrap(), g);
        let short = GenerateRequest {
            slow_state: Some(vec![0.0]),
            ..given
        };
        assert!(generate(&model, &short).is_err());
    }
}

#[test]
fn activity_starts_at_the_learned_slow_state() {
    let model = trained(ModelKind::Mtrnn);
    let data = case1();
    let act = activity(&model, &data, model.alpha).unwrap();
    let si = model.network.layout().find("slow_init").unwrap().clone();
    for (i, a) in act.iter().enumerate() {
        assert_eq!(a.fast.shape(), (100, 12));
        assert_eq!(a.slow.shape(), (100, 3));
        assert!(a.fast.row(0).iter().all(|&v| v == 0.0));
        for k in 0..3 {
            let p = f64::from(model.network.params()[si.offset + k * si.rows + i]);
            assert!((a.slow[(0, k)] - p.tanh()).abs() < 1e-6);
        }
    }
}

/// Error regression on a training sequence's own first half: the fitted
/// state predicts the observed half of every sequence better than p = 0
/// (what the search minimises). How it does on the unobserved half and how
/// near it lands to the learned state are printed, not asserted.
///
/// Earlier versions asserted, per sequence and then on average, that the
/// rest is predicted better than from 0 and that the fitted state lands
/// nearer the learned one than 0 is. Those held by luck: which model 400 Adam steps at lr 1e-2 learn moves with
/// float rounding alone (the SIMD kernels' summation order, which differs
/// between AVX-512, AVX2 and scalar CPUs, changed seq2's learned state from
/// |0.055| to |0.156|), the slow start is not identifiable from half a
/// sequence, and a local search from 0 can stop short (MTGRU seq2: 0.57
/// observed RMSE). So those figures are printed, not asserted.
/// RMSE (model units) over frames 1..n of `s` predicted from slow start `p`.
fn observed_rmse(model: &Model, s: &mtdata_learner::SequenceData, p: &[f64], n: usize) -> f64 {
    let d = model.channels.len();
    let norm = &model.normalization;
    let x = DMatrix::from_fn(d, n, |c, t| norm.to_model(c, s.values[(t, c)]) as f32);
    let p32: Vec<f32> = p.iter().map(|&v| v as f32).collect();
    let mut ws = model.network.workspace(n);
    let loss = model
        .network
        .forward_masked(
            &mut ws,
            &x,
            SlowStart::State(&p32),
            &Masks::uniform(d, model.alpha),
        )
        .unwrap();
    f64::from(loss).sqrt()
}

#[test]
fn recognition_recovers_a_training_sequence_better_than_zero() {
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let model = trained(kind);
        let data = case1();
        let si = model.network.layout().find("slow_init").unwrap().clone();
        let mut rest = (0.0, 0.0);
        for (i, s) in data.sequences.iter().enumerate() {
            let r = recognize(&model, s, &RecognizeParams::default()).unwrap();
            let learned: Vec<f64> = (0..3)
                .map(|k| f64::from(model.network.params()[si.offset + k * si.rows + i]))
                .collect();
            let dist = |a: &[f64]| {
                a.iter()
                    .zip(&learned)
                    .map(|(x, y)| (x - y).powi(2))
                    .sum::<f64>()
                    .sqrt()
            };
            println!(
                "{kind:?} {}: rmse obs {:.4} (zero {:.4}) rest {:.4} (zero {:.4}); |p - learned| {:.3}, |learned| {:.3}",
                s.id,
                r.rmse_observed,
                r.zero_rmse_observed,
                r.rmse_rest.unwrap(),
                r.zero_rmse_rest.unwrap(),
                dist(&r.state),
                dist(&[0.0; 3])
            );
            assert_eq!(r.observed_frames, 50);
            assert!(r.rmse_observed < r.zero_rmse_observed);
            rest.0 += r.rmse_rest.unwrap();
            rest.1 += r.zero_rmse_rest.unwrap();
            let learned_rmse = observed_rmse(&model, s, &learned, r.observed_frames);
            println!("  the learned state's rmse obs {learned_rmse:.4}");
        }
        println!(
            "{kind:?}: mean rest rmse {:.4} (zero {:.4})",
            rest.0 / 2.0,
            rest.1 / 2.0
        );
    }
}

/// Candidate recognition of several sequences at once (every sequence and
/// candidate a column of the same block passes) gives each sequence the
/// answer it gets alone, with scores equal to f32 rounding, and the same
/// bits on one thread as on two.
#[test]
fn candidates_of_many_sequences_at_once_equal_one_at_a_time() {
    use mtdata_learner::{Candidate, recognize_candidates, recognize_candidates_all};
    let model = trained(ModelKind::Mtgru);
    let data = case1();
    let params = RecognizeParams {
        hidden: vec![1],
        iterations: 40,
        ..RecognizeParams::default()
    };
    let learned = |row: usize| mtdata_learner::recognize::learned_state(&model, row);
    let candidates: Vec<Candidate> = [-0.6, 0.0, 0.4]
        .iter()
        .enumerate()
        .map(|(k, &v)| Candidate {
            values: vec![v],
            starts: vec![learned(k % 2)],
        })
        .collect();
    let pool = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let all = pool(2)
        .install(|| {
            recognize_candidates_all(&model, &data.sequences, &params, &candidates, &|_, _| {})
        })
        .unwrap();
    let one_thread = pool(1)
        .install(|| {
            recognize_candidates_all(&model, &data.sequences, &params, &candidates, &|_, _| {})
        })
        .unwrap();
    assert_eq!(all, one_thread);
    assert_eq!(all.len(), 2);
    for (s, batched) in data.sequences.iter().zip(&all) {
        let alone = recognize_candidates(&model, s, &params, &candidates).unwrap();
        assert_eq!(batched.best, alone.best, "{}", s.id);
        for (a, b) in batched.rmse.iter().zip(&alone.rmse) {
            assert!((a - b).abs() <= 1e-4 * b.abs(), "{}: {a} vs {b}", s.id);
        }
    }
}
