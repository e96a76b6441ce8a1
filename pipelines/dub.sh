#!/bin/sh
# Re-animate the face in a video to match new audio (the new audio replaces
# the sound track; the lower face follows the puppet).
#   pipelines/dub.sh actor.puppet film.mp4 dubbed.wav out.mkv
set -eu
. "$(dirname "$0")/vp-pipelines.inc"
[ $# -eq 4 ] || vp_usage "PUPPET FILM AUDIO OUT.{mp4,mkv,webm}"
vp_require vpfeatures vpviterbi vpgeodesic facetrack facewarp
film=$(vp_uri "$2" video)
uri=$(vp_uri "$3" audio)
case "$4" in
  *.mp4) vp_require x264enc avenc_aac; venc="x264enc speed-preset=veryfast"; aenc=avenc_aac; mux=mp4mux ;;
  *.mkv) vp_require vp8enc opusenc; venc="vp8enc deadline=1"; aenc=opusenc; mux=matroskamux ;;
  *.webm) vp_require vp8enc opusenc; venc="vp8enc deadline=1"; aenc=opusenc; mux=webmmux ;;
  *) vp_usage "PUPPET FILM AUDIO OUT.{mp4,mkv,webm}" ;;
esac
big="queue max-size-buffers=0 max-size-bytes=0 max-size-time=0"
# shellcheck disable=SC2086
vp_run uridecodebin uri="$film" ! $big ! videoconvert ! facetrack ! queue ! warp.video \
  uridecodebin uri="$uri" caps=audio/x-raw ! audioconvert ! audioresample ! \
  audio/x-raw,format=F32LE,layout=interleaved,channels=1 ! tee name=voice \
  voice. ! queue ! vpfeatures ! vpviterbi puppet="$1" ! vpgeodesic puppet="$1" ! queue ! warp.face \
  facewarp name=warp puppet="$1" regions=lower ! videoconvert ! $venc ! queue ! mux. \
  voice. ! $big ! audioconvert ! $aenc ! queue ! mux. \
  $mux name=mux ! filesink location="$4"
