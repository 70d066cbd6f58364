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

echo
echo "demo: wrote $(find "$out" -type f | wc -l) files to $out (report: $out/report.txt)"
