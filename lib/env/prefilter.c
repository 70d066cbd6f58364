/* Glossy prefiltering (env.h): each output level the source seen through a
 * GGX or Phong lobe, importance-sampled with a fixed Hammersley set and
 * read from the source's mip chain at each sample's footprint (filtered
 * importance sampling), through the seamless cube sampler. */
#include "env_internal.h"
#include "texkit/mip.h"
#include "texkit/texture.h"

#include <math.h>
#include <string.h>

static const char *const lobe_names[TK_ENV_LOBE_COUNT] = {"ggx", "phong"};

const char *tk_env_lobe_name(tk_env_lobe l) { return (unsigned)l < TK_ENV_LOBE_COUNT ? lobe_names[l] : "?"; }

tk_status tk_env_lobe_parse(const char *name, tk_env_lobe *out) {
  for (int i = 0; name && i < TK_ENV_LOBE_COUNT; i++)
    if (!strcmp(name, lobe_names[i])) return *out = (tk_env_lobe)i, TK_OK;
  return TK_ERR_UNSUPPORTED;
}

/* One level's samples in the frame of R (x, y tangent, z = R): direction,
 * weight, and the source level to read it at. */
typedef struct lobe {
  int count;
  float *dir; /* count * 3 */
  float *w;   /* count */
  float *lod; /* count */
  float *off; /* count * 2: where in the output texel (texels, -0.5 .. 0.5) */
  double wsum;
} lobe;

/* The radical inverse of i in another base (3 and 5: the texel offsets,
 * the third and fourth axes of a Halton-Hammersley set). */
static double radical_inverse_b(uint32_t i, uint32_t base) {
  double r = 0, f = 1.0 / base;
  for (; i; i /= base, f /= base) r += f * (i % base);
  return r;
}

static double radical_inverse(uint32_t i) {
  i = (i << 16) | (i >> 16);
  i = ((i & 0x55555555u) << 1) | ((i & 0xAAAAAAAAu) >> 1);
  i = ((i & 0x33333333u) << 2) | ((i & 0xCCCCCCCCu) >> 2);
  i = ((i & 0x0F0F0F0Fu) << 4) | ((i & 0xF0F0F0F0u) >> 4);
  i = ((i & 0x00FF00FFu) << 8) | ((i & 0xFF00FF00u) >> 8);
  return i * (1.0 / 4294967296.0);
}

/* The samples of a level: GGX of alpha (exponent < 0) or Phong of
 * `exponent`; a mirror (alpha 0, infinite exponent) is one sample. lod_min
 * is the output texel's own level in the source, texel_sr the solid angle
 * of a source texel of level 0. */
