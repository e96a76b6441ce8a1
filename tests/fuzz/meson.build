# libFuzzer targets (issue 9, docs/reliability.md). tools/fuzz.sh configures a
# separate clang build with coverage instrumentation of *all* code (without it
# libFuzzer only sees the target file and fuzzes blind), e.g.
#   CC=clang-14 CXX=clang++-14 meson setup build-fuzz -Dfuzzing=true \
#     -Db_sanitize=address,undefined -Db_lundef=false \
#     -Dc_args=-fsanitize=fuzzer-no-link -Dcpp_args=-fsanitize=fuzzer-no-link
#   ninja -C build-fuzz tests/fuzz/fuzz-puppet && build-fuzz/tests/fuzz/fuzz-puppet CORPUS
# Every target is also built without libFuzzer in the normal build
# (tests/reliability/meson.build) to replay tests/fuzz/crashers and corpus.
fuzz_args = ['-fsanitize=fuzzer']
executable('fuzz-puppet', 'fuzz-puppet.c',
  dependencies : [vp_lib_dep], c_args : fuzz_args, link_args : fuzz_args)
executable('fuzz-caps', 'fuzz-caps.c',
  dependencies : [vp_elements_dep], c_args : fuzz_args, link_args : fuzz_args)
executable('fuzz-points', 'fuzz-points.c',
  dependencies : [vp_lib_dep], c_args : fuzz_args, link_args : fuzz_args)
executable('fuzz-init-points', 'fuzz-init-points.c',
  dependencies : [vp_lib_dep], c_args : fuzz_args, link_args : fuzz_args)
executable('fuzz-states', 'fuzz-states.c',
  dependencies : [vp_lib_dep], c_args : fuzz_args, link_args : fuzz_args)
# seed corpora from the project's own writers (no command-line tool needed)
executable('fuzz-seeds', 'fuzz-seeds.c', dependencies : [vp_lib_dep])
