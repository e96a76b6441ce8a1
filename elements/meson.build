# GStreamer glue: one gst<element>.{c,h} per element plus the shared caps helpers.
fs = import('fs')

vp_element_sources = ['vp-caps.c', 'vp-common.c', 'vp-face-meta.c']
vp_element_names = []
# Elements land with their issues; each is registered only once its file exists.
foreach e : ['vpviterbi', 'vpgeodesic', 'vpfeatures', 'vptrain', 'facetrack', 'facewarp']
  if fs.exists('gst' + e + '.c')
    vp_element_sources += 'gst' + e + '.c'
    vp_element_names += e
  endif
endforeach

vp_element_cargs = []
foreach e : vp_element_names
  vp_element_cargs += '-DVP_HAVE_' + e.to_upper()
endforeach

vp_gst_deps = [gst_dep, gstbase_dep, gstaudio_dep, gstvideo_dep]
# facetrack's draw overlay; tests load PNG portraits with it
cairo_dep = dependency('cairo')
vp_gst_deps += cairo_dep

libvpelements = static_library('vpelements', vp_element_sources,
  dependencies : vp_gst_deps + [vp_lib_dep],
  include_directories : [config_inc],
  pic : true)

vp_elements_dep = declare_dependency(link_with : libvpelements,
  include_directories : include_directories('.'),
  compile_args : vp_element_cargs,
  dependencies : vp_gst_deps + [vp_lib_dep])
