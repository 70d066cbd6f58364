/* tk_mip_build_given: a chain some of whose levels the caller supplies
 * (maketx --mipimage), made of tk_mip_build's pieces: level 0 and its info
 * from the input, each given level stored as the levels are, and the
 * levels below the last one made from it. */
#include "mip_internal.h"

/* Whether given level k (1-based) fits: the input's channels and alpha,
 * level k's size. */
static tk_status check_given(const tk_ctx *ctx, const tk_image *src, const tk_image *g, int32_t k) {
  int32_t w, h;
  tk_mip_level_size(src->width, src->height, k, &w, &h);
  if (tk_image_validate(g)) return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: given level %d: invalid image view", k);
  if (g->width != w || g->height != h || g->channels != src->channels ||
      (g->alpha == TK_ALPHA_NONE) != (src->alpha == TK_ALPHA_NONE))
    return tk__fail(ctx, TK_ERR_INVALID_ARG,
                    "mip: given level %d is %dx%d with %d channels%s; level %d is %dx%d with %d channels%s", k,
                    g->width, g->height, g->channels, g->alpha ? " (alpha)" : "", k, w, h, src->channels,
                    src->alpha ? " (alpha)" : "");
  return TK_OK;
}

tk_status tk_mip_build_given(const tk_ctx *ctx, const tk_image *src, const tk_image *given, int32_t num_given,
                             const tk_mip_opts *opts, tk_mip_chain *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  if (num_given == 0) return tk_mip_build(ctx, src, opts, out);
  if (tk_image_validate(src)) return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: invalid image view");
  tk_mip_opts o;
  tk_status st = tk__mip_take_opts(ctx, opts, &o);
  if (st) return st;
  int32_t levels = tk_mip_level_count(src->width, src->height, o.min_size);
  if (o.max_levels > 0 && o.max_levels < levels) levels = o.max_levels;
  if (num_given < 0 || !given || num_given >= levels)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: %d levels given for a chain of %d (level 0 is the input's)",
                    num_given, levels);
  if (o.resize_pow2)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: given levels and opts.resize_pow2 (which changes the sizes): not both");
  for (int32_t i = 0; i < num_given; i++)
    if ((st = check_given(ctx, src, &given[i], i + 1))) return st;
  tk_mip_opts top = o;
  top.max_levels = 1;
  if ((st = tk_mip_build(ctx, src, &top, out))) return st;
  for (int32_t i = 0; i < num_given && !st; i++) {
    tk_mip_opts lo = o; /* the given level stored as level 0 is; the last one's chain below it */
    lo.borrow_level0 = 0, lo.format = out->levels[0].format;
    lo.max_levels = i + 1 < num_given ? 1 : levels - (i + 1);
    tk_mip_chain sub;
    if ((st = tk_mip_build(ctx, &given[i], &lo, &sub))) break;
    for (int32_t k = 0; k < sub.num_levels; k++) out->levels[out->num_levels++] = sub.levels[k];
  }
  if (st) tk_mip_chain_free(ctx, out);
  return st;
}
