#!/usr/bin/env bash
# The main job on the bundled data: installs what is missing, builds, then
# runs every stage on data/ and writes the results and a report to out/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh build >/dev/null
out=out/demo
rm -rf "$out"
mkdir -p "$out"
bin=build/tools

# 1. read every bundled image and mesh, write converted copies, report
"$bin/texconv" --out-dir "$out/converted" data/*.png data/*.exr data/*.obj | tee "$out/report.txt"
# float copies of the 8-bit colour images, linearized on the way
"$bin/texconv" -q --out-dir "$out/converted" -t exr data/checker.png data/cutout.png
"$bin/texconv" --json --out-dir "$out/converted" data/*.png data/*.exr data/*.obj > "$out/report.json"

# 2. mip chains: a mip-mapped .tx per image, level files and a contact sheet
"$bin/texmip" --out-dir "$out/mip" --wrap repeat data/checker.png | tee -a "$out/report.txt"
"$bin/texmip" --out-dir "$out/mip" -t exr --alpha-coverage 0.5 data/cutout.png | tee -a "$out/report.txt"
"$bin/texmip" --data --wrap repeat data/height.png -o "$out/mip/height.tx" | tee -a "$out/report.txt"
"$bin/texmip" -q data/cutout.png -o "$out/mip/cutout.dds"
"$bin/texmip" -q --filter lanczos3 data/checker.png -o "$out/mip/checker_level%d.png" \
    --contact-sheet "$out/mip/checker_levels.png"
"$bin/texmip" -q data/cutout.png -o "$out/mip/cutout.tx" --contact-sheet "$out/mip/cutout_levels.png"

# 3. normal maps from the height map (and a lit preview), and back to height
mkdir -p "$out/bump"
"$bin/texbump" --wrap repeat --strength 8 data/height.png -o "$out/bump/height_normal.png" \
    --preview "$out/bump/height_normal_lit.png" | tee -a "$out/report.txt"
"$bin/texbump" --to height --wrap repeat --strength 8 "$out/bump/height_normal.png" -o "$out/bump/height_back.exr" \
    | tee -a "$out/report.txt"

# 4. the sky panorama as an OpenEXR cube, a cross, six face files and a sphere map
mkdir -p "$out/env"
"$bin/envbake" data/sky.exr -o "$out/env/sky_cube.exr" | tee -a "$out/report.txt"
"$bin/envbake" data/sky.exr --to hcross -o "$out/env/sky_cross.exr" | tee -a "$out/report.txt"
"$bin/envbake" data/sky.exr --to faces -o "$out/env/sky_%s.exr" | tee -a "$out/report.txt"
"$bin/envbake" "$out/env/sky_%s.exr" --to sphere -o "$out/env/sky_sphere.exr" | tee -a "$out/report.txt"

# 5. a u-v atlas of the bundled cube, its layout picture, and a render of the textured cube
mkdir -p "$out/uv" "$out/preview"
"$bin/texuv" data/cube.obj -o "$out/uv/cube_atlas.obj" --layout "$out/uv/cube_layout.png" | tee -a "$out/report.txt"
"$bin/texpreview" data/cube.obj -o "$out/preview/cube.png" --size 512x512 | tee -a "$out/report.txt"
"$bin/texpreview" data/cube.obj -o "$out/preview/cube_gouraud.png" --size 512x512 --shading gouraud | tee -a "$out/report.txt"

# 6. the cube rendered with all of it, side by side, and an index.html with a caption per picture
scripts/demo_renders.sh "$bin" data "$out" | tee -a "$out/report.txt"

echo
echo "demo: open $out/render/index.html"
echo "demo: wrote $(find "$out" -type f | wc -l) files to $out (report: $out/report.txt)"
