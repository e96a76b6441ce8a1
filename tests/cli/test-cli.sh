#!/bin/sh
# The voicepuppet CLI on small generated data: help and usage errors, features,
# make-puppet --voice-from, export in every format (parsed back and checked),
# the animator controls (exaggeration, expressions, editing the state track and
# re-synthesising), inspect (summary, JSON, PNG sizes), train from landmarks,
# the progress bar on a terminal and its absence elsewhere.
#   test-cli.sh VOICEPUPPET VP-PNG-INFO SOURCE_ROOT
set -eu
vp="$1"
pnginfo="$2"
PY=/usr/bin/python3
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
export GST_REGISTRY="$dir/registry.bin"
cd "$dir"

fail () { echo "FAIL: $*" >&2; exit 1; }
# expect_status N CMD…: runs CMD, checks the exit status, keeps stderr in err.txt
expect_status () {
  want=$1; shift
  set +e
  "$@" > out.txt 2> err.txt
  got=$?
  set -e
  [ "$got" -eq "$want" ] || { cat out.txt err.txt >&2; fail "'$*' exited $got, expected $want"; }
}
png_size () { "$pnginfo" "$1" || fail "$1 is not a valid PNG"; }

command -v espeak-ng > /dev/null || fail "espeak-ng is needed (tools/setup-debian.sh)"
espeak-ng -w a.wav "The birch canoe slid on the smooth planks. Glue the sheet to the dark blue background."
espeak-ng -w b.wav "A pot of tea helps to pass the evening."

echo "# help and usage errors"
expect_status 0 "$vp" --help
grep -q "Examples:" out.txt
for c in train animate dub export inspect track features demo make-puppet; do
  expect_status 0 "$vp" "$c" --help
  grep -q "Example" out.txt || fail "$c --help has no example"
  grep -q "voicepuppet $c" out.txt || fail "$c --help example does not show the command"
done
expect_status 2 "$vp"
expect_status 2 "$vp" frobnicate
grep -q "unknown command 'frobnicate'" err.txt
expect_status 2 "$vp" export
expect_status 2 "$vp" export builtin a.wav
grep -q -- "-o FILE" err.txt
expect_status 2 "$vp" export builtin a.wav -o x.csv --framerate banana
grep -q "framerate" err.txt
expect_status 2 "$vp" export builtin a.wav -o x.unknown
expect_status 2 "$vp" export builtin a.wav -o x.csv --no-such-option
expect_status 2 "$vp" export builtin a.wav b.wav -o x.csv
expect_status 2 "$vp" features
expect_status 2 "$vp" features a.wav
expect_status 2 "$vp" features a.wav -o f.csv --kinds nonsense
expect_status 2 "$vp" inspect
expect_status 2 "$vp" inspect builtin --cell 5
expect_status 2 "$vp" inspect builtin --plot p.png
expect_status 2 "$vp" train a.wav
expect_status 2 "$vp" train -o x.puppet --prior magic a.wav
expect_status 2 "$vp" train -o x.puppet --pca-voice-share 1.5 a.wav
grep -q -- "--pca-voice-share" err.txt
expect_status 2 "$vp" export talk.puppet a.wav -o x.csv -e state:1 --expression-weight 1e100
expect_status 2 "$vp" animate talk.puppet a.wav --image p.png -o x.mkv --regions eyes
grep -q -- "--regions takes auto, mouth, lower, face, not .eyes." err.txt
expect_status 2 "$vp" dub talk.puppet f.mkv a.wav -o x.mkv --regions eyes
expect_status 2 "$vp" export talk.puppet a.wav -o x.csv -r 1/2
# the CLI's own readers refuse a FIFO instead of waiting on it for ever
mkfifo in.fifo
expect_status 1 timeout 20 "$vp" export builtin --from-states in.fifo -o x.csv
grep -q "not a regular file" err.txt
expect_status 1 timeout 20 "$vp" train --landmarks in.fifo a.wav -o x.puppet
grep -q "not a regular file" err.txt
# vptrain's ranges, checked before anything runs (outside them GLib only warned and the default ran)
for o in "--states 500" "--states -5" "--states -1" "--max-iterations -1" "--pca-components 300" \
    "--pca-components -1" "--pca-variance 0.001" "--pca-variance -1" "--seed -1" \
    "--context-dims 5000" "--context-dims -1" "--network -1" "--pca-voice-share -1"; do
  # shellcheck disable=SC2086
  expect_status 2 "$vp" train --landmarks none.csv a.wav -o x.puppet $o
