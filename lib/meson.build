# libvoicepuppet: the method in plain C + GLib. No GStreamer here.
fs = import('fs')

vp_lib_sources = [
  'core/vp-error.c',
  'core/vp-linalg.c',
  'model/vp-gaussian.c',
  'model/vp-hmm.c',
  'model/vp-hmm-infer.c',
  'model/vp-decoder.c',
  'model/vp-geodesic.c',
  'model/vp-synth.c',
  'model/vp-puppet.c',
  'model/vp-puppet-io.c',
  'model/vp-builtin.c',
  'model/vp-analyzer.c',
  'model/vp-synthesizer.c',
  'model/vp-sample.c',
  'face/vp-layout.c',
]

# The acoustic front end (issue 3) lists its own files here.
vp_audio_sources = [
  'audio/vp-frame.c',
  'audio/vp-lpc.c',
  'audio/vp-plp.c',
  'audio/vp-formants.c',
  'audio/vp-bands.c',
  'audio/vp-features.c',
]
foreach f : vp_audio_sources
  if fs.exists(f)
    vp_lib_sources += f
  endif
endforeach

vp_lib_deps = [glib_dep, m_dep, openblas_dep, lapacke_dep]
vp_lib_deps += dependency('fftw3')

libvoicepuppet = static_library('voicepuppet', vp_lib_sources,
  dependencies : vp_lib_deps,
  include_directories : include_directories('.'),
  pic : true,
  install : false)

vp_lib_dep = declare_dependency(link_with : libvoicepuppet,
  include_directories : include_directories('.'),
  dependencies : vp_lib_deps)
