#!/usr/bin/env bash
# Files named inside inputs are inputs too: an OBJ's MTL and the maps it
# names, a scene file's `object MESH` and `texture FILE`. An output that is
# one of them (by any name) is refused naming it, and nothing is written;
# texuv's MTL beside an output OBJ is where tk_mesh_write_obj puts it, even
# when a folder's name has a '.' ("dir.v2/mesh" -> "dir.v2/mesh.mtl").
# usage: refs.sh TOOLS_DIR DATA_DIR TMP
set -u
bin=$1 data=$2 tmp=$3/cli-refs.$$
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/lib.sh"
sum() { cksum < "$1"; }
# kept LABEL FILE SUM: FILE still has those bytes
kept() { [ "$(sum "$2")" = "$3" ] && ok || fail "$1: $2 changed"; }

d=$tmp/dir.v2; mkdir -p "$d"
cp "$data/cube.obj" "$d/in.obj"; cp "$data/checker.png" "$d/"
# the input names its MTL mesh.mtl: "-o dir.v2/mesh" would write exactly it
sed 's/^mtllib .*/mtllib mesh.mtl/' "$data/cube.obj" > "$d/in.obj"
cp "$data/cube.mtl" "$d/mesh.mtl"
mtl=$(sum "$d/mesh.mtl") png=$(sum "$d/checker.png")
expect 1 -- "$bin/texuv" "$d/in.obj" -o "$d/mesh"
has "$err" "texuv: $d/mesh.mtl: would overwrite the input $d/mesh.mtl"
kept "texuv -o dir.v2/mesh" "$d/mesh.mtl" "$mtl"
[ ! -e "$d/mesh" ] && ok || fail "texuv -o dir.v2/mesh: the OBJ written"
expect 1 -- "$bin/texconv" "$d/in.obj" -o "$d/mesh.obj"
has "$err" "would overwrite the input $d/mesh.mtl"; kept "texconv -o mesh.obj" "$d/mesh.mtl" "$mtl"
# an output over a map the MTL names (map_Kd checker.png)
grep -q "map_Kd checker.png" "$d/mesh.mtl" || fail "cube.mtl no longer names checker.png"
expect 1 -- "$bin/texpreview" --size 16x16 "$d/in.obj" -o "$d/checker.png"
has "$err" "would overwrite the input $d/checker.png"; kept "texpreview over map_Kd" "$d/checker.png" "$png"
# -o beside, through a '.' folder: written where the plan said
expect 0 -- "$bin/texuv" -q "$d/in.obj" -o "$d/out"
[ -s "$d/out" ] && [ -s "$d/out.mtl" ] && [ ! -e "$tmp/dir.mtl" ] && ok || fail "texuv -o dir.v2/out: $(ls "$d" "$tmp")"

# a scene's texture and mesh lines (a texture the MTL does not name)
cp "$data/cutout.png" "$d/wood.png"; wood=$(sum "$d/wood.png")
printf 'size 16 16\nobject in.obj\n  texture wood.png\n' > "$d/tex.scene"
expect 1 -- "$bin/texpreview" --scene "$d/tex.scene" -o "$d/wood.png"
has "$err" "would overwrite the input $d/wood.png"; kept "scene texture" "$d/wood.png" "$wood"
ln -sf wood.png "$d/alias.png"
expect 1 -- "$bin/texpreview" --scene "$d/tex.scene" -o "$d/alias.png"
has "$err" "would overwrite the input"; kept "scene texture by a symlink" "$d/wood.png" "$wood"
obj=$(sum "$d/in.obj")
expect 1 -- "$bin/texpreview" --scene "$d/tex.scene" -o "$d/in.obj"
has "$err" "would overwrite the input $d/in.obj"; kept "scene mesh" "$d/in.obj" "$obj"
[ -z "$(find "$tmp" -name '.texkit.tmp-*')" ] && ok || fail "temporary files left"
finish "inputs named by inputs"
