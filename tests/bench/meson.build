# Benchmarks (standalone executables, not tests): meson setup -Dbenchmarks=true.
# Each tests/bench/bench-<name>.c is built when present; results go in docs/benchmarks.md.
vp_benchmarks = ['geodesic']
foreach b : vp_benchmarks
  src = 'bench-' + b + '.c'
  if fs.exists(src)
    executable('bench-' + b, src, dependencies : [vp_lib_dep], install : false)
  endif
endforeach

# bench-features (issue 3): the analyser, SPTK lpc and the element (the
# element row needs the build's plugin directory).
if fs.exists('bench-features.c')
  executable('bench-features', 'bench-features.c', dependencies : [vp_lib_dep],
    c_args : ['-DVP_PLUGIN_DIR="' + meson.project_build_root() / 'plugins' + '"'],
    install : false)
endif

# bench-train (issue 4): Baum-Welch per iteration against GHMM (libghmm-dev, when
# found) and pomegranate (python3-pomegranate, spawned), and a full entropic training.
if fs.exists('bench-train.c')
  vp_ghmm_dep = cc.find_library('ghmm', required : false)
  executable('bench-train', 'bench-train.c', dependencies : [vp_lib_dep, vp_ghmm_dep],
    c_args : ['-DVP_BENCH_DIR="' + meson.current_source_dir() + '"']
      + (vp_ghmm_dep.found() ? ['-DVP_HAVE_GHMM'] : []),
    install : false)
endif

# bench-soak (issue 9): an hour of audio through the chain, RSS per minute
# (docs/reliability.md). Needs the build's plugin directory.
if fs.exists('bench-soak.c')
  executable('bench-soak', 'bench-soak.c',
    dependencies : [vp_lib_dep, gst_dep, dependency('gstreamer-app-1.0', version : gst_req)],
    c_args : ['-DVP_PLUGIN_DIR="' + meson.project_build_root() / 'plugins' + '"'],
    install : false)
endif

# bench-facewarp (issue 6): frames per second of the mesh warp (still, head
# motion, video) and of the element; the element row needs the build's plugin.
if fs.exists('bench-facewarp.c')
  executable('bench-facewarp', 'bench-facewarp.c', dependencies : [vp_lib_dep, gst_dep],
    c_args : ['-DVP_PLUGIN_DIR="' + meson.project_build_root() / 'plugins' + '"'],
    install : false)
endif

# bench-facetrack (issue 5): facetrack against GStreamer's OpenCV facedetect
# (gstreamer1.0-opencv) and per-frame dlib, fps and accuracy at 640×480 and
# 1280×720 (docs/benchmarks.md, facetrack). C++: the dlib row calls dlib itself.
if fs.exists('bench-facetrack.cpp') and vp_have_cv
  executable('bench-facetrack', 'bench-facetrack.cpp',
    dependencies : [vp_elements_dep, gstcheck_dep, cairo_dep, dlib_dep],
    cpp_args : ['-DVP_PLUGIN_DIR="' + meson.project_build_root() / 'plugins' + '"'],
    override_options : ['cpp_std=c++17'],
    install : false)
endif

# bench-synth (issue 7): end-to-end synthesis speed, × real time, to
# trajectories (features, analysis, geodesic) and to 720p video (facewarp's warp).
if fs.exists('bench-synth.c')
  executable('bench-synth', 'bench-synth.c', dependencies : [vp_lib_dep], install : false)
endif
