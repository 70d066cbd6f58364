/* texpreview's part 2 files: environments (any envbake layout) and the
 * maps an MTL names beside map_Kd (raster.h: OTHER MAPS), read for the
 * rasterizer. */
#ifndef TK_PREVIEW_MAPS_H
#define TK_PREVIEW_MAPS_H

#include "cli.h"

/* An environment from a picture (layout -1: by its shape, cli.h), or six
 * face files (faces[6] not NULL: GL's +X -X +Y -Y +Z -Z), with its SH.
 * `in` is named in messages. 0 on success. */
int pv_env_read(cli *c, const char *in, const char *path, int layout, const char *const *faces, tk_raster_env **out);

/* The maps of a mesh's materials (num_materials entries). */
typedef struct pv_maps {
  int32_t count;
  tk_raster_maps *maps;
  tk_texture *tex;        /* 7 per material: Ks Ns d Ke norm, bump slopes, disp */
  tk_raster_env **envs;   /* per material: its refl map, or NULL */
  int any;                /* 1: some material has a map of this part */
} pv_maps;

/* Reads every map of every material: colour maps (map_Ks, map_Ke) decoded
 * to linear light, data maps (map_Ns, map_d, norm) as stored, a bump map's
 * heights made texbump's slopes (per unit of u-v, times its -bm), disp a
 * height in object units (scale 1), refl a
 * sphere map or six cube faces. Materials of illum 3 without a refl map
 * reflect `env` (NULL: none). A map that cannot be read warns (an error
 * with strict). */
int pv_maps_load(cli *c, const char *in, const tk_mesh *m, int strict, const tk_raster_env *env, int flip_y,
                 pv_maps *out);
void pv_maps_free(cli *c, pv_maps *p);

/* One height map's slopes as a texture (texbump's derivatives, repeat). */
int pv_bump_texture(cli *c, const char *path, tk_texture *out);

#endif
