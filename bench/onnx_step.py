"""Time per step of a run's ONNX step model in onnxruntime (CPU, one thread)
beside mtdata's own closed-loop generate, in the same run, medians of 5.

usage: onnx_step.py RUN MODEL.onnx [--steps N]

mtdata's figure is `Run.generate(seq, steps=N)` divided by N: the whole call
(reading the first frame, the rollout, the output table), so it is an upper
bound on mtdata's per-step cost. The ONNX figure is N `session.run` calls from
Python, each one step of batch 1, closed loop, divided by N.
"""

import argparse
import statistics
import time

import numpy as np
import onnx
import onnxruntime as ort
from onnx import numpy_helper

import mtdata


def median_s(f, repeats=5):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run")
    ap.add_argument("model")
    ap.add_argument("--steps", type=int, default=1000)
    args = ap.parse_args()
    run = mtdata.Run.load(args.run)
    seq = run.sequences[0]
    model = onnx.load(args.model)
    init = {t.name: numpy_helper.to_array(t) for t in model.graph.initializer}
    fast_size = int({p.key: p.value for p in model.metadata_props}["mtdata.fast"])
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    options.log_severity_level = 3
    sess = ort.InferenceSession(args.model, options, providers=["CPUExecutionProvider"])
    x = np.zeros((1, len(run.channels)), np.float32)
    one = np.array(1.0, np.float32)

    def onnx_loop():
        fast = np.zeros((1, fast_size), np.float32)
        slow = init["slow_init"][0:1]
        y = x
        for _ in range(args.steps):
            y, fast, slow = sess.run(None, {"x": y, "y_prev": y, "fast": fast, "slow": slow, "alpha": one})

    def mtdata_generate():
        run.generate(seq, steps=args.steps)

    onnx_loop()
    mtdata_generate()  # warm both
    ort_s = median_s(onnx_loop)
    mt_s = median_s(mtdata_generate)
    spec = f"{run.kind.upper()}, {len(run.channels)} channels"
    print(f"{spec}: {args.steps} closed-loop steps, medians of 5")
    print(f"  onnxruntime {ort.__version__}, 1 thread, one session.run per step: {1e6 * ort_s / args.steps:.1f} us/step")
    print(f"  mtdata Run.generate (whole call / steps):              {1e6 * mt_s / args.steps:.1f} us/step")
    print(f"  ratio onnxruntime / mtdata: {ort_s / mt_s:.2f}")


if __name__ == "__main__":
    main()
