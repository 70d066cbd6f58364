#!/usr/bin/env bash
# envbake run as a user runs it, on ../shared/data/env/forest.exr; the files
# checked with OpenImageIO's iinfo and oiiotool (openimageio-tools), OpenEXR's
# exrheader, and the presets against Filament's cmgen (libfilament-tools).
# usage: envbake.sh ENVBAKE SHARED_DATA TMP
set -u
tool=$1 shared=$2 tmp=$3/cli-envbake.$$
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/lib.sh"
for t in oiiotool iinfo exrheader python3; do command -v $t >/dev/null || { echo "envbake.sh: $t is missing (openimageio-tools, openexr)"; exit 1; }; done
in=$shared/env/forest.exr
lt() { awk -v a="$1" -v b="$2" 'BEGIN {print (a < b) ? 1 : 0}'; }

expect 0 -- "$tool" --help; has "$out" "usage: envbake"; has "$out" "octahedral"
expect 2 -- "$tool";                              has "$err" "no input"
expect 2 -- "$tool" --to dome "$in" -o x.exr;     has "$err" "--to wants"
expect 2 -- "$tool" --from faces "$in" -o x.exr;  has "$err" "%s in its name"

# lat-long -> OpenEXR cube (W/4 faces) -> lat-long: the shapes, and values
# close to the input's (mean absolute difference, the sun aside)
expect 0 -- "$tool" "$in" -o "$tmp/cube.exr"; has "$out" "latlong -> cube"
has "$(iinfo "$tmp/cube.exr")" "256 x 1536, 3 channel, float openexr"
expect 0 -- "$tool" "$tmp/cube.exr" -o "$tmp/back.exr"; has "$out" "cube -> latlong"
has "$(iinfo "$tmp/back.exr")" "1024 x  512, 3 channel, float openexr"
d=$(oiiotool "$in" --clamp:max=1 "$tmp/back.exr" --clamp:max=1 --absdiff --printstats 2>/dev/null | awk '/Stats Avg/ {print $3}')
[ "$(lt "$d" 0.04)" = 1 ] && ok || fail "round trip: mean difference $d (0.025 measured; a turned or mirrored map gives 0.1 and more)"
# six GL face files out and back in, a cross, a sphere map, --size, --json
expect 0 -- "$tool" --to faces "$in" -o "$tmp/f_%s.exr"
for f in px nx py ny pz nz; do [ -s "$tmp/f_$f.exr" ] && ok || fail "face $f not written"; done
expect 0 -- "$tool" --json --to hcross --size 64 "$tmp/f_%s.exr" -o "$tmp/cross.exr"
has "$out" '"from":"faces","to":"hcross","width":256,"height":192'
expect 0 -- "$tool" --to sphere "$in" -o "$tmp/sphere.exr"; has "$(iinfo "$tmp/sphere.exr")" "512 x  512"
expect 0 -- "$tool" --from sphere "$tmp/sphere.exr" -o "$tmp/from_sphere.exr"; has "$out" "sphere -> latlong"
expect 0 -- "$tool" --out-dir "$tmp/outdir" --to strip "$in"; [ -s "$tmp/outdir/forest_strip.exr" ] && ok || fail "--out-dir name"
# without --to, the name is the default layout's, as the help says NAME_LAYOUT
expect 0 -- "$tool" --out-dir "$tmp/outdir" "$in"; [ -s "$tmp/outdir/forest_cube.exr" ] && ok || fail "--out-dir default name: $(ls "$tmp/outdir")"
expect 0 -- "$tool" --out-dir "$tmp/outdir" "$tmp/cube.exr"; [ -s "$tmp/outdir/cube_latlong.exr" ] && ok || fail "--out-dir default name from a cube"