done
expect_status 2 "$vp" animate builtin a.wav -o x.mp4
expect_status 2 "$vp" animate builtin a.wav --image x.png -o x.wmv
expect_status 2 "$vp" dub builtin a.wav -o x.mp4
expect_status 2 "$vp" track -o x.csv
expect_status 2 "$vp" track a.wav -o x.txt
expect_status 2 "$vp" make-puppet --kinds bands -o x.puppet
# runtime errors: exit 1 with a message naming the cause
expect_status 1 "$vp" export /nonexistent.puppet a.wav -o x.csv
grep -q "nonexistent.puppet" err.txt
echo "not a puppet" > notpuppet.puppet
expect_status 1 "$vp" export notpuppet.puppet a.wav -o x.csv
[ "$(grep -o notpuppet.puppet err.txt | wc -l)" -eq 1 ] || fail "the file named other than once: $(cat err.txt)"
expect_status 1 "$vp" export builtin a.wav -o x.csv
grep -q "does not come from vpfeatures" err.txt
expect_status 1 "$vp" features missing.wav -o f.csv
grep -q "missing.wav" err.txt
echo "not a sound" > junk.wav
expect_status 1 "$vp" features junk.wav -o f.csv
grep -q "error" err.txt

echo "# features"
"$vp" features a.wav -o f.csv --print-pipeline > log.txt 2> err.txt
grep -q "gst-launch-1.0 uridecodebin" log.txt
grep -q "vpfeatures" log.txt
$PY - "$dir" <<'EOF'
import csv, struct, sys, wave
d = sys.argv[1]
w = wave.open(d + "/a.wav")
n, rate = w.getnframes(), w.getframerate()
rows = list(csv.reader(open(d + "/f.csv")))
head, data = rows[0], rows[1:]
assert head[:2] == ["frame", "time"], head[:2]
assert len(head) == 2 + 42, len(head)
assert "bands.voicing" in head and "formants.F1" in head, head
# every frame whose time lies inside the stream: ceil(N * fps / rate)
import math
want = math.ceil(n * 30000 / (rate * 1001))
assert len(data) == want, (len(data), want)
assert all(len(r) == 44 for r in data)
assert [int(r[0]) for r in data] == list(range(want))
float(data[-1][-1])
EOF
"$vp" features a.wav -o f.f32 --kinds rasta-plp,bands -q
frames=$(($(wc -l < f.csv) - 1))
[ "$(wc -c < f.f32)" -eq $((frames * 17 * 4)) ] || fail "f32 size $(wc -c < f.f32) for $frames frames of 17"

echo "# make-puppet --voice-from: a puppet that audio can drive"
"$vp" make-puppet --voice-from a.wav -o talk.puppet > out.txt
grep -q "wrote talk.puppet" out.txt
"$vp" make-puppet --split --voice-from a.wav -o split.puppet > /dev/null
"$vp" make-puppet -o builtin.puppet > /dev/null

echo "# export: every format"
"$vp" export talk.puppet b.wav -o m.csv -o m.json -o cues.tsv -o cues.cues.json --states st.tsv \
  --print-pipeline > log.txt 2> err.txt
grep -q "vpviterbi" log.txt
grep -q "wrote m.csv, m.json, cues.tsv, cues.cues.json, st.tsv" err.txt
# outputs are written beside and renamed over (vp_cli_output_begin; cli-video has the failed
# and stopped runs): a new file, not the old one rewritten, with the old one's mode and the
# same contents, and no temporary left
cp m.csv m0.csv
chmod 600 m.csv
ino=$(stat -c %i m.csv)
"$vp" export talk.puppet b.wav -o m.csv -q
[ "$(stat -c %i m.csv)" != "$ino" ] || fail "export rewrote m.csv in place"
[ "$(stat -c %a m.csv)" = 600 ] || fail "export changed the output's mode to $(stat -c %a m.csv)"
cmp -s m.csv m0.csv || fail "the same export wrote a different m.csv"
[ -z "$(ls -A | grep '[.]partial$')" ] || fail "an export left its temporary"
$PY - "$dir" <<'EOF'
import csv, json, sys
d = sys.argv[1]
rows = list(csv.reader(open(d + "/m.csv")))
head, data = rows[0], rows[1:]
assert head[:9] == ["frame", "time", "found", "confidence", "tx", "ty", "scale", "rotation", "state"], head[:9]
assert len(head) == 9 + 136 and head[9] == "x0" and head[-1] == "y67"
assert len(data) > 30 and all(len(r) == len(head) for r in data)
assert all(0 <= int(r[8]) < 8 for r in data)
T = len(data)
j = json.load(open(d + "/m.json"))
assert j["format"] == "voicepuppet-trajectory" and j["version"] == 1
assert j["framerate"] == [30000, 1001] and j["layout"] == "ibug68" and j["coordinates"] == "normalised"
assert j["point_ids"] == list(range(68))
assert len(j["frames"]) == T
f = j["frames"][5]
for k in ("frame", "time", "found", "tracked", "predicted", "confidence", "pose", "states", "points"):
    assert k in f, k
