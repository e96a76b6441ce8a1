espeak_dep = dependency('espeak-ng', required : false)
zlib_dep = dependency('zlib', required : false)
if espeak_dep.found()
  vp_corpus = executable('vp-corpus', 'vp-corpus.c', dependencies : [vp_lib_dep, espeak_dep, cairo_dep],
    c_args : ['-DVP_ASTRONAUT_POINTS="' + meson.current_source_dir() / '..' / 'data' / 'astronaut.points' + '"'])
endif
vp_untrack = executable('vp-untrack', 'vp-untrack.c', dependencies : [vp_lib_dep])
if zlib_dep.found() and fs.exists('../../lib/train/vp-train.c')
  vp_eval = executable('vp-eval', 'vp-eval.c', dependencies : [vp_lib_dep, zlib_dep])
endif

if espeak_dep.found() and zlib_dep.found() and fs.exists('../../lib/train/vp-train.c')
  test('e2e', find_program('test-e2e.sh'),
    args : [vp_corpus.full_path(), vp_eval.full_path(), vp_untrack.full_path(),
      voicepuppet_cli.full_path()],
    env : vp_test_env, suite : 'e2e', timeout : 600,
    depends : [vp_corpus, vp_eval, vp_untrack, voicepuppet_cli, gstvoicepuppet])
endif
