//! One time step of a trained network as an ONNX graph: MODEL.md's
//! equations, node for node, in data units at both ends.
//!
//! Inputs (`B` is the batch): `x` and `y_prev` (B x D, data units), `fast`
//! (B x F) and `slow` (B x S), and `alpha` (a scalar whose default is the
//! run's). Outputs: `y` (B x D, the prediction of the next step, data units)
//! and `fast_next`, `slow_next`. For an MTRNN the states are the
//! pre-activations u, for an MTGRU the activations h. A rollout starts from
//! `fast` = 0 and `slow` = a row of the initializer `slow_init`, already in
//! the state's form (MTRNN p, MTGRU tanh p); its first call passes
//! `y_prev = x`, so that x~_0 = x_0 whatever alpha is.

use mtdata_learner::{Model, ModelKind, Network};

use crate::graph::{Dim, Graph};

/// The weight tensor `name` of `net` as the right-hand side of `h @ W^T`:
/// its column-major data is `W^T` row-major, `cols x rows`.
fn weight(g: &mut Graph, net: &Network<f32>, name: &str) -> String {
    let t = net
        .layout()
        .find(name)
        .unwrap_or_else(|| panic!("the layout of every network has `{name}`"));
    let data = net.params()[t.offset..t.offset + t.len()].to_vec();
    if t.vector {
        g.constant(name, &[t.rows], data)
    } else {
        g.constant(name, &[t.cols, t.rows], data)
    }
}

/// `sum_i sources[i].0 @ W_i^T + bias`, the weights named `prefix.<source>`.
fn affine(g: &mut Graph, net: &Network<f32>, prefix: &str, sources: &[(&str, &str)]) -> String {
    let bias = weight(g, net, &format!("{prefix}.bias"));
    let mut sum = bias;
    for (value, source) in sources {
        let w = weight(g, net, &format!("{prefix}.{source}"));
        let term = g.matmul(value, &w);
        sum = g.add(&term, &sum);
    }
    sum
}

/// `keep * old + (1 - keep) * new` with `keep = 1 - 1/tau`.
fn leak(g: &mut Graph, name: &str, tau: f64, old: &str, new: &str) -> String {
    let inv = g.constant(&format!("{name}.inv_tau"), &[], vec![(1.0 / tau) as f32]);
    let keep = g.constant(&format!("{name}.keep"), &[], vec![(1.0 - 1.0 / tau) as f32]);
    let a = g.mul(&keep, old);
    let b = g.mul(&inv, new);
    g.add(&a, &b)
}

/// A GRU cell `G = (1 - z) h + z c` of MODEL.md: `sources` feed every gate,
/// `h` (named `recurrent` in the weights) is the state the reset gate
/// multiplies in the candidate.
fn gru(
    g: &mut Graph,
    net: &Network<f32>,
    layer: &str,
    sources: &[(&str, &str)],
    (h, recurrent): (&str, &str),
) -> String {
    let gate = |g: &mut Graph, name: &str, last: &str| {
        let mut all = sources.to_vec();
        all.push((last, recurrent));
        affine(g, net, &format!("{layer}.{name}"), &all)
    };
    let r_pre = gate(g, "reset", h);
    let r = g.sigmoid(&r_pre);
    let z_pre = gate(g, "update", h);
    let z = g.sigmoid(&z_pre);
    let rh = g.mul(&r, h);
    let c_pre = gate(g, "candidate", &rh);
    let c = g.tanh(&c_pre);
    // (1 - z) h + z c = h + z (c - h)
    let diff = g.sub(&c, h);
    let step = g.mul(&z, &diff);
    g.add(h, &step)
}

