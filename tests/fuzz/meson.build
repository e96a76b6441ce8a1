# libFuzzer targets (issue 9): configure a separate build with clang, e.g.
#   CC=clang-14 CXX=clang++-14 meson setup build-fuzz -Dfuzzing=true -Db_sanitize=address,undefined -Db_lundef=false
#   ninja -C build-fuzz && build-fuzz/tests/fuzz/fuzz-puppet tests/fuzz/corpus/puppet
fuzz_args = ['-fsanitize=fuzzer']
executable('fuzz-puppet', 'fuzz-puppet.c',
  dependencies : [vp_lib_dep], c_args : fuzz_args, link_args : fuzz_args)
executable('fuzz-caps', 'fuzz-caps.c',
  dependencies : [vp_elements_dep], c_args : fuzz_args, link_args : fuzz_args)
