//! The forward pass against an independent numpy implementation of
//! MODEL.md (`tests/py/reference_forward.py`), to 1e-10 in f64, both models,
//! alpha 0.9, tau_s 5. Weights come from a formula both sides implement:
//! `W[i, j] = 0.6 sin(0.37 (i+1) + 0.91 (j+1) + 0.13 s)`, `s` = byte sum of
//! the tensor name; `x[t, d] = 0.8 sin(0.5 t + 1.1 d)`; D 3, F 6, S 3, T 12,
//! slow_init row 1 of 2, tau_f 1.
#![allow(clippy::unwrap_used)]

use std::process::Command;

use mtdata_learner::{ModelKind, NetSpec, Network, Sizes, TensorLayout};
use nalgebra::DMatrix;

const SIZES: Sizes = Sizes {
    input: 3,
    fast: 6,
    slow: 3,
    sequences: 2,
};
const STEPS: usize = 12;
const ALPHA: f64 = 0.9;

fn formula_net(kind: ModelKind) -> Network<f64> {
    let layout = TensorLayout::new(kind, SIZES);
    let mut params = vec![0.0; layout.len];
    for t in &layout.tensors {
        let s: u32 = t.name.bytes().map(u32::from).sum();
        for j in 0..t.cols {
            for i in 0..t.rows {
                let v = 0.37 * (i + 1) as f64 + 0.91 * (j + 1) as f64 + 0.13 * f64::from(s);
                params[t.offset + j * t.rows + i] = 0.6 * v.sin();
            }
        }
    }
    let spec = NetSpec {
        kind,
        sizes: SIZES,
        tau_fast: 1.0,
        tau_slow: 5.0,
    };
    Network::from_params(spec, params).unwrap()
}

/// Predictions `(T-1) x D` and loss of the formula network.
fn run(kind: ModelKind) -> (Vec<[f64; 3]>, f64) {
    let net = formula_net(kind);
    let x = DMatrix::from_fn(3, STEPS, |d, t| {
        0.8 * (0.5 * t as f64 + 1.1 * d as f64).sin()
    });
    let mut ws = net.workspace(STEPS);
    let loss = net.forward(&mut ws, &x, Some(1), ALPHA).unwrap();
    let y = (1..STEPS)
        .map(|t| std::array::from_fn(|d| ws.prediction(t, d)))
        .collect();
    (y, loss)
}

fn assert_close(kind: ModelKind, y: &[[f64; 3]], loss: f64, want_y: &[[f64; 3]], want_loss: f64) {
    assert_eq!(y.len(), want_y.len());
    for (t, (a, b)) in y.iter().zip(want_y).enumerate() {
        for d in 0..3 {
            let err = (a[d] - b[d]).abs();
            assert!(
                err < 1e-10,
                "{kind:?} step {} channel {d}: {} vs numpy {} ({err:e})",
                t + 1,
                a[d],
                b[d]
            );
        }
    }
    assert!(
        (loss - want_loss).abs() < 1e-10,
        "{kind:?} loss {loss} vs numpy {want_loss}"
    );
}

// Produced by: python3 tests/py/reference_forward.py
// (the "loss" and "y" fields of each model, 17 significant digits).
const MTRNN_LOSS: f64 = 0.9151801019260009;
const MTRNN_Y: [[f64; 3]; 11] = [
    [
        -0.5823051094530407,
        0.016316890472998436,
        0.6020595370707064,
    ],
    [0.35440199410849943, 0.6298373231041606, 0.7663871152231402],
    [0.051453789467204886, 0.6395082616295459, 0.8765508596329097],
    [0.3875324055064445, 0.7016873799776583, 0.8380262450110825],
    [0.37322606619286436, 0.7114576114400386, 0.8531506911278931],
    [0.40034454086513915, 0.6990611675916631, 0.8304947090720384],
    [0.4005745318820345, 0.6937408952362069, 0.8243337971707879],
    [0.40247147160361685, 0.6904407674159184, 0.8197712899329804],
    [0.40268812972771845, 0.6898834700915027, 0.8190343099296136],
    [0.403167474571698, 0.6905328500930537, 0.8196063640306909],
    [0.404077165668784, 0.6915436081717313, 0.8204320365574352],
];
const MTGRU_LOSS: f64 = 0.7298447964030021;
const MTGRU_Y: [[f64; 3]; 11] = [
    [-0.6013218007193472, -0.2549208120773212, 0.2061605113994463],
    [
        -0.39020297240812063,
        -0.06897829506432546,
        0.2758772424534539,
    ],
    [-0.268495407414606, 0.08126686503839874, 0.402904266826473],
    [-0.22582195298313298, 0.1976807742406884, 0.5393979564312621],
    [
        -0.20161705012167155,
        0.30384920254972214,
        0.6581042037981333,
    ],
    [-0.1730582896605636, 0.4018421878749096, 0.7482071063408667],
    [-0.14307129018744644, 0.483060036165724, 0.8098775549372135],
    [-0.11670540291808854, 0.5438274320712874, 0.8493695711445438],
    [-0.09602286823362786, 0.586589041435593, 0.8741019696277763],
    [-0.0797332686863767, 0.61659629830073, 0.8899139893996221],
    [-0.06480349368584605, 0.6388961595827857, 0.9005543064396186],
];

#[test]
fn forward_matches_pasted_numpy_output() {
    let (y, loss) = run(ModelKind::Mtrnn);
    assert_close(ModelKind::Mtrnn, &y, loss, &MTRNN_Y, MTRNN_LOSS);
    let (y, loss) = run(ModelKind::Mtgru);
    assert_close(ModelKind::Mtgru, &y, loss, &MTGRU_Y, MTGRU_LOSS);
}

/// Runs the script now, so a change on either side shows up even if the
/// pasted values were not regenerated. Needs python3 with numpy on PATH;
/// fails (never skips) otherwise.
#[test]
fn forward_matches_numpy_at_test_time() {
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/py/reference_forward.py"
    );
    let out = Command::new("python3")
        .arg(script)
        .output()
        .expect("python3 must be on PATH");
    assert!(
        out.status.success(),
        "reference script failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let m = &json[kind.as_str()];
        let want_y: Vec<[f64; 3]> = serde_json::from_value(m["y"].clone()).unwrap();
        let want_loss = m["loss"].as_f64().unwrap();
        let (y, loss) = run(kind);
        assert_close(kind, &y, loss, &want_y, want_loss);
    }
}
