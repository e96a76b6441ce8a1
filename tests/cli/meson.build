# Tests of the everyday tools (issue 8): the voicepuppet CLI, the ready
# pipelines (pipelines/*.sh) and the export library (lib/export). Suite 'cli'.
vp_png_info = executable('vp-png-info', 'vp-png-info.c', dependencies : [cairo_dep])

test_exports = executable('test-exports', 'test-exports.c', dependencies : [vp_lib_dep])
test('exports', test_exports, env : vp_test_env, suite : 'cli', timeout : 60)

vp_cli_test_args = [voicepuppet_cli.full_path(), vp_png_info.full_path(),
                    meson.project_source_root()]
test('cli', find_program('test-cli.sh'), args : vp_cli_test_args,
  env : vp_test_env, suite : 'cli', timeout : 300,
  depends : [gstvoicepuppet, voicepuppet_cli, vp_png_info])
# Tracks and renders video end to end (train from video, track, dub, mp4 and
# mkv outputs): about 30 s.
test('cli-video', find_program('test-cli-video.sh'), args : vp_cli_test_args,
  env : vp_test_env, suite : 'cli', timeout : 600,
  depends : [gstvoicepuppet, voicepuppet_cli, vp_png_info])
test('pipelines', find_program('test-pipelines.sh'), args : vp_cli_test_args,
  env : vp_test_env, suite : 'cli', timeout : 300,
  depends : [gstvoicepuppet, voicepuppet_cli, vp_png_info])
