/* voicepuppet — error domain shared by the whole library. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

#define VP_ERROR (vp_error_quark ())
GQuark vp_error_quark (void);

typedef enum {
  VP_ERROR_FAILED,        /* anything not covered below */
  VP_ERROR_INVALID_ARG,   /* caller passed something inconsistent */
  VP_ERROR_NUMERIC,       /* a matrix that must be SPD is not, NaN/Inf met, ... */
  VP_ERROR_BAD_MAGIC,     /* model file: not a puppet file */
  VP_ERROR_VERSION,       /* model file: version this build cannot read */
  VP_ERROR_TRUNCATED,     /* model file: shorter than its header says */
  VP_ERROR_CORRUPT,       /* model file: checksum or serialisation broken */
  VP_ERROR_INVALID_MODEL, /* model file: decodes, but the model is inconsistent */
} VpErrorCode;

G_END_DECLS
