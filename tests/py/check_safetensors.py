#!/usr/bin/env python3
"""Reads a learner checkpoint with the safetensors Python package.

Prints JSON: {"tensors": {name: {"shape": [...], "dtype": "float32"}},
"metadata": {...}}. The Rust test compares it with the layout it wrote.
Run: python3 tests/py/check_safetensors.py RUN/model.safetensors
"""
import json
import sys

from safetensors import safe_open
from safetensors.numpy import load_file


def main(path):
    tensors = load_file(path)
    with safe_open(path, framework="numpy") as f:
        metadata = f.metadata()
    out = {
        "tensors": {k: {"shape": list(v.shape), "dtype": str(v.dtype)} for k, v in tensors.items()},
        "metadata": metadata,
    }
    json.dump(out, sys.stdout)
    print()


if __name__ == "__main__":
    main(sys.argv[1])
