#!/bin/sh
# The video commands of the CLI on small generated data: animate a portrait
# (video file and PNG frames), track the result, dub it with another voice,
# train a puppet from it; and the clear message of a build without the
# elements.
#   test-cli-video.sh VOICEPUPPET VP-PNG-INFO SOURCE_ROOT
set -eu
vp="$1"
pnginfo="$2"
src="$3"
PY=/usr/bin/python3
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
export GST_REGISTRY="$dir/registry.bin"
cd "$dir"

fail () { echo "FAIL: $*" >&2; exit 1; }
expect_status () {
  want_rc=$1; shift
  set +e
  "$@" > out.txt 2> err.txt
  got=$?
  set -e
  [ "$got" -eq "$want_rc" ] || { cat out.txt err.txt >&2; fail "'$*' exited $got, expected $want_rc"; }
}
have () { gst-inspect-1.0 --exists --atleast-version=0.0.0 "$1"; }

echo "# a build without the elements says so"
(
  export GST_PLUGIN_PATH_1_0= GST_REGISTRY="$dir/registry-none.bin"
  espeak-ng -w x.wav "x"
  for c in "track x.wav -o x.csv" "animate builtin x.wav --image x.wav -o x.mkv" \
           "dub builtin x.wav x.wav -o x.mkv" "train x.wav -o x.puppet"; do
    # shellcheck disable=SC2086
    expect_status 1 "$vp" $c
    grep -q "this build has no [a-z]* element yet" err.txt || { cat err.txt; fail "$c: no clear message"; }
  done
)

espeak-ng -w a.wav "The birch canoe slid on the smooth planks."
espeak-ng -w b.wav "Help the woman get back to her feet."
"$vp" make-puppet --voice-from a.wav -o talk.puppet > /dev/null

# the portrait: scikit-image's astronaut (with its landmarks in tests/data), at 256x256
astro=/usr/lib/python3/dist-packages/skimage/data/astronaut.png
if [ ! -r "$astro" ] || ! have facewarp; then
  fail "missing prerequisite: no facewarp or no astronaut portrait (python3-skimage)"
fi
gst-launch-1.0 -q filesrc location="$astro" ! pngdec ! videoconvert ! videoscale ! \
  video/x-raw,width=256,height=256 ! videoconvert ! pngenc ! filesink location=portrait.png 2> /dev/null
awk '/^#/ { next } NF == 2 { printf "%.3f %.3f\n", $1 / 2, $2 / 2 }' \
  "$src/tests/data/astronaut.points" > portrait.points
[ "$(wc -l < portrait.points)" -eq 68 ] || fail "portrait.points"

echo "# animate"
"$vp" animate talk.puppet a.wav --image portrait.png --image-points portrait.points -o film.mkv \
  --print-pipeline > log.txt 2> err.txt || { cat err.txt; fail "animate"; }
grep -q "facewarp name=warp image=portrait.png" log.txt
[ -s film.mkv ] || fail "film.mkv is empty"
# --weighted: posterior-weighted synthesis (vpviterbi's posteriors into vpgeodesic), a different
# film of the same length
"$vp" animate talk.puppet a.wav --image portrait.png --image-points portrait.points -o filmw.mkv \
  --weighted --print-pipeline > logw.txt 2> err.txt || { cat err.txt; fail "animate --weighted"; }
grep -q "vpviterbi puppet=talk.puppet latency=0 posteriors=true" logw.txt || fail "--weighted: no posteriors"
grep -q "weighted=true" logw.txt || fail "--weighted: vpgeodesic not weighted"
[ -s filmw.mkv ] || fail "filmw.mkv is empty"
mkdir frames
"$vp" animate talk.puppet a.wav --image portrait.png --image-points portrait.points \
  -o 'frames/%05d.png' -x 1.5 -q
n=$(ls frames | wc -l)
want=$($PY -c "import wave, math; w = wave.open('a.wav'); print(math.ceil(w.getnframes() * 30000 / (w.getframerate() * 1001)))")
[ "$n" -eq "$want" ] || fail "animate wrote $n frames, expected $want"
# a name that is not one frame number (multifilesink would printf it with the number alone)
for pat in 'frames/%s.png' 'frames/%d%d.png' 'frames/x.%.png'; do
  expect_status 2 "$vp" animate talk.puppet a.wav --image portrait.png -o "$pat"
  grep -q "needs exactly one frame number" err.txt || fail "animate -o $pat: $(cat err.txt)"
done
[ "$(ls frames | wc -l)" -eq "$want" ] || fail "a refused pattern wrote frames"
[ "$("$pnginfo" frames/00010.png)" = "256 256" ] || fail "frame size $("$pnginfo" frames/00010.png)"
# tools/setup-debian.sh installs x264enc (plugins-ugly) and avenc_aac (libav)
have x264enc && have avenc_aac || fail "x264enc/avenc_aac missing: run tools/setup-debian.sh"
{
  "$vp" animate talk.puppet b.wav --image portrait.png --image-points portrait.points -o anim.mp4 -q
  gst-launch-1.0 -q uridecodebin uri="file://$dir/anim.mp4" caps=video/x-raw ! fakesink || fail "anim.mp4 does not decode"
  # H.264 video and AAC audio in the MP4 (the capsfilters refuse other streams)
  gst-launch-1.0 -q filesrc location=anim.mp4 ! qtdemux name=d \
    d.video_0 ! queue ! video/x-h264 ! fakesink d.audio_0 ! queue ! audio/mpeg,mpegversion=4 ! fakesink ||
    fail "anim.mp4 is not H.264 + AAC"
}

