fs = import('fs')

# Upstream-style test environment: only our build dir plus the system plugin
# dir (for core/base elements), a private registry per test, so an installed
# copy of voicepuppet never shadows the build.
gst_system_plugin_dir = gst_dep.get_variable(pkgconfig : 'pluginsdir')
vp_test_env = environment()
vp_test_env.set('GST_PLUGIN_SYSTEM_PATH_1_0', '')
vp_test_env.set('GST_PLUGIN_PATH_1_0', meson.project_build_root() / 'plugins' + ':' + gst_system_plugin_dir)
vp_test_env.set('GST_STATE_IGNORE_ELEMENTS', '')
vp_test_env.set('CK_DEFAULT_TIMEOUT', '120')
vp_test_env.set('G_DEBUG', 'fatal-criticals')
vp_test_env.set('VP_SPTK_DIR', '/usr/libexec/sptk/bin')
vp_test_env.set('VP_BUILD_ROOT', meson.project_build_root())
vp_test_env.set('VP_SOURCE_ROOT', meson.project_source_root())

# Unit tests of lib/ (GLib's GTest). Each file tests/lib/test-<name>.c.
vp_lib_tests = [
  'linalg', 'hmm', 'decoder', 'geodesic', 'puppet', 'layout',
  'audio-lpc', 'audio-plp', 'audio-formants', 'audio-bands', 'audio-features',
  'face-warp', 'face-retarget',
  'face-shape', 'face-tracker',
  'entropic', 'train',
]
foreach t : vp_lib_tests
  src = 'lib' / 'test-' + t + '.c'
  if fs.exists(src)
    exe = executable('test-' + t, src, dependencies : [vp_lib_dep, cairo_dep])
    test(t, exe, env : vp_test_env, suite : 'lib', timeout : 300)
  endif
endforeach

subdir('corpus')
subdir('elements')
subdir('cli')
subdir('reliability')

if get_option('fuzzing')
  subdir('fuzz')
endif

if get_option('benchmarks')
  subdir('bench')
endif
