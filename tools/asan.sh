#!/bin/sh
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer
# (issue 9, docs/reliability.md "ASan and UBSan").
#   tools/asan.sh [BUILD_DIR=build-asan] [extra meson test arguments…]
# Configures BUILD_DIR with gcc and -Db_sanitize=address,undefined if it does
# not exist, builds it (JOBS, default 2) and runs every test, suite 'slow'
# included (add `--no-suite slow` to leave it out). Any ASan or UBSan report
# fails its test. Exit status: non-zero if any test failed.
set -eu
cd "$(dirname "$0")/.."
dir="${1:-build-asan}"
[ $# -gt 0 ] && shift
if [ ! -d "$dir" ]; then
  CC="${CC:-gcc}" CXX="${CXX:-g++}" meson setup "$dir" -Db_sanitize=address,undefined \
    -Db_lundef=false -Dbuildtype=debugoptimized
fi
ninja -C "$dir" -j"${JOBS:-2}"
# Leak checking is valgrind's job (GStreamer keeps its type system until
# exit). gst-plugin-scanner is not instrumented and cannot load the
# instrumented plugin: the registry is scanned in the (instrumented) test
# process instead. check's own per-test timeouts need the same slack as meson's.
export ASAN_OPTIONS=detect_leaks=0:verify_asan_link_order=0
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
export GST_REGISTRY_FORK=no CK_TIMEOUT_MULTIPLIER=4
rc=0
meson test -C "$dir" --no-rebuild --print-errorlogs --no-suite e2e --num-processes 2 -t 4 "$@" \
  || rc=$?
# e2e runs gst-launch-1.0 (not instrumented) with every system plugin: the
# runtimes are preloaded into it (only here: preloaded into the SPTK tools of
# audio-lpc they hang), and the registry is scanned by the (now instrumented)
# scanner, since a late-loaded runtime trips on a system library's C++ init.
unset GST_REGISTRY_FORK
meson test -C "$dir" --no-rebuild --print-errorlogs --suite e2e -t 4 \
  --wrapper "env LD_PRELOAD=$(gcc -print-file-name=libasan.so):$(gcc -print-file-name=libubsan.so)" \
  || rc=$?
exit $rc
