/* The mip stage's small public pieces: the options (defaults, the options
 * rule, every field checked), the filters' names, the level sizes, and
 * tk_mip_downsample, one level made by the streaming engine. tk_mip_build
 * is in chain.c; mip_internal.h lists the other files. */
#include "mip_internal.h"

#include <stddef.h>

/* The layout of tk_mip_opts first published with a size field: what a
 * caller's struct of size 0 holds. */
#define MIP_OPTS_FIRST_SIZE (offsetof(tk_mip_opts, premultiplied) + sizeof(int))

/* The filter and wrap modes, checked; what names them in a message. */
static tk_status check_filter_wraps(const tk_ctx *ctx, const char *what, tk_mip_filter filter, tk_wrap wrap_s,
                                    tk_wrap wrap_t) {
  if ((unsigned)filter >= TK_MIP_FILTER_COUNT)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: %sfilter %d is not a filter", what, (int)filter);
  if ((unsigned)wrap_s > TK_WRAP_MIRROR)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: %swrap_s %d is not a wrap mode", what, (int)wrap_s);
  if ((unsigned)wrap_t > TK_WRAP_MIRROR)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: %swrap_t %d is not a wrap mode", what, (int)wrap_t);
  return TK_OK;
}

/* Every field of the options, checked; the message names the one refused. */
static tk_status check_opts(const tk_ctx *ctx, const tk_mip_opts *o) {
  static const struct {
    const char *name;
    size_t at;
  } flags[] = {{"data", offsetof(tk_mip_opts, data)},
               {"normal_map", offsetof(tk_mip_opts, normal_map)},
               {"from_level0", offsetof(tk_mip_opts, from_level0)},
               {"keep_nonfinite", offsetof(tk_mip_opts, keep_nonfinite)},
               {"borrow_level0", offsetof(tk_mip_opts, borrow_level0)},
               {"premultiplied", offsetof(tk_mip_opts, premultiplied)},
               {"nonfinite_box3", offsetof(tk_mip_opts, nonfinite_box3)},
               {"resize_pow2", offsetof(tk_mip_opts, resize_pow2)},
               {"hicomp", offsetof(tk_mip_opts, hicomp)}};
  tk_status st = check_filter_wraps(ctx, "opts.", o->filter, o->wrap_s, o->wrap_t);
  if (st) return st;
  if ((unsigned)o->colorspace > TK_COLOR_ACESCG)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: opts.colorspace %d is not a colour space", (int)o->colorspace);
  if (!(o->alpha_coverage >= 0 && o->alpha_coverage < 1))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: opts.alpha_coverage %g is not in [0, 1)",
                    (double)o->alpha_coverage);
  if (o->max_levels < 0)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: opts.max_levels %d is negative", o->max_levels);
  if (o->min_size < 0) return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: opts.min_size %d is negative", o->min_size);
  if ((unsigned)o->format > TK_FORMAT_F32)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: opts.format %d is not a storage format", (int)o->format);
  for (size_t i = 0; i < sizeof flags / sizeof flags[0]; i++) {
    int v;
    memcpy(&v, (const char *)o + flags[i].at, sizeof v);
    if (v != 0 && v != 1) return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: opts.%s %d is not 0 or 1", flags[i].name, v);
  }
  if (!(o->sharpen >= 0 && o->sharpen <= 1000))
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: opts.sharpen %g is not in [0, 1000]", (double)o->sharpen);
  if (o->hicomp && o->normal_map)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: opts.hicomp compresses colour, not normals: not with opts.normal_map");
  if (o->nonfinite_box3 && o->keep_nonfinite)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: opts.nonfinite_box3 fixes what opts.keep_nonfinite keeps: not both");
  return TK_OK;
}

tk_status tk__mip_take_opts(const tk_ctx *ctx, const tk_mip_opts *user, tk_mip_opts *o) {
  tk__opts_take(o, sizeof *o, user, MIP_OPTS_FIRST_SIZE);
  return check_opts(ctx, o);
}

tk_status tk__axes_make(const tk_ctx *ctx, tk__axes *a, const tk_image *from, const tk_image *to, tk_mip_filter filter,
                        tk_wrap wrap_s, tk_wrap wrap_t) {
  memset(a, 0, sizeof *a);
  tk_status st = tk__axis_make(ctx, &a->x, from->width, to->width, filter, wrap_s);
  if (!st) st = tk__axis_make(ctx, &a->y, from->height, to->height, filter, wrap_t);
  return st;
}

void tk__axes_free(const tk_ctx *ctx, tk__axes *a) {
  tk__axis_free(ctx, &a->x);
  tk__axis_free(ctx, &a->y);
}

const char *tk_mip_filter_name(tk_mip_filter f) {
  return (unsigned)f < TK_MIP_FILTER_COUNT ? tk__filters[f].name : "?";
}

tk_status tk_mip_filter_parse(const char *name, tk_mip_filter *out) {
  /* OpenImageIO's other spellings */
  static const struct {
    const char *name;
    tk_mip_filter f;
  } aliases[] = {{"lanczos", TK_MIP_LANCZOS3}, {"catrom", TK_MIP_CATMULL_ROM}, {"bspline", TK_MIP_BSPLINE}};
  for (int i = 0; name && i < TK_MIP_FILTER_COUNT; i++)
    if (!strcmp(name, tk__filters[i].name)) return *out = (tk_mip_filter)i, TK_OK;
  for (size_t i = 0; name && i < sizeof aliases / sizeof aliases[0]; i++)
    if (!strcmp(name, aliases[i].name)) return *out = aliases[i].f, TK_OK;
  return TK_ERR_UNSUPPORTED;
}

int32_t tk_mip_level_count(int32_t w, int32_t h, int32_t min_size) {
  if (w < 1 || h < 1) return 0;
  if (min_size < 1) min_size = 1;
  int32_t n = 1;
  while ((w > 1 || h > 1) && n < TK_MAX_LEVELS) {
    int32_t nw = w > 1 ? w / 2 : 1, nh = h > 1 ? h / 2 : 1;
    if ((nw < min_size && nw < w) || (nh < min_size && nh < h)) break;
    w = nw, h = nh, n++;
  }
  return n;
}

void tk_mip_level_size(int32_t w, int32_t h, int32_t level, int32_t *ow, int32_t *oh) {
  for (int32_t k = 0; k < level; k++) w = w > 1 ? w / 2 : 1, h = h > 1 ? h / 2 : 1;
  *ow = w, *oh = h;
}

tk_status tk_mip_downsample(const tk_ctx *ctx, const tk_image *src,
                            tk_mip_filter filter, tk_wrap wrap_s, tk_wrap wrap_t, tk_image *dst) {
  if (tk_image_validate(src) || tk_image_validate(dst) || src->format != TK_FORMAT_F32 ||
      dst->format != TK_FORMAT_F32 || src->channels != dst->channels ||
      dst->width > src->width || dst->height > src->height)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: downsample needs float32 images of the same channels, dst no larger");
  tk_status st = check_filter_wraps(ctx, "downsample: ", filter, wrap_s, wrap_t);
  if (st) return st;
  tk__axes a;
  if (!(st = tk__axes_make(ctx, &a, src, dst, filter, wrap_s, wrap_t))) {
    tk__level_job j = {0};
    j.src = src, j.dst = dst, j.ax = &a.x, j.ay = &a.y, j.minmax = tk__minmax(filter);
    st = tk__run_level(ctx, &j, tk__thread_count(ctx, (int64_t)src->width * src->height));
  }
  tk__axes_free(ctx, &a);
  return st;
}
