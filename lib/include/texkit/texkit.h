/* texkit.h - textures for 3D assets. Includes every public header.
 *
 *   base.h   statuses, the context, memory, logging
 *   image.h  image views, formats, conversions, the sRGB curve
 *   mesh.h   polygon meshes, materials, triangulation, adjacency
 *   texture.h  the sampler: 2D and cube textures, the GL filters and levels
 *   mip.h    mip chains: filters, linear light, alpha, normal maps
 *   bump.h   height maps to normal and slope maps, normals back to height
 *   env.h    environment maps: lat-long, cube, cross, sphere, octahedral
 *   uv.h     u-v coordinates from positions: texgen planes, box, cylinder, sphere
 *   raster.h the reference rasterizer: meshes lit, shaded and textured by GL's rules
 *   io.h     image and mesh files, colour spaces (texkit::io)
 *
 * The conventions (texture space, mip sizes, colour, cube-face order) are
 * written out in each header and in ARCHITECTURE.md. */
#ifndef TEXKIT_H
#define TEXKIT_H
#include "base.h"
#include "image.h"
#include "mesh.h"
#include "texture.h"
#include "mip.h"
#include "bump.h"
#include "env.h"
#include "uv.h"
#include "raster.h"
#include "io.h"
#endif
