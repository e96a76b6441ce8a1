#!/bin/sh
# Install every Debian 12 package voicepuppet needs to build, test and run.
# Idempotent: apt-get skips what is already installed. Run as root (or with sudo).
set -eu

PKGS="
  build-essential meson ninja-build pkg-config
  libglib2.0-dev
  libgstreamer1.0-dev libgstreamer-plugins-base1.0-dev
  gstreamer1.0-tools gstreamer1.0-plugins-base gstreamer1.0-plugins-base-apps gstreamer1.0-plugins-good
  gstreamer1.0-plugins-ugly gstreamer1.0-libav gstreamer1.0-opencv
  libopenblas-dev liblapacke-dev libfftw3-dev zlib1g-dev
  libopencv-dev opencv-data libdlib-dev libdlib-data libcairo2-dev libpng-dev libjpeg-dev
  espeak-ng libespeak-ng-dev
  python3 python3-skimage graphviz
  sptk valgrind
"

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=""
for p in $PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done

if [ -n "$missing" ]; then
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update
  # shellcheck disable=SC2086
  $SUDO apt-get install -y --no-install-recommends $missing
fi
