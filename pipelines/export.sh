#!/bin/sh
# Face motion from a voice, as raw application/x-vp-face frames (a 24-byte
# header and x, y of every landmark per frame; docs/caps.md). For CSV, JSON
# and mouth cues use `voicepuppet export`.
#   pipelines/export.sh actor.puppet speech.wav face.f32 [FRAMERATE]
set -eu
. "$(dirname "$0")/vp-pipelines.inc"
[ $# -ge 3 ] && [ $# -le 4 ] || vp_usage "PUPPET AUDIO OUT.f32 [FRAMERATE]"
vp_require vpfeatures vpviterbi vpgeodesic
uri=$(vp_uri "$2" audio)
rate=${4:+,framerate=$4}
vp_run uridecodebin uri="$uri" caps=audio/x-raw ! audioconvert ! audioresample ! \
  audio/x-raw,format=F32LE,layout=interleaved,channels=1 ! vpfeatures ! \
  vpviterbi puppet="$1" ! vpgeodesic puppet="$1" ! "application/x-vp-face$rate" ! \
  filesink location="$3"
