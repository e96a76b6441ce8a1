#!/bin/sh
# Every ready pipeline (pipelines/*.sh) on small generated data: the files they
# write have whole frames of the documented sizes; bad arguments are usage
# errors (2); a build without an element says so (1).
#   test-pipelines.sh VOICEPUPPET VP-PNG-INFO SOURCE_ROOT
set -eu
vp="$1"
src="$3"
P="$src/pipelines"
PY=/usr/bin/python3
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
export GST_REGISTRY="$dir/registry.bin"
cd "$dir"

fail () { echo "FAIL: $*" >&2; exit 1; }
expect_status () {
  want=$1; shift
  set +e
  "$@" > out.txt 2> err.txt
  got=$?
  set -e
  [ "$got" -eq "$want" ] || { cat out.txt err.txt >&2; fail "'$*' exited $got, expected $want"; }
}
have () { gst-inspect-1.0 --exists --atleast-version=0.0.0 "$1"; }
# frames WAV: video frames at 30000/1001 in the sound file
frames () { $PY -c "import wave, math; w = wave.open('$1'); print(math.ceil(w.getnframes() * 30000 / (w.getframerate() * 1001)))"; }

espeak-ng -w a.wav "The birch canoe slid on the smooth planks."
espeak-ng -w b.wav "Help the woman get back to her feet."
n=$(frames a.wav)
"$vp" make-puppet --voice-from a.wav -o talk.puppet > /dev/null

echo "# usage errors and missing elements"
for s in features export train animate dub live track; do
  expect_status 2 "$P/$s.sh"
  grep -q "usage: $s.sh" err.txt
done
(
  export GST_PLUGIN_PATH_1_0= GST_REGISTRY="$dir/registry-none.bin"
  expect_status 1 "$P/features.sh" a.wav f.f32
  grep -q "this build has no vpfeatures element yet" err.txt
)
expect_status 1 "$P/features.sh" missing.wav f.f32
grep -q "cannot read missing.wav" err.txt
VP_PRINT=1 "$P/export.sh" talk.puppet a.wav face.f32 2> err.txt
grep -q "^gst-launch-1.0 uridecodebin uri=file://$dir/a.wav" err.txt
[ ! -e face.f32 ] || fail "VP_PRINT=1 ran the pipeline"

echo "# features.sh"
"$P/features.sh" a.wav f.f32 2> /dev/null
[ "$(wc -c < f.f32)" -eq $((n * 42 * 4)) ] || fail "features.sh: $(wc -c < f.f32) bytes for $n frames"
"$P/features.sh" a.wav f2.f32 rasta-plp+bands 2> /dev/null
[ "$(wc -c < f2.f32)" -eq $((n * 17 * 4)) ] || fail "features.sh with kinds"

echo "# export.sh"
"$P/export.sh" talk.puppet a.wav face.f32 2> /dev/null
fsize=$((24 + 68 * 8))
[ "$(wc -c < face.f32)" -eq $((n * fsize)) ] || fail "export.sh: $(wc -c < face.f32) bytes for $n frames"
"$P/export.sh" talk.puppet a.wav face60.f32 60/1 2> /dev/null
n60=$(($(wc -c < face60.f32) / fsize))
[ $((n60 * fsize)) -eq "$(wc -c < face60.f32)" ] && [ "$n60" -ge $((2 * n - 2)) ] || fail "export.sh at 60/1: $n60 frames"
# the same motion as the CLI's
"$vp" export talk.puppet a.wav -o m.csv -q
$PY - "$dir" <<'EOF'
import csv, struct, sys
d = sys.argv[1]
raw = open(d + "/face.f32", "rb").read()
rows = list(csv.reader(open(d + "/m.csv")))[1:]
size = 24 + 68 * 8
assert len(raw) == size * len(rows)
for k, r in enumerate(rows):
    flags, conf = struct.unpack_from("<If", raw, k * size)
    pts = struct.unpack_from("<136f", raw, k * size + 24)
    assert flags & 5 == 5, flags
    assert max(abs(a - float(b)) for a, b in zip(pts, r[9:])) < 1e-5
EOF

astro=/usr/lib/python3/dist-packages/skimage/data/astronaut.png
if ! have facewarp || [ ! -r "$astro" ]; then
  fail "missing prerequisite: animate.sh, live.sh, dub.sh, track.sh, train.sh (no facewarp or no portrait)"