assert f["predicted"] is True and f["tracked"] is False
assert set(f["pose"]) == {"tx", "ty", "scale", "rotation"}
assert len(f["points"]) == 68 and len(f["points"][0]) == 2
assert abs(f["points"][0][0] - float(data[5][9])) < 1e-5
# Rhubarb TSV: "start<TAB>shape", times ascending, shapes A-H/X, closing X at the end
lines = [l.rstrip("\n").split("\t") for l in open(d + "/cues.tsv")]
assert all(len(l) == 2 for l in lines), lines
times = [float(l[0]) for l in lines]
assert times == sorted(times) and times[0] == 0.0
assert all(l[1] in "ABCDEFGHX" and len(l[1]) == 1 for l in lines)
assert lines[-1][1] == "X"
assert abs(times[-1] - T * 1001 / 30000) < 0.011, (times[-1], T)
assert len({l[1] for l in lines}) >= 3, "the cues never change shape"
# Rhubarb JSON
c = json.load(open(d + "/cues.cues.json"))
assert c["metadata"]["soundFile"].endswith("b.wav")
cues = c["mouthCues"]
assert [q["value"] for q in cues] == [l[1] for l in lines[:-1]]
assert all(q["start"] < q["end"] for q in cues)
assert all(abs(a["end"] - b["start"]) < 1e-9 for a, b in zip(cues, cues[1:]))
assert abs(c["metadata"]["duration"] - cues[-1]["end"]) < 1e-9
# the state track: per frame, with posteriors summing to 1, a silence flag
rows = [l.rstrip("\n").split("\t") for l in open(d + "/st.tsv") if not l.startswith("#")]
head, data = rows[0], rows[1:]
assert head[:5] == ["frame", "time", "state", "label", "silent"], head
assert head[5:] == ["p%d" % k for k in range(8)]
assert len(data) == T
for r in data:
    p = [float(x) for x in r[5:]]
    assert abs(sum(p) - 1) < 2e-3, sum(p)
    assert r[4] in ("0", "1")
assert any(r[4] == "1" for r in data) and any(r[4] == "0" for r in data)
EOF

echo "# re-synthesis from the state track gives the same motion"
"$vp" export talk.puppet --from-states st.tsv -o again.csv -q
cmp m.csv again.csv || fail "re-synthesis from the unedited state track differs"

echo "# editing the state track: every voiced frame 'open'"
awk -F'\t' 'BEGIN { OFS = "\t" } /^#/ { print; next } $1 == "frame" { print; next }
  { if ($5 == "0") { $3 = "open"; } print }' st.tsv > edited.tsv
expect_status 2 "$vp" export talk.puppet --from-states edited.tsv -o e1.csv -o e2.csv --format csv
"$vp" export talk.puppet --from-states edited.tsv -o edited.csv -o edited-cues.tsv -q \
  --cues-from states
"$vp" export talk.puppet --from-states edited.tsv -o edited-face-cues.tsv -q
expect_status 2 "$vp" export talk.puppet --from-states edited.tsv -o x.tsv --cues-from face --cue-map 1=A
expect_status 2 "$vp" export talk.puppet --from-states edited.tsv -o x.tsv --cues-from lips
$PY - "$dir" <<'EOF'
import csv, sys
d = sys.argv[1]
def opening(path):
    rows = list(csv.reader(open(path)))
    h = rows[0]
    i62, i66 = h.index("y62"), h.index("y66")
    return [float(r[i66]) - float(r[i62]) for r in rows[1:]]
