/* tk_mip_build: a plan (the space and storage of every stage, decided from
 * the image and the options before a texel is read), then the levels, each
 * made from the input or from the working level above (engine.c), level
 * 0's analysis summed into the info, and level 0 itself, made last so that
 * it can be fixed. */
#include "mip_internal.h"

#include <math.h>

/* What a chain is made of, decided before a texel is read. */
typedef struct chain_plan {
  tk_mip_opts o;     /* the caller's options, taken and checked */
  tk__mip_work w;    /* the working form and the post-processing */
  tk_image in;       /* the input, as the space it is read in */
  tk_image like;     /* the levels' storage (sizes aside), tagged */
  tk_image working;  /* the form filtered: float, linear, premultiplied */
  tk_image stored;   /* what the encoder reads */
  int as_input;      /* the levels are stored as the input is */
  int keep_cov;      /* alpha coverage kept level to level */
  int pre;           /* hicomp or sharpen: every source level prepared
                        whole (prefilter.c), the levels made one by one */
  int32_t levels;
} chain_plan;

static tk_status plan_chain(const tk_ctx *ctx, const tk_image *src, const tk_mip_opts *user, chain_plan *p) {
  memset(p, 0, sizeof *p);
  tk_status st = tk__mip_take_opts(ctx, user, &p->o);
  if (st) return st;
  const tk_mip_opts *o = &p->o;
  const int ncol = src->channels - (src->alpha != TK_ALPHA_NONE);
  if (o->normal_map && ncol < 3)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: a normal map needs 3 colour channels, this image has %d", ncol);
  /* the input's space */
  tk_colorspace cs = o->colorspace ? o->colorspace : src->colorspace;
  if (cs == TK_COLOR_UNKNOWN)
    cs = src->format == TK_FORMAT_U8 || src->format == TK_FORMAT_U16 ? TK_COLOR_SRGB : TK_COLOR_LINEAR;
  if (o->data || o->normal_map) cs = TK_COLOR_DATA;
  tk__mip_work *w = &p->w;
  w->nc = src->channels;
  w->has_alpha = src->alpha != TK_ALPHA_NONE;
  w->normal = o->normal_map;
  w->data = cs == TK_COLOR_DATA;
  w->premul = w->has_alpha && !w->normal; /* colour weighted by alpha */
  /* kernels with negative lobes can overshoot; box, triangle, min, max cannot */
  w->clamp = !w->data && (tk__filters[o->filter].negative_lobes || o->sharpen > 0);
  w->space = cs == TK_COLOR_SRGB ? TK_COLOR_LINEAR : cs;
  tk_image *like = &p->like; /* the output storage: the input's (or as asked), tagged */
  *like = *src;
  like->colorspace = w->normal ? TK_COLOR_DATA : cs;
  if (o->format && o->format != src->format) {
    like->format = o->format; /* float storage holds linear light, 8/16-bit sRGB */
    const int fl = like->format == TK_FORMAT_F16 || like->format == TK_FORMAT_F32;
    if (fl && like->colorspace == TK_COLOR_SRGB) like->colorspace = TK_COLOR_LINEAR;
    if (!fl && like->colorspace == TK_COLOR_LINEAR) like->colorspace = TK_COLOR_SRGB;
  }
  if (o->premultiplied && w->premul) like->alpha = TK_ALPHA_PREMULTIPLIED;
  p->as_input = like->format == src->format && like->colorspace == cs && like->alpha == src->alpha;
  p->in = *src;
  p->in.colorspace = cs;
  p->working = *src;
  p->working.format = TK_FORMAT_F32;
  p->working.colorspace = w->space;
  p->working.alpha = !w->has_alpha ? TK_ALPHA_NONE : w->premul ? TK_ALPHA_PREMULTIPLIED : src->alpha;
  p->stored = p->working;
  p->stored.alpha = !w->has_alpha ? TK_ALPHA_NONE : w->premul ? TK_ALPHA_PREMULTIPLIED : like->alpha;
  p->levels = tk_mip_level_count(src->width, src->height, o->min_size);
  if (o->max_levels > 0 && o->max_levels < p->levels) p->levels = o->max_levels;
  p->keep_cov = o->alpha_coverage > 0 && w->has_alpha;
  p->pre = o->hicomp || o->sharpen > 0;
  return TK_OK;
}

