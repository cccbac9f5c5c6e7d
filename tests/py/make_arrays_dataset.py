"""Writes an array dataset the way other labs publish theirs, with numpy:
`paired` (the paired-recurrent-autoencoder layout: one numpy.savetxt file per
sequence and modality, INPUT/target/<modality>_<split>/<session>/targetNNNNNN.txt,
one-hot language files framed by a begin/end token, INPUT/vocabulary.txt), or
`stacked` (eipl: INPUT/<split>/joints.npy N x T x D, images.npy N x T x H x W x 3,
joint_bounds.npy, descriptions.txt).

Sentences are VERB COLOUR [MANNER] (--words 2 or 3). Each slot changes the data:
the verb which joints move and how, the manner how fast, and the colour only the
non-joint modality (vision features, or the image's colour), as in the real
dataset the tests stand in for. Each paired language file lists the canonical
sentence and synonymous ones (raise = lift, scarlet = red, ...).

usage: make_arrays_dataset.py paired|stacked OUTDIR [--words 2|3] [--seed N] [--contrast C]
"""

import argparse
import pathlib

import numpy as np

VERBS = ["lift", "push", "turn"]
COLOURS = ["red", "green", "blue"]
MANNERS = ["slowly", "fast"]
SYNONYMS = {"lift": "raise", "push": "shove", "turn": "rotate", "red": "scarlet",
            "green": "lime", "blue": "navy", "slowly": "gently", "fast": "quickly"}
RGB = {"red": (0.9, 0.1, 0.1), "green": (0.1, 0.8, 0.2), "blue": (0.1, 0.2, 0.9)}
STEPS = 40
JOINTS = 6


def motion(verb, manner, rng):
    """STEPS x JOINTS joint angles (rad): the verb picks the joints and shape,
    the manner the speed; small noise and a per-demonstration offset."""
    t = np.linspace(0.0, 1.0, STEPS)
    speed = 2.0 if manner == "fast" else 1.0
    s = np.clip(t * speed, 0.0, 1.0)
    bump = 0.5 - 0.5 * np.cos(np.pi * s)
    q = np.zeros((STEPS, JOINTS))
    v = VERBS.index(verb)
    q[:, v] = 0.8 * bump
    q[:, (v + 1) % JOINTS] = 0.3 * np.sin(np.pi * s) * (1 if v != 1 else -1)
    q[:, 3 + v] = 0.4 * bump ** 2
    q += rng.normal(0.0, 0.01, size=q.shape) + rng.normal(0.0, 0.02, size=(1, JOINTS))
    return q


def vision(colour, q, rng, contrast=1.0):
    """STEPS x 5 visual features: the object's colour (3, `contrast` times
    its distance from grey) and its position, which the hand moves (2)."""
    rgb = 0.5 + contrast * (np.array(RGB[colour]) - 0.5) + rng.normal(0.0, 0.03, size=3)
    pos = np.stack([q[:, 0] + 0.5 * q[:, 2], q[:, 1] - 0.3 * q[:, 2]], axis=1)
    return np.concatenate([np.tile(rgb, (STEPS, 1)), pos], axis=1) + rng.normal(0.0, 0.01, size=(STEPS, 5))


def sentences(words):
    """Every description, as word lists."""
    out = []
    for v in VERBS:
        for c in COLOURS:
            if words == 3:
                for m in MANNERS:
                    out.append([v, c, m])
            else:
                for m in MANNERS:
                    out.append([v, c, m])  # the manner varies the motion, unsaid
    return out


def paired(out, words, rng, contrast=1.0):
    vocab = VERBS + COLOURS + MANNERS + [SYNONYMS[w] for w in VERBS + COLOURS + MANNERS] + ["<bos/eos>"]
    (out / "vocabulary.txt").write_text("\n".join(vocab) + "\n")
    eos = len(vocab) - 1
    k = 0
    for session in ["171107", "180110"]:
        for rep, split in [(0, "train"), (1, "train"), (2, "test")]:
            for v, c, m in sentences(words):
                said = [v, c, m][:words]
                q = motion(v, m, rng)
                feats = vision(c, q, rng, contrast)
                # The canonical sentence, then one with synonyms, then a mixed one.
                synonym = [SYNONYMS[w] for w in said]
                mixed = [said[0]] + synonym[1:]
                tokens = []
                for sentence in (said, synonym, mixed):
                    tokens += [eos] + [vocab.index(w) for w in sentence] + [eos]
                onehot = np.zeros((len(tokens), len(vocab)))
                onehot[np.arange(len(tokens)), tokens] = 1.0
                name = f"target{k:06}.txt"
                k += 1
                for modality, array in [("behavior", q), ("vision", feats), ("language", onehot)]:
                    d = out / "target" / f"{modality}_{split}" / session
                    d.mkdir(parents=True, exist_ok=True)
                    np.savetxt(d / name, array)


def stacked(out, words, rng):
    for split, reps in [("train", 4), ("test", 2)]:
        joints, images, lines = [], [], []
        for _ in range(reps):
            for v, c, m in sentences(words):
                q = motion(v, m, rng)
                joints.append(q)
                frame = np.zeros((STEPS, 8, 8, 3))
                frame[:] = np.array(RGB[c]) * 255
                frame[:, 2:6, 2:6, :] = 255 * np.clip(q[:, None, None, :3], 0, 1)
                images.append(frame.astype(np.uint8))
                lines.append(" ".join([v, c, m][:words]))
        d = out / split
        d.mkdir(parents=True, exist_ok=True)
        joints = np.asarray(joints, dtype=np.float32)
        np.save(d / "joints.npy", joints)
        np.save(d / "images.npy", np.asarray(images))
        np.save(d / "joint_bounds.npy", np.stack([joints.min(axis=(0, 1)), joints.max(axis=(0, 1))]))
        (d / "descriptions.txt").write_text("\n".join(lines) + "\n")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("form", choices=["paired", "stacked"])
    p.add_argument("out")
    p.add_argument("--words", type=int, default=2, choices=[2, 3])
    p.add_argument("--seed", type=int, default=3)
    p.add_argument("--contrast", type=float, default=1.0, help="paired: how far the colours are from grey")
    a = p.parse_args()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(a.seed)
    if a.form == "paired":
        paired(out, a.words, rng, a.contrast)
    else:
        stacked(out, a.words, rng)


if __name__ == "__main__":
    main()
