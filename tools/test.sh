#!/bin/sh
# The whole test suite on a fresh Debian 12 machine: install what is needed,
# configure, build, run every test (README command 2; .ci/run runs this).
set -eu
cd "$(dirname "$0")/.."

./tools/setup-debian.sh
if [ -d build ]; then
  meson setup --reconfigure build
else
  meson setup build
fi
ninja -C build
# suite 'slow' (the wall-clock live-latency check) is left out: meson test -C build --suite slow
meson test -C build --print-errorlogs --num-processes 2 --no-suite slow
# A fast subset again under valgrind (leaks and invalid accesses fail): the
# numerical core and the streaming elements. The OpenCV/dlib tests are left
# out here (minutes each under valgrind); run the whole lib and elements
# suites with: meson test -C build --setup valgrind --suite lib --suite elements
meson test -C build --print-errorlogs --setup valgrind --num-processes 2 \
  hmm decoder geodesic puppet layout audio-lpc audio-plp audio-bands audio-features \
  vpviterbi vpgeodesic vpfeatures states
