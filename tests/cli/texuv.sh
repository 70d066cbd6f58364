#!/usr/bin/env bash
# texuv run as a user runs it. usage: texuv.sh TEXUV DATA_DIR SHARED_DATA TMP
set -u
tool=$1 data=$2 shared=$3 tmp=$4/cli-texuv.$$
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/lib.sh"

# vt lines outside [0,1] (or not numbers) in an OBJ
vt_outside() { awk '/^vt/ { if (!($2 >= 0 && $2 <= 1 && $3 >= 0 && $3 <= 1)) n++ } END { print n + 0 }' "$1"; }

expect 0 -- "$tool" --help; has "$out" "usage: texuv"; has "$out" "--s-plane"; has "$out" "--layout"
expect 2 -- "$tool" --project dome "$data/cube.obj" -o "$tmp/x.obj"; has "$err" "--project wants"
expect 2 -- "$tool" --project planar --s-plane 1 2 "$data/cube.obj" -o "$tmp/x.obj"; has "$err" "4 numbers"
expect 2 -- "$tool" --resolution 0 "$data/cube.obj" -o "$tmp/x.obj"; has "$err" "--resolution wants"
expect 2 -- "$tool" --cone-angle 95 "$data/cube.obj" -o "$tmp/x.obj"; has "$err" "--cone-angle wants"
expect 2 -- "$tool" --layout "$tmp/l.png" --out-dir "$tmp/two" "$data/cube.obj" "$data/cube.obj"; has "$err" "--layout takes one input"
expect 2 -- "$tool" --measure "$data/cube.obj" -o "$tmp/x.obj"; has "$err" "--measure writes nothing"
expect 2 -- "$tool" "$data/cube.obj" -o "$tmp/x.png"; has "$err" "texuv writes OBJ files"  # not an OBJ named .png
[ ! -e "$tmp/x.png" ] && ok || fail "an OBJ was written as x.png"
[ ! -e "$tmp/x.obj" ] && [ ! -e "$tmp/l.png" ] && ok || fail "an output was written on a usage error"

# the default: an atlas. The cube: six charts, nothing flipped or overlapping,
# every vt inside [0,1], normals and materials kept
expect 0 -- "$tool" "$data/cube.obj" -o "$tmp/cube_atlas.obj"
has "$out" "12 faces, 6 charts"; has "$out" "L2 stretch 1.0000"; has "$out" "0 flips, 0 overlaps"
[ "$(vt_outside "$tmp/cube_atlas.obj")" = 0 ] && ok || fail "atlas vt outside [0,1]"
grep -q '^f .*/.*/' "$tmp/cube_atlas.obj" && ok || fail "the atlas's faces lost their normals"
grep -q '^mtllib' "$tmp/cube_atlas.obj" && ok || fail "the atlas dropped the material library"
# the written file measured again (read back by the OBJ reader): the same charts
expect 0 -- "$tool" --measure --json "$tmp/cube_atlas.obj"
has "$out" '"charts":6'; has "$out" '"flips":0'; has "$out" '"overlaps":0'
# --json, --layout (checked by OpenImageIO's iinfo when it is installed)
expect 0 -- "$tool" --json --layout "$tmp/cube.png" --layout-stretch --resolution 256 "$data/cube.obj" -o "$tmp/cube2.obj"
has "$out" '"method":"atlas","faces":12,"charts":6'
if command -v iinfo >/dev/null; then
  iinfo "$tmp/cube.png" | grep -q "256 x  *256, 3 channel" && ok || fail "layout: $(iinfo "$tmp/cube.png")"
else
  [ "$(head -c 4 "$tmp/cube.png" | od -An -c | tr -d ' ')" = "211PNG" ] && ok || fail "the layout is not a PNG"
