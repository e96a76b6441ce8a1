# libvoicepuppet: the method in plain C + GLib. No GStreamer here.
fs = import('fs')

vp_lib_sources = [
  'core/vp-error.c',
  'core/vp-file.c',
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
  'model/vp-mlp.c',
  'face/vp-layout.c',
]

# Parts that land with later issues list their files here; each is compiled
# once it exists (so work in progress never breaks the build).
vp_optional_sources = [
  # training (issue 4)
  'train/vp-lambertw.c',
  'train/vp-entropic.c',
  'train/vp-kmeans.c',
  'train/vp-pca.c',
  'train/vp-ridge.c',
  'train/vp-baumwelch.c',
  'train/vp-remap.c',
  'train/vp-train.c',
  # face (issues 5, 6)
  'face/vp-shape.c',
  'face/vp-springs.c',
  'face/vp-tracker.c',
  'face/vp-mesh.c',
  'face/vp-warp.c',
  'face/vp-retarget.c',
  'face/vp-mouth.c',
  # acoustic front end (issue 3)
  'audio/vp-frame.c',
  'audio/vp-lpc.c',
  'audio/vp-plp.c',
  'audio/vp-formants.c',
  'audio/vp-bands.c',
  'audio/vp-features.c',
  # exports and animator controls (issue 8)
  'export/vp-track.c',
  'export/vp-cues.c',
  'export/vp-blendshapes.c',
  'export/vp-controls.c',
  'export/vp-voice-fit.c',
]
foreach f : vp_optional_sources
  if fs.exists(f)
    vp_lib_sources += f
  endif
endforeach

vp_lib_deps = [glib_dep, m_dep, openblas_dep, lapacke_dep]

# The C++ bridge to OpenCV and dlib (issues 5, 6): the only C++ in the
# project, behind C headers in cv/. Compiled once its files exist.
vp_cv_sources = []
foreach f : ['cv/vp-cv-detect.cpp', 'cv/vp-cv-track.cpp', 'cv/vp-cv-landmarks.cpp',
             'cv/vp-cv-delaunay.cpp', 'cv/vp-cv-image.cpp']
  if fs.exists(f)
    vp_cv_sources += f
  endif
endforeach
vp_have_cv = vp_cv_sources.length() > 0
if vp_have_cv
  add_languages('cpp', native : false, required : true)
  cxx = meson.get_compiler('cpp')
  # Only the OpenCV modules the bridge uses (the opencv4 .pc lists all ~50;
  # imgcodecs alone would pull GDAL, Poppler, HDF5… into every process that
  # loads the plugin, ~0.2 s of CPU each): images go through libpng and libjpeg.
  opencv_dep = [dependency('opencv4', version : '>= 4.5').partial_dependency(
    compile_args : true, includes : true)]
  foreach m : ['core', 'imgproc', 'objdetect', 'video']
    opencv_dep += cxx.find_library('opencv_' + m)
  endforeach
  dlib_dep = cxx.find_library('dlib')
  vp_lib_deps += [opencv_dep, dlib_dep, dependency('libpng'), dependency('libjpeg')]
  vp_lib_sources += vp_cv_sources
endif
vp_lib_deps += dependency('fftw3')

libvoicepuppet = static_library('voicepuppet', vp_lib_sources,
  dependencies : vp_lib_deps,
  include_directories : include_directories('.'),
  pic : true,
  override_options : ['cpp_std=c++17'],
  install : false)

vp_lib_dep = declare_dependency(link_with : libvoicepuppet,
  include_directories : include_directories('.'),
  dependencies : vp_lib_deps)