a, b = opening(d + "/m.csv"), opening(d + "/edited.csv")
assert len(a) == len(b)
assert sum(b) / len(b) > sum(a) / len(a) + 0.005, (sum(a) / len(a), sum(b) / len(b))
shapes = {l.split("\t")[1].strip() for l in open(d + "/edited-cues.tsv")}
assert shapes <= {"C", "X"}, shapes
# from the face (the default) the cues follow the mouth as it moves: mostly C
# while voiced, with the in-between shapes where the face opens and closes
rows = [l.rstrip("\n").split("\t") for l in open(d + "/edited-face-cues.tsv")]
dur = {}
for (t0, s0), (t1, _) in zip(rows, rows[1:]):
    dur[s0] = dur.get(s0, 0) + float(t1) - float(t0)
voiced = sum(v for k, v in dur.items() if k != "X")
assert dur.get("C", 0) > 0.7 * voiced, dur
# ... and they are the face's: the openings and closings show other shapes
assert set(dur) - {"C", "X"}, dur
EOF
# a run table works too, by label
printf 'start\tend\tstate\n0\t0.5\tclosed\n0.5\t1\topen\n' > runs.tsv
"$vp" export builtin --from-states runs.tsv -o runs.csv -q
[ $(($(wc -l < runs.csv) - 1)) -eq 30 ] || fail "run table: expected 30 frames"
printf 'frame\tstate\n0\tnosuch\n' > bad.tsv
expect_status 1 "$vp" export builtin --from-states bad.tsv -o x.csv
grep -q "bad.tsv:2" err.txt

echo "# animator controls: exaggeration and expressions"
"$vp" export talk.puppet b.wav -x 0 -o still.csv -q
"$vp" export talk.puppet b.wav -x 0 -e state:wide -o smile.csv -q
"$vp" export talk.puppet b.wav -x 0 -e m.csv:10 --expression-weight 2 -o twice.csv -q
"$vp" export talk.puppet b.wav -r 60/1 -o m60.csv --coords image --image-size 320x240 -q
expect_status 1 "$vp" export talk.puppet b.wav -e state:nosuch -o x.csv
$PY - "$dir" <<'EOF'
import csv, sys
d = sys.argv[1]
def load(p):
    rows = list(csv.reader(open(d + "/" + p)))
    return rows[0], [[float(x) for x in r[9:]] for r in rows[1:]]
h, still = load("still.csv")
# exaggeration 0: every frame is the mean face
assert all(max(abs(a - b) for a, b in zip(f, still[0])) < 1e-6 for f in still)
_, smile = load("smile.csv")
# the 'wide' state widens the mouth: corners 48 and 54 apart
i48, i54 = h.index("x48") - 9, h.index("x54") - 9
assert smile[0][i54] - smile[0][i48] > still[0][i54] - still[0][i48] + 0.05
_, orig = load("m.csv")
_, twice = load("twice.csv")
# frame 10 of the motion, projected on the face space and added twice to the still face
dx = [(o - s) for o, s in zip(orig[10], still[0])]
got = [(t - s) for t, s in zip(twice[0], still[0])]
err = max(abs(g - 2 * x) for g, x in zip(got, dx))
assert err < 1e-3, err
_, m60 = load("m60.csv")
assert abs(len(m60) - 2 * len(orig) * 1.001) < 3, (len(m60), len(orig))
xs = [v for f in m60 for v in f[0::2]]
ys = [v for f in m60 for v in f[1::2]]
assert 60 < min(xs) and max(xs) < 260 and 20 < min(ys) and max(ys) < 220, (min(xs), max(xs), min(ys), max(ys))
EOF

echo "# inspect: summary, JSON, pictures of the expected size"
"$vp" inspect talk.puppet b.wav -d pics > summary.txt 2> err.txt
grep -q "perplexity 2.230" summary.txt
grep -q "context 2.59 frames" summary.txt
grep -q "8 states" summary.txt
grep -q "voice: 42 features, kinds lpc-cepstra,rasta-plp,formants,bands" summary.txt
[ "$(png_size pics/states.png)" = "900 600" ] || fail "states.png is $(png_size pics/states.png)"
[ "$(png_size pics/faces.png)" = "480 480" ] || fail "faces.png is $(png_size pics/faces.png)"
[ "$(png_size pics/mouth.png)" = "1000 360" ] || fail "mouth.png is $(png_size pics/mouth.png)"
expect_status 1 "$vp" inspect split.puppet --from-states st.tsv --plot p.png
grep -q "st.tsv:1: the state track has 8 states in 1 part, but the puppet has 16 in 2: was it made with another puppet?" err.txt \
  || fail "a track of another puppet: $(cat err.txt)"
