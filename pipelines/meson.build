gstapp_dep = dependency('gstreamer-app-1.0', version : gst_req)
gstpbutils_dep = dependency('gstreamer-pbutils-1.0', version : gst_req)

voicepuppet_cli = executable('voicepuppet',
  'voicepuppet.c', 'vp-cli.c', 'vp-cli-synth.c', 'vp-cli-draw.c',
  'cmd-demo.c', 'cmd-export.c', 'cmd-inspect.c', 'cmd-media.c',
  dependencies : [vp_elements_dep, gstapp_dep, gstpbutils_dep, cairo_dep],
  include_directories : [config_inc],
  install : true)

# The ready gst-launch-1.0 lines (docs/cli.md), installed as examples.
install_data('train.sh', 'animate.sh', 'dub.sh', 'live.sh', 'export.sh', 'features.sh',
  'track.sh', 'vp-pipelines.inc',
  install_dir : get_option('datadir') / 'voicepuppet' / 'pipelines',
  install_mode : 'rwxr-xr-x')
