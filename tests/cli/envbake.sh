#!/usr/bin/env bash
# envbake run as a user runs it, on ../shared/data/env/forest.exr; the files
# checked with OpenImageIO's iinfo and oiiotool (openimageio-tools).
# usage: envbake.sh ENVBAKE SHARED_DATA TMP
set -u
tool=$1 shared=$2 tmp=$3/cli-envbake.$$
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/lib.sh"
for t in oiiotool iinfo; do command -v $t >/dev/null || { echo "envbake.sh: $t is missing (openimageio-tools)"; exit 1; }; done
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

# prefiltered levels (a file each), the SH as JSON, the irradiance cube
expect 2 -- "$tool" --specular ggx "$in" -o "$tmp/ggx.exr";          has "$err" "%d in its name"
expect 2 -- "$tool" --specular blinn "$in" -o "$tmp/ggx_%d.exr";     has "$err" "--specular wants"
expect 0 -- "$tool" --specular ggx --levels 4 --size 32 --sh "$tmp/sh.json" --irradiance "$tmp/irr.exr" "$in" -o "$tmp/ggx_%d.exr"
for k in 0 1 2 3; do [ -s "$tmp/ggx_$k.exr" ] && ok || fail "level $k not written"; done
[ ! -e "$tmp/ggx_4.exr" ] && ok || fail "more levels than asked"
has "$(iinfo "$tmp/ggx_3.exr")" "4 x   24"
has "$(cat "$tmp/sh.json")" '"coefficients"'
has "$(iinfo "$tmp/irr.exr")" "32 x  192"

# bad input: a shape that is no layout, faces without %s, a missing face
oiiotool --pattern constant:color=1 30x20 3 -d float -o "$tmp/odd.exr"
expect 1 -- "$tool" "$tmp/odd.exr" -o "$tmp/odd_out.exr"; has "$err" "odd.exr: a 30x20 picture"
[ ! -e "$tmp/odd_out.exr" ] && ok || fail "an output was written for a bad input"
expect 1 -- "$tool" --to faces "$in" -o "$tmp/faces.exr"; has "$err" "with %s"
rm "$tmp/f_nz.exr"
expect 1 -- "$tool" "$tmp/f_%s.exr" -o "$tmp/missing.exr"; has "$err" "f_nz.exr"

finish envbake
