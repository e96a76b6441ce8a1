#!/usr/bin/python3
"""How well the ARKit blendshape weights follow the articulation that made the face.

    blendshapes.py CORPUS PUPPET VOICEPUPPET

CORPUS is a vp-corpus directory (its <id>.art.csv hold the generator's articulation
weights per frame), PUPPET a puppet trained on it (vp-eval --save-puppet), VOICEPUPPET the
CLI (with GST_PLUGIN_PATH_1_0 set). For every held-out utterance (test-sentence and
test-voice) it writes the blendshapes of the true face (`voicepuppet track --landmarks
X.csv -o X.arkit.csv`: how well the measures themselves isolate the articulations; again
with the corpus's face at rest as the neutral face, --neutral rest.csv), of
the voice-driven face (`voicepuppet export PUPPET WAV -o X.arkit.csv`) and, where the corpus
has the utterance's video (vp-corpus --video), of the tracked face (`voicepuppet track X.y4m
-o X.arkit.csv`). Each is measured against its own neutral face: the utterance's frames, or
the puppet's states. It reports, per split, the correlation of each measured channel with the generator's
weight that drives it:

    jawOpen ~ jaw, mouthFunnel + mouthPucker ~ round, mouthStretchLeft + Right ~ width,
    browInnerUp ~ brow, eyeBlinkLeft + Right ~ blink

Results: docs/results.md, log item 30.
"""
import csv
import os
import subprocess
import sys
import tempfile

PAIRS = [
    ("jawOpen", ["jawOpen"], "jaw"),
    ("mouthFunnel+mouthPucker", ["mouthFunnel", "mouthPucker"], "round"),
    ("mouthStretchL+R", ["mouthStretchLeft", "mouthStretchRight"], "width"),
    ("browInnerUp", ["browInnerUp"], "brow"),
    ("eyeBlinkL+R", ["eyeBlinkLeft", "eyeBlinkRight"], "blink"),
]


def columns(path):
    rows = list(csv.reader(open(path)))
    return {h: [float(r[k]) for r in rows[1:]] for k, h in enumerate(rows[0])}


def corr(x, y):
    n = min(len(x), len(y))
    x, y = x[:n], y[:n]
    mx, my = sum(x) / n, sum(y) / n
    sxx = sum((a - mx) ** 2 for a in x)
    syy = sum((b - my) ** 2 for b in y)
    if sxx == 0 or syy == 0:
        return float("nan")
    return sum((a - mx) * (b - my) for a, b in zip(x, y)) / (sxx * syy) ** 0.5


def main():
    corpus, puppet, vp = sys.argv[1:4]
    splits = {}
    for line in open(os.path.join(corpus, "corpus.tsv")).read().splitlines()[1:]:
        f = line.split("\t")
        if len(f) >= 4 and f[3] != "train":
            splits.setdefault(f[3], []).append(f[0])
    tmp = tempfile.mkdtemp()
    for split, ids in sorted(splits.items()):
        for source in ("true landmarks", "true, --neutral rest.csv", "voice-driven", "tracked"):
            got = {name: ([], []) for name, _, _ in PAIRS}
            n_utt = 0
            for uid in ids:
                out = os.path.join(tmp, uid + ".arkit.csv")
                if source == "true landmarks":
                    cmd = [vp, "track", "--landmarks", os.path.join(corpus, uid + ".csv")]
                elif source == "true, --neutral rest.csv":
                    cmd = [vp, "track", "--landmarks", os.path.join(corpus, uid + ".csv"),
                           "--neutral", os.path.join(corpus, "rest.csv")]
                elif source == "voice-driven":
                    cmd = [vp, "export", puppet, os.path.join(corpus, uid + ".wav")]
                else:
                    video = os.path.join(corpus, uid + ".y4m")
                    if not os.path.exists(video):
                        continue
                    cmd = [vp, "track", video]
                subprocess.run(cmd + ["-o", out, "-q"], check=True)
                n_utt += 1
                w = columns(out)
                art = columns(os.path.join(corpus, uid + ".art.csv"))
                n = min(len(w["frame"]), len(art["frame"]))
                for name, chans, truth in PAIRS:
                    got[name][0].extend(sum(w[c][i] for c in chans) for i in range(n))
                    got[name][1].extend(art[truth][:n])
            if n_utt == 0:
                continue
            print("%s, %s (%d utterances, %d frames):" % (split, source, n_utt,
                  len(got["jawOpen"][0])))
            for name, _, truth in PAIRS:
                x, y = got[name]
                print("  %-24s ~ %-5s  r = %.3f   mean weight %.3f" % (name, truth, corr(x, y),
                      sum(x) / len(x)))


if __name__ == "__main__":
    main()
