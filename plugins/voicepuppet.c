/* voicepuppet — the plugin: registers every element that has landed. */
#include "config.h"

#include <gst/gst.h>
#include <cblas.h>

#include "vp-elements.h"

static gboolean
plugin_init (GstPlugin *plugin)
{
  gboolean ret = FALSE;

  /* Our matrices are small (≤ 64×64 blocks): OpenBLAS threads only add
   * synchronisation (full-covariance D=32 synthesis is 2.4–5.5× slower with 2
   * threads, docs/benchmarks.md). Respect an explicit user choice. */
  if (g_getenv ("OPENBLAS_NUM_THREADS") == NULL && g_getenv ("OMP_NUM_THREADS") == NULL)
    openblas_set_num_threads (1);

#ifdef VP_HAVE_VPFEATURES
  ret |= GST_ELEMENT_REGISTER (vpfeatures, plugin);
#endif
#ifdef VP_HAVE_VPVITERBI
  ret |= GST_ELEMENT_REGISTER (vpviterbi, plugin);
#endif
#ifdef VP_HAVE_VPGEODESIC
  ret |= GST_ELEMENT_REGISTER (vpgeodesic, plugin);
#endif
#ifdef VP_HAVE_VPTRAIN
  ret |= GST_ELEMENT_REGISTER (vptrain, plugin);
#endif
#ifdef VP_HAVE_FACETRACK
  ret |= GST_ELEMENT_REGISTER (facetrack, plugin);
#endif
#ifdef VP_HAVE_FACEWARP
  ret |= GST_ELEMENT_REGISTER (facewarp, plugin);
#endif
  return ret;
}

GST_PLUGIN_DEFINE (GST_VERSION_MAJOR, GST_VERSION_MINOR, voicepuppet,
    "Voice puppetry: drive a learned face model with any voice (Brand, SIGGRAPH 1999)",
    plugin_init, VERSION, GST_LICENSE, GST_PACKAGE_NAME, GST_PACKAGE_ORIGIN)
