#!/usr/bin/env python3
"""Writes small word-embedding files with gensim for the mtdata-vocab reader tests.

Usage: make_embeddings.py OUT_DIR

The reader in ``vocab/src/embed`` must read the files people actually have,
and those are written by gensim (or by the original C word2vec tool), not by
us. So this script builds a gensim ``KeyedVectors`` of dimension 8 and lets
gensim write it:

* ``w2v.txt``: ``save_word2vec_format(binary=False)``, a ``count dim`` header
  then one ``word v1 .. v8`` line per word.
* ``w2v.bin``: ``save_word2vec_format(binary=True)``, the same header then
  ``word``, a space and 8 little-endian float32 per word. gensim 4.4 writes
  no newline after a vector.
* ``w2v_c.bin``: the layout of the original C tool (``word2vec.c``), which
  does write a ``\\n`` after each vector. gensim cannot write it, so it is
  written here by hand from the same vectors: header, then per word
  ``word + b" " + float32 bytes + b"\\n"``.
* ``glove.txt``: GloVe text, which is word2vec text without the header line.
  It is gensim's ``w2v.txt`` with its first line removed (gensim has no GloVe
  writer of its own; its ``glove2word2vec`` only adds that line).
* ``vectors.json``: ``{word: [float32 values as float]}`` in file order, so
  the tests can compare exactly (every float32 is exactly a JSON double).

Words: every word of the shipped vocabulary ``data/vocab/table3.toml``
(verbs, nouns and aliases, split into words: "slide left" gives "slide" and
"left"), plus ``box``, plus distractors the tests filter out or use for the
casing rule: ``front``, ``blue``, ``red``, ``the``, ``Ball`` (written before
``ball``; the lowercase one must win), and ``Green`` then ``GREEN`` (no
lowercase form; the first must win).

Vectors come from ``numpy.random.default_rng(SEED)``, so every run writes the
same bytes.
"""

import json
import pathlib
import sys
import tomllib

import numpy as np
from gensim.models import KeyedVectors

DIM = 8
SEED = 20240607
VOCAB = pathlib.Path(__file__).resolve().parents[2] / "data" / "vocab" / "table3.toml"
EXTRA = ["box", "front", "blue", "red", "the", "Green", "GREEN"]


def vocabulary_words():
    """Words of the verbs, nouns and aliases of table3.toml, first mention first."""
    with open(VOCAB, "rb") as f:
        table = tomllib.load(f)
    phrases = list(table["verbs"]) + list(table["nouns"]) + list(table["aliases"])
    words = []
    for phrase in phrases:
        for word in phrase.lower().split():
            if word not in words:
                words.append(word)
    return words


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: make_embeddings.py OUT_DIR")
    out = pathlib.Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)

    keys = ["Ball"] + vocabulary_words() + EXTRA
    assert len(set(keys)) == len(keys), "duplicate key"
    rng = np.random.default_rng(SEED)
    vectors = rng.standard_normal((len(keys), DIM)).astype(np.float32)

    kv = KeyedVectors(vector_size=DIM)
    kv.add_vectors(keys, vectors)
    kv.save_word2vec_format(str(out / "w2v.txt"), binary=False)
    kv.save_word2vec_format(str(out / "w2v.bin"), binary=True)

    with open(out / "w2v_c.bin", "wb") as f:
        f.write(f"{len(kv.index_to_key)} {DIM}\n".encode())
        for key in kv.index_to_key:
            f.write(key.encode() + b" " + kv[key].astype("<f4").tobytes() + b"\n")

    text = (out / "w2v.txt").read_bytes()
    (out / "glove.txt").write_bytes(text[text.index(b"\n") + 1 :])

    table = {key: [float(v) for v in kv[key]] for key in kv.index_to_key}
    (out / "vectors.json").write_text(json.dumps(table))


if __name__ == "__main__":
    main()
