#!/bin/sh
# End to end on a small generated corpus (issue 7): train entropic and
# conventional puppets from ground-truth landmarks + vpfeatures' features,
# evaluate on held-out sentences and voices, check the ranking the paper
# reports where it holds here, determinism, and that the puppet drives the
# GStreamer synthesis chain.
set -eu
corpus_bin="$1"; eval_bin="$2"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
export GST_REGISTRY="$dir/registry.bin"

"$corpus_bin" -o "$dir/c" --seed 3 --voices 4 --sentences 10 > /dev/null
"$eval_bin" "$dir/c" --iterations 30 --save-puppet "$dir/p.puppet" > "$dir/r1" 2> /dev/null
"$eval_bin" "$dir/c" --iterations 30 > "$dir/r2" 2> /dev/null
cat "$dir/r1"
s1=$(grep '^summary' "$dir/r1"); s2=$(grep '^summary' "$dir/r2")
[ "$s1" = "$s2" ] || { echo "same seed gave different numbers:"; echo "$s1"; echo "$s2"; exit 1; }

get() { echo "$s1" | tr ' ' '\n' | sed -n "s/^$1=//p"; }
check() {  # check 'description' awk-expression
  awk -v ent="$(get err_ent)" -v entv="$(get err_ent_voice)" -v ml="$(get err_ml)" \
      -v mean="$(get err_mean)" -v oracle="$(get err_oracle)" \
      -v rent="$(get rate_ent)" -v rml="$(get rate_ml)" "BEGIN { exit !($2) }" \
    || { echo "FAILED: $1"; exit 1; }
  echo "ok: $1"
}
check "the mean face scores 1 (eq. 7 baseline)" "mean > 0.999 && mean < 1.001"
check "the oracle state sequence is far better than voice (the model can represent the face)" "oracle < 0.5 * ent"
check "voice-driven entropic error far below the mean face" "ent < 0.7 && entv < 0.8"
check "entropic below the conventional HMM" "ent < ml"
check "entropy rate entropic below conventional" "rent < rml"

# the trained puppet loads and drives vpfeatures ! vpviterbi ! vpgeodesic
wav=$(ls "$dir"/c/*.wav | head -1)
gst-launch-1.0 -q filesrc location="$wav" ! wavparse ! audioconvert ! audioresample ! vpfeatures \
  ! vpviterbi puppet="$dir/p.puppet" ! vpgeodesic puppet="$dir/p.puppet" ! filesink location="$dir/face.f32"
[ -s "$dir/face.f32" ] || { echo "no face trajectory"; exit 1; }
echo "ok: the puppet drives the synthesis pipeline ($(wc -c < "$dir/face.f32") bytes of faces)"