static tk_status lobe_make(const tk_ctx *ctx, tk_env_lobe kind, double alpha, double exponent, int m,
                           double lod_min, double texel_sr, lobe *out) {
  memset(out, 0, sizeof *out);
  const int mirror = kind == TK_ENV_LOBE_GGX ? alpha <= 0 : isinf(exponent);
  const int cap = mirror ? 1 : m;
  out->dir = (float *)tk_alloc(ctx, (size_t)cap * 7 * sizeof(float));
  if (!out->dir) return TK_ERR_NO_MEMORY;
  out->w = out->dir + (size_t)cap * 3, out->lod = out->w + cap, out->off = out->lod + cap;
  if (mirror) {
    out->dir[0] = out->dir[1] = 0, out->dir[2] = 1, out->w[0] = 1, out->lod[0] = (float)lod_min;
    out->off[0] = out->off[1] = 0;
    out->count = 1, out->wsum = 1;
    return TK_OK;
  }
  const double a2 = alpha * alpha;
  for (int i = 0; i < m; i++) {
    const double u = (i + 0.5) / m, v = radical_inverse((uint32_t)i), phi = 2 * M_PI * v;
    double ct, pdf, l[3], w;
    if (kind == TK_ENV_LOBE_GGX) { /* the half vector h, then L = 2 (R.h) h - R */
      ct = sqrt((1 - u) / (1 + (a2 - 1) * u));
      const double st = sqrt(fmax(0, 1 - ct * ct));
      const double h[3] = {st * cos(phi), st * sin(phi), ct};
      l[0] = 2 * ct * h[0], l[1] = 2 * ct * h[1], l[2] = 2 * ct * h[2] - 1;
      if (l[2] <= 0) continue; /* below the horizon */
      const double q = ct * ct * (a2 - 1) + 1, d = a2 / (M_PI * q * q);
      pdf = d / 4; /* D(h) (N.h) / (4 V.h), N = V */
      w = l[2];
    } else {
      ct = pow(u, 1 / (exponent + 1));
      const double st = sqrt(fmax(0, 1 - ct * ct));
      l[0] = st * cos(phi), l[1] = st * sin(phi), l[2] = ct;
      pdf = (exponent + 1) / (2 * M_PI) * pow(ct, exponent);
      w = 1;
    }
    const double omega_s = 1 / (m * pdf);
    double lod = 0.5 * log2(omega_s / texel_sr) + 1;
    if (!(lod > lod_min)) lod = lod_min;
    const int k = out->count++;
    for (int c = 0; c < 3; c++) out->dir[k * 3 + c] = (float)l[c];
    out->w[k] = (float)w, out->lod[k] = (float)lod;
    /* spread over the output texel, so that a texel holds the lobe's mean
     * over its area, not its value at the centre (coarse levels keep the
     * energy) */
    out->off[2 * k] = (float)(radical_inverse_b((uint32_t)i, 3) - 0.5);
    out->off[2 * k + 1] = (float)(radical_inverse_b((uint32_t)i, 5) - 0.5);
    out->wsum += w;
  }
  if (!out->count) { /* cannot happen for m >= 1 with u < 1; kept safe */
    out->dir[0] = out->dir[1] = 0, out->dir[2] = 1, out->w[0] = 1, out->lod[0] = (float)lod_min;
    out->off[0] = out->off[1] = 0;
    out->count = 1, out->wsum = 1;
  }
  return TK_OK;
}

/* One output level: every texel of the six faces from its lobe, each
 * sample around the direction through its own point of the texel, weighted
 * by the solid angle there (4 / |p|^3 on a face at distance 1). */
static void level_run(const tk_ctx *ctx, const tk_texture *tex, const tk_sampler *smp, const lobe *lb,
                      tk_mip_chain *out, int k) {
  const int32_t n = out[0].levels[k].width;
#pragma omp parallel for schedule(dynamic, 1) num_threads(tk__env_threads(ctx, 6 * (int64_t)n * n * lb->count))
  for (int64_t r = 0; r < 6 * (int64_t)n; r++) {
    const int f = (int)(r / n);
    const int32_t j = (int32_t)(r % n);
    float *row = (float *)tk_image_row(&out[f].levels[k], j);
    for (int32_t i = 0; i < n; i++) {
      float acc[4] = {0, 0, 0, 0}, wsum = 0;
      for (int s = 0; s < lb->count; s++) {
        float d[3];
        tk_cube_face_dir(f, (i + 0.5f + lb->off[2 * s]) / n, (j + 0.5f + lb->off[2 * s + 1]) / n, d);
        const float len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2], len = sqrtf(len2);
        const float z[3] = {d[0] / len, d[1] / len, d[2] / len};
        /* a frame around z (Duff et al., "Building an orthonormal basis, revisited") */
        const float sg = z[2] >= 0 ? 1.0f : -1.0f, a = -1.0f / (sg + z[2]), b = z[0] * z[1] * a;
        const float tx[3] = {1 + sg * z[0] * z[0] * a, sg * b, -sg * z[0]};
        const float ty[3] = {b, sg + z[1] * z[1] * a, -z[1]};
        const float *l = lb->dir + s * 3;
        const float w[3] = {l[0] * tx[0] + l[1] * ty[0] + l[2] * z[0], l[0] * tx[1] + l[1] * ty[1] + l[2] * z[1],
                            l[0] * tx[2] + l[1] * ty[2] + l[2] * z[2]};
        const float wt = lb->w[s] / (len2 * len);
        float v[4];
        tk_texture_sample_cube(tex, smp, w, lb->lod[s], v);
        const float q = wt / v[3];
        for (int c = 0; c < 3; c++) acc[c] += q * v[c];
        wsum += wt;
      }
      for (int c = 0; c < 3; c++) row[(size_t)i * 3 + c] = acc[c] / wsum;
    }
  }
}

