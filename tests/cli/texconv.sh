#!/usr/bin/env bash
# texconv run as a user runs it: exit codes, messages, what is written and
# what is not. usage: texconv.sh TEXCONV SHARED_DATA TMP
set -u
tool=$1 data=$2 tmp=$3/cli-texconv.$$
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/lib.sh"

# help and version go to stdout, exit 0
expect 0 -- "$tool" --help;  has "$out" "usage: texconv"; has "$out" "--out-dir"; [ -z "$err" ] && ok || fail "help wrote to stderr"
expect 0 -- "$tool" -h;      has "$out" "usage: texconv"
expect 0 -- "$tool" --version; has "$out" "texconv (texkit) 0.1.0"
# usage errors: exit 2, a hint, nothing on stdout
expect 2 -- "$tool";                 has "$err" "no input"; has "$err" "Try 'texconv --help'"
expect 2 -- "$tool" --bogus x.png;   has "$err" "Try 'texconv --help'"
expect 2 -- "$tool" a.png b.png -o c.png; has "$err" "-o takes one input"
expect 2 -- "$tool" a.png;           has "$err" "either -o OUTPUT or --out-dir"
expect 2 -- "$tool" -j x a.png -o b.png; has "$err" "-j wants a whole number"
expect 2 -- "$tool" --format u9 a.png -o b.png; has "$err" "--format wants"
expect 2 -- "$tool" --feature-angle nan a.obj -o b.obj; has "$err" "--feature-angle wants degrees"

# a good image: converted, reported, tagged
expect 0 -- "$tool" "$data/obj/SpiderTex.jpg" -o "$tmp/spider.png"
has "$out" "SpiderTex.jpg: image 249x250 RGB u8 sRGB -> $tmp/spider.png"; [ -s "$tmp/spider.png" ] && ok || fail "no output"
# to EXR: linear half by default
expect 0 -- "$tool" "$data/obj/SpiderTex.jpg" -o "$tmp/spider.exr"
expect 0 -- "$tool" --json "$tmp/spider.exr" -o "$tmp/spider2.tif"
has "$out" '"format":"f16"'; has "$out" '"colorspace":"linear"'
python3 -c 'import json,sys; d=json.loads(sys.argv[1]); assert d["width"]==249 and d["kind"]=="image"' "$out" && ok || fail "--json is not JSON: $out"
# a mesh: counts and an OBJ copy
expect 0 -- "$tool" "$data/mesh/rotor.off" -o "$tmp/rotor.obj"
has "$out" "600 vertices, 1200 triangles"; grep -q '^f ' "$tmp/rotor.obj" && ok || fail "rotor.obj has no faces"
# an OBJ whose mtllib is a FIFO: a warning, no hang (a probe by open() blocked on it)
mkdir -p "$tmp/mtlfifo"; mkfifo "$tmp/mtlfifo/cube.mtl"
printf 'mtllib cube.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' > "$tmp/mtlfifo/cube.obj"
expect 0 -- timeout 30 "$tool" "$tmp/mtlfifo/cube.obj" -o "$tmp/mtlfifo_out.obj"; has "$err" "cube.mtl cannot be read"
# a mesh written as anything but OBJ: refused, naming the output, nothing written
expect 1 -- "$tool" "$data/mesh/rotor.off" -o "$tmp/rotor.ply"; has "$err" "rotor.ply: texconv writes meshes as OBJ only"
[ ! -e "$tmp/rotor.ply" ] && ok || fail "an OBJ was written as rotor.ply"
# degenerate faces (a vertex named twice): a warning naming the file, the copy written
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\nf 1 2 2\nf 1 1 1\n' > "$tmp/degenerate.obj"
expect 0 -- "$tool" "$tmp/degenerate.obj" -o "$tmp/degenerate_out.obj"
has "$err" "$tmp/degenerate.obj: 2 of 4 faces name a vertex twice"
[ "$(grep -c '^f ' "$tmp/degenerate_out.obj")" = 4 ] && ok || fail "degenerate.obj: the copy lacks faces"
# quiet: nothing on stdout or stderr
expect 0 -- "$tool" -q "$data/obj/box_longline.obj" -o "$tmp/box.obj"; [ -z "$out$err" ] && ok || fail "-q printed: $out$err"
# not a terminal: no progress line (no carriage returns)
expect 0 -- "$tool" "$data/photo/RainDrops.jpg" -o "$tmp/rain.tif"; lacks "$err" $'\r'