/* What a run holds, freed in one place (run_free). */
typedef struct chain_run {
  tk__conv *decode;      /* input -> working form */
  tk__conv *encode;      /* working form -> the levels' storage */
  tk__row_stats *stats;  /* level 0's analysis, a row each */
  float *row0;           /* a decoded row of level 0, and its scratch */
  tk__level_job j0;      /* what every level made from the input shares */
  tk_image prev;         /* the working level the next one is made from */
  tk_image next, next2;  /* the working levels being made */
  tk_image level0;       /* plan.pre: level 0 in the working form */
  int analysed;          /* every row of level 0 analysed */
} chain_run;

static void run_free(const tk_ctx *ctx, chain_run *r) {
  tk_image_free(ctx, &r->prev);
  tk_image_free(ctx, &r->next);
  tk_image_free(ctx, &r->next2);
  tk_image_free(ctx, &r->level0);
  tk_free(ctx, r->stats);
  tk_free(ctx, r->row0);
  tk__conv_free(ctx, r->decode);
  tk__conv_free(ctx, r->encode);
}

/* Row y of level 0 decoded into r->row0, fixed and (when own) analysed. */
static void analyse_row(const tk_image *src, chain_run *r, int32_t y, int own) {
  tk__conv_row(r->decode, tk_image_row(src, y), r->row0, (size_t)src->width,
               r->row0 + (size_t)src->width * src->channels);
  tk__after_decode(&r->j0, r->row0, y, own, 0);
}

/* The conversions, the statistics' rows and the job every level made from
 * the input shares (with the first texel, for the constant test). */
static tk_status run_start(const tk_ctx *ctx, const tk_image *src, const chain_plan *p, chain_run *r) {
  tk_status st;
  memset(r, 0, sizeof *r);
  if ((st = tk__conv_new(ctx, &p->in, &p->working, &r->decode)) ||
      (st = tk__conv_new(ctx, &p->stored, &p->like, &r->encode)))
    return st;
  r->stats = tk_alloc(ctx, sizeof *r->stats * (size_t)src->height);
  r->row0 = tk_alloc(ctx, sizeof(float) * (size_t)src->width * (src->channels + 8));
  if (!r->stats || !r->row0) return TK_ERR_NO_MEMORY;
  memset(r->stats, 0, sizeof *r->stats * (size_t)src->height);
  tk__level_job *j = &r->j0;
  j->src = src, j->decode = r->decode, j->normal_decode = p->w.normal, j->fix = !p->o.keep_nonfinite;
  j->cov_thr = p->keep_cov ? p->o.alpha_coverage : 2.0f;
  j->minmax = tk__minmax(p->o.filter), j->w = &p->w;
  analyse_row(src, r, 0, 0);
  memcpy(j->first_texel, r->row0, sizeof(float) * (size_t)src->channels);
  j->stats = r->stats;
  return TK_OK;
}

/* Level 0's rows no thread analysed (every row when no level was made from
 * the input), analysed here; then level 0's coverage. */
static void finish_analysis(const tk_image *src, const chain_plan *p, chain_run *r, tk_mip_chain *out) {
  if (r->analysed) return;
  r->analysed = 1;
  for (int32_t y = 0; y < src->height; y++)
    if (!r->stats[y].done) analyse_row(src, r, y, 1);
  if (p->keep_cov) {
    int64_t n = 0;
    for (int32_t y = 0; y < src->height; y++) n += r->stats[y].covered;
    out->info.coverage = (float)((double)n / ((double)src->width * src->height));
  }
}

/* plan.pre: level 0 decoded whole into r->level0 (once), fixed, analysed
 * and mapped as the engine's rows are. */
static tk_status decode_level0(const tk_ctx *ctx, const tk_image *src, const chain_plan *p, chain_run *r) {
  if (r->level0.data) return TK_OK;
  tk_status st = tk__image_alloc(ctx, src->width, src->height, p->w.nc, TK_FORMAT_F32, 0, &r->level0);
  if (st) return st;
  r->level0.colorspace = p->working.colorspace, r->level0.alpha = p->working.alpha;
  for (int32_t y = 0; y < src->height; y++) {
    float *row = tk_image_row(&r->level0, y);
    tk__conv_row(r->decode, tk_image_row(src, y), row, (size_t)src->width,
                 r->row0 + (size_t)src->width * src->channels);
    tk__after_decode(&r->j0, row, y, 1, 1);
  }
  return TK_OK;
}

