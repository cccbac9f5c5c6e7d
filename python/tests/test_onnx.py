"""The ONNX step model (`mtdata export onnx`, `Run.to_onnx`) run by someone
else's runtime: onnxruntime steps it in a Python loop, closed loop against
`Run.generate` and open loop against `eval --predictions`, for both models,
to 1e-5 relative. Changing one equation (the fast leak, alpha) breaks it."""

import json

import numpy as np
import onnx
import onnxruntime as ort
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from onnx import numpy_helper

import mtdata
from conftest import run_cli

SMALL = dict(schedule="batch", optimizer="adam", lr=1e-2, steps=40, fast=12, slow=3, threads=1)
TOL = 1e-5


@pytest.fixture(scope="module", params=["mtrnn", "mtgru"])
def exported(request, tmp_path_factory):
    tmp = tmp_path_factory.mktemp(request.param)
    data = tmp / "c1.parquet"
    mtdata.synth_case1().write(data)
    run = mtdata.train(data, tmp / "run", model=request.param, **SMALL)
    path = tmp / "step.onnx"
    run.to_onnx(path)
    return run, data, path


def session(model_bytes):
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    options.log_severity_level = 3  # the unused slow_init and overridable alpha warnings
    return ort.InferenceSession(model_bytes, options)


def rollout(sess, frames, slow, fast_size, alpha=None, closed=False):
    """Steps the model over `frames` (T x D, data units) from `slow`: row t of
    the result is the prediction of frame t, row 0 frame 0."""
    x = frames[0:1].astype(np.float32)
    fast = np.zeros((1, fast_size), np.float32)
    y_prev, out = x, [frames[0]]
    for t in range(1, len(frames)):
        feed = {"x": x, "y_prev": y_prev, "fast": fast, "slow": slow}
        if alpha is not None:
            feed["alpha"] = np.array(alpha, np.float32)
        y, fast, slow = sess.run(None, feed)
        out.append(y[0])
        y_prev = y
        x = y if closed else frames[t : t + 1].astype(np.float32)
    return np.array(out)


def frames_of(table, seq, channels):
    """Sequence `seq`'s rows of `table` (a dataset, predictions or a
    generation, anything pyarrow reads), T x D in `channels` order."""
    t = pa.table(table) if not isinstance(table, pa.Table) else table
    mask = np.asarray(t.column("sequence").to_pylist()) == seq
    return np.column_stack([t.column(c).to_numpy()[mask] for c in channels])


