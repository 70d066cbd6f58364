#!/usr/bin/env bash
# texpreview run as a user runs it; its images read back by OpenImageIO
# (iinfo, oiiotool). usage: texpreview.sh TEXPREVIEW DATA_DIR SHARED_DATA TMP
set -u
tool=$1 data=$2 shared=$3 tmp=$4/cli-texpreview.$$
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/lib.sh"
# the value of channel C (0-based) of pixel X Y (row 0 at the top), 0..1
pixel() { oiiotool "$1" --crop "1x1+$2+$3" --printstats 2>/dev/null | awk -v c="$4" '/Stats Min/ { print $(3 + c) }'; }

expect 0 -- "$tool" --help; has "$out" "usage: texpreview"; has "$out" "--shading"
expect 2 -- "$tool" "$data/cube.obj" -o "$tmp/x.png" --size 0x10;        has "$err" "--size wants"
expect 2 -- "$tool" "$data/cube.obj" -o "$tmp/x.png" --shading glossy;   has "$err" "--shading wants"
expect 2 -- "$tool" "$data/cube.obj" -o "$tmp/x.png" --filter cubic;     has "$err" "--filter"
expect 2 -- "$tool" "$data/cube.obj";                                    has "$err" "give either -o"
[ ! -e "$tmp/x.png" ] && ok || fail "an output was written on a usage error"

# the bundled cube with its MTL and checker texture, framed automatically
expect 0 -- "$tool" --size 200x120 "$data/cube.obj" -o "$tmp/cube.png"
has "$out" "12 triangles"
has "$(iinfo "$tmp/cube.png")" "200 x  120, 4 channel"
[ "$(pixel "$tmp/cube.png" 100 60 3)" = 1.000000 ] && ok || fail "the cube is not at the centre"
[ "$(pixel "$tmp/cube.png" 2 2 3)" = 0.000000 ] && ok || fail "the corner is not background"
# a camera of one's own (eye, target), near and far found from the bounds
# (it once refused every --camera without them)
expect 0 -- "$tool" --size 64x64 --camera 0 1.5 4 0 0 0 "$data/cube.obj" -o "$tmp/cube_cam.png"
[ "$(pixel "$tmp/cube_cam.png" 32 32 3)" = 1.000000 ] && ok || fail "--camera: the cube is not at the centre"
# --json, and a mesh OpenMesh reads with a colour given (unlit: that colour exactly)
# (a build without OpenMesh says so, naming the file)
if [ -e "$shared/mesh/bunny00.off" ] && [ "${TK_BUILT_OPENMESH:-1}" = 0 ]; then
  expect 1 -- "$tool" --size 64x64 "$shared/mesh/bunny00.off" -o "$tmp/bunny.png"; has "$err" "bunny00.off: texkit was built without OpenMesh"
elif [ -e "$shared/mesh/bunny00.off" ]; then
  expect 0 -- "$tool" --json --shading unlit --gl --color 1 0.5 0 --size 64x64 "$shared/mesh/bunny00.off" -o "$tmp/bunny.png"
  has "$out" '"shading":"unlit"'; has "$out" '"width":64'
  [ "$(pixel "$tmp/bunny.png" 32 32 1)" = 0.501961 ] && ok || fail "unlit --gl colour: $(pixel "$tmp/bunny.png" 32 32 1), wanted 128/255"
