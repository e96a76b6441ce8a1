/* voicepuppet CLI — the subcommands and what they share with each other. */
#pragma once

#include <glib.h>

#include "audio/vp-features.h"
#include "vp-cli.h"

G_BEGIN_DECLS

int cmd_demo (int argc, char **argv);
int cmd_make_puppet (int argc, char **argv);
int cmd_features (int argc, char **argv);
int cmd_export (int argc, char **argv);
int cmd_inspect (int argc, char **argv);
int cmd_train (int argc, char **argv);
int cmd_animate (int argc, char **argv);
int cmd_dub (int argc, char **argv);
int cmd_track (int argc, char **argv);

/* AUDIO → vpfeatures (props) → *data (n_dims floats per frame). */
int vp_cli_collect_features (const char *cmd, const VpCliCommon *common, const char *input,
                             const char *props, const char *rate, GArray **data, guint *n_dims,
                             gint *fps_n, gint *fps_d);
/* --kinds/--lpc-order → vpfeatures properties and a matching library configuration. */
gboolean vp_cli_features_config (const char *kinds, guint lpc_order, VpFeaturesConfig *cfg,
                                 gchar **props, GError **error);
/* --expression SPEC → a whole-face displacement (2·P). */
gboolean vp_cli_expression (const VpPuppet *puppet, const char *spec, gboolean project,
                            float *delta, GError **error);

G_END_DECLS
