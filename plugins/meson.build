gstvoicepuppet = library('gstvoicepuppet', 'voicepuppet.c',
  dependencies : [vp_elements_dep],
  include_directories : [config_inc],
  link_whole : [libvpelements],
  install : true,
  install_dir : plugins_install_dir)
