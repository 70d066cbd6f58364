// The environment layouts against OpenEXR's own envmap functions
// (ImfEnvmap.h, the C++ library): the lat-long and the cube map, each as a
// function of the position on the map. OpenEXR puts the first and last
// texel centres on the map's edges, texkit half a texel inside (env.h): as
// functions of the normalised position they must be the same.
#include <ImfEnvmap.h>

#include <cmath>
#include <cstdio>

extern "C" {
#include "texkit/env.h"
}

static int failures = 0;

static double angle(const double a[3], const double b[3]) {
  const double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2], cz = a[0] * b[1] - a[1] * b[0];
  return std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}

int main() {
  namespace E = OPENEXR_IMF_NAMESPACE;
  const int W = 512, H = 256, N = 64;
  const IMATH_NAMESPACE::Box2i ll(IMATH_NAMESPACE::V2i(0, 0), IMATH_NAMESPACE::V2i(W - 1, H - 1));
  const IMATH_NAMESPACE::Box2i cube(IMATH_NAMESPACE::V2i(0, 0), IMATH_NAMESPACE::V2i(N - 1, 6 * N - 1));
  double worst_ll = 0, worst_cube = 0, worst_back = 0;
  unsigned r = 7;
  auto rnd = [&r]() { r = r * 1664525u + 1013904223u; return (r >> 8) / 16777216.0; };
  for (int k = 0; k < 20000; k++) {
    // lat-long: OpenEXR's direction at a pixel position, ours at the same
    // normalised position
    const float px = (float)(rnd() * (W - 1)), py = (float)(rnd() * (H - 1));
    const IMATH_NAMESPACE::V3f de = E::LatLongMap::direction(ll, IMATH_NAMESPACE::V2f(px, py));
    const double e[3] = {de.x, de.y, de.z};
    double t[3];
    tk_env_to_dir(TK_ENV_LATLONG, 0, px / (W - 1.0), py / (H - 1.0), t);
    worst_ll = std::fmax(worst_ll, angle(e, t));
    // and back: OpenEXR's pixel position of a direction, ours
    const IMATH_NAMESPACE::V2f pe = E::LatLongMap::pixelPosition(ll, de);
    int f;
    double s, tt;
    tk_env_from_dir(TK_ENV_LATLONG, e, &f, &s, &tt);
    if (std::fabs(pe.y - py) < 0.5 * (H - 1) - 1) // not across the poles' singularity
      worst_back = std::fmax(worst_back, std::fmax(std::fabs(s * (W - 1) - pe.x), std::fabs(tt * (H - 1) - pe.y)));
    // the cube: a position in a face (OpenEXR's positionInFace), its
    // direction, and where the face's picture holds it
    const int face = (int)(rnd() * 6) % 6;
    const IMATH_NAMESPACE::V2f pif((float)(rnd() * (N - 1)), (float)(rnd() * (N - 1)));
    const IMATH_NAMESPACE::V3f dc = E::CubeMap::direction((E::CubeMapFace)face, cube, pif);
    const IMATH_NAMESPACE::V2f pp = E::CubeMap::pixelPosition((E::CubeMapFace)face, cube, pif);
    const double ec[3] = {dc.x, dc.y, dc.z};
    double tc[3];
    tk_env_to_dir(TK_ENV_CUBE, face, pp.x / (N - 1.0), (pp.y - face * N) / (N - 1.0), tc);
    worst_cube = std::fmax(worst_cube, angle(ec, tc));
    E::CubeMapFace fe;
    IMATH_NAMESPACE::V2f pife;
    E::CubeMap::faceAndPixelPosition(dc, cube, fe, pife);
    tk_env_from_dir(TK_ENV_CUBE, ec, &f, &s, &tt);
    if (f != (int)fe) failures++;
  }
  std::printf("lat-long %.2e rad, back %.2e pixels; cube %.2e rad\n", worst_ll, worst_back, worst_cube);
  if (worst_ll > 1e-5 || worst_cube > 1e-5 || worst_back > 1e-2) failures++;
  std::printf("envmap_openexr: %d failures\n", failures);
  return failures ? 1 : 0;
}
