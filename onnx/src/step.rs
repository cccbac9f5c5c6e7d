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

/// The state's form, for the inputs' docs: MTRNN pre-activations, MTGRU activations.
pub(crate) fn state_form(kind: ModelKind) -> &'static str {
    match kind {
        ModelKind::Mtrnn => "pre-activation u",
        ModelKind::Mtgru => "activation h",
    }
}

/// The alpha input, its default the run's.
fn alpha_input(g: &mut Graph, model: &Model) -> String {
    g.input_with_default(
        "alpha",
        model.alpha as f32,
        "mixing ratio: x~ = alpha y_prev + (1 - alpha) x (default: the run's)",
    )
}

/// One step's nodes (and the weights as constants) on the values `x`,
/// `y_prev`, `fast`, `slow` and `alpha`; returns (y, fast_next, slow_next).
fn equations(
    g: &mut Graph,
    model: &Model,
    [x, y_prev, fast, slow, alpha]: [&str; 5],
) -> (String, String, String) {
    let net = &model.network;
    let spec = net.spec();
    let d = spec.sizes.input;
    let kind = spec.kind;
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
    let xm = to_model(g, x);
    let ym = to_model(g, y_prev);
    let one = g.constant("one", &[], vec![1.0]);
    let beta = g.sub(&one, alpha);
    let fed = g.mul(alpha, &ym);
    let own = g.mul(&beta, &xm);
    let mixed = g.add(&fed, &own);

    let (fast_next, slow_next, h_fast_next) = match kind {
        ModelKind::Mtrnn => {
            let hf = g.tanh(fast);
            let hs = g.tanh(slow);
            let pre_f = affine(
                g,
                net,
                "fast",
                &[
                    (&mixed, "from_input"),
                    (&hf, "from_fast"),
                    (&hs, "from_slow"),
                ],
            );
            let pre_s = affine(g, net, "slow", &[(&hf, "from_fast"), (&hs, "from_slow")]);
            let uf = leak(g, "fast", spec.tau_fast, fast, &pre_f);
            let us = leak(g, "slow", spec.tau_slow, slow, &pre_s);
            let hf_next = g.tanh(&uf);
            (uf, us, hf_next)
        }
        ModelKind::Mtgru => {
            let gf = gru(
                g,
                net,
                "fast",
                &[(&mixed, "from_input"), (slow, "from_slow")],
                (fast, "from_fast"),
            );
            let gs = gru(g, net, "slow", &[(fast, "from_fast")], (slow, "from_slow"));
            let hf = leak(g, "fast", spec.tau_fast, fast, &gf);
            let hs = leak(g, "slow", spec.tau_slow, slow, &gs);
            (hf.clone(), hs, hf)
        }
    };
    let pre_y = affine(g, net, "output", &[(&h_fast_next, "from_fast")]);
    let ym_next = g.tanh(&pre_y);
    // Model units to data units: v / scale + offset.
    let unscaled = g.div(&ym_next, &scale);
    let y = g.add(&unscaled, &offset);
    (y, fast_next, slow_next)
}

/// The training sequences' slow starts, in the state's form, row-major.
fn slow_starts(g: &mut Graph, model: &Model) {
    let net = &model.network;
    let spec = net.spec();
    let (rows, s) = (spec.sizes.sequences, spec.sizes.slow);
    let mut starts = Vec::with_capacity(rows * s);
    for row in 0..rows {
        for k in 0..s {
            let p = net.slow_init_at(row, k);
            starts.push(match spec.kind {
                ModelKind::Mtrnn => p,
                ModelKind::Mtgru => p.tanh(),
            });
        }
    }
    g.constant("slow_init", &[rows, s], starts);
}

/// Builds the step graph of `model`.
pub fn graph(model: &Model) -> Graph {
    let spec = model.network.spec();
    let (d, f, s) = (spec.sizes.input, spec.sizes.fast, spec.sizes.slow);
    let state = state_form(spec.kind);
    let mut g = Graph::new(
        "mtdata_step",
        "One step of a trained mtdata network; see the model's doc_string.",
    );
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
    let alpha = alpha_input(&mut g, model);
    let (y, fast_next, slow_next) = equations(&mut g, model, [&x, &y_prev, &fast, &slow, &alpha]);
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

    slow_starts(&mut g, model);
    g
}

/// Builds the whole-sequence graph of `model`: an ONNX `Scan` of the step
/// over `x` (batch x T x D). Its output `y` (batch x T x D) holds at t the
/// prediction of step t + 1, from the steps up to t mixed with the
/// predictions at `alpha` (1: closed loop from `x[:, 0]`).
pub fn sequence_graph(model: &Model) -> Graph {
    let spec = model.network.spec();
    let (d, f, s) = (spec.sizes.input, spec.sizes.fast, spec.sizes.slow);
    let state = state_form(spec.kind);
    let mut g = Graph::new(
        "mtdata_sequence",
        "A whole sequence of a trained mtdata network (a Scan of its step); see the model's doc_string.",
    );
    let x = g.input(
        "x",
        &[Dim::Batch, Dim::Time, Dim::Fixed(d)],
        "the observed steps, data units (with alpha = 1 only x[:, 0] is read)",
    );
    let fast = g.input(
        "fast",
        &[Dim::Batch, Dim::Fixed(f)],
        &format!("the fast layer's starting {state}: 0"),
    );
    let slow = g.input(
        "slow",
        &[Dim::Batch, Dim::Fixed(s)],
        &format!("the slow layer's starting {state}: a row of slow_init"),
    );
    alpha_input(&mut g, model);
    // The first step mixes x_0 with itself: y_prev starts as x[:, 0].
    let zero = g.index_constant("first_step", 0);
    let x0 = g.node_with_attr_axis1("Gather", &[&x, &zero], "x0");

    let mut body = Graph::new("mtdata_step_body", "one step, as the Scan's body");
    let by = body.input("s_y_prev", &[Dim::Batch, Dim::Fixed(d)], "");
    let bf = body.input("s_fast", &[Dim::Batch, Dim::Fixed(f)], "");
    let bs = body.input("s_slow", &[Dim::Batch, Dim::Fixed(s)], "");
    let bx = body.input("s_x", &[Dim::Batch, Dim::Fixed(d)], "");
    // alpha comes from the outer graph.
    let (y, fast_next, slow_next) = equations(&mut body, model, [&bx, &by, &bf, &bs, "alpha"]);
    body.output(&y, "s_y_next", &[Dim::Batch, Dim::Fixed(d)], "");
    body.output(&fast_next, "s_fast_next", &[Dim::Batch, Dim::Fixed(f)], "");
    body.output(&slow_next, "s_slow_next", &[Dim::Batch, Dim::Fixed(s)], "");
    body.output(&y, "s_y", &[Dim::Batch, Dim::Fixed(d)], "");
    g.scan(
        body.finish(),
        &[&x0, &fast, &slow, &x],
        1,
        &["y_last", "fast_next", "slow_next", "y"],
    );
    g.output_as_is(
        "y",
        &[Dim::Batch, Dim::Time, Dim::Fixed(d)],
        "at t, the prediction of step t + 1, data units",
    );
    g.output_as_is(
        "fast_next",
        &[Dim::Batch, Dim::Fixed(f)],
        "the fast state after the last step",
    );
    g.output_as_is(
        "slow_next",
        &[Dim::Batch, Dim::Fixed(s)],
        "the slow state after the last step",
    );
    slow_starts(&mut g, model);
    g
}