fi
# padding: at 0, 2 and 8 texels every vt stays inside, and wider padding
# covers less of the atlas
u0=$("$tool" --json --padding 0 --resolution 128 "$data/cube.obj" -o "$tmp/p0.obj" | sed 's/.*"utilization":\([0-9.]*\).*/\1/')
u8=$("$tool" --json --padding 8 --resolution 128 "$data/cube.obj" -o "$tmp/p8.obj" | sed 's/.*"utilization":\([0-9.]*\).*/\1/')
awk -v a="$u0" -v b="$u8" 'BEGIN { exit !(a > b && b > 0) }' && ok || fail "utilization at padding 0 ($u0) not above padding 8 ($u8)"
[ "$(vt_outside "$tmp/p0.obj")" = 0 ] && [ "$(vt_outside "$tmp/p8.obj")" = 0 ] && ok || fail "padded atlas vt outside [0,1]"
# a generated torus of 20,000 triangles (past the one-thread size): the same
# bytes on 1 and 2 threads and on a second run
awk 'BEGIN { n = 100; k = 50; pi = atan2(0, -1)
  for (i = 0; i < n; i++) for (j = 0; j < k; j++) { a = 2 * pi * i / n; b = 2 * pi * j / k
    printf "v %.6f %.6f %.6f\n", (2 + 0.7 * cos(b)) * cos(a), 0.7 * sin(b), (2 + 0.7 * cos(b)) * sin(a) }
  for (i = 0; i < n; i++) for (j = 0; j < k; j++) { i1 = (i + 1) % n; j1 = (j + 1) % k
    printf "f %d %d %d %d\n", i * k + j + 1, i * k + j1 + 1, i1 * k + j1 + 1, i1 * k + j + 1 } }' > "$tmp/torus.obj"
expect 0 -- "$tool" -j 1 "$tmp/torus.obj" -o "$tmp/torus1.obj"; has "$out" "0 flips, 0 overlaps"
expect 0 -- "$tool" -j 2 "$tmp/torus.obj" -o "$tmp/torus2.obj"
expect 0 -- "$tool" -j 2 "$tmp/torus.obj" -o "$tmp/torus3.obj"
cmp -s "$tmp/torus1.obj" "$tmp/torus2.obj" && cmp -s "$tmp/torus2.obj" "$tmp/torus3.obj" && ok || fail "the atlas differs between runs or thread counts"
# several atlases: at 25 texels a unit the torus (55 square units) does not
# fit one 128^2 atlas; with --max-atlases its charts go to UDIM tiles, each
# measured alone (no overlaps), every vt u within the tiles used (small
# charts: --cone-angle 20; at 60 a chart is larger than one atlas)
expect 0 -- "$tool" --texel-density 25 --resolution 128 "$tmp/torus.obj" -o "$tmp/torus_big.obj"
expect 0 -- "$tool" --json --cone-angle 20 --texel-density 25 --resolution 128 --max-atlases 12 "$tmp/torus.obj" -o "$tmp/torus_udim.obj"
has "$out" '"overlaps":0,'; has "$out" '"flips":0,'
na=$(printf '%s' "$out" | sed 's/.*"atlases":\([0-9]*\).*/\1/')
hi=$(awk '/^vt/ { if ($2 > m) m = $2 } END { print m }' "$tmp/torus_udim.obj")
awk -v n="$na" -v h="$hi" 'BEGIN { exit !(n >= 2 && h > n - 1 && h <= n) }' && ok || fail "$na atlases, highest u $hi"
expect 1 -- "$tool" --cone-angle 20 --texel-density 25 --resolution 128 --max-atlases 1 "$tmp/torus.obj" -o "$tmp/torus_one.obj"
has "$err" "max_atlases"; [ ! -e "$tmp/torus_one.obj" ] && ok || fail "an output was written for too few atlases"
expect 2 -- "$tool" --max-atlases 4 "$tmp/torus.obj" -o "$tmp/x.obj"; has "$err" "--max-atlases goes with --texel-density"
# keep-seams: a flat strip of two quads whose u-v are two islands is one
# chart, two when its seams are kept
printf 'v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\nvt 0 0\nvt .4 0\nvt .4 1\nvt 0 1\nvt .6 0\nvt 1 0\nvt 1 1\nvt .6 1\nf 1/1 2/2 5/3 4/4\nf 2/5 3/6 6/7 5/8\n' > "$tmp/strip.obj"
expect 0 -- "$tool" --keep-seams "$tmp/strip.obj" -o "$tmp/seams.obj"; has "$out" "4 faces, 2 charts"
expect 0 -- "$tool" "$tmp/strip.obj" -o "$tmp/noseams.obj"; has "$out" "4 faces, 1 charts"