/* plan.pre: *out (allocated) the level `from` as it is filtered: its colour
 * range-compressed (hicomp), then unsharp-masked (sharpen), in maketx's
 * order. */
static tk_status prefilter(const tk_ctx *ctx, const chain_plan *p, const tk_image *from, tk_image *out) {
  tk_image comp = {0};
  if (p->o.hicomp) {
    tk_status st = tk__image_alloc(ctx, from->width, from->height, from->channels, TK_FORMAT_F32, 0, &comp);
    if (st) return st;
    comp.colorspace = from->colorspace, comp.alpha = from->alpha;
    for (int32_t y = 0; y < from->height; y++)
      memcpy(tk_image_row(&comp, y), tk_image_row(from, y), tk_image_row_bytes(from));
    tk__hicomp_level(&comp, &p->w, 0);
    from = &comp;
  }
  if (!(p->o.sharpen > 0)) {
    *out = comp;
    return TK_OK;
  }
  const tk_status st = tk__sharpen(ctx, from, p->o.sharpen, p->o.wrap_s, p->o.wrap_t, out);
  tk_image_free(ctx, &comp);
  return st;
}

/* A working float level of w x h, or (with_data 0) only its size. */
static tk_status working_level(const tk_ctx *ctx, const chain_plan *p, int32_t w, int32_t h, int with_data,
                               tk_image *img) {
  memset(img, 0, sizeof *img);
  if (with_data) {
    const tk_status st = tk__image_alloc(ctx, w, h, p->w.nc, TK_FORMAT_F32, 0, img);
    if (st) return st;
  } else {
    img->width = w, img->height = h, img->channels = p->w.nc, img->format = TK_FORMAT_F32;
  }
  img->colorspace = p->working.colorspace, img->alpha = p->working.alpha;
  return TK_OK;
}

/* Level k of the chain, in the levels' storage, the size of level k. */
static tk_status stored_level(const tk_ctx *ctx, const tk_image *src, const chain_plan *p, int32_t k,
                              tk_mip_chain *out) {
  int32_t w, h;
  tk_mip_level_size(src->width, src->height, k, &w, &h);
  tk_image *l = &out->levels[k];
  const tk_status st = tk__image_alloc(ctx, w, h, p->like.channels, p->like.format, 0, l);
  l->colorspace = p->like.colorspace, l->alpha = p->like.alpha;
  return st;
}

/* Level k of out, and level k + 1 too (*made 2) when the first two are made
 * together; r->prev becomes the last working level made. */
