#!/usr/bin/env bash
# The demo's last step: the bundled cube rendered by texpreview with what the
# other tools made of the bundled data (texuv's atlas, texmip's chain,
# texbump's normal map, envbake's environments), side by side, and an
# index.html beside the pictures with a caption each.
# usage: scripts/demo_renders.sh TOOLS_DIR DATA_DIR OUT_DIR
set -euo pipefail
bin=$1 data=$2 out=$3
mkdir -p "$out/render" "$out/render/inputs"
in=$out/render/inputs
# what the renders use, made by the other tools
"$bin/texmip" -q --wrap repeat "$data/checker.png" -o "$in/checker.tx"
"$bin/texbump" -q --wrap repeat --strength 8 "$data/height.png" -o "$in/height_normal.png"
"$bin/envbake" -q "$data/sky.exr" -o "$in/sky_cube.exr"
"$bin/envbake" -q "$data/sky.exr" --to sphere -o "$in/sky_sphere.exr"
"$bin/texuv" -q "$data/cube.obj" -o "$in/cube_atlas.obj"
captions=$out/render/captions.txt
: > "$captions"
# render NAME "CAPTION" texpreview-arguments...
render() {
  local name=$1 caption=$2
  shift 2
  "$bin/texpreview" -q --size 256x256 "$@" -o "$out/render/$name.png"
  echo "$name.png|$caption" >> "$captions"
}
cube=$data/cube.obj
row() { echo "#|$1" >> "$captions"; }
row "Shading: flat | Gouraud | Phong (one light, Ks 0.5, Ns 32)"
render flat "flat: lit once per face" --shading flat "$cube"
render gouraud "Gouraud: lit at the vertices" --shading gouraud "$cube"
render phong "Phong: lit at every pixel" --shading phong "$cube"
row "Filters on texmip's chain of the checker, seen at a grazing angle"
cam=(--camera 2.2 0.35 1.2 0 0 0)
render nearest "nearest" "${cam[@]}" --texture "$in/checker.tx" --filter nearest --mag-filter nearest "$cube"
render bilinear "bilinear (no mips: aliasing)" "${cam[@]}" --texture "$in/checker.tx" --filter linear "$cube"
render trilinear "trilinear (texmip's levels)" "${cam[@]}" --texture "$in/checker.tx" --filter linear_mipmap_linear "$cube"
row "Relief from data/height.png: texbump's normal map | bump mapping | displacement (the silhouette moves)"
render normal_map "texbump's normal map (tangent space, +Y)" --normal-map "$in/height_normal.png" "$cube"
render bump "Blinn bump mapping of the height" --bump "$data/height.png" --bump-scale 0.05 "$cube"
render displaced "displacement: the surface cut to about a pixel and moved" --displace "$data/height.png" --displace-scale 0.1 "$cube"
row "envbake's environments: a mirror cube in the sphere map | in the cube map; the atlas"
render env_sphere "mirror in envbake's sphere map" --env "$in/sky_sphere.exr" --env-layout sphere --reflect "$cube"
render env_cube "mirror in envbake's OpenEXR cube" --env "$in/sky_cube.exr" --reflect "$cube"
render uv_checker "texuv's atlas on the cube with the checker (seams where squares break)" --texture "$data/checker.png" "$in/cube_atlas.obj"
# index.html: a row per "#" line, a figure per picture
{
  echo '<!doctype html><html><head><meta charset="utf-8"><title>texkit demo</title>'
  echo '<style>body{font-family:sans-serif;background:#222;color:#ddd}figure{display:inline-block;margin:6px}img{background:#444}</style></head><body>'
  echo '<h1>texkit: the bundled data through every tool</h1>'
  while IFS='|' read -r file caption; do
    if [ "$file" = "#" ]; then echo "<h2>$caption</h2>"; continue; fi
    echo "<figure><img src=\"$file\" width=\"256\" height=\"256\" alt=\"$caption\"><figcaption>$caption</figcaption></figure>"
  done < "$captions"
  echo '</body></html>'
} > "$out/render/index.html"
echo "demo: $(grep -vc '^#' "$captions") pictures and $out/render/index.html"