fi
# a missing texture: a warning naming the mesh and the map, the material's colour; --strict refuses
sed 's/checker.png/missing.png/' "$data/cube.mtl" > "$tmp/cube.mtl"; cp "$data/cube.obj" "$tmp/cube.obj"
# (one line: the MTL, the map and why, what is drawn instead; the library's own error is not printed too)
expect 0 -- "$tool" "$tmp/cube.obj" -o "$tmp/nomap.png"
has "$err" "texpreview: warning: $tmp/cube.mtl: map_Kd $tmp/missing.png: No such file or directory: material checker rendered with its Kd colour"
[ "$(printf '%s\n' "$err" | grep -c .)" = 1 ] && ok || fail "a missing map said more than one line: $err"
expect 0 -- "$tool" -q "$tmp/cube.obj" -o "$tmp/nomap.png"; [ -z "$err" ] && ok || fail "-q: a missing map printed: $err"
expect 1 -- "$tool" --strict "$tmp/cube.obj" -o "$tmp/strict.png"; has "$err" "$tmp/cube.obj"
[ ! -e "$tmp/strict.png" ] && ok || fail "--strict wrote an output"
if [ "${TK_BUILT_OPENEXR:-1}" = 1 ]; then # (the build without OpenEXR writes no .exr)
# an .exr holds linear light: the PNG's sRGB value decoded (unlit --gl: the colour's byte)
expect 0 -- "$tool" --gl --shading unlit --color 0.5 0.25 1 --size 16x16 "$data/cube.obj" -o "$tmp/lin.exr"
expect 0 -- "$tool" --gl --shading unlit --color 0.5 0.25 1 --size 16x16 "$data/cube.obj" -o "$tmp/lin.png"
has "$(iinfo -v "$tmp/lin.exr")" 'oiio:ColorSpace: "Linear"'
awk -v e="$(pixel "$tmp/lin.exr" 8 8 0)" -v p="$(pixel "$tmp/lin.png" 8 8 0)" 'BEGIN {
  l = p <= 0.04045 ? p / 12.92 : ((p + 0.055) / 1.055) ^ 2.4; exit !(p > 0.4 && e > l - 0.001 && e < l + 0.001) }' \
  && ok || fail "the .exr holds $(pixel "$tmp/lin.exr" 8 8 0) for the PNG's $(pixel "$tmp/lin.png" 8 8 0): not linear light"
# --depth and --normals beside the frame (the camera on +Z looking at the cube's front face:
# normal (0, 0, 1) -> 0.5 0.5 1 in the picture, depth in the .exr between near and far), --ssaa
expect 0 -- "$tool" --ssaa 3 --size 48x48 --camera 0.5 0.5 4 0.5 0.5 0 "$data/cube.obj" -o "$tmp/f.png" \
  --depth "$tmp/f_depth.exr" --normals "$tmp/f_normals.png"
has "$(iinfo "$tmp/f_depth.exr")" "48 x   48, 1 channel, float"
awk -v z="$(pixel "$tmp/f_depth.exr" 24 24 0)" 'BEGIN { exit !(z > 2.99 && z < 3.01) }' && ok || fail "depth at the centre: $(pixel "$tmp/f_depth.exr" 24 24 0), wanted 3"
[ "$(pixel "$tmp/f_depth.exr" 1 1 0)" = 0.000000 ] && ok || fail "depth where nothing is drawn is not 0"
[ "$(pixel "$tmp/f_normals.png" 24 24 0) $(pixel "$tmp/f_normals.png" 24 24 2)" = "0.501961 1.000000" ] && ok \
  || fail "normal at the centre: $(pixel "$tmp/f_normals.png" 24 24 0) $(pixel "$tmp/f_normals.png" 24 24 2)"
fi
expect 2 -- "$tool" "$data/cube.obj" --out-dir "$tmp/od" --depth "$tmp/dd.png"; has "$err" "--depth and --normals go with -o"
expect 2 -- "$tool" "$data/cube.obj" -o "$tmp/x.png" --ssaa 17; has "$err" "--ssaa"
# --compare: three panels side by side over a label strip (a point light near the cube: the three
# shadings differ); the middle one is the render with
# that setting alone (pixel for pixel: oiiotool --diff of the crop); labels are drawn (white in the strip)
expect 0 -- "$tool" --compare shading --light 0.5 0.6 1.3 1 --size 40x30 "$data/cube.obj" -o "$tmp/cmp.png"
has "$(iinfo "$tmp/cmp.png")" "120 x   52, 4 channel"
expect 0 -- "$tool" --shading gouraud --light 0.5 0.6 1.3 1 --size 40x30 "$data/cube.obj" -o "$tmp/gouraud.png"
oiiotool "$tmp/cmp.png" --cut 40x30+40+0 -o "$tmp/cmp_mid.png"
has "$(oiiotool "$tmp/cmp_mid.png" "$tmp/gouraud.png" --diff 2>&1)" "PASS"
[ "$(oiiotool "$tmp/cmp.png" --cut 120x22+0+30 --printstats 2>/dev/null | awk '/Stats Max/ { print $3 }')" = 1.000000 ] \
  && ok || fail "--compare: no label in the strip"
