#!/bin/sh
# Runs the libFuzzer campaigns (issue 9, docs/reliability.md).
#   tools/fuzz.sh [SECONDS per target] [TARGET...]
#     (default 1800 s; targets puppet caps points init-points states)
# Needs clang-14 and libfuzzer-14-dev (apt-get install clang-14 libfuzzer-14-dev
# libclang-rt-14-dev). The targets run one after the other, or all at once
# with FUZZ_PARALLEL=1. Each campaign's libFuzzer log is build-fuzz/fuzz-<target>.log,
# its final stats and coverage (-print_final_stats, and a -runs=0 pass over the
# corpus with -print_coverage) are at the end. Crashers land in
# tests/fuzz/crashers/<target>/; the normal test run replays them (suite
# reliability, fuzz-replay-*), so keep them once fixed.
set -eu
cd "$(dirname "$0")/.."
secs="${1:-1800}"
[ $# -gt 0 ] && shift
targets="${*:-puppet caps points init-points states}"
# Coverage instrumentation for every object, not just the targets: without
# it libFuzzer sees only the target's own few edges (the first campaign
# stayed at 15 edges for 4.5 million runs).
cov=-fsanitize=fuzzer-no-link
# (meson configure: `meson setup --reconfigure -Dc_args=…` did not keep them, meson 1.0.1)
if [ -d build-fuzz ] && ! meson introspect --buildoptions build-fuzz | grep -q -- "$cov"; then
  meson configure build-fuzz -Dc_args="$cov" -Dcpp_args="$cov"
fi
if [ ! -d build-fuzz ]; then
  CC=clang-14 CXX=clang++-14 meson setup build-fuzz -Dfuzzing=true \
    -Db_sanitize=address,undefined -Db_lundef=false -Dbuildtype=debugoptimized \
    -Dc_args="$cov" -Dcpp_args="$cov"
fi
ninja -C build-fuzz tests/fuzz/fuzz-seeds $(for t in $targets; do echo tests/fuzz/fuzz-$t; done)
grep -q -- "$cov" build-fuzz/build.ninja || { echo "build-fuzz lacks $cov" >&2; exit 1; }
# Seeds: puppets from the project's own writer (the built-in ones and a tiny one,
# whole files and 'P' + payload, which the target re-wraps with a valid
# checksum) plus tests/fuzz/corpus/puppet; the stored corpora for the rest.
seeds=build-fuzz/fuzz-seeds
build-fuzz/tests/fuzz/fuzz-seeds "$seeds"
run() {
  t=$1
  mkdir -p "tests/fuzz/crashers/$t" "build-fuzz/fuzz-work/$t"
  corpus="tests/fuzz/corpus/$t"
  [ "$t" = puppet ] && corpus="$seeds/puppet tests/fuzz/corpus/puppet"
  # gst_caps_from_string() itself leaks on some malformed strings (GStreamer
  # 1.22, outside our code), so leak detection is off for the caps target.
  leaks=1; [ "$t" = caps ] && leaks=0
  log="build-fuzz/fuzz-$t.log"
  # UBSan reports are crashes too (by default they print and go on)
  ASAN_OPTIONS=detect_leaks=$leaks:allocator_may_return_null=1 \
    UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    nice "build-fuzz/tests/fuzz/fuzz-$t" -max_total_time="$secs" -max_len=65536 \
    -rss_limit_mb=4096 -timeout=30 \
    -artifact_prefix="tests/fuzz/crashers/$t/" -print_final_stats=1 \
    "build-fuzz/fuzz-work/$t" $corpus > "$log" 2>&1 || echo "fuzz-$t stopped: $?" >> "$log"
  # coverage of the final corpus
  ASAN_OPTIONS=detect_leaks=0 "build-fuzz/tests/fuzz/fuzz-$t" -runs=0 -print_coverage=1 \
    "build-fuzz/fuzz-work/$t" > "build-fuzz/fuzz-$t.coverage" 2>&1 || true
  grep -E '^#[0-9]+[[:space:]]+(INITED|DONE)|^stat::|^Done|stopped' "$log" | sed "s/^/fuzz-$t: /"
  printf 'fuzz-%s: %s functions reached (COVERED_FUNC lines), corpus %s inputs\n' "$t" \
    "$(grep -c COVERED_FUNC "build-fuzz/fuzz-$t.coverage" || true)" \
    "$(ls "build-fuzz/fuzz-work/$t" | wc -l)"
}
if [ "${FUZZ_PARALLEL:-0}" = 1 ]; then
  for t in $targets; do run "$t" & done
  wait
else
  for t in $targets; do run "$t"; done
fi