# planes as GL's texgen: u = x, v = z on the unit cube: every vt is 0 or 1
expect 0 -- "$tool" --project planar --s-plane 1 0 0 0 --t-plane 0 0 1 0 "$data/cube.obj" -o "$tmp/cube.obj"
has "$out" "u 0..1, v 0..1"
bad=$(grep '^vt' "$tmp/cube.obj" | awk '{ if (($2 != 0 && $2 != 1) || ($3 != 0 && $3 != 1)) n++ } END { print n + 0 }')
[ "$bad" = 0 ] && ok || fail "$bad vt lines off the planes"
grep -q '^f .*/.*/' "$tmp/cube.obj" && ok || fail "faces lost their normals"
grep -q '^mtllib' "$tmp/cube.obj" && ok || fail "the material library was dropped"
# eye-linear from a camera straight above (+Y up gives no direction across
# that view: gluLookAt's NaN): a plan view, x to the right and -z up, so the
# unit cube gets u = x, v = -z
expect 0 -- "$tool" --project eye-linear --view 0 5 0 0 0 0 "$data/cube.obj" -o "$tmp/eye.obj"
has "$out" "u 0..1, v -1..0"
bad=$(grep '^vt' "$tmp/eye.obj" | awk '{ if (($2 != 0 && $2 != 1) || ($3 != 0 && $3 != -1)) n++ } END { print n + 0 }')
[ "$bad" = 0 ] && ok || fail "$bad vt lines off the plan view (NaN?)"
expect 0 -- "$tool" --project eye-linear --view 0 -5 0 0 0 0 "$data/cube.obj" -o "$tmp/eye_up.obj"
has "$out" "u 0..1, v 0..1"
# the real meshes: box and sphere, several inputs with --out-dir and --json
# (OBJ files: the build without OpenMesh runs this too)
expect 0 -- "$tool" --json --project sphere --out-dir "$tmp/outdir" "$data/cube.obj" "$shared/obj/spider.obj"
has "$out" '"projection":"sphere","faces":12'
[ -s "$tmp/outdir/cube_uv.obj" ] && [ -s "$tmp/outdir/spider_uv.obj" ] && ok || fail "--out-dir outputs"
u=$(grep '^vt' "$tmp/outdir/spider_uv.obj" | awk 'BEGIN{lo=9;hi=-9} {if($2<lo)lo=$2; if($2>hi)hi=$2} END {print (lo >= 0 && hi < 2) ? "ok" : lo" "hi}')
[ "$u" = ok ] && ok || fail "sphere u outside [0, 2): $u"
# the odd OBJ files: each an atlas inside [0,1] without flips or overlaps,
# or refused with its name (never a crash)
for f in "$shared"/obj/*.obj; do
  b=$(basename "$f" .obj)
  "$tool" "$f" -o "$tmp/odd_$b.obj" >"$tmp/odd.out" 2>"$tmp/odd.err"; rc=$?
  if [ $rc = 0 ]; then
    grep -q "0 flips, 0 overlaps" "$tmp/odd.out" && [ "$(vt_outside "$tmp/odd_$b.obj")" = 0 ] && ok || fail "$b: $(cat "$tmp/odd.out")"
  else
    [ $rc = 1 ] && grep -q "$b.obj" "$tmp/odd.err" && ok || fail "$b: exit $rc: $(head -1 "$tmp/odd.err")"
  fi
done
# bad input named
printf 'v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n' > "$tmp/nan.obj"
expect 1 -- "$tool" "$tmp/nan.obj" -o "$tmp/nan_uv.obj"; has "$err" "nan.obj"
expect 1 -- "$tool" --project box "$tmp/nan.obj" -o "$tmp/nan_uv.obj"; has "$err" "nan.obj"
[ ! -e "$tmp/nan_uv.obj" ] && ok || fail "an output was written for a NaN mesh"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' > "$tmp/nouv.obj"
expect 1 -- "$tool" --measure "$tmp/nouv.obj"; has "$err" "nouv.obj"
finish texuv
