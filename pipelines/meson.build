gstapp_dep = dependency('gstreamer-app-1.0', version : gst_req)

voicepuppet_cli = executable('voicepuppet', 'voicepuppet.c',
  dependencies : [vp_elements_dep, gstapp_dep],
  include_directories : [config_inc],
  install : true)