static tk_status make_levels(const tk_ctx *ctx, const tk_image *src, const chain_plan *p, chain_run *r, int32_t k,
                             tk_mip_chain *out, int32_t *made) {
  const tk_mip_opts *o = &p->o;
  /* levels 1 and 2 together, level 1 never stored in float (a quarter of
   * level 0's texels, four times its bytes): the fused 2:1 box from the
   * bytes when the sides divide by 4, else the two streamed levels */
  const int two = k == 1 && p->levels > 2 && !p->keep_cov && !o->from_level0 && !p->pre;
  const int fuse = two && o->filter == TK_MIP_BOX && src->width % 4 == 0 && src->height % 4 == 0;
  *made = two ? 2 : 1;
  int32_t lw, lh, lw2, lh2;
  tk_mip_level_size(src->width, src->height, k, &lw, &lh);
  tk_mip_level_size(src->width, src->height, k + 1, &lw2, &lh2);
  tk_status st;
  if ((st = working_level(ctx, p, lw, lh, !two, &r->next)) ||
      (two && (st = working_level(ctx, p, lw2, lh2, 1, &r->next2))) || (st = stored_level(ctx, src, p, k, out)) ||
      (two && (st = stored_level(ctx, src, p, k + 1, out))))
    return st;
  tk__level_job j = r->j0;
  tk_image prepared = {0};
  if (p->pre) { /* from level 0 or the level above, prepared whole */
    if ((k == 1 || o->from_level0) && (st = decode_level0(ctx, src, p, r))) return st;
    if ((st = prefilter(ctx, p, k == 1 || o->from_level0 ? &r->level0 : &r->prev, &prepared))) return st;
    j.src = &prepared, j.decode = NULL, j.normal_decode = 0, j.fix = 0, j.stats = NULL;
  } else if (k > 1 && !o->from_level0) { /* from the working level above, in place */
    j.src = &r->prev, j.decode = NULL, j.normal_decode = 0, j.fix = 0, j.stats = NULL;
  } else if (k > 1) {
    j.stats = NULL;
  }
  j.dst = &r->next, j.out = &out->levels[k];
  if (fuse) j.dst2 = &r->next2, j.out2 = &out->levels[k + 1];
  j.encode = p->keep_cov || p->pre ? NULL : r->encode;
  const int threads = tk__thread_count(ctx, (int64_t)j.src->width * j.src->height);
  tk__axes a = {0}, b = {0};
  if (!(st = tk__axes_make(ctx, &a, j.src, &r->next, o->filter, o->wrap_s, o->wrap_t))) {
    j.ax = &a.x, j.ay = &a.y;
    if (!two || fuse) {
      st = tk__run_level(ctx, &j, threads);
    } else if (!(st = tk__axes_make(ctx, &b, &r->next, &r->next2, o->filter, o->wrap_s, o->wrap_t))) {
      tk__level_job jb = j; /* level 2 from level 1 */
      jb.src = &r->next, jb.decode = NULL, jb.normal_decode = 0, jb.fix = 0, jb.stats = NULL;
      jb.dst = &r->next2, jb.out = &out->levels[k + 1], jb.ax = &b.x, jb.ay = &b.y;
      st = tk__run_two_levels(ctx, &j, &jb, threads);
    }
  }
  tk__axes_free(ctx, &a);
  tk__axes_free(ctx, &b);
  tk_image_free(ctx, &prepared);
  if (st) return st;
  if (k == 1) finish_analysis(src, p, r, out);
  if (o->hicomp) tk__hicomp_level(&r->next, &p->w, 1);
  if (p->keep_cov) tk__keep_coverage(&r->next, &p->w, o->alpha_coverage, out->info.coverage);
  if (p->keep_cov || p->pre) {
    j.encode = r->encode;
    if ((st = tk__encode_level(ctx, &j))) return st;
  }
  tk_image_free(ctx, &r->prev);
  r->prev = two ? r->next2 : r->next; /* made two: next held only the size */
  memset(&r->next, 0, sizeof r->next);
  memset(&r->next2, 0, sizeof r->next2);
  return TK_OK;
}

/* What level 0 holds, summed in row order into out->info. */
static void chain_info(const tk_ctx *ctx, const tk_image *src, const chain_plan *p, const chain_run *r,
                       tk_mip_chain *out) {
  const tk__mip_work *w = &p->w;
  double sum[4] = {0, 0, 0, 0};
  int constant = 1, opaque = 1, mono = w->nc - w->has_alpha >= 3;
  int64_t bad = 0;
  for (int32_t y = 0; y < src->height; y++) {
    const tk__row_stats *s = &r->stats[y];
    for (int c = 0; c < 4; c++) sum[c] += s->sum[c];
    bad += s->bad;
    constant &= s->constant, opaque &= s->opaque, mono &= s->mono;
  }
  out->info.nonfinite = bad;
  out->info.constant = constant && !bad;
  out->info.opaque = opaque;
  out->info.monochrome = mono;
  if (bad && !p->o.keep_nonfinite)
    tk_log(ctx, TK_LOG_WARNING, "mip: %lld NaN or infinite values set to 0", (long long)bad);
  /* the average of level 0 (alpha-weighted colour, straight) */
  const double n = (double)src->width * src->height;
  const int ncol = w->nc - w->has_alpha;
  const double alpha_sum = w->has_alpha ? sum[w->nc - 1] : n;
  const double denom = w->premul ? alpha_sum : n; /* premultiplied colour: the alpha-weighted mean */
  for (int c = 0; c < 3; c++) {
    const int from = ncol == 1 ? 0 : c; /* grey is replicated; a missing blue is 0 */
    out->info.average[c] = from < ncol && denom > 0 ? (float)(sum[from] / denom) : 0.0f;
  }
  out->info.average[3] = (float)(alpha_sum / n);
  for (int c = 0; c < 4; c++)
    if (isnan(out->info.average[c])) out->info.average[c] = NAN;
}

