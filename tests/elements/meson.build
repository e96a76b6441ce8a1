# GstHarness / GstCheck tests of the elements, run against the build's plugin.
vp_element_tests = ['vpviterbi', 'vpgeodesic', 'states', 'launch', 'vpfeatures', 'facewarp', 'vptrain',
  'facetrack']
foreach t : vp_element_tests
  src = 'test-' + t + '.c'
  if fs.exists(src)
    exe = executable('test-' + t, src,
      dependencies : [vp_elements_dep, gstcheck_dep],
      include_directories : [config_inc])
    env = vp_test_env
    env.set('GST_REGISTRY', meson.current_build_dir() / 'registry-' + t + '.bin')
    test(t, exe, env : env, suite : 'elements', timeout : 300, depends : [gstvoicepuppet])
  endif
endforeach

# README command (1): the demo writes a trajectory with the built-in puppet.
test('demo', find_program('test-demo.sh'),
  args : [voicepuppet_cli.full_path()],
  env : vp_test_env, suite : 'cli', timeout : 120, depends : [gstvoicepuppet, voicepuppet_cli])

test('element-docs', find_program('test-element-docs.sh'),
  args : [meson.project_source_root(), meson.project_build_root()],
  suite : 'cli', timeout : 60, depends : [gstvoicepuppet])
