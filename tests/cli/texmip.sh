#!/usr/bin/env bash
# texmip run as a user runs it. usage: texmip.sh TEXMIP DATA_DIR TMP
# Checks what OpenImageIO's own iinfo says of the files, when it is there.
set -u
tool=$1 data=$2 tmp=$3/cli-texmip.$$
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/lib.sh"

expect 0 -- "$tool" --help; has "$out" "usage: texmip"; has "$out" "--alpha-coverage"
expect 0 -- "$tool" -V; has "$out" "texmip (texkit)"
# OpenMP's idle threads sleep: the tool restarts itself once with
# OMP_WAIT_POLICY=passive (libgomp shows its settings at each start), and
# leaves a policy the user set alone
starts=$(env -u OMP_WAIT_POLICY OMP_DISPLAY_ENV=true "$tool" -V 2>&1 | grep -c "OPENMP DISPLAY ENVIRONMENT BEGIN")
if [ "$starts" -gt 0 ]; then
  shown=$(env -u OMP_WAIT_POLICY OMP_DISPLAY_ENV=true "$tool" -V 2>&1 | grep "OMP_WAIT_POLICY" | tail -1)
  [ "$starts" -eq 2 ] && case "$shown" in *PASSIVE*) true ;; *) false ;; esac && ok || fail "passive restart: $starts starts, $shown"
  shown=$(OMP_WAIT_POLICY=active OMP_DISPLAY_ENV=true "$tool" -V 2>&1 | grep "OMP_WAIT_POLICY")
  case "$shown" in *ACTIVE*) ok ;; *) fail "the user's OMP_WAIT_POLICY was overridden: $shown" ;; esac
fi
expect 2 -- "$tool";                             has "$err" "no input"
expect 2 -- "$tool" --filter gauss a.png -o b.tx; has "$err" "--filter wants"
expect 2 -- "$tool" --wrap tile a.png -o b.tx;    has "$err" "--wrap wants"
expect 2 -- "$tool" --alpha-coverage 2 a.png -o b.tx; has "$err" "between 0 and 1"
expect 2 -- "$tool" --separate a.png -o b.tx;     has "$err" "--separate goes with --out-dir"
expect 2 -- "$tool" --compression zip:13 a.png -o b.tx; has "$err" "from 1 to 12"
expect 2 -- "$tool" --compression lzw a.png -o b.tx; has "$err" "--compression wants"

# a mip-mapped .tx that OpenImageIO reads as one texture, with every level
expect 0 -- "$tool" --wrap repeat "$data/checker.png" -o "$tmp/checker.tx"
has "$out" "8 levels"
if command -v iinfo >/dev/null; then
  info=$(iinfo -v "$tmp/checker.tx")
  has "$info" "MIP-map levels: 128x128 64x64 32x32 16x16 8x8 4x4 2x2 1x1"
  has "$info" 'wrapmodes: "periodic,periodic"'
  has "$info" 'textureformat: "Plain Texture"'
  has "$info" "tile size: 64 x 64"
  # an odd-sized, alpha EXR
  expect 0 -- "$tool" --filter lanczos3 "$data/cutout.png" -o "$tmp/cutout.exr"
  info=$(iinfo -v "$tmp/cutout.exr")
  has "$info" "MIP-map levels: 96x96 48x48 24x24 12x12 6x6 3x3 1x1"
  has "$info" "half openexr"
  expect 0 -- "$tool" "$data/cutout.png" -o "$tmp/cutout.dds"
  # the storage asked for is the storage written: half .tx files are half
  expect 0 -- "$tool" --format f16 "$data/checker.png" -o "$tmp/half.tx"; has "$out" "f16"
  has "$(iinfo -v "$tmp/half.tx")" "half tiff"
  has "$(iinfo -v "$tmp/cutout.dds")" "MIP-map levels: 96x96 48x48 24x24 12x12 6x6 3x3 1x1"