if ! have facetrack; then
  fail "missing prerequisite: no facetrack element: track, dub and train from video untested"
fi

echo "# track"
"$vp" track film.mkv -o lm.csv -o lm.json --coords image -q
$PY - "$dir" "$want" <<'EOF'
import csv, json, sys
d, want = sys.argv[1], int(sys.argv[2])
rows = list(csv.reader(open(d + "/lm.csv")))
head, data = rows[0], rows[1:]
assert head[:8] == ["frame", "time", "found", "confidence", "tx", "ty", "scale", "rotation"], head
assert len(head) == 8 + 136
assert len(data) == want, (len(data), want)
found = [r for r in data if r[2] == "1"]
assert len(found) >= 0.9 * want, (len(found), want)
# pixel coordinates inside the 256x256 frame, the mouth below the eyes
for r in found:
    v = [float(x) for x in r[8:]]
    assert all(0 <= x <= 256 for x in v)
    assert v[2 * 62 + 1] > v[2 * 37 + 1]
j = json.load(open(d + "/lm.json"))
assert j["coordinates"] == "image" and len(j["frames"]) == want
assert j["frames"][5]["tracked"] is True
EOF
"$vp" track film.mkv -o lmn.csv -q
# ARKit blendshapes of the tracked film against those of the motion it was drawn from
# (the same puppet and sound): the jaw, the blinks, the funnel and the brows follow it
"$vp" track film.mkv -o tbs.arkit.csv -q
"$vp" export talk.puppet a.wav -o truth.arkit.csv -q
$PY - "$dir" <<'EOF'
import csv, sys
d = sys.argv[1]
a = list(csv.reader(open(d + "/tbs.arkit.csv")))
b = list(csv.reader(open(d + "/truth.arkit.csv")))
assert a[0] == b[0] and len(a[0]) == 55
n = min(len(a), len(b)) - 1
assert n > 60 and abs(len(a) - len(b)) <= 1, (len(a), len(b))
def col(rows, name):
    k = rows[0].index(name)
    return [float(r[k]) for r in rows[1:n + 1]]
def corr(x, y):
    mx, my = sum(x) / n, sum(y) / n
    sxy = sum((p - mx) * (q - my) for p, q in zip(x, y))
    sxx, syy = sum((p - mx) ** 2 for p in x), sum((q - my) ** 2 for q in y)
    return sxy / (sxx * syy) ** 0.5 if sxx > 0 and syy > 0 else 0.0   # a flat channel: no r
for name, low in (("jawOpen", 0.8), ("eyeBlinkLeft", 0.8), ("eyeBlinkRight", 0.8),
                  ("mouthFunnel", 0.8), ("browInnerUp", 0.7)):
    c = corr(col(a, name), col(b, name))
    assert c > low, (name, c)
assert all(0 <= float(x) <= 1 for r in a[1:] for x in r[3:])
EOF
# --max-zoom 1: this film's small face is tracked unenlarged — other points, as many found
"$vp" track film.mkv -o lm1.csv --coords image --max-zoom 1 -q
$PY - "$dir" <<'EOF'
import csv, sys
d = sys.argv[1]
a = list(csv.reader(open(d + "/lm.csv")))[1:]
b = list(csv.reader(open(d + "/lm1.csv")))[1:]
assert len(a) == len(b), (len(a), len(b))
fb = sum(r[2] == "1" for r in b)
assert fb >= 0.9 * len(b), (fb, len(b))
diff = max(abs(float(x) - float(y)) for r, q in zip(a, b) if r[2] == q[2] == "1"
           for x, y in zip(r[8:], q[8:]))
assert diff > 0.05, diff
EOF
if "$vp" track film.mkv -o bad.csv --max-zoom 4 2> err.txt; then fail "--max-zoom 4 accepted"; fi
grep -q -- "--max-zoom takes 1, 2 or 3" err.txt || fail "--max-zoom 4: no message"
# H.264 in MP4 decodes into the tracker too (the face is found in most frames)
"$vp" track anim.mp4 -o mp4.csv -q
nm=$(awk -F, 'NR > 1 && $3 == 1' mp4.csv | wc -l)
nt=$(($(wc -l < mp4.csv) - 1))
[ "$nt" -gt 10 ] && [ $((10 * nm)) -ge $((9 * nt)) ] || fail "anim.mp4: face in $nm of $nt frames"
"$vp" export talk.puppet a.wav -e lmn.csv:5 -o withexpr.csv -q

echo "# dub"
"$vp" dub talk.puppet film.mkv b.wav -o dubbed.mkv --max-zoom 3 --print-pipeline > log.txt 2> err.txt \
  || { cat err.txt; fail "dub"; }