def rel(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


def test_the_model_checks_and_carries_the_run(exported):
    run, data, path = exported
    model = onnx.load(path)
    onnx.checker.check_model(model, full_check=True)
    assert model.opset_import[0].version >= 17
    meta = {p.key: p.value for p in model.metadata_props}
    assert meta["mtdata.model"] == run.kind
    assert json.loads(meta["mtdata.channels"]) == run.channels
    assert json.loads(meta["mtdata.sequences"]) == run.sequences
    assert float(meta["mtdata.rate_hz"]) == 10.0
    assert float(meta["mtdata.alpha"]) == pytest.approx(run.alpha)
    init = {t.name: numpy_helper.to_array(t) for t in model.graph.initializer}
    assert init["slow_init"].shape == (len(run.sequences), 3)
    # The CLI writes the same bytes.
    cli = path.with_name("cli.onnx")
    run_cli("export", "onnx", run.dir, "-o", cli)
    assert cli.read_bytes() == path.read_bytes()


def test_closed_loop_equals_generate(exported):
    run, data, path = exported
    model = onnx.load(path)
    init = {t.name: numpy_helper.to_array(t) for t in model.graph.initializer}
    sess = session(path.read_bytes())
    for row, seq in enumerate(run.sequences):
        want = frames_of(run.generate(seq, steps=100), seq, run.channels)
        got = rollout(sess, want, init["slow_init"][row : row + 1], 12, alpha=1.0, closed=True)
        assert rel(got, want) < TOL, (seq, rel(got, want))


def test_open_loop_equals_eval_predictions(exported):
    run, data, path = exported
    model = onnx.load(path)
    init = {t.name: numpy_helper.to_array(t) for t in model.graph.initializer}
    preds = pa.table(run.predictions(data))
    sess = session(path.read_bytes())
    for row, seq in enumerate(run.sequences):
        want = frames_of(preds, seq, run.channels)
        frames = frames_of(pq.read_table(data), seq, run.channels)
        # alpha left out: the model's default is the run's.
        got = rollout(sess, frames, init["slow_init"][row : row + 1], 12)
        assert rel(got[1:], want[1:]) < TOL, (seq, rel(got[1:], want[1:]))
        # Another alpha is another equation: the check can fail.
        other = rollout(sess, frames, init["slow_init"][row : row + 1], 12, alpha=0.5)
        assert rel(other[1:], want[1:]) > 1e-3


def test_a_changed_leak_breaks_the_match(exported):
    """The fast layer's leak edited in the file (its 1/tau_f weight of the new
    value, times 0.9): closed loop no longer equals generate."""
    run, data, path = exported
    model = onnx.load(path)
    init = {t.name: numpy_helper.to_array(t) for t in model.graph.initializer}
    for t in model.graph.initializer:
        if t.name == "fast.inv_tau":
            t.CopyFrom(numpy_helper.from_array(np.array(0.9 * numpy_helper.to_array(t), np.float32), t.name))
    sess = session(model.SerializeToString())
    seq = run.sequences[0]
    want = frames_of(run.generate(seq, steps=100), seq, run.channels)
    got = rollout(sess, want, init["slow_init"][0:1], 12, alpha=1.0, closed=True)
    assert rel(got, want) > 1e-3


def test_one_call_serves_a_batch(exported):
    run, data, path = exported
    model = onnx.load(path)
    init = {t.name: numpy_helper.to_array(t) for t in model.graph.initializer}
    sess = session(path.read_bytes())
    n = len(run.sequences)
    table = pq.read_table(data)
    frames = [frames_of(table, s, run.channels)[0] for s in run.sequences]
    x = np.asarray(frames, np.float32)
    feed = {"x": x, "y_prev": x, "fast": np.zeros((n, 12), np.float32), "slow": init["slow_init"]}
    batch, _, _ = sess.run(None, feed)
    for i in range(n):
        one = {k: v[i : i + 1] for k, v in feed.items()}
        y, _, _ = sess.run(None, one)
        np.testing.assert_allclose(batch[i], y[0], rtol=1e-6)


@pytest.mark.parametrize("kind", ["mtrnn", "mtgru"])
def test_the_whole_sequence_model_equals_generate_and_predictions(kind, tmp_path):
    """`--sequence`: the step inside an ONNX Scan, one call per sequence."""
    data = tmp_path / "c1.parquet"
    mtdata.synth_case1().write(data)
    run = mtdata.train(data, tmp_path / "run", model=kind, **SMALL)
    path = tmp_path / "seq.onnx"
    run.to_onnx(path, sequence=True)
    model = onnx.load(path)
    onnx.checker.check_model(model, full_check=True)
    assert [n.op_type for n in model.graph.node] == ["Gather", "Scan"]
    cli = tmp_path / "cli.onnx"
    run_cli("export", "onnx", run.dir, "-o", cli, "--sequence")
    assert cli.read_bytes() == path.read_bytes()
    init = {t.name: numpy_helper.to_array(t) for t in model.graph.initializer}
    sess = session(path.read_bytes())
    preds = pa.table(run.predictions(data))
    for row, seq in enumerate(run.sequences):
        slow = init["slow_init"][row : row + 1]
        fast = np.zeros((1, 12), np.float32)
        # Closed loop: only x[:, 0] is read.
        want = frames_of(run.generate(seq, steps=100), seq, run.channels)
        y, _, _ = sess.run(None, {"x": want[None].astype(np.float32), "fast": fast, "slow": slow,
                                  "alpha": np.array(1.0, np.float32)})
        assert rel(y[0, :-1], want[1:]) < TOL, (seq, rel(y[0, :-1], want[1:]))
        # Open loop at the run's alpha (the default): the predictions of eval.
        frames = frames_of(pq.read_table(data), seq, run.channels)
        open_loop = frames_of(preds, seq, run.channels)
        y, _, _ = sess.run(None, {"x": frames[None].astype(np.float32), "fast": fast, "slow": slow})
        assert rel(y[0, :-1], open_loop[1:]) < TOL, (seq, rel(y[0, :-1], open_loop[1:]))
