#!/bin/sh
# End to end on a small generated corpus (issue 7): train entropic and
# conventional puppets from ground-truth landmarks + vpfeatures' features,
# evaluate on held-out sentences and voices, check the ranking the paper
# reports where it holds here, determinism, and that the puppet drives the
# GStreamer synthesis chain. The puppets use the trainer's default voice
# front end: the spliced context (-4,-2,0,2,4, LDA to 20 dims; VpTrainConfig
# context_*), which vp-eval sets through the training config.
set -eu
corpus_bin="$1"; eval_bin="$2"; untrack_bin="${3:-}"; cli_bin="${4:-}"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
export GST_REGISTRY="$dir/registry.bin"

# 20 sentences: with 10 (1 400 training frames) the 20-dim context model
# over-fits the few training sentences (docs/results.md)
"$corpus_bin" -o "$dir/c" --seed 3 --voices 4 --sentences 20 > /dev/null
"$eval_bin" "$dir/c" --iterations 30 --train-context=-4,-2,0,2,4 --train-context-dims 20 \
  --save-puppet "$dir/p.puppet" --network > "$dir/r1" 2> /dev/null
"$eval_bin" "$dir/c" --iterations 30 > "$dir/r2" 2> /dev/null
"$eval_bin" "$dir/c" --iterations 30 --train-context= > "$dir/r0" 2> /dev/null
cat "$dir/r1"
grep -q "the trainer's context front end (20 dims)" "$dir/r1" \
  || { echo "FAILED: the trainer did not build its context front end"; exit 1; }
s1=$(grep '^summary ' "$dir/r1"); s2=$(grep '^summary ' "$dir/r2"); s0=$(grep '^summary ' "$dir/r0")
g1=$(grep '^summary_guided ' "$dir/r1") || { echo "FAILED: no guided row (the trainer's voice network)"; exit 1; }
g2=$(grep '^summary_guided ' "$dir/r2")
[ "$g1" = "$g2" ] || { echo "same seed gave different guided numbers:"; echo "$g1"; echo "$g2"; exit 1; }
[ "$s1" = "$s2" ] || { echo "same seed gave different numbers (or the default is not the context front end):"; echo "$s1"; echo "$s2"; exit 1; }
echo "plain front end: $s0"

get() { echo "$s1" | tr ' ' '\n' | sed -n "s/^$1=//p"; }
check() {  # check 'description' awk-expression
  awk -v ent="$(get err_ent)" -v entv="$(get err_ent_voice)" -v ml="$(get err_ml)" \
      -v mlv="$(get err_ml_voice)" -v post="$(get err_post)" -v postv="$(get err_post_voice)" \
      -v ridge="$(get err_ridge)" -v ridgev="$(get err_ridge_voice)" \
      -v mean="$(get err_mean)" -v meanv="$(get err_mean_voice)" -v oracle="$(get err_oracle)" \
      -v oraclev="$(get err_oracle_voice)" \
      -v rent="$(get rate_ent)" -v rml="$(get rate_ml)" \
      -v postv0="$(echo "$s0" | tr ' ' '\n' | sed -n 's/^err_post_voice=//p')" "BEGIN { exit !($2) }" \
    || { echo "FAILED: $1"; exit 1; }
  echo "ok: $1"
}
# What holds on this corpus, with margins (docs/results.md has the numbers
# and what does not hold: on a corpus this small the ridge regression is
# still ahead of the HMMs, so "entropic < ridge" is not asserted, and
# entropic and conventional are within a few per cent of each other, either
# way round depending on the training details, in error and in entropy rate).
check "the mean face scores 1 on both test sets (eq. 7 baseline)" \
  "mean > 0.999 && mean < 1.001 && meanv > 0.999 && meanv < 1.001"
check "the oracle state sequence is far better than voice (the model can represent the face)" \
  "oracle < 0.25 * ent && oraclev < 0.25 * entv && oracle < 0.5 * ridge"
check "voice-driven entropic error far below the mean face" "ent < 0.6 && entv < 0.7"
check "voice-driven baselines far below the mean face" "ml < 0.6 && ridge < 0.6 && ridgev < 0.6"
check "entropic no worse than the conventional HMM on held-out sentences (within 5 %)" \
  "ent < 1.05 * ml"
check "posterior-weighted synthesis no worse than Viterbi (within 5 %)" \
  "post < 1.05 * ent && postv < 1.05 * entv"
