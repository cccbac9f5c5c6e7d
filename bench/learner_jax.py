"""One GD step of MODEL.md's MTRNN / MTGRU in JAX (jit + lax.scan), timed.

What a user would write instead of mtdata's learner: the same model, sizes,
closed-loop input mixing (alpha 0.9), MSE over steps 1..T-1, full BPTT by
jax.grad and a plain SGD update, all in one jitted function, in f32. With
`--sequences N` the step is the batch schedule's: `jax.vmap` of the same loss
over N sequences (each with its own learned slow start), averaged, as mtdata's
`bench train --sequences N` times it. Called by `mtdata bench train --compare`
and `mtdata bench all`; prints one JSON object.

    python3 bench/learner_jax.py --case case2 --model mtgru --steps 50
    python3 bench/learner_jax.py --case case2 --model mtrnn --sequences 486 --steps 3
"""

import argparse
import json
import statistics
import time

import jax
import jax.numpy as jnp
import numpy as np

SIZES = {"case1": (2, 100, 5), "case2": (43, 450, 8)}
TAU_FAST, TAU_SLOW, ALPHA, LR, T = 1.0, 20.0, 0.9, 1e-4, 100


def init(key, model, d, f, s):
    """N(0, 1/fan_in) weights (stored to x from), zero biases and slow_init."""
    gates = 3 if model == "mtgru" else 1
    shapes = {
        "fx": (gates, f, d), "fs": (gates, f, s), "ff": (gates, f, f), "bf": (gates, f),
        "sf": (gates, s, f), "ss": (gates, s, s), "bs": (gates, s),
        "yf": (d, f), "by": (d,), "p": (s,),
    }
    params = {}
    for name, shape in shapes.items():
        key, sub = jax.random.split(key)
        if name.startswith("b") or name == "p":
            params[name] = jnp.zeros(shape, jnp.float32)
        else:
            params[name] = jax.random.normal(sub, shape, jnp.float32) / np.sqrt(shape[-1])
    return params


def mtrnn_step(P, state, xin):
    uf, hf, us, hs = state
    kf, ks = 1.0 / TAU_FAST, 1.0 / TAU_SLOW
    af = P["fx"][0] @ xin + P["ff"][0] @ hf + P["fs"][0] @ hs + P["bf"][0]
    as_ = P["sf"][0] @ hf + P["ss"][0] @ hs + P["bs"][0]
    uf = (1 - kf) * uf + kf * af
    us = (1 - ks) * us + ks * as_
    return (uf, jnp.tanh(uf), us, jnp.tanh(us)), jnp.tanh(uf)


def gru(wi, wh_rz, wh_c, b, inp, h, k):
    """The paper's G = (1 - z) h + z c, mixed by the time constant; the three
    gates' input weights are one matrix product, r and z's recurrent ones
    another (fused, as a careful JAX user would write it)."""
    n = h.shape[0]
    gi = wi @ inp + b
    gh = wh_rz @ h
    r = jax.nn.sigmoid(gi[:n] + gh[:n])
    z = jax.nn.sigmoid(gi[n:2 * n] + gh[n:])
    c = jnp.tanh(gi[2 * n:] + wh_c @ (r * h))
    return k * ((1 - z) * h + z * c) + (1 - k) * h


def mtgru_step(W, state, xin):
    hf, hs = state
    new_f = gru(W["fi"], W["ff_rz"], W["ff_c"], W["bf"], jnp.concatenate([xin, hs]), hf,
                1.0 / TAU_FAST)
    new_s = gru(W["sf"], W["ss_rz"], W["ss_c"], W["bs"], hf, hs, 1.0 / TAU_SLOW)
    return (new_f, new_s), new_f


def fuse(P):
    """Gate-stacked weights, built once per GD step outside the scan."""
    f, s = P["ff"].shape[1], P["ss"].shape[1]
    return {
        "fi": jnp.concatenate([P["fx"], P["fs"]], axis=2).reshape(3 * f, -1),
        "ff_rz": P["ff"][:2].reshape(2 * f, f), "ff_c": P["ff"][2],
        "bf": P["bf"].reshape(-1),
        "sf": P["sf"].reshape(3 * s, f),
        "ss_rz": P["ss"][:2].reshape(2 * s, s), "ss_c": P["ss"][2],
        "bs": P["bs"].reshape(-1),
    }


def loss(P, x, model, p=None):
    """One sequence's MSE; `p` is its slow start (default: P["p"])."""
    d, f = P["yf"].shape
    p = P["p"] if p is None else p
    if model == "mtrnn":
        state = (jnp.zeros(f), jnp.zeros(f), p, jnp.tanh(p))
        W = P
        step = mtrnn_step
    else:
        state = (jnp.zeros(f), jnp.tanh(p))
        W = fuse(P)
        step = mtgru_step

    def body(carry, xt):
        state, y_prev, t = carry
        xin = jnp.where(t == 0, xt, ALPHA * y_prev + (1 - ALPHA) * xt)
        state, hf = step(W, state, xin)
        y = jnp.tanh(P["yf"] @ hf + P["by"])
        return (state, y, t + 1), y

    _, ys = jax.lax.scan(body, (state, jnp.zeros(d), 0), x[:-1])
    return jnp.mean((ys - x[1:]) ** 2)


def batch_loss(P, xs, model):
    """The mean over sequences of each one's loss, vmapped: xs is (N, T, D)
    and P["p"] (N, S), one slow start per sequence."""
    return jnp.mean(jax.vmap(lambda p, x: loss(P, x, model, p))(P["p"], xs))


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--case", choices=SIZES, default="case1")
    ap.add_argument("--model", choices=["mtrnn", "mtgru"], default="mtrnn")
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--warmup", type=int, default=10)
    ap.add_argument("--sequences", type=int, default=1)
    args = ap.parse_args()
    d, f, s = SIZES[args.case]
    P = init(jax.random.PRNGKey(0), args.model, d, f, s)
    t = np.arange(T)[:, None]
    c = np.arange(d)[None, :]
    n = args.sequences
    # mtdata's bench data: a phase per sequence k.
    xs = np.stack([0.9 * np.sin(0.1 * t * (1 + c / d) + c + k) for k in range(n)])
    if n == 1:
        x = jnp.asarray(xs[0], jnp.float32)
        objective = loss
    else:
        x = jnp.asarray(xs, jnp.float32)
        P["p"] = jnp.zeros((n, s), jnp.float32)
        objective = batch_loss

    @jax.jit
    def gd_step(P, x):
        value, grads = jax.value_and_grad(objective)(P, x, args.model)
        return jax.tree.map(lambda p, g: p - LR * g, P, grads), value

    times = []
    for i in range(args.warmup + args.steps):
        t0 = time.perf_counter()
        P, value = gd_step(P, x)
        value.block_until_ready()
        if i >= args.warmup:
            times.append((time.perf_counter() - t0) * 1e3)
    print(json.dumps({
        "tool": f"JAX {jax.__version__} (jit + lax.scan{' + vmap' if n > 1 else ''}, CPU)",
        "case": args.case,
        "model": args.model,
        "sequences": n,
        "steps": args.steps,
        "ms_per_step": {
            "median": statistics.median(times),
            "min": min(times),
            "max": max(times),
        },
        "loss": float(value),
    }))


if __name__ == "__main__":
    main()
