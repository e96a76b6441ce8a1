#!/usr/bin/python3
"""Which part of the tracker's error a puppet trained from the tracks inherits.

Usage: tracker-split.py CORPUS_DIR TRACKED_DIR [COMPONENTS]
  CORPUS_DIR   vp-corpus output (<id>.csv: the true landmarks, face units)
  TRACKED_DIR  vp-untrack output (<id>.csv: the tracked landmarks mapped back)
  COMPONENTS   PCA components of the true shape to regress on (default 10)

Each utterance's error (tracked − true) and true motion are taken about their
own means. The error is regressed (least squares, all frames pooled) on the
true shape's first PCA coefficients. The part that regression explains is a
function of what the face does: a puppet learns it as if it were motion. The
rest does not depend on the face, and a puppet largely averages it away. Printed per
region, as energy over the whole face's true motion energy: the error, its
explained part and the rest, and the error in x and in y. numpy only.
(docs/results.md, log item 26.)
"""
import csv
import glob
import os
import sys

import numpy as np

REGIONS = [("jaw line", range(0, 17)), ("brows", range(17, 27)), ("nose", range(27, 36)),
           ("eyes", range(36, 48)), ("outer lips", range(48, 60)),
           ("inner lips", range(60, 68)), ("all", range(0, 68))]


def load(path):
    rows = list(csv.reader(open(path)))
    first = rows[0].index("x0")
    return np.array([[float(v) for v in row[first:first + 136]] for row in rows[1:]])


def main(corpus, tracked, k):
    true, err, shape = [], [], []
    for path in sorted(glob.glob(os.path.join(corpus, "v*_s*.csv"))):
        other = os.path.join(tracked, os.path.basename(path))
        if not os.path.exists(other):
            continue
        t, r = load(path), load(other)
        m = min(len(t), len(r))
        t, r = t[:m], r[:m]
        e = r - t
        shape.append(t)
        true.append(t - t.mean(0))
        err.append(e - e.mean(0))
    if not true:
        sys.exit("no utterance of %s is in %s" % (corpus, tracked))
    motion, error, shape = np.concatenate(true), np.concatenate(err), np.concatenate(shape)
    centred = shape - shape.mean(0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    coef = centred @ vt[:k].T
    coef -= coef.mean(0)
    beta = np.linalg.lstsq(coef, error, rcond=None)[0]
    rest = error - coef @ beta
    total = (motion ** 2).sum()
    print("%d frames; energies over the true motion's (%d shape components)" % (len(motion), k))
    print("| region | true motion | error | explained by the true shape | rest | error in x | in y |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name, points in REGIONS:
        cols = [2 * i for i in points] + [2 * i + 1 for i in points]
        xs, ys = cols[:len(points)], cols[len(points):]
        e = (error[:, cols] ** 2).sum() / total
        left = (rest[:, cols] ** 2).sum() / total
        print("| %s | %.3f | %.4f | %.4f | %.4f | %.4f | %.4f |" % (
            name, (motion[:, cols] ** 2).sum() / total, e, e - left, left,
            (error[:, xs] ** 2).sum() / total, (error[:, ys] ** 2).sum() / total))


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]) if len(sys.argv) == 4 else 10)
