/* Links the installed library and uses the core and io. */
#include <texkit/texkit.h>

#include <stdio.h>
#include <string.h>

int main(int argc, char **argv) {
  /* argv[1]: 1 when the build has OpenImageIO, whose bridge must then load
   * from the installed prefix */
  const int want_images = argc > 1 && argv[1][0] == '1';
  tk_image img;
  if (tk_image_alloc(NULL, 4, 4, 4, TK_FORMAT_U8, &img) != TK_OK) return 1;
  tk_image lin;
  img.colorspace = TK_COLOR_SRGB;
  if (tk_image_convert_new(NULL, &img, TK_FORMAT_F32, 4, TK_COLOR_LINEAR, TK_ALPHA_STRAIGHT, &lin)) return 1;
  tk_mesh_read_opts o;
  tk_mesh_read_opts_init(&o);
  printf("texkit %s linked: %s, images %d\n", tk_version(), tk_status_str(TK_OK), tk_io_has_images());
  tk_image_free(NULL, &lin);
  tk_image_free(NULL, &img);
  if (tk_io_has_images() != want_images) {
    fprintf(stderr, "consumer: images %d, expected %d\n", tk_io_has_images(), want_images);
    return 1;
  }
  return strcmp(tk_version(), "0.1.0") != 0;
}