# bad inputs: "texconv: FILE: problem", exit 1, nothing written
expect 1 -- "$tool" "$tmp/missing.png" -o "$tmp/m.png"; has "$err" "texconv: $tmp/missing.png: No such file"
[ -e "$tmp/m.png" ] && fail "output written for a missing input" || ok
: > "$tmp/empty.png"
expect 1 -- "$tool" "$tmp/empty.png" -o "$tmp/e.png"; has "$err" "texconv: $tmp/empty.png:"
[ -e "$tmp/e.png" ] && fail "output written for an empty input" || ok
head -c 3000 "$tmp/spider.png" > "$tmp/trunc.png"
cp "$tmp/trunc.png" "$tmp/trunc.before"
echo "old" > "$tmp/t.png"
expect 1 -- "$tool" "$tmp/trunc.png" -o "$tmp/t.png"; has "$err" "texconv: $tmp/trunc.png:"
[ "$(cat "$tmp/t.png")" = "old" ] && ok || fail "existing output changed by a failed run"
cmp -s "$tmp/trunc.png" "$tmp/trunc.before" && ok || fail "input modified"
printf 'v 0 0 0\nf 1 2 3\n' > "$tmp/badidx.obj"
expect 1 -- "$tool" "$tmp/badidx.obj" -o "$tmp/bi.obj"; has "$err" "badidx.obj:2: vertex index 2 out of range"
[ -e "$tmp/bi.obj" ] && fail "output written for a bad mesh" || ok
# a batch with one bad file: the rest are done, exit 1, a summary
expect 1 -- "$tool" --out-dir "$tmp/batch" "$data/obj/SpiderTex.jpg" "$tmp/missing.png" "$data/mesh/knot.off"
[ -s "$tmp/batch/SpiderTex.png" ] && [ -s "$tmp/batch/knot.obj" ] && ok || fail "batch did not convert the good inputs"
has "$err" "1 of 3 inputs failed"
ls -a "$tmp" "$tmp/batch" | grep -q '\.tmp-' && fail "temporary files left behind" || ok
# -u (tools/uptodate.c, as texmip's): a second run skips an EXR or TIFF made
# with the same options; other options, or a PNG (no options recorded), are
# made again
in="$data/obj/SpiderTex.jpg"
for ext in exr tif; do
  expect 0 -- "$tool" -u "$in" -o "$tmp/u.$ext"; lacks "$out" "up to date"
  expect 0 -- "$tool" -u "$in" -o "$tmp/u.$ext"; has "$out" "up to date"
  expect 0 -- "$tool" -u --format f32 "$in" -o "$tmp/u.$ext"; lacks "$out" "up to date"
done
expect 0 -- "$tool" -u "$in" -o "$tmp/u.png"
expect 0 -- "$tool" -u "$in" -o "$tmp/u.png"; lacks "$out" "up to date"

# values that are not values: usage errors
expect 2 -- "$tool" --feature-angle nan "$data/mesh/rotor.off" -o "$tmp/r.obj"; has "$err" "--feature-angle wants"
expect 2 -- "$tool" --from bogus "$data/obj/SpiderTex.jpg" -o "$tmp/s.png"; has "$err" "--from: 'bogus'"
# a mesh's MTL is an input, and the MTL written beside an OBJ an output
m=$tmp/mesh; mkdir -p "$m"; cp "$data/obj/spider.obj" "$data/obj/spider.mtl" "$data/obj/SpiderTex.jpg" "$m/"
keep=$(cat "$m/spider.obj" "$m/spider.mtl" | cksum)
expect 1 -- "$tool" "$m/spider.obj" -o "$m/spider.OBJ"; has "$err" "texconv: $m/spider.mtl: would overwrite the input $m/spider.mtl"
[ -e "$m/spider.OBJ" ] && fail "spider.OBJ written over its own MTL" || ok
expect 1 -- "$tool" --out-dir "$m" "$m/spider.obj"; has "$err" "would overwrite the input"
expect 1 -- "$tool" "$m/spider.obj" -o "$m/spider.mtl"; has "$err" "texconv: $m/spider.mtl: "
[ "$(cat "$m/spider.obj" "$m/spider.mtl" | cksum)" = "$keep" ] && ok || fail "the mesh or its MTL changed"
expect 0 -- "$tool" -q "$m/spider.obj" -o "$m/copy.obj"; [ -s "$m/copy.mtl" ] && ok || fail "copy.mtl not written"
# --json: names escaped, the text strict UTF-8
odd=$(printf '%s/q"\\\001\377.png' "$tmp")
expect 0 -- "$tool" --json "$data/obj/SpiderTex.jpg" -o "$odd"
python3 -c 'import json,os,sys; d=json.loads(open(sys.argv[1],"rb").read().decode("utf-8")); assert os.fsencode(d["output"]) == os.fsencode(sys.argv[2]), d["output"]' "$tmp/out" "$odd" && ok || fail "--json name: $out"

finish "texconv cli"