grep -v '^# voicepuppet state track' st.tsv > st-nohead.tsv
expect_status 1 "$vp" inspect split.puppet --from-states st-nohead.tsv --plot p.png
grep -q "its state columns: 'state.upper', 'state.lower'" err.txt
# the header's rate against the puppet's (a track decoded at another rate)
sed 's|framerate=30000/1001|framerate=25/1|' st.tsv > st25.tsv
expect_status 1 "$vp" export talk.puppet --from-states st25.tsv -o x.csv
grep -q "is at 25/1 frames per second, but the puppet's states are at 30000/1001" err.txt \
  || fail "a track at another rate: $(cat err.txt)"
"$vp" inspect split.puppet --json --faces split-faces.png --cell 100 --graph g.png --graph-size 640x480 > s.json
[ "$(png_size split-faces.png)" = "400 400" ] || fail "split faces: $(png_size split-faces.png)"
[ "$(png_size g.png)" = "640 480" ] || fail "g.png: $(png_size g.png)"
"$vp" inspect builtin --from-states runs.tsv --plot p.png --plot-size 800x300 -q > /dev/null
[ "$(png_size p.png)" = "800 300" ] || fail "p.png: $(png_size p.png)"
expect_status 1 env PATH=/nonexistent "$vp" inspect builtin --graph nodot.png
grep -q "Graphviz 'dot' is not installed" err.txt
"$vp" inspect builtin --graph g.dot -q > q.txt
[ ! -s q.txt ] || fail "inspect -q printed the summary"
grep -q "digraph" g.dot
grep -q "penwidth" g.dot
$PY - "$dir" <<'EOF'
import json, sys
j = json.load(open(sys.argv[1] + "/s.json"))
assert j["states"] == 16 and len(j["parts"]) == 2
assert [p["name"] for p in j["parts"]] == ["upper", "lower"]
assert abs(j["parts"][1]["perplexity"] - 2.23) < 0.01
lower = j["parts"][1]["state-list"]
assert lower[0]["label"] == "closed" and lower[0]["cue"] == "A"
assert "cue" not in j["parts"][0]["state-list"][0]
# too few frames for the trainer's voice test: the key is there, as null
assert all("voice-test" in p and p["voice-test"] is None for p in j["parts"])
assert j["voice"]["dims"] == 42
EOF

echo "# train from landmarks (vptrain)"
if "$vp" train --help > /dev/null && gst-inspect-1.0 --exists --atleast-version=0.0.0 vptrain; then
  "$vp" export talk.puppet a.wav -o face.csv -q
  "$vp" train --landmarks face.csv a.wav -o learned.puppet --states 10 --max-iterations 15 \
    --print-pipeline > log.txt 2> err.txt || { cat err.txt; fail "train --landmarks"; }
  grep -q "vptrain name=train" log.txt
  grep -q "wrote learned.puppet" err.txt
  "$vp" inspect learned.puppet > summary.txt
  grep -q "source vptrain" summary.txt
  "$vp" export learned.puppet b.wav -o learned.tsv -q
  tail -1 learned.tsv | grep -q "	X$"
  # a trained puppet has a voice network: its guide is in the state track, an
  # unedited track re-synthesises the guided motion exactly, an edited frame
  # is keyed to its new state (and moves further than the states alone move it)
  "$vp" inspect learned.puppet | grep -q "voice network: 128 hidden units" || fail "no voice network"
  "$vp" export learned.puppet b.wav -o lg.csv --states lg.tsv -q
  grep -q "	decoded	g0	" lg.tsv || fail "the state track has no guide columns"
  "$vp" export learned.puppet --from-states lg.tsv -o lg2.csv -q
  cmp lg.csv lg2.csv || fail "re-synthesis from the unedited guided state track differs"
  "$vp" export learned.puppet b.wav -o lg0.csv --guide-weight 0 -q
  if cmp -s lg.csv lg0.csv; then fail "the guide does not change the exported motion"; fi
  awk -F'\t' 'BEGIN { OFS = "\t" } /^#/ || $1 == "frame" { print; next }
    { if ($1 == 20) $3 = ($3 == 0 ? 1 : 0); print }' lg.tsv > lg-edit.tsv
  "$vp" export learned.puppet --from-states lg-edit.tsv -o lg3.csv -q
  $PY - "$dir" <<'EOF3'
