#!/bin/sh
# Facial landmarks and head pose of a video, as raw application/x-vp-face
# frames (docs/caps.md); `voicepuppet track` writes CSV or JSON.
#   pipelines/track.sh film.mp4 landmarks.f32
set -eu
. "$(dirname "$0")/vp-pipelines.inc"
[ $# -eq 2 ] || vp_usage "VIDEO OUT.f32"
vp_require facetrack
uri=$(vp_uri "$1" video)
vp_run uridecodebin uri="$uri" ! videoconvert ! facetrack name=t ! fakesink sync=false \
  t.face ! queue ! filesink location="$2"
