project('voicepuppet', 'c',
  version : '0.1.0',
  license : 'LGPL-2.1-or-later',
  meson_version : '>= 1.0.1',
  default_options : ['c_std=c11', 'warning_level=2', 'buildtype=debugoptimized'])

cc = meson.get_compiler('c')
gst_req = '>= 1.22.0'

add_project_arguments(
  cc.get_supported_arguments([
    '-Wshadow', '-Wmissing-prototypes', '-Wstrict-prototypes', '-Wno-unused-parameter',
    '-Wpointer-arith', '-Wformat=2', '-Wdeclaration-after-statement', '-fno-strict-aliasing',
  ]) + ['-D_POSIX_C_SOURCE=200809L', '-DG_LOG_DOMAIN="voicepuppet"',
        '-DGLIB_VERSION_MIN_REQUIRED=GLIB_VERSION_2_74'],
  language : 'c')

m_dep = cc.find_library('m', required : true)
glib_dep = dependency('glib-2.0', version : '>= 2.74')
gio_dep = dependency('gio-2.0', version : '>= 2.74')
gobject_dep = dependency('gobject-2.0')
openblas_dep = dependency('openblas')
lapacke_dep = dependency('lapacke')

gst_dep = dependency('gstreamer-1.0', version : gst_req)
gstbase_dep = dependency('gstreamer-base-1.0', version : gst_req)
gstaudio_dep = dependency('gstreamer-audio-1.0', version : gst_req)
gstvideo_dep = dependency('gstreamer-video-1.0', version : gst_req)
gstfft_dep = dependency('gstreamer-fft-1.0', version : gst_req)
gstcheck_dep = dependency('gstreamer-check-1.0', version : gst_req, required : get_option('tests'))

plugins_install_dir = get_option('libdir') / 'gstreamer-1.0'

cdata = configuration_data()
cdata.set_quoted('VERSION', meson.project_version())
cdata.set_quoted('PACKAGE', 'voicepuppet')
cdata.set_quoted('GST_LICENSE', 'LGPL')
cdata.set_quoted('GST_PACKAGE_NAME', 'voicepuppet')
cdata.set_quoted('GST_PACKAGE_ORIGIN', 'https://github.com/voicepuppet/voicepuppet')
configure_file(output : 'config.h', configuration : cdata)
config_inc = include_directories('.')

subdir('lib')
subdir('elements')
subdir('plugins')
subdir('pipelines')
if get_option('tests').allowed()
  subdir('tests')
endif

valgrind = find_program('valgrind', required : false)
if valgrind.found()
  add_test_setup('valgrind',
    exe_wrapper : [valgrind, '--leak-check=full', '--error-exitcode=1',
                   '--errors-for-leak-kinds=definite,indirect',
                   '--suppressions=/usr/share/glib-2.0/valgrind/glib.supp',
                   '--suppressions=' + meson.project_source_root() / 'tests' / 'valgrind.supp',
                   '--num-callers=30'],
    env : ['CK_FORK=no', 'G_SLICE=always-malloc', 'G_DEBUG=gc-friendly', 'VP_TEST_LIGHT=1'],
    timeout_multiplier : 10)
endif
