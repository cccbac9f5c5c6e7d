"""Writes the array files the array-reader tests read, with numpy itself:
every way numpy stores a numeric array that a robot dataset may use, and
the broken and refused ones. `expected.json` holds each good file's shape
and values in C order, as numpy reads them back.

usage: make_arrays.py OUTDIR
"""

import json
import pathlib
import sys

import numpy as np

out = pathlib.Path(sys.argv[1])
out.mkdir(parents=True, exist_ok=True)
rng = np.random.default_rng(7)
a = rng.normal(size=(5, 4))
expected = {}


def keep(name, array):
    expected[name] = {"shape": list(array.shape), "values": np.asarray(array, dtype=np.float64).ravel(order="C").tolist()}


# Text, as numpy.savetxt writes it: %.18e, spaces; a comma variant; a header comment.
np.savetxt(out / "savetxt.txt", a)
keep("savetxt.txt", a)
np.savetxt(out / "comma.csv", a, delimiter=",", fmt="%.6f", header="j0,j1,j2,j3", comments="")
keep("comma.csv", np.loadtxt(out / "comma.csv", delimiter=",", skiprows=1))
np.savetxt(out / "commented.txt", a, header="joints of one demonstration")
keep("commented.txt", a)

# .npy in every layout numpy writes.
np.save(out / "c.npy", a)
keep("c.npy", a)
np.save(out / "fortran.npy", np.asfortranarray(a))
keep("fortran.npy", a)
stack = rng.normal(size=(3, 6, 2)).astype(np.float32)
np.save(out / "fortran3.npy", np.asfortranarray(stack))
keep("fortran3.npy", stack)
np.save(out / "big.npy", a.astype(">f8"))
keep("big.npy", a)
np.save(out / "int16.npy", np.arange(12, dtype=np.int16).reshape(3, 4) - 5)
keep("int16.npy", np.arange(12, dtype=np.int16).reshape(3, 4) - 5)
np.save(out / "bool.npy", np.array([[True, False], [False, True]]))
keep("bool.npy", np.array([[1.0, 0.0], [0.0, 1.0]]))
images = rng.integers(0, 256, size=(2, 3, 4, 5, 3), dtype=np.uint8)
np.save(out / "images.npy", images)
keep("images.npy", images)

# .npz, stored and deflated.
np.savez(out / "stored.npz", joints=a, bounds=np.array([-1.0, 1.0]))
np.savez_compressed(out / "deflated.npz", joints=a, bounds=np.array([-1.0, 1.0]))
keep("stored.npz:joints", a)
keep("stored.npz:bounds", np.array([-1.0, 1.0]))

# Refused: pickled objects, strings, complex.
np.save(out / "object.npy", np.array([{"a": 1}, None], dtype=object), allow_pickle=True)
np.save(out / "strings.npy", np.array(["lift", "push"]))
np.save(out / "complex.npy", np.array([1 + 2j]))
# Broken: a truncated .npy, a truncated .npz, a zip member that is no .npy.
whole = (out / "c.npy").read_bytes()
(out / "truncated.npy").write_bytes(whole[: len(whole) - 9])
zipped = (out / "deflated.npz").read_bytes()
(out / "truncated.npz").write_bytes(zipped[: len(zipped) // 2])
import zipfile

with zipfile.ZipFile(out / "not_npy.npz", "w") as z:
    z.writestr("joints.npy", b"these are not numpy bytes")

(out / "expected.json").write_text(json.dumps(expected))