# the paper's entropy rate ordering (0.0315 entropic vs 0.875 conventional)
# does not reproduce here: on speech no state dies and the two rates are
# within a few per cent either way (docs/results.md, table 4), so only
# "not worse" is asserted
check "entropy rate entropic no higher than conventional (within 5 %)" "rent < 1.05 * rml"
# the decoder's log-score of the true (oracle) states: the oracle path is one
# the state machine can take, so it is finite; the same seed gives the same
p1=$(grep '^summary_paths ' "$dir/r1") || { echo "FAILED: no log-score of the true states"; exit 1; }
[ "$p1" = "$(grep '^summary_paths ' "$dir/r2")" ] || { echo "FAILED: the log-scores differ for the same seed"; exit 1; }
echo "$p1" | tr ' ' '\n' | sed -n 's/^nll_[a-z_]*=//p' | awk '{ if (!($1 ~ /^[0-9]+[.][0-9]+$/ && $1 + 0 > 0 && $1 + 0 < 1e6)) bad = 1 } END { exit bad || NR != 4 }' \
  || { echo "FAILED: a log-score of the true states is not finite and positive: $p1"; exit 1; }
echo "ok: the log-scores of the true states are finite ($p1)"
check "the context front end beats the plain one on held-out voices (by 10 %)" "postv < 0.9 * postv0"
# the reference row (a nonlinear regression, not the product): trained and far below the mean face
net=$(grep '^summary_network' "$dir/r1") || { echo "FAILED: no voice network row"; exit 1; }
awk -v e="$(echo "$net" | tr ' ' '\n' | sed -n 's/^err=//p')" \
    -v ev="$(echo "$net" | tr ' ' '\n' | sed -n 's/^err_voice=//p')" 'BEGIN { exit !(e < 0.6 && ev < 0.7) }' \
  || { echo "FAILED: voice network ($net)"; exit 1; }
echo "ok: the voice network reference row ($net)"
# the product: the posterior-weighted states guided by the puppet's own voice
# network (vptrain's default) — below the states alone, the ridge regression
# and the reference network, on both test sets (docs/results.md, table 5)
gv() { echo "$g1" | tr ' ' '\n' | sed -n "s/^$1=//p"; }
nv() { echo "$net" | tr ' ' '\n' | sed -n "s/^$1=//p"; }
awk -v g="$(gv err)" -v gvo="$(gv err_voice)" -v gvit="$(gv err_viterbi)" \
    -v post="$(get err_post)" -v postv="$(get err_post_voice)" -v ridge="$(get err_ridge)" \
    -v ridgev="$(get err_ridge_voice)" -v n="$(nv err)" -v nvo="$(nv err_voice)" \
    'BEGIN { exit !(g < 0.9 * post && gvo < 0.9 * postv && g < ridge && gvo < ridgev \
      && g < n && gvo < nvo && gvit < 0.9 * post) }' \
  || { echo "FAILED: the guided puppet is not ahead ($g1; $s1; $net)"; exit 1; }
echo "ok: the guided puppet beats the states alone (by 10 %), ridge and the network ($g1)"

# the analyzer's spliced-context front end (voice config "context-*") decodes
# exactly what the plain analyzer decodes on the features projected by vp-eval
"$eval_bin" "$dir/c" --iterations 10 --context=-4,-2,0,2,4 --lda-dims 20 --diagnose \
  > /dev/null 2> "$dir/ctx"
line=$(grep 'context front end in the analyzer' "$dir/ctx") || { echo "FAILED: no context check"; exit 1; }
echo "$line" | grep -q ': 0 of [1-9][0-9]* frames decode differently' \
  || { echo "FAILED: $line"; exit 1; }
echo "ok: the analyzer's context front end matches the projection (${line#diagnose: })"

