# Reliability tests (issue 9, docs/reliability.md): bad input, faults, load,
# live latency, flat memory, and the fuzzers' crashers and corpora replayed
# through the parsers. Suite 'reliability'; each test is short by default
# (VP_RELIABILITY_FULL=1 runs the long variants; tests/bench/bench-soak runs
# the one-hour soak).
#
# Known bugs in files of other issues are tests too: each is its own check
# tcase, registered here with should_fail, so it shows as an expected failure
# until it is fixed and then as an unexpected pass (move it to 'general').
vp_rel_tests = ['bad-puppets', 'streams', 'load', 'live', 'memory', 'train-faults', 'portraits']
vp_rel_known_bugs = {
}
# Bugs found here and fixed since: their tcases now run as ordinary tests.
vp_rel_fixed_bugs = {
  'bad-puppets' : ['bug-path-twice', 'bug-unset-puppet-message'],
  'streams' : ['bug-confidence-range', 'bug-discont-lost', 'bug-geodesic-grid'],
  'portraits' : ['bug-opencv-message', 'bug-not-regular-file'],
}
# Wall-clock checks (a live source against a clocked sink) are only meaningful
# on an otherwise idle machine: suite 'slow', left out of tools/test.sh.
vp_rel_timing = ['live']
vp_rel_app_dep = dependency('gstreamer-app-1.0', version : gst_req)
foreach t : vp_rel_tests
  src = 'test-' + t + '.c'
  if fs.exists(src)
    exe = executable('test-rel-' + t, src,
      dependencies : [vp_elements_dep, gstcheck_dep, vp_rel_app_dep],
      include_directories : [config_inc])
    env = vp_test_env
    env.set('GST_REGISTRY', meson.current_build_dir() / 'registry-' + t + '.bin')
    env.set('CK_RUN_CASE', 'general')
    test(t, exe, env : env, suite : vp_rel_timing.contains(t) ? ['reliability', 'slow'] : 'reliability',
      timeout : 300, depends : [gstvoicepuppet])
    foreach bug : vp_rel_known_bugs.get(t, [])
      benv = vp_test_env
      benv.set('GST_REGISTRY', meson.current_build_dir() / 'registry-' + t + '-' + bug + '.bin')
      benv.set('CK_RUN_CASE', bug)
      test(t + '-' + bug, exe, env : benv, suite : 'reliability', timeout : 120,
        should_fail : true, depends : [gstvoicepuppet])
    endforeach
    foreach bug : vp_rel_fixed_bugs.get(t, [])
      benv = vp_test_env
      benv.set('GST_REGISTRY', meson.current_build_dir() / 'registry-' + t + '-' + bug + '.bin')
      benv.set('CK_RUN_CASE', bug)
      test(t + '-' + bug.replace('bug-', 'fixed-'), exe, env : benv, suite : 'reliability',
        timeout : 120, depends : [gstvoicepuppet])
    endforeach
  endif
endforeach

# The libFuzzer targets built with a plain main() that replays every stored
# crasher and corpus file (tests/fuzz/crashers/*, tests/fuzz/corpus/*):
# whatever the fuzzers once broke stays fixed, in every normal test run.
fuzz_dir = meson.project_source_root() / 'tests' / 'fuzz'
replay_main = files('..' / 'fuzz' / 'replay-main.c')
vp_replay = {
  'puppet' : [files('..' / 'fuzz' / 'fuzz-puppet.c'), vp_lib_dep],
  'caps' : [files('..' / 'fuzz' / 'fuzz-caps.c'), vp_elements_dep],
  'points' : [files('..' / 'fuzz' / 'fuzz-points.c'), vp_lib_dep],
  'init-points' : [files('..' / 'fuzz' / 'fuzz-init-points.c'), vp_lib_dep],
  'states' : [files('..' / 'fuzz' / 'fuzz-states.c'), vp_lib_dep],
}
foreach target, spec : vp_replay
  exe = executable('replay-' + target, [spec[0], replay_main], dependencies : [spec[1]])
  test('fuzz-replay-' + target, exe,
    args : [fuzz_dir / 'crashers' / target, fuzz_dir / 'corpus' / target],
    env : vp_test_env, suite : 'reliability', timeout : 120)
endforeach