/* Non-finite values of a float or half image set to 0, in place. */
static void zero_nonfinite(const tk_image *img) {
  const size_t n = (size_t)img->width * (size_t)img->channels;
  for (int32_t y = 0; y < img->height; y++) {
    if (img->format == TK_FORMAT_F32) {
      float *q = tk_image_row(img, y);
      for (size_t i = 0; i < n; i++)
        if (!isfinite(q[i])) q[i] = 0;
    } else if (img->format == TK_FORMAT_F16) {
      uint16_t *q = tk_image_row(img, y);
      for (size_t i = 0; i < n; i++)
        if ((q[i] & 0x7c00) == 0x7c00) q[i] = 0;
    }
  }
}

/* Level 0 into out->levels[0]: src itself when borrowed, else src (read as
 * p->in unless stored as it is) converted to the levels' storage; with fix,
 * made from a copy of src whose NaN and Inf values are 0 (then never src
 * itself). */
static tk_status level0_make(const tk_ctx *ctx, const tk_image *src, const chain_plan *p, int fix,
                             tk_mip_chain *out) {
  if (p->o.borrow_level0 && p->as_input && !fix) {
    out->levels[0] = *src;
    out->levels[0].colorspace = p->like.colorspace;
    out->level0_borrowed = 1;
    return TK_OK;
  }
  tk_image from = p->as_input ? *src : p->in, fixed = {0};
  tk_status st;
  if (fix) {
    if ((st = tk__image_alloc(ctx, src->width, src->height, src->channels, src->format, 0, &fixed))) return st;
    for (int32_t y = 0; y < src->height; y++)
      memcpy(tk_image_row(&fixed, y), tk_image_row(src, y), tk_image_row_bytes(src));
    zero_nonfinite(&fixed);
    from.data = fixed.data, from.stride = fixed.stride;
  }
  if (fix && p->as_input) {
    fixed.colorspace = src->colorspace, fixed.alpha = src->alpha;
    out->levels[0] = fixed; /* the fixed copy is level 0 */
    st = TK_OK;
  } else {
    st = tk_image_convert_new(ctx, &from, p->like.format, p->like.channels,
                              p->as_input ? src->colorspace : p->like.colorspace, p->like.alpha, &out->levels[0]);
    tk_image_free(ctx, &fixed);
  }
  out->levels[0].colorspace = p->like.colorspace;
  return st;
}

void tk_mip_chain_free(const tk_ctx *ctx, tk_mip_chain *chain) {
  if (!chain) return;
  for (int32_t i = chain->level0_borrowed ? 1 : 0; i < chain->num_levels; i++)
    tk_image_free(ctx, &chain->levels[i]);
  memset(chain, 0, sizeof *chain);
}

/* The chain of `made` (owned, the input remade by an option), which
 * becomes the chain's own level 0 when it is borrowed; the options with
 * that option done. */
static tk_status build_from(const tk_ctx *ctx, tk_image *made, const tk_mip_opts *o, tk_mip_chain *out) {
  tk_status st = tk_mip_build(ctx, made, o, out);
  if (!st && out->level0_borrowed) out->level0_borrowed = 0; /* the chain owns it */
  else tk_image_free(ctx, made);
  return st;
}

/* opts.nonfinite_box3 with `bad` NaN or Inf in src: the chain of the fixed
 * copy. */
static tk_status build_box3(const tk_ctx *ctx, const tk_image *src, const tk_mip_opts *o, int64_t bad,
                            tk_mip_chain *out) {
  tk_image fixed;
  tk_status st = tk__box3_nonfinite(ctx, src, &fixed);
  if (st) return st;
  tk_log(ctx, TK_LOG_WARNING, "mip: %lld NaN or infinite values set to the mean of their finite 3x3 neighbours",
         (long long)bad);
  tk_mip_opts fo = *o;
  fo.nonfinite_box3 = 0;
  st = build_from(ctx, &fixed, &fo, out);
  if (!st) out->info.nonfinite = bad, out->info.constant = 0;
  return st;
}

