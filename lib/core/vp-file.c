/* voicepuppet — reading a whole input file safely (see vp-file.h). */
#include "core/vp-file.h"

#include <errno.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <glib/gstdio.h>

#include "core/vp-error.h"

#define SET_ERRNO_ERROR(error, e, fmt, display) \
  g_set_error ((error), G_FILE_ERROR, g_file_error_from_errno (e), fmt, (display), g_strerror (e))

GBytes *
vp_file_read (const char *path, guint64 max_size, const char *what, GError **error)
{
  g_autofree gchar *display = g_filename_display_name (path);
  struct stat st;
  guint8 *buf;
  gsize len = 0;
  int fd;

#ifdef O_CLOEXEC
  fd = g_open (path, O_RDONLY | O_NONBLOCK | O_CLOEXEC, 0);
#else
  fd = g_open (path, O_RDONLY | O_NONBLOCK, 0);
#endif
  if (fd < 0) {
    SET_ERRNO_ERROR (error, errno, "Failed to open file \u201c%s\u201d: %s", display);
    return NULL;
  }
  if (fstat (fd, &st) != 0) {
    int e = errno;

    g_close (fd, NULL);
    SET_ERRNO_ERROR (error, e, "Could not get information about file \u201c%s\u201d: %s", display);
    return NULL;
  }
  if (S_ISDIR (st.st_mode)) {
    g_close (fd, NULL);
    SET_ERRNO_ERROR (error, EISDIR, "Error reading file \u201c%s\u201d: %s", display);
    return NULL;
  }
  if (!S_ISREG (st.st_mode)) {
    g_close (fd, NULL);
    g_set_error (error, G_FILE_ERROR, G_FILE_ERROR_INVAL,
        "\u201c%s\u201d is not a regular file (a FIFO, a device or a socket); %s must be one",
        display, what);
    return NULL;
  }
  if (st.st_size < 0 || (guint64) st.st_size > max_size) {
    g_close (fd, NULL);
    g_set_error (error, VP_ERROR, VP_ERROR_CORRUPT,
        "%s: the file has %" G_GUINT64_FORMAT " bytes, more than the %" G_GUINT64_FORMAT
        " %s can have", display, (guint64) st.st_size, max_size, what);
    return NULL;
  }
  buf = g_malloc ((gsize) st.st_size + 1);
  /* read what fstat() announced; a file that shrinks meanwhile gives what is
   * there (the parsers report short contents) */
  while (len < (gsize) st.st_size) {
    gssize r = read (fd, buf + len, (gsize) st.st_size - len);

    if (r < 0 && errno == EINTR)
      continue;
    if (r < 0) {
      int e = errno;

      g_free (buf);
      g_close (fd, NULL);
      SET_ERRNO_ERROR (error, e, "Error reading file \u201c%s\u201d: %s", display);
      return NULL;
    }
    if (r == 0)
      break;
    len += (gsize) r;
  }
  g_close (fd, NULL);
  buf[len] = 0;
  return g_bytes_new_take (buf, len);
}
