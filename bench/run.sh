#!/usr/bin/env bash
# Benchmarks, side by side with the peers Debian ships, in one run.
# usage: bench/run.sh [io]   (default: everything)
# Inputs are generated from ../shared/data/photo into build/bench-data.
set -euo pipefail
cd "$(dirname "$0")/.."
shared=${TK_SHARED_DATA:-$(cd .. && pwd)/shared/data}
scripts/setup.sh build >/dev/null
peers=(openimageio-tools)
missing=()
for p in "${peers[@]}"; do dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p"); done
[ ${#missing[@]} -eq 0 ] || { apt-get update -qq; DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null; }
data=build/bench-data
mkdir -p "$data"
# 4096x4096 RGBA8 PNG and RGB8, from the photos (made once)
[ -s "$data/photo4k_rgba.png" ] || oiiotool "$shared/photo/Elephants_3840x2160.jpg" --resize 4096x4096 \
    --ch R,G,B,A=1.0 -d uint8 -o "$data/photo4k_rgba.png"
[ -s "$data/photo4k_rgb.jpg" ] || oiiotool "$shared/photo/Elephants_3840x2160.jpg" --resize 4096x4096 -o "$data/photo4k_rgb.jpg"
[ -s "$data/photo4k_rgba.exr" ] || oiiotool "$data/photo4k_rgba.png" --colorconvert sRGB linear -d float -o "$data/photo4k_rgba.exr"

# best of 3 wall-clock seconds of a command
wall() {
  local best=999999
  for _ in 1 2 3; do
    local t0 t1
    t0=$(date +%s.%N); "$@" >/dev/null 2>&1; t1=$(date +%s.%N)
    best=$(echo "$t1 - $t0" | bc -l | awk -v b="$best" '{print ($1 < b) ? $1 : b}')
  done
  echo "$best"
}

what=${1:-all}
if [ "$what" = all ] || [ "$what" = io ]; then
  echo "== image I/O (in process; memcpy of the same bytes is the floor)"
  build/bench/bench_io "$data/photo4k_rgba.png" "$data/photo4k_rgb.jpg" "$data/photo4k_rgba.exr"
  echo
  echo "== whole command: PNG 4096^2 RGBA8 sRGB -> EXR half linear (best of 3, s)"
  t_tk=$(wall build/tools/texconv -q "$data/photo4k_rgba.png" -o /tmp/bench_tk.exr)
  t_oiio=$(wall oiiotool "$data/photo4k_rgba.png" --colorconvert sRGB linear -d half -o /tmp/bench_oiio.exr)
  printf "texconv %.2f s   oiiotool %.2f s   ratio oiiotool/texconv %.2f\n" "$t_tk" "$t_oiio" "$(echo "$t_oiio / $t_tk" | bc -l)"
  rm -f /tmp/bench_tk.exr /tmp/bench_oiio.exr
fi