fi
gst-launch-1.0 -q filesrc location="$astro" ! pngdec ! videoconvert ! videoscale ! \
  video/x-raw,width=192,height=192 ! videoconvert ! pngenc ! filesink location=portrait.png 2> /dev/null
awk '/^#/ { next } NF == 2 { printf "%.3f %.3f\n", $1 * 0.375, $2 * 0.375 }' \
  "$src/tests/data/astronaut.points" > portrait.points

echo "# animate.sh"
"$P/animate.sh" talk.puppet a.wav portrait.png film.mkv portrait.points 2> err.txt || { cat err.txt; fail "animate.sh"; }
[ -s film.mkv ] || fail "animate.sh wrote nothing"
gst-launch-1.0 -q uridecodebin uri="file://$dir/film.mkv" caps=video/x-raw ! videoconvert ! \
  video/x-raw,format=GRAY8 ! fakesink || fail "film.mkv does not decode"

echo "# live.sh (a sound file instead of the microphone, no window)"
VP_AUDIO_SRC="uridecodebin uri=file://$dir/b.wav" VP_VIDEO_SINK="pngenc ! multifilesink location=live%04d.png" \
  "$P/live.sh" talk.puppet portrait.png 200 portrait.points 2> err.txt || { cat err.txt; fail "live.sh"; }
grep -q "latency=200" err.txt
nl=$(ls live*.png | wc -l)
nb=$(frames b.wav)
[ "$nl" -eq "$nb" ] || fail "live.sh rendered $nl frames for $nb"

if ! have facetrack; then
  fail "missing prerequisite: dub.sh, track.sh, train.sh (no facetrack)"
fi

echo "# track.sh"
"$P/track.sh" film.mkv lm.f32 2> err.txt || { cat err.txt; fail "track.sh"; }
[ "$(wc -c < lm.f32)" -eq $((n * fsize)) ] || fail "track.sh: $(wc -c < lm.f32) bytes for $n frames"

echo "# dub.sh"
"$P/dub.sh" talk.puppet film.mkv b.wav dubbed.mkv 2> err.txt || { cat err.txt; fail "dub.sh"; }
[ -s dubbed.mkv ] || fail "dub.sh wrote nothing"

echo "# train.sh"
VP_TRAIN_PROPS="states=6 max-iterations=8" "$P/train.sh" film.puppet film.mkv dubbed.mkv 2> err.txt \
  || { cat err.txt; fail "train.sh"; }
"$vp" inspect film.puppet > summary.txt
grep -q "source vptrain" summary.txt
# an input without pictures or without sound: an error that says so, not a wait for ever
command -v gst-discoverer-1.0 > /dev/null || fail "missing prerequisite: gst-discoverer-1.0 (tools/setup-debian.sh)"
timeout 120 "$P/train.sh" none.puppet a.wav > out.txt 2>&1 && fail "train.sh on a sound file succeeded"
[ $? -ne 124 ] || fail "train.sh on a sound file (no pictures) hangs"
grep -q "a.wav has no pictures" out.txt || { cat out.txt; fail "train.sh: no pictures, no message"; }
timeout 120 "$P/train.sh" none.puppet portrait.png > out.txt 2>&1 && fail "train.sh on a picture succeeded"
[ $? -ne 124 ] || fail "train.sh on a picture (no sound) hangs"
grep -q "portrait.png has no sound track" out.txt || { cat out.txt; fail "train.sh: no sound, no message"; }
[ ! -e none.puppet ] || fail "train.sh wrote a puppet from a broken input"
timeout 120 "$P/dub.sh" talk.puppet a.wav b.wav none.mkv > out.txt 2>&1 && fail "dub.sh on a sound file as the film succeeded"
grep -q "a.wav has no pictures" out.txt || { cat out.txt; fail "dub.sh: no pictures, no message"; }
timeout 120 "$P/export.sh" talk.puppet portrait.png none.f32 > out.txt 2>&1 && fail "export.sh on a picture succeeded"
grep -q "portrait.png has no sound track" out.txt || { cat out.txt; fail "export.sh: no sound, no message"; }
printf 'not media\n' > notes.txt
timeout 120 "$P/features.sh" notes.txt none.f32 > out.txt 2>&1 && fail "features.sh on a text file succeeded"
grep -q "cannot read notes.txt: Could not determine type of stream" out.txt || { cat out.txt; fail "features.sh: text file, no reason"; }
[ ! -e none.mkv ] && [ ! -e none.f32 ] || fail "a pipeline wrote output from a broken input"
echo ok