# prefiltered levels (a file each), the SH as JSON, the irradiance cube
expect 2 -- "$tool" --specular ggx "$in" -o "$tmp/ggx.exr";          has "$err" "%d in its name"
expect 2 -- "$tool" --specular blinn "$in" -o "$tmp/ggx_%d.exr";     has "$err" "--specular wants"
expect 0 -- "$tool" --specular ggx --levels 4 --size 32 --sh "$tmp/sh.json" --irradiance "$tmp/irr.exr" "$in" -o "$tmp/ggx_%d.exr"
for k in 0 1 2 3; do [ -s "$tmp/ggx_$k.exr" ] && ok || fail "level $k not written"; done
# --irradiance holds E / pi, as engines' irradiance maps: a constant sky L gives L
oiiotool --pattern constant:color=0.5,1,2 64x32 3 -d float -o "$tmp/const.exr"
expect 0 -- "$tool" "$tmp/const.exr" -o "$tmp/const_cube.exr" --irradiance "$tmp/const_irr.exr"
for stat in Min Max; do
  v=$(oiiotool "$tmp/const_irr.exr" --printstats | awk -v s="$stat:" '$2 == s {print $3, $4, $5}')
  awk -v v="$v" 'BEGIN {split(v, a, " "); exit !(a[1] > 0.4995 && a[1] < 0.5005 && a[2] > 0.999 && a[2] < 1.001 && a[3] > 1.998 && a[3] < 2.002)}' \
    && ok || fail "--irradiance of a constant 0.5 1 2: $stat $v (pi times it is E itself)"
done
# --irradiance beside six faces is six faces (%s), each checked against the
# inputs (it once crashed without %s, and overwrote input faces with it)
expect 2 -- "$tool" --to faces "$in" -o "$tmp/fi_%s.exr" --irradiance "$tmp/irr1.exr"; has "$err" "give %s in its name"
expect 2 -- "$tool" "$in" -o "$tmp/c1.exr" --irradiance "$tmp/irr_%s.exr";                has "$err" "is for --to faces"
before=$(cksum < "$tmp/f_px.exr")
expect 1 -- "$tool" --to faces --size 16 "$tmp/f_%s.exr" -o "$tmp/g_%s.exr" --irradiance "$tmp/f_%s.exr"; has "$err" "would overwrite the input"
[ "$(cksum < "$tmp/f_px.exr")" = "$before" ] && ok || fail "--irradiance overwrote an input face"
[ ! -e "$tmp/ggx_4.exr" ] && ok || fail "more levels than asked"
has "$(iinfo "$tmp/ggx_3.exr")" "4 x   24"
has "$(cat "$tmp/sh.json")" '"coefficients"'
has "$(iinfo "$tmp/irr.exr")" "32 x  192"

# outputs users expect: the envmap attribute (read by exrheader), Radiance
# .hdr, 8-bit sRGB PNG (clamped: against oiiotool's own conversion), --preview
has "$(exrheader "$tmp/cube.exr")" "envmap (type envmap): cube"
has "$(exrheader "$tmp/back.exr")" "envmap (type envmap): latitude-longitude"
lacks "$(exrheader "$tmp/sphere.exr")" "envmap"
expect 0 -- "$tool" "$tmp/cube.exr" -o "$tmp/back.hdr"
has "$(iinfo "$tmp/back.hdr")" "1024 x  512, 3 channel, float hdr"
d=$(oiiotool "$tmp/back.exr" --clamp:max=1 "$tmp/back.hdr" --clamp:max=1 --absdiff --printstats 2>/dev/null | awk '/Stats Max/ {print $3}')
[ "$(lt "$d" 0.02)" = 1 ] && ok || fail "hdr differs from exr by $d (RGBE keeps 8 bits of the largest channel: 1/128 at 1)"
expect 0 -- "$tool" "$tmp/cube.exr" -o "$tmp/back.png"
has "$(iinfo "$tmp/back.png")" "1024 x  512, 3 channel, uint8 png"
oiiotool "$tmp/back.exr" --clamp:min=0:max=1 --colorconvert linear sRGB -d uint8 -o "$tmp/back_ref.png"
d=$(oiiotool "$tmp/back_ref.png" "$tmp/back.png" --absdiff --printstats 2>/dev/null | awk '/Stats Max/ {print $3}')
[ "$(lt "$d" 0.0040)" = 1 ] && ok || fail "png differs from oiiotool's sRGB of the exr by $d (more than a code)"
expect 0 -- "$tool" --specular ggx --levels 3 --size 32 --preview "$tmp/sheet.png" "$in" -o "$tmp/pv_%d.exr"
has "$(iinfo "$tmp/sheet.png")" "448 x  288, 3 channel, uint8 png"
expect 2 -- "$tool" --preview "$tmp/p.png" "$in" "$in" --out-dir "$tmp/pd"; has "$err" "--preview take"

