#!/usr/bin/python3
"""How well tracked landmarks follow the true motion, per face region.

Usage: tracker-regions.py CORPUS_DIR TRACKED_DIR [--split [COMPONENTS]]
  CORPUS_DIR   vp-corpus output (<id>.csv: the true landmarks, face units)
  TRACKED_DIR  vp-untrack output (<id>.csv: the tracked landmarks mapped back)

Each utterance's motion is taken about its own mean (the tracker's constant
placement offset drops out). Per region: the true motion's RMS, the slope of
the regression of tracked on true motion (1: not damped), and the RMS of the
difference over the true motion's RMS (0: exact).

--split: which part of the tracker's error a puppet trained from the tracks
inherits. The error (tracked − true, each utterance about its mean) is
regressed, all frames pooled, on the true shape's first COMPONENTS PCA
coefficients (default 10). The part that explains is a function of what the
face does: a puppet learns it as if it were motion. The rest does not depend
on the face, and a puppet largely averages it away (docs/results.md, log item
26). Per region, as energy over the whole face's true motion energy: the
error, its explained part and the rest, and the error in x and in y.

numpy only.
"""
import csv
import glob
import os
import sys

import numpy as np

REGIONS = [("jaw line", range(0, 17)), ("brows", range(17, 27)), ("eyes", range(36, 48)),
           ("outer lips", range(48, 60)), ("inner lips", range(60, 68))]
SPLIT_REGIONS = REGIONS[:2] + [("nose", range(27, 36))] + REGIONS[2:] + [("all", range(0, 68))]


def load(path):
    rows = list(csv.reader(open(path)))
    first = rows[0].index("x0")
    return np.array([[float(v) for v in row[first:first + 136]] for row in rows[1:]])


def utterances(corpus, tracked):
    """(true, tracked) landmarks of every utterance with a track, equal lengths."""
    pairs = []
    for path in sorted(glob.glob(os.path.join(corpus, "v*_s*.csv"))):
        other = os.path.join(tracked, os.path.basename(path))
        if not os.path.exists(other):
            continue
        t, r = load(path), load(other)
        m = min(len(t), len(r))
        pairs.append((t[:m], r[:m]))
    if not pairs:
        sys.exit("no utterance of %s has a track in %s" % (corpus, tracked))
    return pairs


def columns(ids):
    return [2 * i for i in ids] + [2 * i + 1 for i in ids]


def regions(pairs):
    t = np.concatenate([a - a.mean(0) for a, _ in pairs])
    r = np.concatenate([b - b.mean(0) for _, b in pairs])
    print("%d frames" % len(t))
    print("| region | true motion RMS (face units) | slope | error |")
    print("|---|---|---|---|")
    for name, ids in REGIONS:
        cols = columns(ids)
        a, b = t[:, cols], r[:, cols]
        print("| %s | %.4f | %.2f | %.2f |" % (name, np.sqrt((a ** 2).mean()),
              (a * b).sum() / (a ** 2).sum(), np.sqrt(((b - a) ** 2).sum() / (a ** 2).sum())))


def split(pairs, k):
    motion = np.concatenate([a - a.mean(0) for a, _ in pairs])
    error = np.concatenate([(b - a) - (b - a).mean(0) for a, b in pairs])
    shape = np.concatenate([a for a, _ in pairs])
    centred = shape - shape.mean(0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    coef = centred @ vt[:k].T
    coef -= coef.mean(0)
    rest = error - coef @ np.linalg.lstsq(coef, error, rcond=None)[0]
    total = (motion ** 2).sum()
    print("%d frames; energies over the true motion's (%d shape components)" % (len(motion), k))
    print("| region | true motion | error | explained by the true shape | rest | error in x | in y |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name, ids in SPLIT_REGIONS:
        cols = columns(ids)
        xs, ys = cols[:len(ids)], cols[len(ids):]
        e = (error[:, cols] ** 2).sum() / total
        left = (rest[:, cols] ** 2).sum() / total
        print("| %s | %.3f | %.4f | %.4f | %.4f | %.4f | %.4f |" % (
            name, (motion[:, cols] ** 2).sum() / total, e, e - left, left,
            (error[:, xs] ** 2).sum() / total, (error[:, ys] ** 2).sum() / total))


if __name__ == "__main__":
    args = sys.argv[1:]
    if len(args) == 2:
        regions(utterances(*args))
    elif len(args) in (3, 4) and args[2] == "--split":
        split(utterances(args[0], args[1]), int(args[3]) if len(args) == 4 else 10)
    else:
        sys.exit(__doc__)
