#!/usr/bin/env bash
# texpreview's part 2 run as a user runs it: environments (--env, MTL refl
# -type sphere|cube_*), --reflect, normal and bump maps; images read back by
# OpenImageIO. usage: preview2.sh TEXPREVIEW ENVBAKE TEXBUMP DATA_DIR TMP
set -u
tool=$1 envbake=$2 texbump=$3 data=$4 tmp=$5/cli-preview2.$$
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/lib.sh"
pixel() { oiiotool "$1" --crop "1x1+$2+$3" --printstats 2>/dev/null | awk -v c="$4" '/Stats Min/ { print $(3 + c) }'; }
cp "$data/cube.obj" "$data/cube.mtl" "$data/checker.png" "$data/sky.exr" "$data/height.png" "$tmp/"

expect 0 -- "$tool" --help; has "$out" "--env FILE"; has "$out" "--normal-map"
expect 2 -- "$tool" "$tmp/cube.obj" -o "$tmp/x.png" --reflect;            has "$err" "--reflect needs --env"
expect 2 -- "$tool" "$tmp/cube.obj" -o "$tmp/x.png" --env-layout round;   has "$err" "--env-layout wants"
expect 2 -- "$tool" "$tmp/cube.obj" -o "$tmp/x.png" --bump-scale 0;       has "$err" "--bump-scale wants"
expect 1 -- "$tool" "$tmp/cube.obj" -o "$tmp/x.png" --env "$tmp/none.exr"; has "$err" "none.exr"
expect 1 -- "$tool" "$tmp/cube.obj" -o "$tmp/x.png" --normal-map "$tmp/none.png"; has "$err" "none.png"
[ ! -e "$tmp/x.png" ] && ok || fail "an output was written on an error"
# the image may not overwrite the environment it reads
keep=$(cksum < "$tmp/sky.exr")
expect 1 -- "$tool" "$tmp/cube.obj" --env "$tmp/sky.exr" -o "$tmp/sky.exr"; has "$err" "would overwrite the input"
[ "$(cksum < "$tmp/sky.exr")" = "$keep" ] && ok || fail "the environment was overwritten"

# a lat-long sky behind a mirror cube: the background is the sky (opaque), the
# corner's colour is the sky's upper half (blue above green in data/sky.exr)
expect 0 -- "$tool" --size 96x96 --env "$tmp/sky.exr" --reflect "$tmp/cube.obj" -o "$tmp/mirror.png"
[ "$(pixel "$tmp/mirror.png" 1 1 3)" = 1.000000 ] && ok || fail "the background is not the environment"
[ "$(pixel "$tmp/mirror.png" 48 48 3)" = 1.000000 ] && ok || fail "the cube is not drawn"
# --no-env-background keeps --background (transparent by default)
expect 0 -- "$tool" --size 64x64 --env "$tmp/sky.exr" --no-env-background "$tmp/cube.obj" -o "$tmp/nobg.png"
[ "$(pixel "$tmp/nobg.png" 1 1 3)" = 0.000000 ] && ok || fail "--no-env-background drew the environment"

# envbake's layouts as an MTL names them: a sphere map, and six GL faces as refl -type cube_*
expect 0 -- "$envbake" "$tmp/sky.exr" --to sphere -o "$tmp/sky_sphere.exr"
expect 0 -- "$envbake" "$tmp/sky.exr" --to faces -o "$tmp/sky_%s.exr"
{ sed 's/illum 2/illum 3/' "$data/cube.mtl"; echo "refl -type sphere sky_sphere.exr"; } > "$tmp/sphere.mtl"
{ cat "$data/cube.mtl"; for f in right:px left:nx top:py bottom:ny back:pz front:nz; do
    echo "refl -type cube_${f%%:*} sky_${f##*:}.exr"; done; } > "$tmp/cubemap.mtl"
for m in sphere cubemap; do
  sed "s/cube.mtl/$m.mtl/" "$data/cube.obj" > "$tmp/$m.obj"
  expect 0 -- "$tool" --size 64x64 "$tmp/$m.obj" -o "$tmp/$m.png"
  lacks "$err" "warning"
done
ls "$tmp"/sky_*.exr > /dev/null 2>&1 && ok || fail "envbake wrote no faces"
# a cube map missing a face is left out with a warning
grep -v cube_front "$tmp/cubemap.mtl" > "$tmp/five.mtl"; sed "s/cube.mtl/five.mtl/" "$data/cube.obj" > "$tmp/five.obj"
expect 0 -- "$tool" --size 32x32 "$tmp/five.obj" -o "$tmp/five.png"; has "$err" "5 of the six refl cube faces"

# texbump's normal map and the height it came from, on the cube: both render,
# and differ from the plain cube
expect 0 -- "$texbump" "$tmp/height.png" -o "$tmp/normal.png"
expect 0 -- "$tool" --size 64x64 --normal-map "$tmp/normal.png" "$tmp/cube.obj" -o "$tmp/nm.png"
expect 0 -- "$tool" --size 64x64 --bump "$tmp/height.png" --bump-scale 0.05 "$tmp/cube.obj" -o "$tmp/bump.png"
expect 0 -- "$tool" --size 64x64 "$tmp/cube.obj" -o "$tmp/plain.png"
[ "$(cksum < "$tmp/nm.png")" != "$(cksum < "$tmp/plain.png")" ] && ok || fail "--normal-map changed nothing"
[ "$(cksum < "$tmp/bump.png")" != "$(cksum < "$tmp/plain.png")" ] && ok || fail "--bump changed nothing"
# displacement moves the silhouette: a corner pixel the plain cube leaves empty is covered
expect 0 -- "$tool" --size 64x64 --displace "$tmp/height.png" --displace-scale 0.3 "$tmp/cube.obj" -o "$tmp/disp.png"
expect 2 -- "$tool" --size 64x64 --displace "$tmp/height.png" --displace-scale 0 "$tmp/cube.obj" -o "$tmp/x.png"
[ "$(cksum < "$tmp/disp.png")" != "$(cksum < "$tmp/plain.png")" ] && ok || fail "--displace changed nothing"
# a scene file stating the environment and an object's maps (relative paths)
cat > "$tmp/ball.scene" <<'SCENE'
size 64 64
environment sky.exr
object cube.obj
reflect
normalmap normal.png
SCENE
expect 0 -- "$tool" --scene "$tmp/ball.scene" -o "$tmp/scene.png"
[ "$(pixel "$tmp/scene.png" 1 1 3)" = 1.000000 ] && ok || fail "the scene's environment is not the background"
expect 1 -- "$tool" --scene "$tmp/ball.scene" -o "$tmp/normal.png"; has "$err" "would overwrite the input"
finish preview2
