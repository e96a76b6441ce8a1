#!/bin/sh
# The main job on a built-in default (README command 1): install, build, then
# synthesise a face trajectory from generated voice with the built-in puppet.
# Usage: tools/demo.sh [OUTPUT.csv] — default out/trajectory.csv
set -eu
cd "$(dirname "$0")/.."

./tools/setup-debian.sh
[ -d build ] || meson setup build
ninja -C build
out="${1:-out/trajectory.csv}"
mkdir -p "$(dirname "$out")"
GST_PLUGIN_PATH_1_0="$PWD/build/plugins" GST_REGISTRY="$PWD/build/registry-demo.bin" \
  ./build/pipelines/voicepuppet demo --print-pipeline -o "$out"
