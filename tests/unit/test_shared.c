/* Round trips of every real file in ../shared/data (TK_SHARED_DATA): each
 * image read, written losslessly, read back identical; each mesh read,
 * written as OBJ, read back identical. A failure names the file. */
#define _POSIX_C_SOURCE 200809L
#include "texkit/texkit.h"
#include "tk_test.h"

#include <dirent.h>
#include <unistd.h>

static const char *data_dir(void) {
  const char *d = getenv("TK_SHARED_DATA");
  return d && *d ? d : "../shared/data";
}

static int by_name(const void *a, const void *b) {
  return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The files of data/<sub> ending in one of exts (space-separated), sorted. */
static int list_files(const char *sub, const char *exts, char ***out) {
  char dir[1024];
  snprintf(dir, sizeof dir, "%s/%s", data_dir(), sub);
  DIR *d = opendir(dir);
  if (!d) {
    fprintf(stderr, "  cannot open %s (set TK_SHARED_DATA to ../shared/data)\n", dir);
    CHECK(d != NULL);
    return 0;
  }
  char **names = NULL;
  int n = 0;
  struct dirent *e;
  while ((e = readdir(d))) {
    const char *dot = strrchr(e->d_name, '.');
    if (!dot || e->d_name[0] == '.') continue;
    char key[16];
    snprintf(key, sizeof key, " %s ", dot + 1);
    char list[64];
    snprintf(list, sizeof list, " %s ", exts);
    if (!strstr(list, key)) continue;
    names = realloc(names, sizeof(char *) * (size_t)(n + 1));
    names[n] = malloc(strlen(dir) + strlen(e->d_name) + 2);
    sprintf(names[n], "%s/%s", dir, e->d_name);
    n++;
  }
  closedir(d);
  qsort(names, (size_t)n, sizeof(char *), by_name);
  *out = names;
  return n;
}

static void free_list(char **names, int n) {
  for (int i = 0; i < n; i++) free(names[i]);
  free(names);
}

static const char *tmp_file(const char *ext) {
  static char p[1024];
  const char *t = getenv("TK_TEST_TMP");
  snprintf(p, sizeof p, "%s/shared-%d.%s", t && *t ? t : "/tmp", (int)getpid(), ext);
  return p;
}

static int failures_before;
static void begin(void) { failures_before = tk_test_failures; }
static void report(const char *file) {
  if (tk_test_failures != failures_before) fprintf(stderr, "  ^ file: %s\n", file);
}

/* read -> write as `ext` -> read: identical size, layout and values */
static void image_round_trip(const char *file, const char *ext) {
  begin();
  tk_image a, b;
  CHECK_OK(tk_image_read(NULL, file, &a));
  if (a.data) {
    CHECK(a.width > 0 && a.height > 0 && a.channels >= 1);
    const char *p = tmp_file(ext);
    CHECK_OK(tk_image_write(NULL, p, &a, NULL));
    CHECK_OK(tk_image_read(NULL, p, &b));
    if (b.data) {
      CHECK_INT(b.width, a.width);
      CHECK_INT(b.height, a.height);
      CHECK_INT(b.channels, a.channels);
      CHECK_INT(b.format, a.format);
      CHECK_INT(b.alpha, a.alpha);
      if (b.format == a.format && b.channels == a.channels && b.width == a.width &&
          b.height == a.height)
        CHECK(!memcmp(a.data, b.data, tk_image_row_bytes(&a) * (size_t)a.height));
    }
    unlink(p);
    tk_image_free(NULL, &b);
  }
  tk_image_free(NULL, &a);
  report(file);
}

static void images_in(const char *sub, const char *exts, const char *out_ext, int want) {
  SKIP_UNLESS(tk_io_has_images(), "built without OpenImageIO");
  char **files;
  int n = list_files(sub, exts, &files);
  CHECK(n >= want);
  for (int i = 0; i < n; i++) image_round_trip(files[i], out_ext);
  free_list(files, n);
}

TEST(env_exr) { images_in("env", "exr", "exr", 4); }
TEST(matcap_exr) { images_in("matcap", "exr", "exr", 6); }
TEST(photos_to_tiff) { images_in("photo", "jpg", "tif", 4); }
TEST(obj_textures_to_png) { images_in("obj", "jpg", "png", 5); }

/* read -> OBJ -> read: identical arrays (floats are written with %.9g, which
 * round-trips binary32 exactly) */
static void mesh_round_trip(const char *file) {
  begin();
  tk_mesh_read_opts o;
  tk_mesh_read_opts_init(&o);
  tk_mesh a, b;
  CHECK_OK(tk_mesh_read(NULL, file, &o, &a));
  CHECK(a.num_faces > 0 && a.num_vertices > 0);
  CHECK_OK(tk_mesh_validate(NULL, &a));
  const char *p = tmp_file("obj");
  CHECK_OK(tk_mesh_write_obj(NULL, p, &a));
  o.skip_materials = 1; /* the copy names the MTL by file name only */
  CHECK_OK(tk_mesh_read(NULL, p, &o, &b));
  CHECK_INT(b.num_vertices, a.num_vertices);
  CHECK_INT(b.num_faces, a.num_faces);
  CHECK_INT(b.num_corners, a.num_corners);
  CHECK((a.corner_uv == NULL) == (b.corner_uv == NULL));
  CHECK((a.corner_normal == NULL) == (b.corner_normal == NULL));
  if (b.num_vertices == a.num_vertices && b.num_corners == a.num_corners) {
    size_t nc = (size_t)a.num_corners;
    CHECK(!memcmp(a.positions, b.positions, sizeof(float) * 3 * (size_t)a.num_vertices));
    CHECK(!memcmp(a.corner_vertex, b.corner_vertex, sizeof(int32_t) * nc));
    if (a.corner_uv && b.corner_uv) CHECK(!memcmp(a.corner_uv, b.corner_uv, sizeof(float) * 2 * nc));
    if (a.corner_normal && b.corner_normal)
      CHECK(!memcmp(a.corner_normal, b.corner_normal, sizeof(float) * 3 * nc));
  }
  /* material names survive (the faces that had none keep none) */
  if (a.face_material && b.face_material)
    for (int f = 0; f < a.num_faces; f++) {
      int ma = a.face_material[f], mb = b.face_material[f];
      CHECK((ma < 0) == (mb < 0));
      if (ma >= 0 && mb >= 0 && strcmp(a.materials[ma].name, b.materials[mb].name)) {
        CHECK(0);
        break;
      }
    }
  unlink(p);
  tk_mesh_free(NULL, &a);
  tk_mesh_free(NULL, &b);
  report(file);
}

TEST(meshes_off) {
  SKIP_UNLESS(tk_io_has_openmesh(), "built without OpenMesh");
  char **files;
  int n = list_files("mesh", "off", &files);
  CHECK(n >= 5);
  for (int i = 0; i < n; i++) mesh_round_trip(files[i]);
  free_list(files, n);
}

TEST(meshes_obj) {
  char **files;
  int n = list_files("obj", "obj", &files);
  CHECK(n >= 7);
  for (int i = 0; i < n; i++) mesh_round_trip(files[i]);
  free_list(files, n);
}

TEST(spider_materials) {
  /* the textured OBJ: five materials whose maps resolve to files that exist */
  char path[1024];
  snprintf(path, sizeof path, "%s/obj/spider.obj", data_dir());
  tk_mesh m;
  CHECK_OK(tk_mesh_read(NULL, path, NULL, &m));
  CHECK_INT(m.num_materials, 5);
  CHECK(m.corner_uv != NULL);
  for (int i = 0; i < m.num_materials; i++) {
    const char *map = m.materials[i].map_diffuse;
    CHECK(map != NULL);
    if (map && access(map, R_OK) != 0) {
      fprintf(stderr, "  %s: map_Kd %s does not resolve\n", m.materials[i].name, map);
      CHECK(0);
    }
  }
  tk_mesh_free(NULL, &m);
}

TEST_MAIN()
