/* DDS input checks: the sizes a DDS header claims, against the file's size,
 * before OpenImageIO (which reads DDS) decodes it. OpenImageIO 2.4 reads a
 * truncated DDS as black blocks without a word; this makes it an error. */
#define _POSIX_C_SOURCE 200809L
#include "internal_io.h"
#include "texkit/mip.h"

#include <errno.h>
#include <fcntl.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static uint32_t le32(const uint8_t *p) {
  return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* Bytes of a 4x4 block (compressed) or bits of a pixel (not), from the
 * DX10 header's DXGI format; 0 when not one we know (then no check). */
static int dxgi_size(uint32_t f, int *block) {
  *block = 1;
  if ((f >= 70 && f <= 72) || (f >= 79 && f <= 81)) return 8;                          /* BC1, BC4 */
  if ((f >= 73 && f <= 78) || (f >= 82 && f <= 84) || (f >= 94 && f <= 99)) return 16; /* BC2 3 5 6 7 */
  *block = 0;
  if (f >= 1 && f <= 4) return 128;                           /* R32G32B32A32 */
  if (f >= 9 && f <= 14) return 64;                           /* R16G16B16A16 */
  if ((f >= 23 && f <= 32) || (f >= 33 && f <= 45) || (f >= 87 && f <= 93)) return 32;
  if (f >= 48 && f <= 59) return 16;                          /* R8G8, R16 */
  if (f >= 60 && f <= 65) return 8;                           /* R8, A8 */
  return 0;
}

tk_status tk__dds_check(const tk_ctx *ctx, const char *path) {
  uint8_t h[148];
  int fd = open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return tk__fail(ctx, TK_ERR_IO, "%s: %s", path, strerror(errno));
  struct stat st;
  ssize_t got = fstat(fd, &st) == 0 ? read(fd, h, sizeof h) : -1;
  close(fd);
  if (got < 0) return tk__fail(ctx, TK_ERR_IO, "%s: %s", path, strerror(errno));
  return tk__dds_check_header(ctx, path, h, (size_t)got, (uint64_t)st.st_size);
}

tk_status tk__dds_check_header(const tk_ctx *ctx, const char *path, const uint8_t *h, size_t got,
                               uint64_t file_size) {
  if (got < 4 || memcmp(h, "DDS ", 4)) return TK_OK; /* not a DDS: not ours to judge */
  if (got < 128 || le32(h + 4) != 124)
    return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: truncated DDS header (%llu bytes)", path,
                    (unsigned long long)file_size);
  const uint32_t height = le32(h + 12), width = le32(h + 16), flags = le32(h + 8);
  const uint32_t depth = (flags & 0x800000) && le32(h + 24) ? le32(h + 24) : 1;
  const uint32_t levels = (flags & 0x20000) && le32(h + 28) ? le32(h + 28) : 1;
  const uint32_t pf_flags = le32(h + 80), caps2 = le32(h + 112);
  size_t header = 128;
  int block = 0, size = 0;
  if (pf_flags & 0x4) { /* a four-character code */
    const uint8_t *cc = h + 84;
    if (!memcmp(cc, "DX10", 4)) {
      if (got < 148) return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: truncated DDS header", path);
      header = 148;
      size = dxgi_size(le32(h + 128), &block);
    } else if (!memcmp(cc, "DXT1", 4) || !memcmp(cc, "ATI1", 4) || !memcmp(cc, "BC4U", 4) ||
               !memcmp(cc, "BC4S", 4)) {
      block = 1, size = 8;
    } else if (!memcmp(cc, "DXT2", 4) || !memcmp(cc, "DXT3", 4) || !memcmp(cc, "DXT4", 4) ||
               !memcmp(cc, "DXT5", 4) || !memcmp(cc, "ATI2", 4) || !memcmp(cc, "BC5U", 4) ||
               !memcmp(cc, "BC5S", 4)) {
      block = 1, size = 16;
    }
  } else {
    size = (int)le32(h + 88); /* bits a pixel */
    if (size <= 0 || size > 128 || size % 8) size = 0;
  }
  if (!width || !height) return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: DDS of size %ux%u", path, width, height);
  if (!size) return TK_OK; /* a layout we do not know: OpenImageIO judges it */
  /* each level of each face (a cube map has six), as the header claims */
  const int faces = (caps2 & 0x200) ? 6 : 1;
  uint64_t need = 0;
  uint64_t w = width, hh = height, d = depth;
  int overflow = 0;
  for (uint32_t k = 0; k < levels && k < 32 && !overflow; k++) {
    uint64_t bytes = block ? tk__mul_u64((w + 3) / 4, (hh + 3) / 4, &overflow)
                           : tk__mul_u64(w, hh, &overflow);
    bytes = tk__mul_u64(tk__mul_u64(bytes, (uint64_t)(block ? size : size / 8), &overflow), d, &overflow);
    need += bytes;
    overflow |= need < bytes;
    w = w > 1 ? w / 2 : 1, hh = hh > 1 ? hh / 2 : 1, d = d > 1 ? d / 2 : 1;
  }
  need = tk__mul_u64(need, (uint64_t)faces, &overflow);
  overflow |= need > UINT64_MAX - header;
  need += header;
  if (overflow)
    return tk__fail(ctx, TK_ERR_BAD_FILE, "%s: its DDS header (%ux%u, %u levels) claims more bytes than a file holds",
                    path, width, height, levels);
  if (file_size < need)
    return tk__corrupt(ctx, "%s: truncated: %llu bytes, where its header (%ux%u, %u levels) needs %llu", path,
                       (unsigned long long)file_size, width, height, levels, (unsigned long long)need);
  return TK_OK;
}

