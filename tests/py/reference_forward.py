#!/usr/bin/env python3
"""Independent forward pass of MODEL.md (MTRNN and MTGRU), in numpy.

Written from the equations in shared/MODEL.md, not from the Rust code. Both
sides build the same fixed weights from a formula, so no file is shared:

    tensor `name` (rows x cols, "to x from"; biases are cols = 1):
    W[i, j] = 0.6 * sin(0.37 (i + 1) + 0.91 (j + 1) + 0.13 s),
    s = sum of the bytes of `name`
    input x[t, d] = 0.8 * sin(0.5 t + 1.1 d), t = 0..T-1

Sizes D = 3, F = 6, S = 3, T = 12, two sequences (slow_init is 2 x S, the
pass uses row 1), tau_f = 1, tau_s = 5, alpha = 0.9.

Prints JSON: {"mtrnn": {"loss": L, "y": [[...] per step t = 1..T-1]}, "mtgru": ...}
Run: python3 tests/py/reference_forward.py
"""
import json
import sys

import numpy as np

D, F, S, T, SEQS, ROW = 3, 6, 3, 12, 2, 1
TAU_F, TAU_S, ALPHA = 1.0, 5.0, 0.9


def weight(name, rows, cols):
    s = sum(name.encode())
    i = np.arange(rows)[:, None] + 1
    j = np.arange(cols)[None, :] + 1
    return 0.6 * np.sin(0.37 * i + 0.91 * j + 0.13 * s)


def bias(name, rows):
    return weight(name, rows, 1)[:, 0]


def sigmoid(v):
    return 1.0 / (1.0 + np.exp(-v))


def inputs():
    t = np.arange(T)[:, None]
    d = np.arange(D)[None, :]
    return 0.8 * np.sin(0.5 * t + 1.1 * d)


def mtrnn(x):
    Wfx, Wff, Wfs = weight("fast.from_input", F, D), weight("fast.from_fast", F, F), weight("fast.from_slow", F, S)
    bf = bias("fast.bias", F)
    Wsf, Wss, bs = weight("slow.from_fast", S, F), weight("slow.from_slow", S, S), bias("slow.bias", S)
    Wyf, by = weight("output.from_fast", D, F), bias("output.bias", D)
    p = weight("slow_init", SEQS, S)[ROW]
    uf, hf = np.zeros(F), np.zeros(F)
    us, hs = p.copy(), np.tanh(p)
    ys, y_prev = [], None
    for t in range(T - 1):
        xin = x[0] if t == 0 else ALPHA * y_prev + (1 - ALPHA) * x[t]
        uf_new = (1 - 1 / TAU_F) * uf + (1 / TAU_F) * (Wfx @ xin + Wff @ hf + Wfs @ hs + bf)
        us_new = (1 - 1 / TAU_S) * us + (1 / TAU_S) * (Wsf @ hf + Wss @ hs + bs)
        uf, us = uf_new, us_new
        hf, hs = np.tanh(uf), np.tanh(us)
        y_prev = np.tanh(Wyf @ hf + by)
        ys.append(y_prev)
    return np.array(ys)


def gru(prefix, inputs_w, h_name, h, size):
    """G(input, h); `inputs_w` lists (suffix, vector) of the cell's inputs."""

    def pre(gate, hvec):
        v = bias(f"{prefix}.{gate}.bias", size)
        for suffix, vec in inputs_w:
            v = v + weight(f"{prefix}.{gate}.{suffix}", size, len(vec)) @ vec
        return v + weight(f"{prefix}.{gate}.{h_name}", size, size) @ hvec

    r = sigmoid(pre("reset", h))
    z = sigmoid(pre("update", h))
    c = np.tanh(pre("candidate", r * h))
    return (1 - z) * h + z * c


def mtgru(x):
    Wyf, by = weight("output.from_fast", D, F), bias("output.bias", D)
    p = weight("slow_init", SEQS, S)[ROW]
    hf, hs = np.zeros(F), np.tanh(p)
    ys, y_prev = [], None
    for t in range(T - 1):
        xin = x[0] if t == 0 else ALPHA * y_prev + (1 - ALPHA) * x[t]
        gf = gru("fast", [("from_input", xin), ("from_slow", hs)], "from_fast", hf, F)
        gs = gru("slow", [("from_fast", hf)], "from_slow", hs, S)
        hf_new = (1 / TAU_F) * gf + (1 - 1 / TAU_F) * hf
        hs_new = (1 / TAU_S) * gs + (1 - 1 / TAU_S) * hs
        hf, hs = hf_new, hs_new
        y_prev = np.tanh(Wyf @ hf + by)
        ys.append(y_prev)
    return np.array(ys)


def main():
    x = inputs()
    out = {}
    for name, model in [("mtrnn", mtrnn), ("mtgru", mtgru)]:
        y = model(x)
        loss = float(np.mean((y - x[1:]) ** 2))
        out[name] = {"loss": loss, "y": y.tolist()}
    json.dump(out, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