# the trained puppet (context front end: vpviterbi takes vpfeatures' 42
# features, not the puppet's 20) loads and drives vpfeatures ! vpviterbi ! vpgeodesic
wav=$(ls "$dir"/c/*.wav | head -1)
gst-launch-1.0 -q filesrc location="$wav" ! wavparse ! audioconvert ! audioresample ! vpfeatures \
  ! vpviterbi puppet="$dir/p.puppet" ! vpgeodesic puppet="$dir/p.puppet" ! filesink location="$dir/face.f32"
[ -s "$dir/face.f32" ] || { echo "no face trajectory"; exit 1; }
echo "ok: the puppet drives the synthesis pipeline ($(wc -c < "$dir/face.f32") bytes of faces)"
# the trainer's voice test ran and kept every component of the true face
# (docs/training.md step 1; here shares 0.84, 0.06 and 0.10 against the 0.01 bound)
[ -n "$cli_bin" ] || { echo "FAILED: no voicepuppet given"; exit 1; }
vt=$("$cli_bin" inspect "$dir/p.puppet" | grep 'voice test:') \
  || { echo "FAILED: the trainer's voice test did not run"; exit 1; }
echo "$vt" | grep -q 'kept \([0-9][0-9]*\) of the \1 components' \
  || { echo "FAILED: the voice test dropped a component of the true face:$vt"; exit 1; }
echo "ok: the voice test kept every component of the true face (${vt#  voice test: })"
# the JSON summary carries the same test
"$cli_bin" inspect "$dir/p.puppet" --json > "$dir/p.json"
/usr/bin/python3 - "$dir/p.json" "$vt" <<'EOF'
import json, re, sys
t = json.load(open(sys.argv[1]))["parts"][0]["voice-test"]
n = int(re.search(r"kept (\d+) of", sys.argv[2]).group(1))
assert t is not None and len(t["candidates"]) == n, t
assert all(c["kept"] and c["share"] >= t["share-min"] for c in t["candidates"]), t
assert t["predicted"] >= 0.05 and abs(sum(c["share"] for c in t["candidates"]) - 1) < 1e-6, t
EOF
echo "ok: inspect --json carries the voice test"
# the guide rides in the state stream: vpgeodesic guide-weight=0 ignores it,
# which is exactly vpviterbi guide=false (same states, no network), and
# differs from the guided default
run_chain() {  # run_chain 'vpviterbi props' 'vpgeodesic props' out
  gst-launch-1.0 -q filesrc location="$wav" ! wavparse ! audioconvert ! audioresample ! vpfeatures \
    ! vpviterbi puppet="$dir/p.puppet" $1 ! vpgeodesic puppet="$dir/p.puppet" $2 ! filesink location="$3"
}
run_chain "" "guide-weight=0" "$dir/face-w0.f32"
run_chain "guide=false" "" "$dir/face-off.f32"
cmp -s "$dir/face-w0.f32" "$dir/face-off.f32" \
  || { echo "FAILED: guide-weight=0 is not the same as guide=false"; exit 1; }
if cmp -s "$dir/face.f32" "$dir/face-off.f32"; then
  echo "FAILED: the guide does not change the trajectory"; exit 1
fi
echo "ok: vpviterbi's guide steers vpgeodesic (guide-weight=0 = guide=false, the default differs)"

# through facetrack on rendered video (docs/results.md): two utterances of
# the portrait deformed by the true face, tracked by the project's tracker
# and mapped back (calibrated on the portrait at rest); the tracked face
# must follow the truth: every frame, RMSE well under the motion's own size
# (the mean face scores about 0.04 face units), and the inner lips' opening
# following the true one closely (r > 0.97) and with more than 0.45 of its
# amplitude (regression slope). These 28 px faces are tracked at zoom 2:
# r 0.99, slope 0.57–0.62 (0.55–0.59 before tracks were weighted by
# direction); unzoomed (max-zoom 1) r is 0.94–0.96 and the
# slope 0.30–0.35, and both bounds fail (docs/facetrack.md, "Small faces").
[ -n "$untrack_bin" ] && [ -n "$cli_bin" ] || { echo "FAILED: no vp-untrack / voicepuppet given"; exit 1; }
"$corpus_bin" -o "$dir/v" --seed 3 --voices 1 --sentences 2 --test-sentences 0 --test-voices 0 \
  --video > /dev/null
mkdir "$dir/vt"
for y in "$dir"/v/v0_s0[01].y4m "$dir/v/rest.y4m"; do
  "$cli_bin" track "$y" -o "$dir/vt/$(basename "$y" .y4m).csv" --coords image -q
done
"$untrack_bin" "$dir/v" "$dir/vt" "$dir/vu" "$dir/vt/rest.csv"
for id in v0_s00 v0_s01; do
  line=$(awk -F, 'NR == FNR { if (FNR > 1) { for (i = 7; i <= 142; i++) t[FNR, i] = $i; nt++ } next }
    FNR > 1 && ((FNR, 7) in t) {
      for (i = 7; i <= 142; i++) { d = $i - t[FNR, i]; s += d * d }
      g1 = t[FNR, 140] - t[FNR, 132]; g2 = $140 - $132   # y66 - y62: inner-lip opening
      a += g1; b += g2; aa += g1 * g1; bb += g2 * g2; ab += g1 * g2; n++ }
    END { r = (ab - a * b / n) / sqrt((aa - a * a / n) * (bb - b * b / n))
      printf "%d %d %.4f %.3f %.3f\n", nt, n, sqrt(s / (n * 68)), r, (ab - a * b / n) / (aa - a * a / n) }' \
      "$dir/v/$id.csv" "$dir/vu/$id.csv")
  set -- $line
  [ "$1" -gt 0 ] && [ "$1" = "$2" ] || { echo "FAILED: $id: $2 tracked frames for $1 true ones"; exit 1; }
  awk -v e="$3" -v r="$4" -v k="$5" 'BEGIN { exit !(e < 0.05 && r > 0.97 && k > 0.45) }' \
    || { echo "FAILED: $id tracked through video: RMSE $3 face units, lip r $4, lip slope $5"; exit 1; }
  echo "ok: $id tracked through rendered video: $1 frames, RMSE $3 face units, lip r $4, lip slope $5"
done

# ARKit blendshape weights against the generator's own articulation weights
# (<id>.art.csv; docs/results.md, log item 30): on the true landmarks, measured
# against the corpus's face at rest, jawOpen is the jaw (r 1.000) and the blinks
# the blinks (1.000), the lips' narrowing the rounding (0.965), the brows the
# brows (0.964); voice-driven on the held-out sentences jawOpen follows the jaw
# at r 0.78 (0.81 on c50); tracked from the rendered videos against their own
# neutral face jaw 0.99, brows 0.985, rounding 0.93-0.94, blinks 0.85-0.97
ids=$(awk -F'\t' '$4 == "test-sentence" { print $1 }' "$dir/c/corpus.tsv")
mkdir "$dir/bs"
for id in $ids; do
  "$cli_bin" track --landmarks "$dir/c/$id.csv" --neutral "$dir/c/rest.csv" -o "$dir/bs/$id.true.arkit.csv" -q
  "$cli_bin" export "$dir/p.puppet" "$dir/c/$id.wav" -o "$dir/bs/$id.voice.arkit.csv" -q
done
for id in v0_s00 v0_s01; do
  "$cli_bin" track "$dir/v/$id.y4m" -o "$dir/bs/$id.tracked.arkit.csv" -q
done
/usr/bin/python3 - "$dir" $ids <<'EOF'
import csv, sys
d, ids = sys.argv[1], sys.argv[2:]
PAIRS = {"jaw": ["jawOpen"], "round": ["mouthFunnel", "mouthPucker"], "brow": ["browInnerUp"],
         "blink": ["eyeBlinkLeft", "eyeBlinkRight"]}
def cols(path):
    rows = list(csv.reader(open(path)))
    return {h: [float(r[k]) for r in rows[1:]] for k, h in enumerate(rows[0])}
def corr(x, y):
    n = len(x); mx, my = sum(x) / n, sum(y) / n
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y))
    sxx, syy = sum((a - mx) ** 2 for a in x), sum((b - my) ** 2 for b in y)
    return sxy / (sxx * syy) ** 0.5 if sxx > 0 and syy > 0 else 0.0   # a flat channel: no r
def score(pairs):   # pairs: [(blendshape csv, art csv)] -> {articulation: r}, pooled
    got = {k: ([], []) for k in PAIRS}
    for b, a in pairs:
        w, t = cols(b), cols(a)
        assert all(0 <= v <= 1 for k in w if k not in ("frame", "time", "found") for v in w[k])
        n = min(len(w["frame"]), len(t["frame"]))
        assert n > 30 and abs(len(w["frame"]) - len(t["frame"])) <= 1, (b, n)
        for k, chans in PAIRS.items():
            got[k][0].extend(sum(w[c][i] for c in chans) for i in range(n))
            got[k][1].extend(t[k][:n])
    return {k: corr(*got[k]) for k in PAIRS}
true = score([("%s/bs/%s.true.arkit.csv" % (d, i), "%s/c/%s.art.csv" % (d, i)) for i in ids])
voice = score([("%s/bs/%s.voice.arkit.csv" % (d, i), "%s/c/%s.art.csv" % (d, i)) for i in ids])
print("ok: blendshapes of the true face: " + ", ".join("%s r %.3f" % kv for kv in true.items()))
assert true["jaw"] > 0.99 and true["blink"] > 0.99 and true["round"] > 0.9 and true["brow"] > 0.9, true
print("ok: voice-driven jawOpen follows the true jaw: r %.3f" % voice["jaw"])
assert voice["jaw"] > 0.65, voice
for i in ("v0_s00", "v0_s01"):
    t = score([("%s/bs/%s.tracked.arkit.csv" % (d, i), "%s/v/%s.art.csv" % (d, i))])
    print("ok: %s tracked from video: " % i + ", ".join("%s r %.3f" % kv for kv in t.items()))
    assert t["jaw"] > 0.95 and t["brow"] > 0.9 and t["round"] > 0.85 and t["blink"] > 0.7, t
EOF