int tk__dds_read_dx10(const tk_ctx *ctx, const char *path, tk_mip_chain *out, tk_status *st) {
  uint8_t h[148];
  int fd = open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return 0; /* the usual path says why */
  const ssize_t got = read(fd, h, sizeof h);
  close(fd);
  if (got < 148 || memcmp(h, "DDS ", 4) || le32(h + 4) != 124 || !(le32(h + 80) & 0x4) || memcmp(h + 84, "DX10", 4))
    return 0;
  const uint32_t fmt = le32(h + 128), dim = le32(h + 132), misc = le32(h + 136), array = le32(h + 140);
  if ((fmt != 28 && fmt != 29) || dim != 3 || (misc & 0x4) || array > 1) return 0;
  if ((*st = tk__dds_check(ctx, path))) return 1; /* the sizes against the file's */
  const uint32_t height = le32(h + 12), width = le32(h + 16), flags = le32(h + 8);
  const uint32_t mips = (flags & 0x20000) && le32(h + 28) ? le32(h + 28) : 1;
  const uint32_t alpha_mode = le32(h + 144) & 7; /* 1 straight, 2 premultiplied, 3 opaque */
  char *data = NULL;
  size_t size = 0;
  if ((*st = tk__read_file(ctx, path, &data, &size))) return 1;
  size_t at = 148;
  int32_t w = (int32_t)width, hh = (int32_t)height;
  const int32_t n = (int32_t)(mips < TK_MAX_LEVELS ? mips : TK_MAX_LEVELS);
  for (int32_t k = 0; k < n && !*st; k++) {
    tk_image *l = &out->levels[k];
    if ((*st = tk_image_alloc(ctx, w, hh, 4, TK_FORMAT_U8, l))) break;
    out->num_levels = k + 1;
    l->colorspace = fmt == 29 ? TK_COLOR_SRGB : TK_COLOR_UNKNOWN;
    l->alpha = alpha_mode == 2 ? TK_ALPHA_PREMULTIPLIED : TK_ALPHA_STRAIGHT;
    const size_t row = (size_t)w * 4;
    if (size - at < row * (size_t)hh) { /* short (a --lenient read): what is missing stays 0 */
      *st = tk__corrupt(ctx, "%s: truncated DDS level %d", path, k);
      if (*st) break;
    }
    for (int32_t y = 0; y < hh && size - at >= row; y++, at += row) memcpy(tk_image_row(l, y), data + at, row);
    w = w > 1 ? w / 2 : 1, hh = hh > 1 ? hh / 2 : 1;
  }
  tk_free(ctx, data);
  if (*st) { /* every level is this reader's own (not tk_mip_chain_free: the DDS fuzz target has no lib/mip) */
    for (int32_t k = 0; k < out->num_levels; k++) tk_image_free(ctx, &out->levels[k]);
    memset(out, 0, sizeof *out);
  }
  return 1;
}