static void chains_free(const tk_ctx *ctx, tk_mip_chain *c, int count) {
  for (int f = 0; f < count; f++) tk_mip_chain_free(ctx, &c[f]);
}

tk_status tk_env_prefilter(const tk_ctx *ctx, const tk_env *src, const tk_env_prefilter_opts *opts_in,
                           tk_mip_chain *out) {
  if (!out) return TK_ERR_INVALID_ARG;
  memset(out, 0, 6 * sizeof *out);
  tk_env_prefilter_opts o;
  tk__opts_take(&o, sizeof o, opts_in, sizeof o);
  int32_t n;
  tk_status st = tk__env_check(ctx, "env prefilter", src, &n);
  if (st) return st;
  if (o.face_size < 0 || o.face_size > 16384)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "env prefilter: opts.face_size %d is not in 0..16384", (int)o.face_size);
  if (o.source_size < 0 || o.source_size > 16384)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "env prefilter: opts.source_size %d is not in 0..16384",
                    (int)o.source_size);
  if ((unsigned)o.lobe >= TK_ENV_LOBE_COUNT)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "env prefilter: opts.lobe %d is not a lobe", (int)o.lobe);
  if (o.samples < 0 || o.samples > 65536)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "env prefilter: opts.samples %d is not in 0..65536", (int)o.samples);
  const int32_t def = tk_env_default_size(src->layout, &src->faces[0], TK_ENV_FACES);
  const int32_t size = o.face_size ? o.face_size : def, ssize = o.source_size ? o.source_size : def;
  const int32_t all = tk_mip_level_count(size, size, 1);
  if (o.levels < 0 || o.levels > all)
    return tk__fail(ctx, TK_ERR_INVALID_ARG, "env prefilter: opts.levels %d is not in 0..%d for faces of %d",
                    (int)o.levels, (int)all, (int)size);
  const int levels = o.levels ? o.levels : all;
  for (int k = 0; k < levels; k++) {
    if (o.roughness && !(o.roughness[k] >= 0 && o.roughness[k] <= 1))
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "env prefilter: opts.roughness[%d] %g is not in [0, 1]", k,
                      (double)o.roughness[k]);
    if (o.exponent && !(o.exponent[k] >= 0))
      return tk__fail(ctx, TK_ERR_INVALID_ARG, "env prefilter: opts.exponent[%d] %g is not >= 0", k,
                      (double)o.exponent[k]);
  }
  const int m = o.samples ? o.samples : 256;

  /* the source: six GL faces of ssize, their box chains, one seamless cube */
  tk_env_convert_opts co;
  tk_env_convert_opts_init(&co);
  co.face_size = ssize;
  tk_env cube;
  if ((st = tk_env_convert(ctx, src, TK_ENV_FACES, &co, &cube))) return st;
  tk_mip_chain sch[6];
  memset(sch, 0, sizeof sch);
  /* each texel as (R w, G w, B w, w), w its solid angle (relative to the
   * mean): the box levels then hold solid-angle-weighted means, and a
   * sample is (RGB w) / w. A face's plain box mean would count its corner
   * texels, a fifth of the centre's solid angle, as much as the centre. */
  for (int f = 0; f < 6 && !st; f++) {
    tk_image wf;
    if ((st = tk_image_alloc(ctx, ssize, ssize, 4, TK_FORMAT_F32, &wf))) break;
    wf.colorspace = TK_COLOR_DATA, wf.alpha = TK_ALPHA_NONE;
    const int cn = cube.faces[f].channels;
    for (int32_t j = 0; j < ssize; j++) {
      const float *in = (const float *)tk_image_row(&cube.faces[f], j);
      float *o4 = (float *)tk_image_row(&wf, j);
      for (int32_t i = 0; i < ssize; i++) {
        const float w = (float)(tk_env_texel_solid_angle(TK_ENV_FACES, f, ssize, i, j) * 6.0 * ssize * ssize /
                                (4 * M_PI));
        const float *p = in + (size_t)i * cn;
        for (int c = 0; c < 3; c++) o4[4 * i + c] = (cn < 3 ? p[0] : p[c]) * w;
        o4[4 * i + 3] = w;
      }
    }
    tk_mip_opts mo;
    tk_mip_opts_init(&mo);
    mo.data = 1;
    st = tk_mip_build(ctx, &wf, &mo, &sch[f]);
    tk_image_free(ctx, &wf);
  }
  tk_env_free(ctx, &cube);
  tk_texture tex;
  memset(&tex, 0, sizeof tex);
  if (!st) {
    const tk_mip_chain *faces[6] = {&sch[0], &sch[1], &sch[2], &sch[3], &sch[4], &sch[5]};
    tk_texture_opts to;
    tk_texture_opts_init(&to);
    to.borrow = 1;
    st = tk_texture_cube_from_chains(ctx, faces, &to, &tex);
  }
  tk_sampler smp;
  memset(&smp, 0, sizeof smp);
  smp.min_filter = TK_SAMPLE_LINEAR_MIPMAP_LINEAR, smp.mag_filter = TK_SAMPLE_LINEAR;

  for (int f = 0; f < 6 && !st; f++) {
    out[f].num_levels = 0;
    for (int k = 0; k < levels && !st; k++) {
      const int32_t nk = size >> k > 1 ? size >> k : 1;
      st = tk_image_alloc(ctx, nk, nk, 3, TK_FORMAT_F32, &out[f].levels[k]);
      out[f].levels[k].colorspace =
          src->faces[0].colorspace == TK_COLOR_UNKNOWN ? TK_COLOR_LINEAR : src->faces[0].colorspace;
      out[f].levels[k].alpha = TK_ALPHA_NONE;
      if (!st) out[f].num_levels = k + 1;
    }
  }
  const double texel_sr = 4 * M_PI / (6.0 * ssize * ssize);
  for (int k = 0; k < levels && !st; k++) {
    const int32_t nk = out[0].levels[k].width;
    const double r = o.roughness ? o.roughness[k] : levels > 1 ? (double)k / (levels - 1) : 0;
    const double alpha = r * r;
    double e = -1;
    if (o.lobe == TK_ENV_LOBE_PHONG)
      e = o.exponent ? o.exponent[k] : alpha > 0 ? fmax(0, 1 / (2 * alpha * alpha) - 0.5) : INFINITY;
    const double lod_min = fmax(0, log2((double)ssize / nk));
    /* narrow lobes need fewer samples (each reads a mip level as wide as
     * its share of the lobe): 4 r^2 m of them (the lobe's solid angle grows
     * as alpha = r^2), at least 8, at most m; r the roughness whose GGX lobe
     * is as wide as the Phong lobe */
    const double rw = o.lobe == TK_ENV_LOBE_PHONG ? (isinf(e) ? 0 : pow(1 / (2 * (e + 0.5)), 0.25)) : r;
    int mk = (int)ceil(4 * rw * rw * m);
    mk = mk < 8 ? 8 : mk > m ? m : mk;
    if (m < 8) mk = m;
    lobe lb;
    if ((st = lobe_make(ctx, o.lobe, alpha, e, mk, lod_min, texel_sr, &lb))) break;
    level_run(ctx, &tex, &smp, &lb, out, k);
    tk_free(ctx, lb.dir);
    st = tk__progress(ctx, (k + 1.0) / levels);
  }
  tk_texture_free(ctx, &tex);
  chains_free(ctx, sch, 6);
  if (st) chains_free(ctx, out, 6);
  return st;
}