import csv, sys
d = sys.argv[1]
rows = lambda p: [[float(x) for x in r[9:]] for r in list(csv.reader(open(d + "/" + p)))[1:]]
a, b = rows("lg.csv"), rows("lg3.csv")
diff = [max(abs(x - y) for x, y in zip(ra, rb)) for ra, rb in zip(a, b)]
assert len(a) == len(b)
assert diff[20] > 1e-4, diff[18:23]                   # the edited frame moved
assert max(diff[:10] + diff[40:]) < 1e-3, max(diff)   # far from it, the guided motion stays
EOF3
  # a one-frame edit is a key: on about twenty frames, one at a time, set to
  # the state whose mouth opening (held for the whole track) is furthest from
  # the frame's own state's, the edited frame covers on average well over the
  # way to that opening that the states alone (--guide-weight 0) cover
  # (docs/exports.md). The trained puppet, and so the figures, depend on the
  # CPU's BLAS kernels and the seed: over seeds 0-5 and OpenBLAS's SkylakeX
  # and Zen kernels, keyed 0.38-0.93 against 0.01-0.36, at least 2.1 times
  # and 0.24 more; the bounds below leave room for that spread.
  $PY - "$dir" "$vp" <<'EOF3'
import csv, subprocess, sys
d, vp = sys.argv[1], sys.argv[2]
rows = [l.split("\t") for l in open(d + "/lg.tsv").read().split("\n")]
def opening(p):
    r = list(csv.reader(open(d + "/" + p)))
    i, j = r[0].index("y62"), r[0].index("y66")
    return [float(x[j]) - float(x[i]) for x in r[1:]]
def synth(edit, out, *extra):
    with open(d + "/key.tsv", "w") as f:
        f.write("\n".join("\t".join([r[0], r[1], str(edit(int(r[0]), int(r[2]))), "-"] + r[4:])
                          if r[0].isdigit() else "\t".join(r) for r in rows))
    subprocess.run([vp, "export", d + "/learned.puppet", "--from-states", d + "/key.tsv",
                    "-o", d + "/" + out, "-q"] + list(extra), check=True)
    return opening(out)