fi
# maketx's options under maketx's names: detections acted on (a constant
# 512x512 RGBA becomes 64x64 RGB, as maketx writes it; grey RGB one channel),
# -d, --nomipmap, --tile W H, --nchannels, --wrap periodic, --checknan
if command -v oiiotool >/dev/null && command -v iinfo >/dev/null; then
  oiiotool --pattern constant:color=0.2,0.4,0.6,1 512x512 4 -d uint8 -o "$tmp/const.png"
  expect 0 -- "$tool" --constant-color-detect --opaque-detect "$tmp/const.png" -o "$tmp/const.tx"
  has "$(iinfo "$tmp/const.tx")" "64 x   64, 3 channel, uint8"
  expect 0 -- "$tool" "$tmp/const.png" -o "$tmp/const4.tx"; has "$(iinfo "$tmp/const4.tx")" "512 x  512, 4 channel"
  oiiotool --pattern fill:top=0.1,0.1,0.1:bottom=0.9,0.9,0.9 64x32 3 -d uint8 -o "$tmp/grey3.png"
  expect 0 -- "$tool" --monochrome-detect "$tmp/grey3.png" -o "$tmp/mono.tx"; has "$(iinfo "$tmp/mono.tx")" "1 channel"
  expect 0 -- "$tool" -d half --nomipmap --tile 32 32 --wrap periodic "$data/checker.png" -o "$tmp/mk.tx"
  info=$(iinfo -v "$tmp/mk.tx"); has "$info" "half tiff"; has "$info" "tile size: 32 x 32"; lacks "$info" "MIP-map"
  has "$info" 'wrapmodes: "periodic,periodic"'
  expect 0 -- "$tool" --nchannels 4 "$data/checker.png" -o "$tmp/n4.tx"; has "$(iinfo "$tmp/n4.tx")" "4 channel"
  expect 0 -- "$tool" --runstats "$data/checker.png" -o "$tmp/rs.tx"; has "$out" "s, filter "
  for e in tx exr; do
    expect 0 -- "$tool" --envlatl --no-compute-average "$data/checker.png" -o "$tmp/env.$e"
    info=$(iinfo -v "$tmp/env.$e"); has "$info" 'textureformat: "LatLong Environment"'
    has "$info" 'wrapmodes: "periodic,clamp"'; lacks "$info" "AverageColor"
  done
  has "$(iinfo -v "$tmp/rs.tx")" "oiio:AverageColor"
fi
expect 2 -- "$tool" --tile 32 16 "$data/checker.png" -o "$tmp/t.tx"; has "$err" "square"
expect 2 -- "$tool" -d int8 "$data/checker.png" -o "$tmp/t.tx"; has "$err" "-d wants"
python3 -c "
import struct
open('$tmp/nan.pfm','wb').write(b'PF\n8 8\n-1.0\n'+b''.join(struct.pack('<3f', float('nan') if i==5 else 0.5,0.5,0.5) for i in range(64)))"
expect 1 -- "$tool" --checknan "$tmp/nan.pfm" -o "$tmp/nan.tx"; has "$err" "$tmp/nan.pfm: 1 NaN or infinite values (--checknan)"
[ -e "$tmp/nan.tx" ] && fail "--checknan wrote an output" || ok
# --fixnan box3: R = i/64 in the file's order (PFM rows bottom up), a NaN at
# i = 27, which is texel (3, 4) from the top: the mean of its 8 neighbours is
# 27/64 = 0.421875; none keeps it; --resize makes a 96x96 input 128x128
expect 2 -- "$tool" --fixnan zero "$data/checker.png" -o "$tmp/f.tx"; has "$err" "--fixnan wants"
if command -v oiiotool >/dev/null && command -v iinfo >/dev/null; then
  python3 -c "