/// Builds the step graph of `model`.
pub fn graph(model: &Model) -> Graph {
    let net = &model.network;
    let spec = net.spec();
    let (d, f, s) = (spec.sizes.input, spec.sizes.fast, spec.sizes.slow);
    let kind = spec.kind;
    let mut g = Graph::new(
        "mtdata_step",
        "One step of a trained mtdata network; see the model's doc_string.",
    );
    let state = match kind {
        ModelKind::Mtrnn => "pre-activation u",
        ModelKind::Mtgru => "activation h",
    };
    let x = g.input(
        "x",
        &[Dim::Batch, Dim::Fixed(d)],
        "the observed step, data units",
    );
    let y_prev = g.input(
        "y_prev",
        &[Dim::Batch, Dim::Fixed(d)],
        "the previous call's y (on the first call, x), data units",
    );
    let fast = g.input(
        "fast",
        &[Dim::Batch, Dim::Fixed(f)],
        &format!("the fast layer's {state}; 0 at the start"),
    );
    let slow = g.input(
        "slow",
        &[Dim::Batch, Dim::Fixed(s)],
        &format!("the slow layer's {state}; a row of slow_init at the start"),
    );
    let alpha = g.input_with_default(
        "alpha",
        model.alpha as f32,
        "mixing ratio: x~ = alpha y_prev + (1 - alpha) x (default: the run's)",
    );

    // Data units to model units: (v - offset) * scale, per channel.
    let channels = &model.normalization.channels;
    let per_channel = |f: fn(&mtdata_learner::ChannelNorm) -> f64| -> Vec<f32> {
        channels.iter().map(|c| f(c) as f32).collect()
    };
    let offset = g.constant("norm.offset", &[d], per_channel(|c| c.offset));
    let scale = g.constant("norm.scale", &[d], per_channel(|c| c.scale));
    let to_model = |g: &mut Graph, v: &str| {
        let centred = g.sub(v, &offset);
        g.mul(&centred, &scale)
    };
    let xm = to_model(&mut g, &x);
    let ym = to_model(&mut g, &y_prev);
    let one = g.constant("one", &[], vec![1.0]);
    let beta = g.sub(&one, &alpha);
    let fed = g.mul(&alpha, &ym);
    let own = g.mul(&beta, &xm);
    let mixed = g.add(&fed, &own);

    let (fast_next, slow_next, h_fast_next) = match kind {
        ModelKind::Mtrnn => {
            let hf = g.tanh(&fast);
            let hs = g.tanh(&slow);
            let pre_f = affine(
                &mut g,
                net,
                "fast",
                &[
                    (&mixed, "from_input"),
                    (&hf, "from_fast"),
                    (&hs, "from_slow"),
                ],
            );
            let pre_s = affine(
                &mut g,
                net,
                "slow",
                &[(&hf, "from_fast"), (&hs, "from_slow")],
            );
            let uf = leak(&mut g, "fast", spec.tau_fast, &fast, &pre_f);
            let us = leak(&mut g, "slow", spec.tau_slow, &slow, &pre_s);
            let hf_next = g.tanh(&uf);
            (uf, us, hf_next)
        }
        ModelKind::Mtgru => {
            let gf = gru(
                &mut g,
                net,
                "fast",
                &[(&mixed, "from_input"), (&slow, "from_slow")],
                (&fast, "from_fast"),
            );
            let gs = gru(
                &mut g,
                net,
                "slow",
                &[(&fast, "from_fast")],
                (&slow, "from_slow"),
            );
            let hf = leak(&mut g, "fast", spec.tau_fast, &fast, &gf);
            let hs = leak(&mut g, "slow", spec.tau_slow, &slow, &gs);
            (hf.clone(), hs, hf)
        }
    };
    let pre_y = affine(&mut g, net, "output", &[(&h_fast_next, "from_fast")]);
    let ym_next = g.tanh(&pre_y);
    // Model units to data units: v / scale + offset.
    let unscaled = g.div(&ym_next, &scale);
    let y = g.add(&unscaled, &offset);
    g.output(
        &y,
        "y",
        &[Dim::Batch, Dim::Fixed(d)],
        "the prediction of the next step, data units",
    );
    g.output(
        &fast_next,
        "fast_next",
        &[Dim::Batch, Dim::Fixed(f)],
        "the fast state to pass back as `fast`",
    );
    g.output(
        &slow_next,
        "slow_next",
        &[Dim::Batch, Dim::Fixed(s)],
        "the slow state to pass back as `slow`",
    );

    // The training sequences' slow starts, in the state's form, row-major.
    let rows = spec.sizes.sequences;
    let mut starts = Vec::with_capacity(rows * s);
    for row in 0..rows {
        for k in 0..s {
            let p = net.slow_init_at(row, k);
            starts.push(match kind {
                ModelKind::Mtrnn => p,
                ModelKind::Mtgru => p.tanh(),
            });
        }
    }
    g.constant("slow_init", &[rows, s], starts);
    g
}
