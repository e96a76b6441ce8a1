#!/bin/sh
# Runs the libFuzzer campaigns (issue 9). Usage: tools/fuzz.sh [SECONDS per target]
# Needs clang-14 and libfuzzer-14-dev (apt-get install clang-14 libfuzzer-14-dev libclang-rt-14-dev).
# Crashers land in tests/fuzz/crashers/<target>/; keep them as regression inputs.
set -eu
cd "$(dirname "$0")/.."
secs="${1:-1800}"
if [ ! -d build-fuzz ]; then
  CC=clang-14 CXX=clang++-14 meson setup build-fuzz -Dfuzzing=true \
    -Db_sanitize=address,undefined -Db_lundef=false -Dbuildtype=debugoptimized
fi
ninja -C build-fuzz tests/fuzz/fuzz-puppet tests/fuzz/fuzz-caps pipelines/voicepuppet
# Seeds for the puppet loader are made by the project's own writer.
seeds=build-fuzz/fuzz-seeds/puppet
mkdir -p "$seeds" build-fuzz/fuzz-work/puppet build-fuzz/fuzz-work/caps
GST_PLUGIN_PATH_1_0=build-fuzz/plugins build-fuzz/pipelines/voicepuppet make-puppet -o "$seeds/builtin.puppet" >/dev/null
GST_PLUGIN_PATH_1_0=build-fuzz/plugins build-fuzz/pipelines/voicepuppet make-puppet --split -o "$seeds/split.puppet" >/dev/null
# payload-mode seeds ('P' + payload): the target re-wraps them with a valid checksum
for f in builtin split; do
  { printf P; tail -c +57 "$seeds/$f.puppet"; } > "$seeds/$f.payload"
done
for t in puppet caps; do
  mkdir -p "tests/fuzz/crashers/$t"
  corpus="tests/fuzz/corpus/$t"
  [ "$t" = puppet ] && corpus="$seeds"
  # gst_caps_from_string() itself leaks on some malformed strings (GStreamer
  # 1.22, outside our code), so leak detection is on for the puppet loader only.
  leaks=1; [ "$t" = caps ] && leaks=0
  ASAN_OPTIONS=detect_leaks=$leaks "build-fuzz/tests/fuzz/fuzz-$t" -max_total_time="$secs" -max_len=65536 \
    -artifact_prefix="tests/fuzz/crashers/$t/" -print_final_stats=1 \
    "build-fuzz/fuzz-work/$t" "$corpus" 2>&1 | tail -25
done
