#!/bin/sh
# Acoustic features of any sound file, as raw application/x-vp-features frames
# (float32, N per frame; docs/caps.md).
#   pipelines/features.sh speech.wav features.f32 [KINDS]
# KINDS: vpfeatures kinds, e.g. rasta-plp+bands (default: vpfeatures' default).
set -eu
. "$(dirname "$0")/vp-pipelines.inc"
[ $# -ge 2 ] && [ $# -le 3 ] || vp_usage "AUDIO OUT.f32 [KINDS]"
vp_require vpfeatures
uri=$(vp_uri "$1" audio)
kinds=${3:+kinds=$3}
# shellcheck disable=SC2086
vp_run uridecodebin uri="$uri" caps=audio/x-raw ! audioconvert ! audioresample ! \
  audio/x-raw,format=F32LE,layout=interleaved,channels=1 ! vpfeatures $kinds ! \
  application/x-vp-features,framerate=30000/1001 ! filesink location="$2"
