/* voicepuppet — reading a whole input file safely. */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

/* The contents of the regular file at path, read without blocking on the
 * open (a FIFO, device or socket is refused, not waited for) and refused
 * when larger than max_size bytes. `what` names the file in messages ("a
 * puppet", "a portrait", …). Errors: G_FILE_ERROR (NOENT, ACCES, ISDIR, …;
 * INVAL for a file that is not regular) with the path in the message, or
 * VP_ERROR_CORRUPT for a file over max_size. what: "a puppet file", … The bytes are followed by a
 * NUL that is not counted, so text can be parsed in place. */
GBytes *vp_file_read (const char *path, guint64 max_size, const char *what, GError **error);

G_END_DECLS
