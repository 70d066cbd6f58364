#!/usr/bin/env bash
# texuv run as a user runs it. usage: texuv.sh TEXUV DATA_DIR SHARED_DATA TMP
set -u
tool=$1 data=$2 shared=$3 tmp=$4/cli-texuv.$$
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/lib.sh"

expect 0 -- "$tool" --help; has "$out" "usage: texuv"; has "$out" "--s-plane"
expect 2 -- "$tool" "$data/cube.obj" -o "$tmp/x.obj";                has "$err" "give --project"
expect 2 -- "$tool" --project dome "$data/cube.obj" -o "$tmp/x.obj"; has "$err" "--project wants"
expect 2 -- "$tool" --project planar --s-plane 1 2 "$data/cube.obj" -o "$tmp/x.obj"; has "$err" "4 numbers"
[ ! -e "$tmp/x.obj" ] && ok || fail "an output was written on a usage error"
# planes as GL's texgen: u = x, v = z on the unit cube: every vt is 0 or 1
expect 0 -- "$tool" --project planar --s-plane 1 0 0 0 --t-plane 0 0 1 0 "$data/cube.obj" -o "$tmp/cube.obj"
has "$out" "u 0..1, v 0..1"
bad=$(grep '^vt' "$tmp/cube.obj" | awk '{ if (($2 != 0 && $2 != 1) || ($3 != 0 && $3 != 1)) n++ } END { print n + 0 }')
[ "$bad" = 0 ] && ok || fail "$bad vt lines off the planes"
grep -q '^f .*/.*/' "$tmp/cube.obj" && ok || fail "faces lost their normals"
grep -q '^mtllib' "$tmp/cube.obj" && ok || fail "the material library was dropped"
# the real meshes: box and sphere, several inputs with --out-dir and --json
# (OBJ files: the build without OpenMesh runs this too)
expect 0 -- "$tool" --json --project sphere --out-dir "$tmp/outdir" "$data/cube.obj" "$shared/obj/spider.obj"
has "$out" '"projection":"sphere","faces":12'
[ -s "$tmp/outdir/cube_uv.obj" ] && [ -s "$tmp/outdir/spider_uv.obj" ] && ok || fail "--out-dir outputs"
u=$(grep '^vt' "$tmp/outdir/spider_uv.obj" | awk 'BEGIN{lo=9;hi=-9} {if($2<lo)lo=$2; if($2>hi)hi=$2} END {print (lo >= 0 && hi < 2) ? "ok" : lo" "hi}')
[ "$u" = ok ] && ok || fail "sphere u outside [0, 2): $u"
# bad input named
printf 'v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n' > "$tmp/nan.obj"
expect 1 -- "$tool" --project box "$tmp/nan.obj" -o "$tmp/nan_uv.obj"; has "$err" "nan.obj"
[ ! -e "$tmp/nan_uv.obj" ] && ok || fail "an output was written for a NaN mesh"
finish texuv