# orientation: a yaw of 90 degrees is the lat-long's columns shifted by a
# quarter (oiiotool --cshift), and back; bad values refused
expect 0 -- "$tool" --to latlong --yaw 90 "$in" -o "$tmp/yaw.exr"
oiiotool "$in" --cshift -256+0 -o "$tmp/yaw_ref.exr"
d=$(oiiotool "$tmp/yaw_ref.exr" --clamp:max=1 "$tmp/yaw.exr" --clamp:max=1 --absdiff --printstats 2>/dev/null | awk '/Stats Max/ {print $3}')
[ "$(lt "$d" 0.005)" = 1 ] && ok || fail "--yaw 90 is not a quarter turn of the columns (max diff $d)"
expect 2 -- "$tool" --yaw east "$in" -o x.exr;            has "$err" "--yaw wants degrees"
expect 2 -- "$tool" --preset unity "$in" -o x.exr;        has "$err" "--preset wants"
expect 2 -- "$tool" --face-xform 1,2,3 "$in" -o x.exr;    has "$err" "--face-xform wants six"
expect 0 -- "$tool" --to faces --size 16 --face-xform 1,0,0,0,0,4 "$in" -o "$tmp/x_%s.exr"
expect 0 -- "$tool" --to faces --size 16 "$in" -o "$tmp/p_%s.exr"
oiiotool "$tmp/p_px.exr" --rotate90 -o "$tmp/px_ref.exr"; oiiotool "$tmp/p_nz.exr" --flop -o "$tmp/nz_ref.exr"
for f in px nz; do
  d=$(oiiotool "$tmp/${f}_ref.exr" "$tmp/x_$f.exr" --absdiff --printstats 2>/dev/null | awk '/Stats Max/ {print $3}')
  [ "$(lt "$d" 1e-5)" = 1 ] && ok || fail "--face-xform on $f: not oiiotool's turn / flop (max diff $d)"
done

# presets against Filament's cmgen (libfilament-tools): a panorama whose
# texels hold their direction (as OpenEXR's lat-long), as faces by cmgen and
# by envbake: the filament preset matches cmgen's faces, the cmft preset
# cmgen --no-mirror's (cmft's lat-long), the angle between the directions
# texel for texel under 3 texels of 64^2 faces (cmgen samples off the texel
# centres: measured 1.0-1.2 texels on average, 2.2 at most, on every face
# alike); crossed, they are tens of texels apart
if command -v cmgen >/dev/null; then
  dirs=$(dirname "$0")/envdirs.py
  python3 "$dirs" hdr 256 "$tmp/dc.hdr"
  mkdir -p "$tmp/cm" "$tmp/cmn"
  cmgen -q --format=exr --size=64 --extract="$tmp/cm" "$tmp/dc.hdr"
  cmgen -q --no-mirror --format=exr --size=64 --extract="$tmp/cmn" "$tmp/dc.hdr"
  expect 0 -- "$tool" --preset filament --to faces "$tmp/dc.hdr" -o "$tmp/fil_%s.exr"
  expect 0 -- "$tool" --preset cmft --to faces "$tmp/dc.hdr" -o "$tmp/cmft_%s.exr"
  for f in px nx py ny pz nz; do
    for pair in "cm fil 1" "cmn cmft 1" "cm cmft 0"; do
      set -- $pair
      oiiotool --dumpdata "$tmp/$1/dc/$f.exr" >"$tmp/a.txt"; oiiotool --dumpdata "$tmp/${2}_$f.exr" >"$tmp/b.txt"
      a=$(python3 "$dirs" angle "$tmp/a.txt" "$tmp/b.txt")
      [ "$(lt "$a" "$([ "$3" = 1 ] && echo 3 || echo 10)")" = "$3" ] && ok || fail "cmgen ($1) vs --preset $2, face $f: $a texels apart"
    done
  done
else
  fail "cmgen is missing (libfilament-tools): the presets are not checked against it"
fi

# bad input: a shape that is no layout, faces without %s, a missing face
oiiotool --pattern constant:color=1 30x20 3 -d float -o "$tmp/odd.exr"
expect 1 -- "$tool" "$tmp/odd.exr" -o "$tmp/odd_out.exr"; has "$err" "odd.exr: a 30x20 picture"
[ ! -e "$tmp/odd_out.exr" ] && ok || fail "an output was written for a bad input"
expect 1 -- "$tool" --to faces "$in" -o "$tmp/faces.exr"; has "$err" "with %s"
rm "$tmp/f_nz.exr"
expect 1 -- "$tool" "$tmp/f_%s.exr" -o "$tmp/missing.exr"; has "$err" "f_nz.exr"

finish envbake