static int32_t pow2_up(int32_t n) {
  int32_t p = 1;
  while (p < n && p < (1 << 30)) p *= 2;
  return p;
}

/* opts.resize_pow2: the chain of src resampled to w x h in its working form
 * (NaN and Inf set to 0 first unless kept), clamped as the levels are, and
 * stored as src is. */
static tk_status build_resized(const tk_ctx *ctx, const tk_image *src, const chain_plan *p, int32_t w, int32_t h,
                               tk_mip_chain *out) {
  tk_image work = {0}, big = {0}, made = {0};
  const int nc = src->channels;
  int64_t bad = 0;
  size_t bytes;
  tk_status st = tk_image_check_size(ctx, w, h, nc, TK_FORMAT_F32, &bytes);
  if (!st) st = tk_image_convert_new(ctx, &p->in, TK_FORMAT_F32, nc, p->working.colorspace, p->working.alpha, &work);
  if (!st && !p->o.keep_nonfinite) {
    bad = tk__image_nonfinite(&work);
    if (bad) zero_nonfinite(&work);
  }
  if (!st) st = tk_image_alloc(ctx, w, h, nc, TK_FORMAT_F32, &big);
  if (!st) {
    big.colorspace = work.colorspace, big.alpha = work.alpha;
    st = tk__resample(ctx, &work, p->o.filter, p->o.wrap_s, p->o.wrap_t, &big);
  }
  if (!st && p->w.clamp)
    for (int32_t y = 0; y < h; y++) tk__clamp_row(tk_image_row(&big, y), w, &p->w);
  if (!st) st = tk_image_convert_new(ctx, &big, src->format, nc, p->in.colorspace, src->alpha, &made);
  tk_image_free(ctx, &work);
  tk_image_free(ctx, &big);
  if (st) return st;
  if (bad) tk_log(ctx, TK_LOG_WARNING, "mip: %lld NaN or infinite values set to 0", (long long)bad);
  tk_mip_opts fo = p->o;
  fo.resize_pow2 = 0, fo.borrow_level0 = 1;
  st = build_from(ctx, &made, &fo, out);
  if (!st && bad) out->info.nonfinite = bad, out->info.constant = 0;
  return st;
}

tk_status tk_mip_build(const tk_ctx *ctx, const tk_image *src, const tk_mip_opts *opts, tk_mip_chain *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, sizeof *out);
  if (tk_image_validate(src)) return tk__fail(ctx, TK_ERR_INVALID_ARG, "mip: invalid image view");
  chain_plan p;
  chain_run r;
  memset(&r, 0, sizeof r);
  tk_status st = plan_chain(ctx, src, opts, &p);
  if (!st && p.o.nonfinite_box3) {
    const int64_t bad = tk__image_nonfinite(src);
    if (bad) return build_box3(ctx, src, &p.o, bad, out);
  }
  if (!st && p.o.resize_pow2) {
    const int32_t w = pow2_up(src->width), h = pow2_up(src->height);
    if (w != src->width || h != src->height) return build_resized(ctx, src, &p, w, h, out);
  }
  if (!st) st = run_start(ctx, src, &p, &r);
  if (!st) out->num_levels = p.levels; /* every level freed by tk_mip_chain_free from here on */
  for (int32_t k = 1, made = 0; !st && k < p.levels; k += made)
    if (!(st = make_levels(ctx, src, &p, &r, k, out, &made)))
      st = tk__progress(ctx, (double)(k + made - 1) / (p.levels - 1));
  if (!st) {
    finish_analysis(src, &p, &r, out);
    chain_info(ctx, src, &p, &r, out);
    if (out->info.nonfinite && p.o.keep_nonfinite) /* NaNs kept: one bit pattern for all */
      for (int32_t k = 1; k < out->num_levels; k++) tk__canonical_nans(&out->levels[k]);
    st = level0_make(ctx, src, &p, out->info.nonfinite && !p.o.keep_nonfinite, out);
  }
  run_free(ctx, &r);
  if (st) tk_mip_chain_free(ctx, out);
  return st;
}
