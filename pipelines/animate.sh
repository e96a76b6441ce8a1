#!/bin/sh
# Animate a portrait with a voice; the voice is the sound track.
#   pipelines/animate.sh actor.puppet speech.wav portrait.jpg out.mkv [portrait.points]
# out: .mp4 (H.264 + AAC) or .mkv / .webm (VP8 + Opus).
set -eu
. "$(dirname "$0")/vp-pipelines.inc"
[ $# -ge 4 ] && [ $# -le 5 ] || vp_usage "PUPPET AUDIO IMAGE OUT.{mp4,mkv,webm} [IMAGE.points]"
vp_require vpfeatures vpviterbi vpgeodesic facewarp
uri=$(vp_uri "$2" audio)
[ -r "$3" ] || { echo "$(basename "$0"): cannot read $3" >&2; exit 1; }
points=${5:+image-points=$5}
case "$4" in
  *.mp4) vp_require x264enc avenc_aac; venc="x264enc speed-preset=veryfast"; aenc=avenc_aac; mux=mp4mux ;;
  *.mkv) vp_require vp8enc opusenc; venc="vp8enc deadline=1"; aenc=opusenc; mux=matroskamux ;;
  *.webm) vp_require vp8enc opusenc; venc="vp8enc deadline=1"; aenc=opusenc; mux=webmmux ;;
  *) vp_usage "PUPPET AUDIO IMAGE OUT.{mp4,mkv,webm} [IMAGE.points]" ;;
esac
# The sound track's queue is unbounded: whole-utterance decoding holds the
# faces back until the voice has ended.
# shellcheck disable=SC2086
vp_run uridecodebin uri="$uri" caps=audio/x-raw ! audioconvert ! audioresample ! \
  audio/x-raw,format=F32LE,layout=interleaved,channels=1 ! tee name=voice \
  voice. ! queue ! vpfeatures ! vpviterbi puppet="$1" ! vpgeodesic puppet="$1" ! queue ! warp.face \
  facewarp name=warp puppet="$1" image="$3" $points ! videoconvert ! $venc ! queue ! mux. \
  voice. ! queue max-size-buffers=0 max-size-bytes=0 max-size-time=0 ! audioconvert ! $aenc ! queue ! mux. \
  $mux name=mux ! filesink location="$4"
