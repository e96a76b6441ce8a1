#!/bin/sh
# Learn a puppet from one or more videos of a person speaking (each file a
# separate training sequence).
#   pipelines/train.sh actor.puppet take1.mp4 [take2.mp4 …]
# Set VP_TRAIN_PROPS for vptrain, e.g. VP_TRAIN_PROPS="split=true states=40".
set -eu
. "$(dirname "$0")/vp-pipelines.inc"
[ $# -ge 2 ] || vp_usage "PUPPET VIDEO [VIDEO…]"
vp_require facetrack vpfeatures vptrain
out=$1; shift
rate=30000/1001
inputs=""
i=0
for f in "$@"; do
  uri=$(vp_uri "$f" video audio)
  inputs="$inputs uridecodebin uri=$uri name=in$i in$i. ! queue ! video/x-raw ! video. in$i. ! queue ! audio/x-raw ! audio."
  i=$((i + 1))
done
# shellcheck disable=SC2086
vp_run concat name=video ! queue ! videoconvert ! videorate ! video/x-raw,framerate=$rate ! \
  facetrack name=track ! fakesink sync=false  track.face ! queue ! train.face \
  concat name=audio ! queue ! audioconvert ! audioresample ! \
  audio/x-raw,format=F32LE,layout=interleaved,channels=1 ! vpfeatures ! \
  application/x-vp-features,framerate=$rate ! queue ! train.voice \
  vptrain name=train location="$out" ${VP_TRAIN_PROPS:-} $inputs