expect 0 -- "$tool" --compare filter --filter nearest --size 40x30 "$data/cube.obj" -o "$tmp/cmpf.png"
expect 0 -- "$tool" --filter trilinear --size 40x30 "$data/cube.obj" -o "$tmp/tri.png"
oiiotool "$tmp/cmpf.png" --cut 40x30+80+0 -o "$tmp/cmpf_right.png"
has "$(oiiotool "$tmp/cmpf_right.png" "$tmp/tri.png" --diff 2>&1)" "PASS"
expect 2 -- "$tool" --compare lights "$data/cube.obj" -o "$tmp/x.png"; has "$err" "--compare wants"
# --dither: a flat colour between two bytes comes out as both (undithered: one value)
expect 0 -- "$tool" --gl --shading unlit --color 0.3931 0.3931 0.3931 --size 8x8 --camera 0.5 0.5 1.2 0.5 0.5 0 "$data/cube.obj" -o "$tmp/d0.png"
expect 0 -- "$tool" --dither --gl --shading unlit --color 0.3931 0.3931 0.3931 --size 8x8 --camera 0.5 0.5 1.2 0.5 0.5 0 "$data/cube.obj" -o "$tmp/d1.png"
[ "$(oiiotool "$tmp/d0.png" --printstats 2>/dev/null | awk '/Stats Min/ { a = $3 } /Stats Max/ { b = $3 } END { print (a == b) }')" = 1 ] && ok || fail "undithered flat colour not flat"
[ "$(oiiotool "$tmp/d1.png" --printstats 2>/dev/null | awk '/Stats Min/ { a = $3 } /Stats Max/ { b = $3 } END { print (b - a == 1) }')" = 1 ] && ok || fail "--dither: not two neighbouring values"
# the image may not overwrite a texture the MTL names
cp "$data/cube.obj" "$data/cube.mtl" "$data/checker.png" "$tmp/"; keep=$(cksum < "$tmp/checker.png")
expect 1 -- "$tool" "$tmp/cube.obj" -o "$tmp/checker.png"; has "$err" "would overwrite the input"
[ "$(cksum < "$tmp/checker.png")" = "$keep" ] && ok || fail "the texture was overwritten"
# a scene file: two cubes, unlit, GL mode, in front of a camera looking down -Z: red on
# the left, green on the right (its meshes relative to its folder)
mkdir -p "$tmp/sc/m"; cp "$data/cube.obj" "$data/cube.mtl" "$data/checker.png" "$tmp/sc/m/"
cat > "$tmp/sc/two.scene" <<'SCENE'
size 160 80
gl on
lighting off
camera eye 0 0 6 target 0 0 0 fovy 30 near 1 far 20
object m/cube.obj   # the unit cube from (0, 0, 0) to (1, 1, 1)
  translate -1.5 0 0
  translate -0.5 -0.5 -0.5
  color 1 0 0
object m/cube.obj
  translate 1 0 0
  rotate 30 0 1 0
  scale 1 1 1
  translate -0.5 -0.5 -0.5
  color 0 1 0
SCENE
expect 0 -- "$tool" --scene --json "$tmp/sc/two.scene" -o "$tmp/sc/two.png"; has "$out" '"objects":2'; has "$out" '"triangles":24'
[ "$(pixel "$tmp/sc/two.png" 40 40 0)" = 1.000000 ] && [ "$(pixel "$tmp/sc/two.png" 40 40 1)" = 0.000000 ] && ok || fail "no red cube on the left"
[ "$(pixel "$tmp/sc/two.png" 120 40 1)" = 1.000000 ] && [ "$(pixel "$tmp/sc/two.png" 120 40 0)" = 0.000000 ] && ok || fail "no green cube on the right"
[ "$(pixel "$tmp/sc/two.png" 80 5 3)" = 0.000000 ] && ok || fail "the background is covered"
printf 'size 10 10\nobject m/cube.obj\n  spin 3\n' > "$tmp/sc/bad.scene"
expect 1 -- "$tool" --scene "$tmp/sc/bad.scene" -o "$tmp/sc/bad.png"; has "$err" "$tmp/sc/bad.scene:3: unknown keyword 'spin'"
[ ! -e "$tmp/sc/bad.png" ] && ok || fail "a bad scene wrote an output"
# bad meshes named, nothing written
printf 'v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n' > "$tmp/nan.obj"
expect 1 -- "$tool" "$tmp/nan.obj" -o "$tmp/nan.png"; has "$err" "nan.obj"
[ ! -e "$tmp/nan.png" ] && ok || fail "an output was written for a NaN mesh"
finish texpreview
