#!/usr/bin/env python3
"""Writes the bad inputs of the harness into a folder, from good files the
harness made with the tools. usage: make_inputs.py DIR GOOD.png GOOD.jpg
GOOD.exr GOOD.dds ODD_DIR (valid but odd inputs go to ODD_DIR). Large ones are never stored in the repository: they are
made here, in the build's tmp folder."""
import os, struct, sys, zlib

out, png, jpg, exr, dds = sys.argv[1:6]
os.makedirs(out, exist_ok=True)


def write(name, data):
    with open(os.path.join(out, name), "wb") as f:
        f.write(data)


def read(path):
    with open(path, "rb") as f:
        return f.read()


good = {"png": read(png), "jpg": read(jpg), "exr": read(exr), "dds": read(dds)}

# empty files, and files cut short (several cut points, down to bare headers)
cuts = {"png": [8, 33, 60, 0.5, -12], "jpg": [2, 100, 600, 0.25, 0.5, 0.9],
        "exr": [4, 100, 0.5, -1], "dds": [60, 128, 129, 0.5, -1]}
for ext, data in good.items():
    write("empty." + ext, b"")
    for c in cuts[ext]:
        if isinstance(c, float):
            n, label = int(len(data) * c), "%dpct" % round(c * 100)
        else:
            n, label = (c, "%dbytes" % c) if c >= 0 else (len(data) + c, "end%d" % c)
        write("cut_%s.%s" % (label, ext), data[:n])

# the wrong magic: text, and another format's bytes under a name
write("text.png", b"this is not an image\n" * 20)
write("text.jpg", b"\xff\xd8 not quite a JPEG" * 10)
write("png_bytes.exr", good["png"][:200])
write("zeros.dds", b"\0" * 4096)


def png_chunk(kind, body):
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))


# huge claimed sizes in small files: over --max-pixels (2^28) or the side limit
def png_claiming(w, h):
    ihdr = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    idat = zlib.compress(b"\0" * 64)
    return b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", ihdr) + png_chunk(b"IDAT", idat) + png_chunk(b"IEND", b"")


write("huge30000.png", png_claiming(30000, 30000))
write("huge100000.png", png_claiming(100000, 100000))

j = bytearray(good["jpg"])
for i in range(len(j) - 9):
    if j[i] == 0xFF and j[i + 1] in (0xC0, 0xC1, 0xC2):  # start of frame: height, width
        struct.pack_into(">HH", j, i + 5, 30000, 30000)
        break
write("huge30000.jpg", bytes(j[:4096]))

e = bytearray(good["exr"])
for name in (b"dataWindow\0box2i\0", b"displayWindow\0box2i\0"):
    at = e.find(name)
    if at >= 0:
        struct.pack_into("<iiii", e, at + len(name) + 4, 0, 0, 29999, 29999)
write("huge30000.exr", bytes(e))

d = bytearray(good["dds"][:4096])
struct.pack_into("<II", d, 12, 60000, 60000)  # height, width
write("huge60000.dds", bytes(d))


# a valid EXR whose R channel is all NaN (and G +Inf): read, the values fixed
# or kept as the tool says, never a crash (uncompressed scanlines, by hand)
def exr_attr(name, kind, body):
    return name + b"\0" + kind + b"\0" + struct.pack("<i", len(body)) + body


w = h = 16
chans = b"".join(c + b"\0" + struct.pack("<iBBBBii", 2, 0, 0, 0, 0, 1, 1) for c in (b"B", b"G", b"R")) + b"\0"
header = (b"\x76\x2f\x31\x01" + struct.pack("<i", 2) + exr_attr(b"channels", b"chlist", chans)
          + exr_attr(b"compression", b"compression", b"\0")
          + exr_attr(b"dataWindow", b"box2i", struct.pack("<iiii", 0, 0, w - 1, h - 1))
          + exr_attr(b"displayWindow", b"box2i", struct.pack("<iiii", 0, 0, w - 1, h - 1))
          + exr_attr(b"lineOrder", b"lineOrder", b"\0")
          + exr_attr(b"pixelAspectRatio", b"float", struct.pack("<f", 1))
          + exr_attr(b"screenWindowCenter", b"v2f", struct.pack("<ff", 0, 0))
          + exr_attr(b"screenWindowWidth", b"float", struct.pack("<f", 1)) + b"\0")
row = struct.pack("<%df" % w, *[0.5] * w) + struct.pack("<%df" % w, *[float("inf")] * w) \
    + struct.pack("<%df" % w, *[float("nan")] * w)
first = len(header) + 8 * h
blocks = b"".join(struct.pack("<ii", y, len(row)) + row for y in range(h))
offsets = b"".join(struct.pack("<Q", first + y * (8 + len(row))) for y in range(h))
os.makedirs(sys.argv[6], exist_ok=True)
with open(os.path.join(sys.argv[6], "nan.exr"), "wb") as f:
    f.write(header + offsets + blocks)
