#!/bin/sh
# Live: a microphone drives a portrait on screen with bounded latency
# (fixed-lag decoding and synthesis, LATENCY ms of look-ahead, default 300).
#   pipelines/live.sh actor.puppet portrait.jpg [LATENCY_MS] [portrait.points]
# VP_AUDIO_SRC replaces the microphone (default autoaudiosrc), VP_VIDEO_SINK
# the window (default autovideosink), e.g. for a file or a test.
set -eu
. "$(dirname "$0")/vp-pipelines.inc"
[ $# -ge 2 ] && [ $# -le 4 ] || vp_usage "PUPPET IMAGE [LATENCY_MS] [IMAGE.points]"
vp_require vpfeatures vpviterbi vpgeodesic facewarp
[ -r "$2" ] || { echo "$(basename "$0"): cannot read $2" >&2; exit 1; }
lat=${3:-300}
points=${4:+image-points=$4}
src=${VP_AUDIO_SRC:-autoaudiosrc}
sink=${VP_VIDEO_SINK:-autovideosink}
# shellcheck disable=SC2086
vp_run $src ! audioconvert ! audioresample ! \
  audio/x-raw,format=F32LE,layout=interleaved,channels=1 ! queue max-size-time=100000000 ! \
  vpfeatures ! vpviterbi puppet="$1" latency=$lat ! vpgeodesic puppet="$1" latency=$lat ! \
  facewarp puppet="$1" image="$2" $points ! videoconvert ! $sink
