#!/usr/bin/python3
"""How well tracked landmarks follow the true motion, per face region.

Usage: tracker-regions.py CORPUS_DIR TRACKED_DIR
  CORPUS_DIR   vp-corpus output (<id>.csv: the true landmarks, face units)
  TRACKED_DIR  vp-untrack output (<id>.csv: the tracked landmarks mapped back)

Each utterance's motion is taken about its own mean (the tracker's constant
placement offset drops out). Per region: the true motion's RMS, the slope of
the regression of tracked on true motion (1: not damped), and the RMS of the
difference over the true motion's RMS (0: exact). numpy only.
"""
import csv
import glob
import os
import sys

import numpy as np

REGIONS = [("jaw line", range(0, 17)), ("brows", range(17, 27)), ("eyes", range(36, 48)),
           ("outer lips", range(48, 60)), ("inner lips", range(60, 68))]


def load(path):
    rows = list(csv.reader(open(path)))
    first = rows[0].index("x0")
    return np.array([[float(v) for v in row[first:first + 136]] for row in rows[1:]])


def main(corpus, tracked):
    true, got = [], []
    for path in sorted(glob.glob(os.path.join(corpus, "v*_s*.csv"))):
        other = os.path.join(tracked, os.path.basename(path))
        if not os.path.exists(other):
            continue
        t, r = load(path), load(other)
        m = min(len(t), len(r))
        true.append(t[:m] - t[:m].mean(0))
        got.append(r[:m] - r[:m].mean(0))
    if not true:
        sys.exit("no utterance of %s has a track in %s" % (corpus, tracked))
    t, r = np.concatenate(true), np.concatenate(got)
    print("%d frames" % len(t))
    print("| region | true motion RMS (face units) | slope | error |")
    print("|---|---|---|---|")
    for name, ids in REGIONS:
        cols = [2 * i for i in ids] + [2 * i + 1 for i in ids]
        a, b = t[:, cols], r[:, cols]
        print("| %s | %.4f | %.2f | %.2f |" % (name, np.sqrt((a ** 2).mean()),
              (a * b).sum() / (a ** 2).sum(), np.sqrt(((b - a) ** 2).sum() / (a ** 2).sum())))


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
