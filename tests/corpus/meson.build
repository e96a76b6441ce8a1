espeak_dep = dependency('espeak-ng', required : false)
if espeak_dep.found()
  vp_corpus = executable('vp-corpus', 'vp-corpus.c', dependencies : [vp_lib_dep, espeak_dep])
endif
