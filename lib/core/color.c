/* The sRGB curve, binary16, and colour-primaries matrices. */
#include "texkit/image.h"

#include <math.h>
#include <string.h>

float tk_srgb_to_linear(float c) {
  double a = fabs((double)c);
  double l = a <= 0.04045 ? a / 12.92 : pow((a + 0.055) / 1.055, 2.4);
  return (float)(c < 0 ? -l : l);
}

float tk_linear_to_srgb(float l) {
  double a = fabs((double)l);
  double c = a <= 0.0031308 ? a * 12.92 : 1.055 * pow(a, 1.0 / 2.4) - 0.055;
  return (float)(l < 0 ? -c : c);
}

float tk_half_to_float(uint16_t h) {
  uint32_t sign = (uint32_t)(h & 0x8000u) << 16;
  uint32_t exp = (h >> 10) & 0x1fu;
  uint32_t man = h & 0x3ffu;
  uint32_t bits;
  if (exp == 0x1f) { /* Inf, NaN (payload kept, quiet bit set) */
    bits = sign | 0x7f800000u | (man << 13) | (man ? 0x400000u : 0);
  } else if (exp == 0) {
    if (man == 0) {
      bits = sign;
    } else { /* subnormal: value is man * 2^-24, exact in float */
      float f = (float)man * 0x1p-24f;
      memcpy(&bits, &f, 4);
      bits |= sign;
    }
  } else {
    bits = sign | ((exp + 112u) << 23) | (man << 13);
  }
  float f;
  memcpy(&f, &bits, 4);
  return f;
}

uint16_t tk_float_to_half(float f) {
  uint32_t bits;
  memcpy(&bits, &f, 4);
  uint16_t sign = (uint16_t)((bits >> 16) & 0x8000u);
  uint32_t abs = bits & 0x7fffffffu;
  if (abs >= 0x7f800000u) /* Inf or NaN */
    return sign | 0x7c00u | (abs > 0x7f800000u ? (uint16_t)(0x200u | ((abs >> 13) & 0x3ffu)) : 0);
  if (abs >= 0x477ff000u) /* rounds to >= 65520: overflow to Inf */
    return sign | 0x7c00u;
  if (abs < 0x38800000u) { /* below 2^-14: subnormal half or zero */
    /* value * 2^24 rounded to nearest even gives the subnormal mantissa */
    float a;
    memcpy(&a, &abs, 4);
    float scaled = a * 0x1p24f; /* exact: power-of-two scale */
    uint32_t m = (uint32_t)scaled;
    float frac = scaled - (float)m;
    if (frac > 0.5f || (frac == 0.5f && (m & 1u))) m++;
    return sign | (uint16_t)m; /* m == 0x400 becomes the smallest normal */
  }
  /* normal: rebias the exponent and round the 13 dropped mantissa bits */
  uint32_t h = ((abs - 0x38000000u) >> 13);
  uint32_t rest = abs & 0x1fffu;
  if (rest > 0x1000u || (rest == 0x1000u && (h & 1u))) h++;
  return sign | (uint16_t)h;
}

/* xy chromaticities: red, green, blue, white. */
static const double rec709_xy[8] = {0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290};
static const double ap1_xy[8] = {0.713, 0.293, 0.165, 0.830, 0.128, 0.044, 0.32168, 0.33767};

static void mat_mul(const double a[9], const double b[9], double out[9]) {
  double r[9];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      r[i * 3 + j] = a[i * 3] * b[j] + a[i * 3 + 1] * b[3 + j] + a[i * 3 + 2] * b[6 + j];
  memcpy(out, r, sizeof r);
}

static void mat_inv(const double m[9], double out[9]) {
  double c[9] = {
      m[4] * m[8] - m[5] * m[7], m[2] * m[7] - m[1] * m[8], m[1] * m[5] - m[2] * m[4],
      m[5] * m[6] - m[3] * m[8], m[0] * m[8] - m[2] * m[6], m[2] * m[3] - m[0] * m[5],
      m[3] * m[7] - m[4] * m[6], m[1] * m[6] - m[0] * m[7], m[0] * m[4] - m[1] * m[3]};
  double det = m[0] * c[0] + m[1] * c[3] + m[2] * c[6];
  for (int i = 0; i < 9; i++) out[i] = c[i] / det;
}

static void mat_vec(const double m[9], const double v[3], double out[3]) {
  for (int i = 0; i < 3; i++) out[i] = m[i * 3] * v[0] + m[i * 3 + 1] * v[1] + m[i * 3 + 2] * v[2];
}

/* RGB -> XYZ for the primaries, and the white point's XYZ. */
static void rgb_to_xyz(const double xy[8], double m[9], double white[3]) {
  double p[9], inv[9], s[3];
  for (int i = 0; i < 3; i++) { /* columns are the primaries' XYZ with Y=1 */
    double x = xy[2 * i], y = xy[2 * i + 1];
    p[i] = x / y;
    p[3 + i] = 1.0;
    p[6 + i] = (1.0 - x - y) / y;
  }
  white[0] = xy[6] / xy[7];
  white[1] = 1.0;
  white[2] = (1.0 - xy[6] - xy[7]) / xy[7];
  mat_inv(p, inv);
  mat_vec(inv, white, s);
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++) m[r * 3 + c] = p[r * 3 + c] * s[c];
}

tk_status tk_color_matrix(tk_colorspace from, tk_colorspace to, double m[9]) {
  static const double bradford[9] = {0.8951, 0.2664, -0.1614, -0.7502, 1.7135,
                                     0.0367, 0.0389, -0.0685, 1.0296};
  if (!m) return TK_ERR_INVALID_ARG;
  if ((from != TK_COLOR_LINEAR && from != TK_COLOR_ACESCG) ||
      (to != TK_COLOR_LINEAR && to != TK_COLOR_ACESCG))
    return TK_ERR_UNSUPPORTED;
  double src[9], dst[9], dst_inv[9], ws[3], wd[3];
  rgb_to_xyz(from == TK_COLOR_LINEAR ? rec709_xy : ap1_xy, src, ws);
  rgb_to_xyz(to == TK_COLOR_LINEAR ? rec709_xy : ap1_xy, dst, wd);
  /* Bradford adaptation from the source white to the destination white */
  double b_inv[9], cs[3], cd[3], scale[9] = {0}, adapt[9];
  mat_inv(bradford, b_inv);
  mat_vec(bradford, ws, cs);
  mat_vec(bradford, wd, cd);
  for (int i = 0; i < 3; i++) scale[i * 4] = cd[i] / cs[i];
  mat_mul(scale, bradford, adapt);
  mat_mul(b_inv, adapt, adapt);
  mat_inv(dst, dst_inv);
  mat_mul(adapt, src, m);
  mat_mul(dst_inv, m, m);
  return TK_OK;
}
