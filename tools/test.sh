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
meson test -C build --print-errorlogs --num-processes 2
# Library and element tests again under valgrind (leaks and invalid accesses fail).
meson test -C build --print-errorlogs --setup valgrind --suite lib --suite elements