grep -q "facetrack name=track max-zoom=3 " log.txt || fail "dub --max-zoom: not in the pipeline"
expect_status 2 "$vp" dub talk.puppet film.mkv b.wav -o bad.mkv --max-zoom 4
grep -q -- "--max-zoom takes 1, 2 or 3" err.txt || fail "dub --max-zoom 4: no message"
[ ! -e bad.mkv ] || fail "a refused dub wrote a video"
grep -q "regions=lower" log.txt
"$vp" track dubbed.mkv -o dubbed.csv -q
[ $(($(wc -l < dubbed.csv) - 1)) -ge $((want / 2)) ] || fail "dubbed.mkv has too few frames"

echo "# train from video"
"$vp" train film.mkv film.mkv -o film.puppet --states 6 --max-iterations 8 --max-zoom 3 \
  --print-pipeline > log.txt 2> err.txt || { cat err.txt; fail "train"; }
grep -q "concat name=video" log.txt
grep -q "facetrack name=track max-zoom=3 " log.txt || fail "train --max-zoom: not in the pipeline"
expect_status 2 "$vp" train film.mkv -o bad.puppet --max-zoom 4
grep -q -- "--max-zoom takes 1, 2 or 3" err.txt || fail "train --max-zoom 4: no message"
for o in "--max-zoom 2" "--layout ibug68"; do
  # shellcheck disable=SC2086
  expect_status 2 "$vp" train --landmarks lmn.csv a.wav -o bad.puppet $o
  grep -q "do not apply to --landmarks" err.txt || fail "train --landmarks $o: no message"
done
[ ! -e bad.puppet ] || fail "a refused train wrote a puppet"
grep -q "uridecodebin uri=file://.*name=in2" log.txt
"$vp" inspect film.puppet > summary.txt
grep -q "source vptrain" summary.txt

echo "# inputs without the sound or the pictures a command needs: a message at once, not a hang"
gst-launch-1.0 -q videotestsrc num-buffers=20 ! video/x-raw,width=64,height=48,framerate=30/1 \
  ! y4menc ! filesink location=silent.y4m
# a film shorter than the new audio: dubbed all the same, with a warning that says so
"$vp" dub talk.puppet silent.y4m a.wav -o short.mkv -q 2> err.txt || { cat err.txt; fail "dub of a short film"; }
grep -q "is longer than the film" err.txt || fail "no warning for a film shorter than the audio"
[ -s short.mkv ] || fail "short.mkv is empty"
cp film.puppet keep.puppet
for c in "train silent.y4m -o film.puppet:silent.y4m has no sound track" \
    "train film.mkv a.wav -o film.puppet:a.wav has no pictures" \
    "track a.wav -o x.csv:a.wav has no pictures" \
    "dub talk.puppet a.wav b.wav -o x.mkv:a.wav has no pictures" \
    "export talk.puppet silent.y4m -o x.csv:silent.y4m has no sound track" \
    "animate talk.puppet silent.y4m --image portrait.png -o x.mkv:silent.y4m has no sound track"; do
  args=${c%%:*}; msg=${c#*:}
  # shellcheck disable=SC2086
  expect_status 1 timeout 60 "$vp" $args
  grep -q "$msg" err.txt || fail "'$args': $(cat err.txt)"
done
cmp -s film.puppet keep.puppet || fail "a refused train touched the puppet"
# a run that fails half-way leaves the video that was there whole, and no temporary beside it
echo "not a sound file" > notes.txt
cp film.mkv old.mkv
expect_status 1 "$vp" animate talk.puppet notes.txt --image portrait.png -o old.mkv
expect_status 1 "$vp" dub talk.puppet film.mkv notes.txt -o old.mkv
expect_status 1 "$vp" track notes.txt -o x.csv --draw old.mkv
cmp -s film.mkv old.mkv || fail "a failed run damaged the video it would have replaced"
[ -z "$(ls -A | grep '[.]partial$')" ] || fail "a failed run left its temporary"
# stopped by SIGTERM (a job runner's timeout): exit 143, the old video whole, no temporary left
$PY -c "import wave; w = wave.open('long.wav', 'wb'); w.setnchannels(1); w.setsampwidth(2); w.setframerate(16000); w.writeframes(bytes(16000 * 2 * 600)); w.close()"
"$vp" animate talk.puppet long.wav --image portrait.png -o old.mkv -q 2> err.txt &
pid=$!
sleep 2
kill -TERM "$pid"
set +e; wait "$pid"; st=$?; set -e
[ "$st" -eq 143 ] || fail "animate after SIGTERM exited $st: $(cat err.txt)"
cmp -s film.mkv old.mkv || fail "SIGTERM damaged the video it would have replaced"
[ -z "$(ls -A | grep '[.]partial$')" ] || fail "SIGTERM left the temporary"
expect_status 1 "$vp" animate talk.puppet a.wav --image portrait.png -o nodir/x.mkv
grep -q "cannot write nodir/x.mkv: there is no directory nodir" err.txt || fail "$(cat err.txt)"
[ ! -e x.mkv ] && [ ! -e x.csv ] || fail "a refused command wrote its output"
echo ok