held = {}
def hold(s):
    if s not in held:
        o = synth(lambda t, cur: s, "hold.csv")
        held[s] = o[len(o) // 2]
    return held[s]
n = len([r for r in rows if r[0].isdigit()])
n_states = int(rows[0][0].split("n-states=")[1].split()[0])
for s in range(n_states):
    hold(s)
a, a0 = opening("lg.csv"), opening("lg0.csv")
state = {int(r[0]): int(r[2]) for r in rows if r[0].isdigit()}
fk, fa = [], []
for t in range(8, n - 4, 3):
    tgt = max(held, key=lambda s: abs(held[s] - held[state[t]]))
    if min(abs(held[tgt] - a[t]), abs(held[tgt] - a0[t])) < 0.01:
        continue   # the frame is there already: no way to measure
    edit = lambda u, cur: tgt if u == t else cur
    b, b0 = synth(edit, "k1.csv"), synth(edit, "k0.csv", "--guide-weight", "0")
    fk.append((b[t] - a[t]) / (held[tgt] - a[t]))
    fa.append((b0[t] - a0[t]) / (held[tgt] - a0[t]))
mk, ma = sum(fk) / len(fk), sum(fa) / len(fa)
print("one-frame edits: %.2f of the way keyed, %.2f by the states alone (%d frames)" % (mk, ma, len(fk)))
assert len(fk) >= 12 and mk > 0.3 and mk > 1.5 * ma and mk > ma + 0.12, (fk, fa)
EOF3
  expect_status 2 "$vp" train --landmarks face.csv -o x.puppet
  # ARKit blendshape weights (.arkit.csv): 52 named weights in 0..1 per frame of the
  # trajectory; jawOpen follows the chin and mouthFunnel the lips' opening
  "$vp" export learned.puppet b.wav -o lg.csv -o lg.arkit.csv -q
  "$vp" export learned.puppet b.wav -o lg-bs.txt --format blendshapes -q
  cmp lg.arkit.csv lg-bs.txt || fail "--format blendshapes differs from .arkit.csv"
  expect_status 2 "$vp" export learned.puppet b.wav -o x.txt --format arkit-json
  grep -q "blendshapes" err.txt || fail "the unknown-format message does not list blendshapes"
  $PY - "$dir" <<'EOF3'
import csv, sys
d = sys.argv[1]
m = list(csv.reader(open(d + "/lg.csv")))
b = list(csv.reader(open(d + "/lg.arkit.csv")))
hb = b[0]
assert hb[:3] == ["frame", "time", "found"] and len(hb) == 55 and len(set(hb)) == 55, hb
for name in ("jawOpen", "mouthClose", "mouthFunnel", "mouthPucker", "mouthSmileLeft",
             "eyeBlinkRight", "browInnerUp", "tongueOut"):
    assert name in hb, name
assert len(b) == len(m), (len(b), len(m))
w = [[float(x) for x in r[3:]] for r in b[1:]]
assert all(0.0 <= x <= 1.0 for r in w for x in r)
assert all(r[2] == "1" for r in b[1:])
assert [r[0] for r in b[1:]] == [r[0] for r in m[1:]] and [r[1] for r in b[1:]] == [r[1] for r in m[1:]]
def corr(a, c):
    ma, mc = sum(a) / len(a), sum(c) / len(c)
    sab = sum((x - ma) * (y - mc) for x, y in zip(a, c))
    saa, scc = sum((x - ma) ** 2 for x in a), sum((y - mc) ** 2 for y in c)
    return sab / (saa * scc) ** 0.5 if saa > 0 and scc > 0 else 0.0   # a flat channel: no r
hm = m[0]
chin = [float(r[hm.index("y8")]) for r in m[1:]]
gap = [float(r[hm.index("y66")]) - float(r[hm.index("y62")]) for r in m[1:]]
jaw = [r[hb.index("jawOpen") - 3] for r in w]
assert max(jaw) > 0.1, max(jaw)
assert corr(jaw, chin) > 0.95, corr(jaw, chin)
never = [hb.index(n) - 3 for n in ("tongueOut", "cheekPuff", "eyeLookUpLeft", "noseSneerRight")]
assert all(r[k] == 0.0 for r in w for k in never)
EOF3
  # a landmark CSV converted without a video (track --landmarks), against a given
  # face at rest (--neutral FILE:FRAME): that frame itself then weighs nothing
  "$vp" track --landmarks lg.csv -o lg2.arkit.csv -o lg2.json -q
  "$vp" track --landmarks lg.csv -o lgn.arkit.csv --neutral lg.csv:5 -q
  "$vp" export learned.puppet b.wav -o lgn2.arkit.csv --neutral lg.csv:5 -q
  $PY - "$dir" <<'EOF3'
import csv, json, sys
d = sys.argv[1]
a = list(csv.reader(open(d + "/lgn.arkit.csv")))
assert all(float(x) == 0.0 for x in a[6][3:]), a[6]
assert any(float(x) > 0.05 for r in a[1:] for x in r[3:])
assert len(json.load(open(d + "/lg2.json"))["frames"]) == len(a) - 1
# export's own faces give the same weights (the CSV's points carry 6 decimals)
b = list(csv.reader(open(d + "/lgn2.arkit.csv")))
assert len(a) == len(b) and a[0] == b[0]
assert max(abs(float(x) - float(y)) for r, q in zip(a[1:], b[1:]) for x, y in zip(r[3:], q[3:])) < 1e-3
EOF3
  # the same landmarks in pixels, turned 8 degrees and in another column order, with a row of
  # zeros (a tracker's failed detection, no found column): the same weights on every good frame,
  # --neutral from the turned file too; a frame number that is no number: an error
  $PY - "$dir" <<'EOF3'
import csv, math, sys
d = sys.argv[1]
rows = list(csv.reader(open(d + "/lg.csv")))
h = rows[0]
ids = [int(c[1:]) for c in h if c[0] == "x" and c[1:].isdigit()]
a = math.radians(8)
out = [["frame", "time"] + [c for i in reversed(ids) for c in ("y%d" % i, "x%d" % i)]]
for k, r in enumerate(rows[1:]):
    cells = [r[0], r[1]]
    for i in reversed(ids):
        x, y = float(r[h.index("x%d" % i)]), float(r[h.index("y%d" % i)])
        px, py = 300 + 120 * (math.cos(a) * x - math.sin(a) * y), 200 + 120 * (math.sin(a) * x + math.cos(a) * y)
        cells += ["0", "0"] if k == 3 else ["%.6f" % py, "%.6f" % px]
    out.append(cells)
csv.writer(open(d + "/turned.csv", "w"), lineterminator="\n").writerows(out)
out[5][0] = "-1"
csv.writer(open(d + "/badframe.csv", "w"), lineterminator="\n").writerows(out)
EOF3
  "$vp" track --landmarks turned.csv -o turned.arkit.csv --neutral turned.csv:5 -q
  $PY - "$dir" <<'EOF3'
import csv, sys
d = sys.argv[1]
a = list(csv.reader(open(d + "/lgn.arkit.csv")))
b = list(csv.reader(open(d + "/turned.arkit.csv")))
assert a[0] == b[0] and len(a) == len(b)
assert b[4][2] == "0" and all(float(x) == 0 for x in b[4][3:]), b[4]   # the row of zeros
worst = max(abs(float(x) - float(y)) for k, (r, q) in enumerate(zip(a[1:], b[1:])) if k != 3
            for x, y in zip(r[3:], q[3:]))
assert worst < 2e-3, worst
EOF3
  expect_status 1 "$vp" track --landmarks badframe.csv -o x.arkit.csv
  grep -q "badframe.csv:6: the frame '-1' is not a frame number" err.txt || fail "frame -1: $(cat err.txt)"
  expect_status 2 "$vp" track film.mkv -o x.arkit.csv --layout ibug86
  grep -q "no landmark layout called 'ibug86'" err.txt || fail "a mistyped layout: $(cat err.txt)"
  expect_status 1 "$vp" track --landmarks lg.csv -o x.arkit.csv --neutral lg.csv:100000
  grep -q "lg.csv: no frame 100000" err.txt || fail "--neutral past the end: $(cat err.txt)"
  expect_status 1 "$vp" export learned.puppet b.wav -o x.arkit.csv --neutral b.wav
  expect_status 2 "$vp" track --landmarks lg.csv -o x.csv --neutral lg.csv
  grep -q "give a .arkit.csv output" err.txt || fail "--neutral without blendshapes: $(cat err.txt)"
  expect_status 2 "$vp" export learned.puppet b.wav -o x.csv --neutral lg.csv
  expect_status 2 "$vp" track --landmarks lg.csv film.mkv -o x.csv
  expect_status 2 "$vp" track --landmarks lg.csv -o x.csv --max-zoom 2
  # the voice context front end: on by default (42 raw features → 20), --no-context, --context
  "$vp" inspect learned.puppet --json > ctx.json
  # the demo cannot sample a context puppet's voice: a clear error, not a crash (a double free)
  expect_status 1 "$vp" demo -p learned.puppet -o d.csv
  grep -q "spliced-context front end" err.txt
  "$vp" train --landmarks face.csv a.wav -o plain.puppet --states 10 --max-iterations 15 --no-context \
    --print-pipeline > log.txt 2> err.txt || { cat err.txt; fail "train --no-context"; }
  grep -q 'context=""' log.txt || fail "--no-context did not reach vptrain"
  "$vp" inspect plain.puppet --json > plain.json
  "$vp" train --landmarks face.csv a.wav -o ctx2.puppet --states 10 --max-iterations 15 \
    --context=-2,0,2 --context-dims 8 -q || fail "train --context"
  "$vp" inspect ctx2.puppet --json > ctx2.json
  $PY - "$dir" <<'EOF2'
import json, sys
d = sys.argv[1]
v = {n: json.load(open("%s/%s.json" % (d, n)))["voice"] for n in ("ctx", "plain", "ctx2")}
assert all(x["dims"] == 42 for x in v.values()), v
assert v["ctx"]["model-dims"] == 20, v["ctx"]
assert v["plain"]["model-dims"] == 42, v["plain"]
assert v["ctx2"]["model-dims"] == 8, v["ctx2"]
EOF2
  expect_status 2 "$vp" train --landmarks face.csv a.wav -o x.puppet --context 1,banana
  expect_status 2 "$vp" train --landmarks face.csv a.wav -o x.puppet --no-context --context-dims 4
else
  expect_status 1 "$vp" train --landmarks m.csv a.wav -o x.puppet
  grep -q "this build has no vptrain element yet" err.txt
fi

echo "# the progress bar: on a terminal only"
"$vp" export talk.puppet a.wav -o q.csv 2> err.txt
if grep -q "ETA" err.txt; then fail "progress bar when stderr is not a terminal"; fi
if command -v script > /dev/null; then
  VP_CMD="$vp export builtin --from-states runs.tsv -o tty.csv" \
    script -qec 'sh -c "$VP_CMD"' /dev/null > tty.txt 2>&1 || true
  grep -q "ETA" tty.txt || { cat tty.txt; fail "no progress bar on a terminal"; }
  grep -q "export  *[0-9]*% \[" tty.txt || { cat tty.txt; fail "no percentage on the bar"; }
  "$vp" export talk.puppet a.wav -o tty.csv -q 2> err.txt
  [ ! -s err.txt ] || fail "--quiet printed something"
fi
echo ok