import struct
open('$tmp/nan27.pfm','wb').write(b'PF\n8 8\n-1.0\n'+b''.join(struct.pack('<3f', float('nan') if i==27 else i/64,0.5,0.5) for i in range(64)))"
  for e in exr tx; do
    expect 0 -- "$tool" --fixnan box3 --format f32 "$tmp/nan27.pfm" -o "$tmp/box3.$e"
    has "$err" "1 NaN or infinite values set to the mean of their finite 3x3 neighbours"
    has "$(oiiotool "$tmp/box3.$e" --cut 1x1+3+4 --printstats)" "Stats Avg: 0.421875 0.500000 0.500000"
    lacks "$(iinfo --stats "$tmp/box3.$e")" "NanCount: 1"
  done
  expect 0 -- "$tool" --fixnan none --format f32 "$tmp/nan27.pfm" -o "$tmp/none.tx"
  has "$(iinfo --stats "$tmp/none.tx" | head -12)" "NanCount: 1 0 0"
  expect 0 -- "$tool" --resize --filter triangle "$data/cutout.png" -o "$tmp/resize.tx"
  info=$(iinfo -v "$tmp/resize.tx"); has "$info" "MIP-map levels: 128x128 64x64"; has "$info" "size=128x128"
  # --hicomp and --sharpen against maketx's own (OpenImageIO 2.4's box path
  # ignores both, so triangle; maketx keeps the sharpened negatives texmip
  # clamps, so its level 1 is clamped to 0 for the comparison); --mipimage
  if command -v maketx >/dev/null; then
    for m in "--hicomp:1 2 3" "--sharpen 0.5:1"; do
      flags=${m%%:*} lv=${m#*:}
      maketx $flags --filter triangle -d float "$data/sky.exr" -o "$tmp/mk.exr" >/dev/null
      expect 0 -- "$tool" $flags --filter triangle -d float "$data/sky.exr" -o "$tmp/tk.exr"
      for l in $lv; do
        d=$(oiiotool --fail 0.001 --warn 0.001 "$tmp/mk.exr" --selectmip $l --clamp:min=0 "$tmp/tk.exr" --selectmip $l --diff 2>&1)
        has "$d" "PASS"
      done
    done
    d=$(oiiotool --fail 0.001 --warn 0.001 "$tmp/mk.exr" --selectmip 1 --clamp:min=0 "$data/sky.exr" --resize 128x64 --diff 2>&1)
    lacks "$d" "PASS" # the comparison can tell sharpened from plain
  else
    fail "no maketx (openimageio-tools): --hicomp and --sharpen not compared"
  fi
  oiiotool --pattern constant:color=1,0,0 64x64 3 -d uint8 -o "$tmp/red1.png"
  expect 0 -- "$tool" --mipimage "$tmp/red1.png" "$data/checker.png" -o "$tmp/given.tx"
  has "$(oiiotool "$tmp/given.tx" --selectmip 1 --printstats)" "Stats Avg: 1.000000 0.000000 0.000000"
  has "$(oiiotool "$tmp/given.tx" --selectmip 5 --printstats)" "Stats Avg: 1.000000 0.000000 0.000000"
  lacks "$(oiiotool "$tmp/given.tx" --printstats)" "Stats Avg: 255.00 0.00 0.00" # level 0 the input's
  expect 1 -- "$tool" --mipimage "$data/checker.png" "$data/checker.png" -o "$tmp/given2.tx"
  has "$err" "given level 1 is 128x128 with 3 channels; level 1 is 64x64"
  [ -e "$tmp/given2.tx" ] && fail "a --mipimage of the wrong size wrote an output" || ok
  expect 1 -- "$tool" --mipimage "$tmp/red1.png" "$data/checker.png" -o "$tmp/red1.png"; has "$err" "red1.png"
  expect 2 -- "$tool" --sharpen -1 "$data/checker.png" -o "$tmp/s.tx"; has "$err" "--sharpen wants"
  # -u: a --mipimage is an input (newer: made again) and part of the options
  cp "$tmp/red1.png" "$tmp/red2.png"; touch -d "-2 hours" "$tmp/red2.png" # older: only its name differs
  expect 0 -- "$tool" -u --mipimage "$tmp/red1.png" "$data/checker.png" -o "$tmp/given.tx"; has "$out" "up to date"
  expect 0 -- "$tool" -u --mipimage "$tmp/red2.png" "$data/checker.png" -o "$tmp/given.tx"; lacks "$out" "up to date"
  touch -d "+1 hour" "$tmp/red2.png"
  expect 0 -- "$tool" -u --mipimage "$tmp/red2.png" "$data/checker.png" -o "$tmp/given.tx"; lacks "$out" "up to date"
  # --attrib (typed as maketx guesses) and --sattrib (a string); the input's
  # metadata copied as maketx copies it: Wood.jpg's camera EXIF and dates
  wood=${TK_SHARED_DATA:-../shared/data}/photo/Wood.jpg
  [ -f "$wood" ] || fail "no $wood (TK_SHARED_DATA)"
  for e in tx exr; do
    expect 0 -- "$tool" --attrib Artist "Ann Example" --sattrib Copyright 42 --attrib lens 7 "$data/checker.png" -o "$tmp/attr.$e"
    info=$(iinfo -v "$tmp/attr.$e"); has "$info" 'Artist: "Ann Example"'; has "$info" 'Copyright: "42"'
    if [ $e = exr ]; then has "$info" "lens: 7"; lacks "$info" 'lens: "7"'
    else has "$err" "TIFF has no place for the attribute lens"; fi
    if [ -f "$wood" ]; then
      expect 0 -- "$tool" --attrib Artist "Ann Example" "$wood" -o "$tmp/wood.$e"
      info=$(iinfo -v "$tmp/wood.$e")
      has "$info" 'DateTime: "2008:04:19 13:43:16"'; has "$info" "ImageDescription: \"KONICA MINOLTA DIGITAL CAMERA"
      has "$info" 'Model: "DiMAGE Z5"'; has "$info" "XResolution: 72"; has "$info" 'ResolutionUnit: "none"'
      has "$info" "ExposureTime: 0.001"; has "$info" "FNumber: 3.2"; has "$info" 'Artist: "Ann Example"'
      has "$info" 'Exif:DateTimeOriginal: "2008:04:19 13:43:16"'; has "$info" "Exif:FocalLength: 10.2768"
      lacks "$info" "DiMAGE Z5 v1.01" # the input's Software is not ours
    fi
  done
  # PNG (tEXt, tIME, pHYs as OpenImageIO's PNG writer makes them) and EXR
  # inputs: their metadata copied too, read back by iinfo
  oiiotool --pattern constant:color=0.2,0.4,0.6 32x16 3 -d uint8 --attrib Artist "Ann Artist" \
    --attrib Copyright "Jane Doe" --attrib ImageDescription "a test" --attrib DateTime "2026:01:02 03:04:05" \
    --attrib XResolution 300.0 --attrib YResolution 300.0 --attrib ResolutionUnit in -o "$tmp/meta.png"
  oiiotool "$tmp/meta.png" -d half --attrib Make Acme --attrib ExposureTime 0.01 -o "$tmp/meta.exr"
  for i in png exr; do
    for e in tx exr; do
      expect 0 -- "$tool" "$tmp/meta.$i" -o "$tmp/meta_$i.$e"
      info=$(iinfo -v "$tmp/meta_$i.$e")
      has "$info" 'Artist: "Ann Artist"'; has "$info" 'Copyright: "Jane Doe"'; has "$info" 'ImageDescription: "a test'
      has "$info" 'DateTime: "2026:01:02 03:04:05"'; has "$info" "XResolution: 299.99"
      [ $i = exr ] && { has "$info" 'Make: "Acme"'; has "$info" "ExposureTime: 0.01"; }
    done
  done
  expect 0 -- "$tool" --unpremult "$data/cutout.png" -o "$tmp/unp.tx"
  expect 0 -- "$tool" "$data/cutout.png" -o "$tmp/unp0.tx"
  cmp -s "$tmp/unp.tx" "$tmp/unp0.tx" && ok || fail "--unpremult is texmip's way: the same file"
  expect 0 -- "$tool" --noresize --fullpixels --sansattrib "$data/cutout.png" -o "$tmp/asis.tx"
  cmp -s "$tmp/asis.tx" "$tmp/unp0.tx" && ok || fail "--noresize, --fullpixels, --sansattrib are texmip's way: the same file"
  # --dds-dx10: the one Debian reader of DX10 RGBA8 (Pillow 9.4; OpenImageIO 2.4
  # and ImageMagick 6 refuse it, nvdecompress decodes black) gives the input's
  # texels and sees sRGB (gamma 1/2.2)
  pil=; for p in /usr/bin/python3 python3; do "$p" -c "import PIL" 2>/dev/null && { pil=$p; break; }; done
  if [ -n "$pil" ]; then
    expect 0 -- "$tool" --dds-dx10 "$data/cutout.png" -o "$tmp/dx10.dds"
    "$pil" -c "
from PIL import Image
im = Image.open('$tmp/dx10.dds'); ref = Image.open('$data/cutout.png').convert('RGBA')
assert im.mode == 'RGBA' and im.size == ref.size and list(im.getdata()) == list(ref.getdata()), 'texels'
assert abs(im.info.get('gamma', 0) - 1 / 2.2) < 1e-6, im.info" && ok || fail "--dds-dx10 through Pillow"
  else
    echo "cli.texmip: no Pillow (python3-pil): --dds-dx10 not checked by a reader of ours"
  fi
  expect 2 -- "$tool" --attrib Artist; has "$err" "--attrib wants a name and a value"
  # --chnames: EXR's channels named as asked, each holding its own values
  expect 0 -- "$tool" --chnames diffuse.R,diffuse.G,diffuse.B,diffuse.A "$data/cutout.png" -o "$tmp/chn.exr"
  has "$(iinfo -v "$tmp/chn.exr")" "channel list: diffuse.R, diffuse.G, diffuse.B, diffuse.A"
  expect 0 -- "$tool" "$data/cutout.png" -o "$tmp/chn0.exr"
  for c in R G B A; do
    a=$(oiiotool "$tmp/chn.exr" --ch "diffuse.$c" --printstats | grep "Stats Avg")
    b=$(oiiotool "$tmp/chn0.exr" --ch "$c" --printstats | grep "Stats Avg")
    [ -n "$a" ] && [ "$a" = "$b" ] && ok || fail "--chnames: diffuse.$c $a, $c $b"
  done
  # and alpha is the input's alpha (no colour conversion: codes / 255)
  a=$(oiiotool "$tmp/chn.exr" --ch diffuse.A --printstats | sed -n 's/.*Stats Avg: \([0-9.]*\).*/\1/p')
  b=$(oiiotool "$data/cutout.png" --ch A --printstats | sed -n 's/.*Stats Avg: \([0-9.]*\).*/\1/p')
  python3 -c "import sys; sys.exit(abs(float('$a') - float('$b')) > 1e-3)" && ok || fail "--chnames: diffuse.A $a, the input's A $b"
  expect 1 -- "$tool" --chnames a,b "$data/cutout.png" -o "$tmp/chn2.exr"; has "$err" "--chnames gives 2 names for 4 channels"
  expect 2 -- "$tool" --chnames a,,b "$data/cutout.png" -o "$tmp/chn2.exr"; has "$err" "--chnames wants 1 to 4 names"
  expect 0 -- "$tool" --resize "$data/checker.png" -o "$tmp/resize2.tx"
  has "$(iinfo -v "$tmp/resize2.tx")" "MIP-map levels: 128x128 64x64"
fi
# DDS as every reader reads it: ImageMagick 6 and nvdecompress decode level
# 0 to the input's bytes (RGB, RGBA), and grey the same in both
im=$(command -v convert-im6.q16 || command -v convert)
if [ -n "$im" ] && command -v nvdecompress >/dev/null; then
  for f in checker cutout height; do
    expect 0 -- "$tool" -q "$data/$f.png" -o "$tmp/r_$f.dds"
    (cd "$tmp" && nvdecompress "r_$f.dds" >/dev/null 2>&1) || fail "nvdecompress r_$f.dds"
    a=$("$im" "$tmp/r_$f.dds[0]" -depth 8 rgba:- | md5sum) b=$("$im" "$tmp/r_$f.tga" -depth 8 rgba:- | md5sum)
    [ "$a" = "$b" ] && ok || fail "$f.dds: ImageMagick and nvdecompress decode it differently"
    if [ "$f" != height ]; then
      c=$("$im" "$data/$f.png" -depth 8 rgba:- | md5sum)
      [ "$a" = "$c" ] && ok || fail "$f.dds: ImageMagick's level 0 is not the input"
    fi
  done
  # grey: R = G = B
  [ "$("$im" "$tmp/r_height.tga" -depth 8 -colorspace gray rgb:- | md5sum)" = "$("$im" "$tmp/r_height.tga" -depth 8 rgb:- | md5sum)" ] && ok || fail "grey .dds not R = G = B"
else
  fail "ImageMagick (convert) and nvdecompress are needed: scripts/setup.sh installs them"
fi
# the compression: none is larger than zip, zip:1 than zip:12; the same pixels
expect 0 -- "$tool" --compression none "$data/height.png" -o "$tmp/c0.tx"
expect 0 -- "$tool" --compression zip:1 "$data/height.png" -o "$tmp/c1.tx"
expect 0 -- "$tool" --compression zip:12 "$data/height.png" -o "$tmp/c12.tx"
s0=$(stat -c %s "$tmp/c0.tx") s1=$(stat -c %s "$tmp/c1.tx") s12=$(stat -c %s "$tmp/c12.tx")
[ "$s0" -gt "$s1" ] && [ "$s1" -gt "$s12" ] && ok || fail "sizes none $s0, zip:1 $s1, zip:12 $s12"
if command -v idiff >/dev/null; then
  expect 0 -- idiff -a "$tmp/c0.tx" "$tmp/c12.tx"
fi
# what is ignored is said: --alpha-coverage of an opaque image, a
# compression of an uncompressed format
expect 0 -- "$tool" --alpha-coverage 0.5 "$data/checker.png" -o "$tmp/cov.tx"; has "$err" "--alpha-coverage has no effect"
expect 0 -- "$tool" --alpha-coverage 0.5 "$data/cutout.png" -o "$tmp/cov.tx"; lacks "$err" "no effect"
expect 0 -- "$tool" --compression zip:9 "$data/checker.png" -o "$tmp/z.dds"; has "$err" "$tmp/z.dds: DDS files are written uncompressed"
# -v: the options, each level's size, the stage times
expect 0 -- "$tool" -v --filter kaiser "$data/cutout.png" -o "$tmp/v.tx"
has "$out" "options: texmip filter=kaiser"; has "$out" "level 6: 1x1"; has "$out" "s, filter "
# --out-dir with a trailing slash: no double slash in what it says
expect 0 -- "$tool" --out-dir "$tmp/slash/" "$data/checker.png"; has "$out" "$tmp/slash/checker.tx"; lacks "$out" "//"
expect 0 -- "$tool" --help; has "$out" "also png"
# separate level files, a contact sheet, JSON
expect 0 -- "$tool" --data "$data/height.png" -o "$tmp/h_%d.png" --contact-sheet "$tmp/sheet.png"
[ -s "$tmp/h_0.png" ] && [ -s "$tmp/h_7.png" ] && [ ! -e "$tmp/h_8.png" ] && ok || fail "separate levels not 0..7"
[ -s "$tmp/sheet.png" ] && ok || fail "no contact sheet"
expect 0 -- "$tool" --json --normal-map "$data/checker.png" -o "$tmp/n.tx"
python3 -c 'import json,sys; d=json.loads(sys.argv[1]); assert d["levels"]==8 and d["colorspace"]=="data"' "$out" && ok || fail "--json: $out"
# the wall time of each stage, for pipeline scripts
python3 -c 'import json,sys; s=json.loads(sys.argv[1])["seconds"]; assert sorted(s)==["filter","read","write"] and all(0 <= v < 60 for v in s.values())' "$out" && ok || fail "--json seconds: $out"
# -u: the second run skips; other options or a newer input do not
expect 0 -- "$tool" -u "$data/cutout.png" -o "$tmp/u.tx"
expect 0 -- "$tool" -u "$data/cutout.png" -o "$tmp/u.tx"; has "$out" "up to date"
expect 0 -- "$tool" -u --filter kaiser "$data/cutout.png" -o "$tmp/u.tx"; has "$out" "7 levels"
# the output records what was done (the real colour space, format and
# compression) and the options stamp -u compares (tools/uptodate.h)
if command -v iinfo >/dev/null; then
  sw=$(iinfo -v "$tmp/u.tx" | grep Software)
  has "$sw" "filter=kaiser"; has "$sw" "cs=sRGB"; has "$sw" "format=u8"; has "$sw" "compression=zip:4"; has "$sw" "[options "
  lacks "$sw" "format=?"
fi
# a newer input is made again; so is a format that records no options (DDS);
# EXR outputs are skipped as TIFF ones are
cp "$data/cutout.png" "$tmp/touched.png"
expect 0 -- "$tool" -u "$tmp/touched.png" -o "$tmp/t.exr"
expect 0 -- "$tool" -u "$tmp/touched.png" -o "$tmp/t.exr"; has "$out" "up to date"
touch -d "+2 seconds" "$tmp/touched.png"
expect 0 -- "$tool" -u "$tmp/touched.png" -o "$tmp/t.exr"; lacks "$out" "up to date"
expect 0 -- "$tool" -u "$data/cutout.png" -o "$tmp/u.dds"
expect 0 -- "$tool" -u "$data/cutout.png" -o "$tmp/u.dds"; lacks "$out" "up to date"
# a batch into a folder
expect 0 -- "$tool" -q --out-dir "$tmp/batch" -t dds "$data/checker.png" "$data/cutout.png"
[ -s "$tmp/batch/checker.dds" ] && [ -s "$tmp/batch/cutout.dds" ] && ok || fail "batch outputs missing"
# several inputs run two at a time (-j 2): the same files as one at a time,
# and a bad input among them fails alone
: > "$tmp/bad.png"
expect 1 -- "$tool" -q -j 2 --out-dir "$tmp/par" "$data/checker.png" "$tmp/bad.png" "$data/cutout.png" "$data/height.png"
has "$err" "$tmp/bad.png:"; has "$err" "1 of 4 inputs failed"
expect 0 -- "$tool" -q -j 1 --out-dir "$tmp/seq" "$data/checker.png" "$data/cutout.png" "$data/height.png"
for f in checker cutout height; do cmp -s "$tmp/par/$f.tx" "$tmp/seq/$f.tx" && ok || fail "$f.tx differs run 2 at a time"; done
[ -e "$tmp/par/bad.tx" ] && fail "output written for the bad input" || ok

# bad inputs: a message naming the file, exit 1, nothing written
: > "$tmp/empty.png"
expect 1 -- "$tool" "$tmp/empty.png" -o "$tmp/e.tx"; has "$err" "texmip: $tmp/empty.png:"
[ -e "$tmp/e.tx" ] && fail "output written for a bad input" || ok
expect 1 -- "$tool" --normal-map "$data/height.png" -o "$tmp/hn.tx"; has "$err" "normal map needs 3"
[ -e "$tmp/hn.tx" ] && fail "output written for a refused input" || ok
expect 1 -- "$tool" "$data/checker.png" -o "$tmp/x.png"; has "$err" "mip-mapped files are"
ls -a "$tmp" | grep -q '\.tmp-' && fail "temporary files left behind" || ok
# a stage's message names the input on its first line
expect 1 -- "$tool" --normal-map "$data/height.png" -o "$tmp/hn.tx"
case "$(head -n 1 "$tmp/err")" in "texmip: $data/height.png: "*) ok ;; *) fail "first line: $(head -n 1 "$tmp/err")" ;; esac

