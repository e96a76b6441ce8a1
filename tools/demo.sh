#!/bin/sh
# The main job on a built-in default (README command 1), on a fresh Debian 12
# machine: install, build, generate a synthetic talking-face corpus, train a
# puppet on it (entropic HMM; the paper's evaluation table is printed on the
# way), then animate the bundled portrait with a held-out sentence of a
# held-out voice and write a playable WebM video with the audio muxed in.
# Usage: tools/demo.sh [OUTDIR]   (default: out/)
set -eu
cd "$(dirname "$0")/.."
out="${1:-out}"

./tools/setup-debian.sh
[ -d build ] || meson setup build
ninja -C build

export GST_PLUGIN_SYSTEM_PATH_1_0=""
export GST_PLUGIN_PATH_1_0="$PWD/build/plugins:$(pkg-config --variable=pluginsdir gstreamer-1.0)"
export GST_REGISTRY="$PWD/build/registry-demo.bin"
portrait=/usr/lib/python3/dist-packages/skimage/data/astronaut.png   # Debian python3-skimage (NASA, public domain)
mkdir -p "$out"

echo "== 1/3 generating the corpus (espeak-ng speech, co-articulated faces) in $out/corpus"
./build/tests/corpus/vp-corpus -o "$out/corpus" --seed 1 --voices 6 --sentences 30

echo "== 2/3 training the puppet and evaluating it (held-out sentences and voices)"
./build/tests/corpus/vp-eval "$out/corpus" --save-puppet "$out/actor.puppet" --markdown | tee "$out/results.md"

# a held-out sentence (the last sentences are held out) spoken by the held-out voice
utt=$(awk -F'\t' '$4 == "test-voice" { u = $1 } END { print u }' "$out/corpus/corpus.tsv")
wav="$out/corpus/$utt.wav"
echo "== 3/3 animating the portrait with $wav"
pipeline="filesrc location=$wav ! wavparse ! tee name=t \
  t. ! queue ! audioconvert ! audioresample ! vpfeatures ! vpviterbi puppet=$out/actor.puppet posteriors=true \
  ! vpgeodesic puppet=$out/actor.puppet weighted=true ! facewarp image=$portrait puppet=$out/actor.puppet \
  ! videoconvert ! vp8enc deadline=1 ! webmmux name=mux ! filesink location=$out/demo.webm \
  t. ! queue max-size-buffers=0 max-size-time=0 max-size-bytes=0 ! audioconvert ! vorbisenc ! mux."
echo "gst-launch-1.0 $pipeline"
# shellcheck disable=SC2086
gst-launch-1.0 -q $pipeline
# the same sentence's motion for animation tools: ARKit blendshape weights and Rhubarb mouth cues
./build/pipelines/voicepuppet export "$out/actor.puppet" "$wav" --weighted \
  -o "$out/demo.arkit.csv" -o "$out/demo-cues.tsv" -q
echo
echo "The animated portrait is $out/demo.webm (VP8 + Vorbis); the puppet is $out/actor.puppet,"
echo "the evaluation table $out/results.md; the motion as ARKit blendshape weights"
echo "$out/demo.arkit.csv and as Rhubarb mouth cues $out/demo-cues.tsv."
