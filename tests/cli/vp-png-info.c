/* Prints "WIDTH HEIGHT" of a PNG that Cairo can decode, or fails (exit 1):
 * the CLI tests check that inspect's pictures are valid images of the
 * expected size. */
#include <stdio.h>
#include <cairo.h>

int
main (int argc, char **argv)
{
  cairo_surface_t *s;

  if (argc != 2) {
    fprintf (stderr, "usage: vp-png-info FILE.png\n");
    return 2;
  }
  s = cairo_image_surface_create_from_png (argv[1]);
  if (cairo_surface_status (s) != CAIRO_STATUS_SUCCESS) {
    fprintf (stderr, "%s: %s\n", argv[1], cairo_status_to_string (cairo_surface_status (s)));
    cairo_surface_destroy (s);
    return 1;
  }
  printf ("%d %d\n", cairo_image_surface_get_width (s), cairo_image_surface_get_height (s));
  cairo_surface_destroy (s);
  return 0;
}
