#!/usr/bin/env python3
"""Direction-coded environment maps for the envbake tests.
  envdirs.py hdr WIDTH OUT.hdr   a lat-long (height WIDTH / 2) as a Radiance
      .hdr whose every texel holds (d + 1) / 2 for its direction d as
      OpenEXR's envmap lays a lat-long out (+Z at the centre column, +X a
      quarter to the left, +Y at the top), for tools such as cmgen
  envdirs.py angle A B           the largest angle between the directions two
      direction-coded pictures hold texel for texel, each given as the text
      of `oiiotool --dumpdata`, in units of 2 / width radians (a cube face's
      texel at its centre)"""
import math
import sys


def rgbe(r, g, b):
    v = max(r, g, b)
    if v < 1e-32:
        return bytes([0, 0, 0, 0])
    m, e = math.frexp(v)
    k = m * 256.0 / v
    return bytes([int(r * k), int(g * k), int(b * k), e + 128])


def directions(path):
    dirs, width = {}, 0
    for line in open(path):
        if "Pixel (" not in line:
            continue
        at, values = line.split("Pixel (")[1].split("):")
        x, y = (int(v) for v in at.split(","))
        width = max(width, x + 1)
        d = [2 * float(v) - 1 for v in values.split()[:3]]
        n = math.sqrt(sum(c * c for c in d)) or 1
        dirs[(x, y)] = [c / n for c in d]
    return dirs, width


def angle():
    a, width = directions(sys.argv[2])
    b, _ = directions(sys.argv[3])
    worst = 0
    for k, u in a.items():
        v = b[k]
        dot = max(-1.0, min(1.0, sum(p * q for p, q in zip(u, v))))
        worst = max(worst, math.acos(dot))
    print("%.3f" % (worst / (2.0 / width)))


def hdr():
    w = int(sys.argv[2])
    h = w // 2
    out = bytearray(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y %d +X %d\n" % (h, w))
    for j in range(h):
        lat = (0.5 - (j + 0.5) / h) * math.pi
        for i in range(w):
            lon = (0.5 - (i + 0.5) / w) * 2 * math.pi
            d = (math.sin(lon) * math.cos(lat), math.sin(lat), math.cos(lon) * math.cos(lat))
            out += rgbe(*[(c + 1) / 2 for c in d])
    with open(sys.argv[3], "wb") as f:
        f.write(out)


if sys.argv[1] == "hdr":
    hdr()
else:
    angle()
