espeak_dep = dependency('espeak-ng', required : false)
zlib_dep = dependency('zlib', required : false)
if espeak_dep.found()
  vp_corpus = executable('vp-corpus', 'vp-corpus.c', dependencies : [vp_lib_dep, espeak_dep])
endif
if zlib_dep.found() and fs.exists('../../lib/train/vp-train.c')
  vp_eval = executable('vp-eval', 'vp-eval.c', dependencies : [vp_lib_dep, zlib_dep])
endif