# outputs that are inputs: level files, the contact sheet; outputs that collide
cp "$data/checker.png" "$tmp/lv_0.png"; keep=$(cksum < "$tmp/lv_0.png")
expect 1 -- "$tool" "$tmp/lv_0.png" -o "$tmp/lv_%d.png"; has "$err" "texmip: $tmp/lv_0.png: would overwrite the input $tmp/lv_0.png"
[ -e "$tmp/lv_1.png" ] && fail "level 1 written beside a refused level 0" || ok
expect 1 -- "$tool" "$tmp/lv_0.png" -o "$tmp/lv.tx" --contact-sheet "$tmp/lv_0.png"; has "$err" "would overwrite the input"
[ -e "$tmp/lv.tx" ] && fail "written with the contact sheet over the input" || ok
expect 1 -- "$tool" "$data/checker.png" -o "$tmp/cl_%d.png" --contact-sheet "$tmp/cl_3.png"; has "$err" "$tmp/cl_3.png: written twice"
[ "$(cksum < "$tmp/lv_0.png")" = "$keep" ] && ok || fail "an input changed"
# a bad contact-sheet path fails before the texture is written
expect 1 -- "$tool" "$data/checker.png" -o "$tmp/cs.tx" --contact-sheet "$tmp/no/such/folder/s.png"
has "$err" "texmip: $tmp/no/such/folder/s.png: "; [ -e "$tmp/cs.tx" ] && fail "the .tx was written with a bad --contact-sheet" || ok
# --json escapes quotes, control characters and bytes that are not UTF-8
odd=$(printf '%s/q"\\\001\377.tx' "$tmp")
expect 0 -- "$tool" --json "$data/checker.png" -o "$odd"
# (strict UTF-8 JSON text; the name read back as Python's surrogateescape gives the bytes)
python3 -c 'import json,os,sys; d=json.loads(open(sys.argv[1],"rb").read().decode("utf-8")); assert os.fsencode(d["output"]) == os.fsencode(sys.argv[2]), d["output"]' "$tmp/out" "$odd" && ok || fail "--json name: $out"
# on a terminal the progress line is cleared before a summary line is printed
if command -v script >/dev/null; then
  shown=$(script -qfec "'$tool' -j 2 --out-dir '$tmp/tty' '$data/checker.png' '$data/cutout.png' '$data/height.png' '$data/sky.exr'" /dev/null | od -An -c | tr -d ' \n')
  case "$shown" in *done[!\\]*) fail "a summary printed over the progress line: $shown" ;; *done*) ok ;; *) fail "no progress line on a terminal: $shown" ;; esac
fi

finish "texmip cli"
