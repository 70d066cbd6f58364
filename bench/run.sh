#!/usr/bin/env bash
# Benchmarks, side by side with the peers Debian ships, in one run.
# usage: bench/run.sh [io|mip|bump|env|uv|raster]   (default: everything)
# Inputs are generated from ../shared/data/photo into build/bench-data.
set -euo pipefail
cd "$(dirname "$0")/.."
shared=${TK_SHARED_DATA:-$(cd .. && pwd)/shared/data}
peers=(openimageio-tools libnvtt-bin libstb-dev libfilament-tools bc)
missing=()
for p in "${peers[@]}"; do dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p"); done
[ ${#missing[@]} -eq 0 ] || { apt-get update -qq; DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null; }
scripts/setup.sh build >/dev/null
data=build/bench-data
mkdir -p "$data"
# 4096x4096 RGBA8 PNG and RGB8, from the photos (made once)
[ -s "$data/photo4k_rgba.png" ] || oiiotool "$shared/photo/Elephants_3840x2160.jpg" --resize 4096x4096 \
    --ch R,G,B,A=1.0 -d uint8 -o "$data/photo4k_rgba.png"
[ -s "$data/photo4k_rgb.jpg" ] || oiiotool "$shared/photo/Elephants_3840x2160.jpg" --resize 4096x4096 -o "$data/photo4k_rgb.jpg"
[ -s "$data/photo8k_rgb.png" ] || oiiotool "$shared/photo/Elephants_3840x2160.jpg" --resize 8192x8192 -d uint8 -o "$data/photo8k_rgb.png"
[ -s "$data/height4k_16.png" ] || oiiotool "$shared/photo/Elephants_3840x2160.jpg" --resize 4096x4096 --ch R -d uint16 \
    -o "$data/height4k_16.png"
[ -s "$data/pano4k.exr" ] || oiiotool "$shared/env/forest.exr" --resize 4096x2048 -d float --compression zip -o "$data/pano4k.exr"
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

if [ "$what" = all ] || [ "$what" = mip ]; then
  echo
  echo "== mip chain in memory (MP/s of level 0; the floor: a memcpy of every level's bytes)"
  echo "-- 4096^2 RGBA8 sRGB, alpha-weighted"
  build/bench/bench_mip "$data/photo4k_rgba.png" box lanczos3 kaiser
  echo "-- the same at the AVX2 level (TK_SIMD=avx2: gathers instead of AVX-512 byte permutes, 8-float vectors)"
  TK_SIMD=avx2 build/bench/bench_mip "$data/photo4k_rgba.png" box lanczos3 | tail -n +3
  [ -x build/bench/bench_stb ] && build/bench/bench_stb "$data/photo4k_rgba.png"
  echo "-- 8192^2 RGB8 sRGB"
  build/bench/bench_mip "$data/photo8k_rgb.png" box lanczos3
  echo "-- 4096^2 RGBA float, linear"
  build/bench/bench_mip "$data/photo4k_rgba.exr" box lanczos3
  echo
  echo "== mip chain end to end: file in -> mip-mapped file out (best of 2, s; x decode: texmip over"
  echo "   decoding the input alone, in process, best of 3)"
  printf "%-22s %-26s %9s %9s %9s %9s\n" input job texmip peer "peer/ours" "x decode"
  run_pair() { # label input ours... -- peer...
    local label=$1 input=$2; shift 2
    local ours=() peer=()
    while [ "$1" != "--" ]; do ours+=("$1"); shift; done; shift
    peer=("$@")
    local a b best=999
    a=$(wall2 "${ours[@]}"); b=$(wall2 "${peer[@]}")
    printf "%-22s %-26s %9.2f %9.2f %9.2f %9.2f\n" "$(basename "$input")" "$label" "$a" "$b" "$(echo "$b / $a" | bc -l)" \
      "$(echo "$a / $decode" | bc -l)"
  }
  wall2() { local best=999999; for _ in 1 2; do local t0 t1; t0=$(date +%s.%N); "$@" >/dev/null 2>&1; t1=$(date +%s.%N);
            best=$(echo "$t1 - $t0" | bc -l | awk -v b="$best" '{print ($1 < b) ? $1 : b}'); done; echo "$best"; }
  for f in photo4k_rgba.png photo8k_rgb.png photo4k_rgba.exr; do
    in="$data/$f"
    decode=$(build/bench/bench_io --read-only "$in" | awk '/read \(decode\)/ {print $4 / 1000; exit}')
    run_pair "box -> .tx vs maketx" "$in" build/tools/texmip -q "$in" -o /tmp/b_tk.tx -- maketx --filter box "$in" -o /tmp/b_mk.tx
    run_pair "lanczos3 -> .tx vs maketx" "$in" build/tools/texmip -q --filter lanczos3 "$in" -o /tmp/b_tk.tx -- maketx --filter lanczos3 "$in" -o /tmp/b_mk.tx
    run_pair "box -> .exr vs maketx" "$in" build/tools/texmip -q "$in" -o /tmp/b_tk.exr -- maketx --filter box "$in" -o /tmp/b_mk.exr
    run_pair "box -> .tx none vs maketx" "$in" build/tools/texmip -q --compression none "$in" -o /tmp/b_tk.tx -- \
      maketx --filter box --compression none "$in" -o /tmp/b_mk.tx
    case "$f" in *.png)
      run_pair "box -> .dds vs nvcompress" "$in" build/tools/texmip -q "$in" -o /tmp/b_tk.dds -- nvcompress -rgb -nocuda "$in" /tmp/b_nv.dds ;;
    esac
  done
  echo
  echo "== a batch: 4 x 4096^2 RGBA8 PNG -> .tx (texmip: one command; maketx: xargs -P $(nproc), as pipelines run it)"
  mkdir -p /tmp/b_batch /tmp/b_out_tk /tmp/b_out_mk
  for i in 1 2 3 4; do cp "$data/photo4k_rgba.png" /tmp/b_batch/p$i.png; done
  t_tk=$(wall build/tools/texmip -q --out-dir /tmp/b_out_tk /tmp/b_batch/p1.png /tmp/b_batch/p2.png /tmp/b_batch/p3.png /tmp/b_batch/p4.png)
  mk_batch() { printf '%s\n' /tmp/b_batch/p1.png /tmp/b_batch/p2.png /tmp/b_batch/p3.png /tmp/b_batch/p4.png |
               xargs -P "$(nproc)" -I{} sh -c 'maketx --filter box "$1" -o /tmp/b_out_mk/$(basename "$1" .png).tx' _ {}; }
  t_mk=$(wall mk_batch)
  printf "texmip %.2f s   maketx %.2f s   ratio maketx/texmip %.2f   (%.1f MP/s of input)\n" "$t_tk" "$t_mk" \
    "$(echo "$t_mk / $t_tk" | bc -l)" "$(echo "4 * 16.777216 / $t_tk" | bc -l)"
  rm -rf /tmp/b_batch /tmp/b_out_tk /tmp/b_out_mk
  echo
  echo "== many small textures: 32 x 1024^2 RGBA8 PNG -> .tx, one process per file (xargs -P $(nproc)), as most pipelines run them"
  mkdir -p /tmp/b_small /tmp/b_out_tk /tmp/b_out_mk
  [ -s "$data/photo1k_rgba.png" ] || oiiotool "$data/photo4k_rgba.png" --resize 1024x1024 -o "$data/photo1k_rgba.png"
  for i in $(seq 1 32); do cp "$data/photo1k_rgba.png" /tmp/b_small/s$i.png; done
  per_file() { # tool
    ls /tmp/b_small/*.png | xargs -P "$(nproc)" -I{} sh -c "$1" _ {}; }
  t_tk=$(wall per_file 'build/tools/texmip -q "$1" -o /tmp/b_out_tk/$(basename "$1" .png).tx')
  t_mk=$(wall per_file 'maketx --filter box "$1" -o /tmp/b_out_mk/$(basename "$1" .png).tx')
  t_one=$(wall build/tools/texmip -q --out-dir /tmp/b_out_tk /tmp/b_small/*.png)
  printf "texmip per file %.2f s   maketx per file %.2f s   ratio %.2f   texmip in one command %.2f s\n" \
    "$t_tk" "$t_mk" "$(echo "$t_mk / $t_tk" | bc -l)" "$t_one"
  rm -rf /tmp/b_small /tmp/b_out_tk /tmp/b_out_mk
  echo
  echo "decode alone (the floor for end to end):"
  build/bench/bench_io --read-only "$data/photo4k_rgba.png" "$data/photo8k_rgb.png" "$data/photo4k_rgba.exr"
  echo "startup alone (texmip loads OpenImageIO only when a file needs it; maketx links its ~260 libraries):"
  printf "texmip -V %.2f s   maketx --help %.2f s\n" "$(wall build/tools/texmip -V)" "$(wall maketx --help)"
  rm -f /tmp/b_tk.tx /tmp/b_mk.tx /tmp/b_tk.dds /tmp/b_nv.dds /tmp/b_tk.exr /tmp/b_mk.exr
fi

if [ "$what" = all ] || [ "$what" = bump ]; then
  echo
  echo "== height map to normal map, 4096^2 16-bit (in memory: x floor is over a memcpy of the input and output bytes)"
  floor_out=$(build/bench/bench_bump "$data/height4k_16.png")
  echo "$floor_out"
  t_io=$(echo "$floor_out" | awk '/^I\/O floor/ {print $(NF-1)}')
  echo "-- end to end (best of 3, s): texbump against its I/O floor (the line above: read the height, write its RGB8"
  echo "   normal map as PNG), and the peers on the same input (one run each), each ratio over texbump's"
  t_tk=$(wall build/tools/texbump -q --format u8 "$data/height4k_16.png" -o /tmp/b_tk_n.png)
  # the peers take 10-25 s a run: one run each (their noise is small beside that)
  once() { local t0; t0=$(date +%s.%N); "$@" >/dev/null 2>&1; echo "$(date +%s.%N) - $t0" | bc -l; }
  t_nv=$(once nvcompress -tonormal -rgb -nocuda "$data/height4k_16.png" /tmp/b_nv_n.dds)
  printf "normals:    texbump %.2f s (x%.2f its I/O floor)   nvcompress -tonormal %.2f s (x%.2f)\n" "$t_tk" \
    "$(echo "$t_tk / $t_io" | bc -l)" "$t_nv" "$(echo "$t_nv / $t_tk" | bc -l)"
  t_tb=$(wall build/tools/texbump -q --to bumpslopes "$data/height4k_16.png" -o /tmp/b_tk_bs.exr)
  t_mk=$(once maketx --bumpslopes "$data/height4k_16.png" -o /tmp/b_mk_bs.exr)
  printf "bumpslopes: texbump --to bumpslopes %.2f s   maketx --bumpslopes %.2f s (x%.2f)\n" "$t_tb" "$t_mk" \
    "$(echo "$t_mk / $t_tb" | bc -l)"
  rm -f /tmp/b_tk_n.png /tmp/b_nv_n.dds /tmp/b_mk_bs.exr /tmp/b_tk_bs.exr
fi

if [ "$what" = all ] || [ "$what" = env ]; then
  echo
  echo "== environment: 4096x2048 float lat-long -> six 1024^2 faces"
  build/bench/bench_env "$data/pano4k.exr"
  # end to end, each tool once per job, by CPU time (user + sys of the process
  # and its threads: fair on a loaded machine) and wall time; cmft (BSD,
  # not in Debian) when CMFT_BIN names a build of github:dariomanesku/cmft
  # (it reads no EXR: its input is the same panorama as .hdr, made once)
  cpu() { /usr/bin/time -f "%U %S %e" "$@" 2>&1 >/dev/null | tail -1 | awk '{printf "%.2f %.2f", $1 + $2, $3}'; }
  line() { printf "  %-34s %6s s CPU %6s s wall" "$1" $2; [ -n "${3:-}" ] && printf "   x%.2f envbake's CPU" "$(echo "$(echo $2 | cut -d' ' -f1) / $3" | bc -l)"; echo; }
  e=/tmp/b_env && rm -rf $e && mkdir -p $e/cm $e/cmld $e/cmirr
  [ -z "${CMFT_BIN:-}" ] || [ -s "$data/pano4k.hdr" ] || oiiotool "$data/pano4k.exr" -o "$data/pano4k.hdr"
  cmft=("${CMFT_BIN:-cmft}" --silent --numCpuProcessingThreads 2 --useOpenCL false) # a command, not a function: /usr/bin/time runs it
  echo "-- lat-long -> six 1024^2 faces"
  t=$(cpu build/tools/envbake -q --to faces "$data/pano4k.exr" -o "$e/tk_%s.exr"); tk=${t% *}; line "envbake (EXR float)" "$t"
  line "cmgen --extract (EXR)" "$(cpu cmgen -q --format=exr --size=1024 --extract=$e/cm "$data/pano4k.exr")" "$tk"
  [ -z "${CMFT_BIN:-}" ] || line "cmft (HDR)" "$(cpu "${cmft[@]}" --input "$data/pano4k.hdr" --filter none --dstFaceSize 1024 --output0 $e/cmft_f --output0params hdr,rgbe,facelist)" "$tk"
  echo "-- six 1024^2 faces -> 4096x2048 lat-long"
  t=$(cpu build/tools/envbake -q --to latlong "$e/tk_%s.exr" -o "$e/ll.exr"); tk=${t% *}; line "envbake" "$t"
  [ -z "${CMFT_BIN:-}" ] || line "cmft (HDR faces)" "$(cpu "${cmft[@]}" --inputFacePosX $e/cmft_f_posx.hdr --inputFaceNegX $e/cmft_f_negx.hdr \
      --inputFacePosY $e/cmft_f_posy.hdr --inputFaceNegY $e/cmft_f_negy.hdr --inputFacePosZ $e/cmft_f_posz.hdr \
      --inputFaceNegZ $e/cmft_f_negz.hdr --filter none --output0 $e/cmft_ll --output0params hdr,rgbe,latlong)" "$tk"
  echo "-- glossy chain of a 256^2 cube, every mip (GGX for envbake from 256^2 faces and cmgen from the panorama, Phong for cmft)"
  build/tools/envbake -q --to faces --size 256 "$data/pano4k.exr" -o "$e/s_%s.exr"
  t=$(cpu build/tools/envbake -q --specular ggx "$e/s_%s.exr" -o "$e/g_%d.exr"); tk=${t% *}; line "envbake --specular ggx" "$t"
  line "cmgen --ibl-ld" "$(cpu cmgen -q --format=exr --size=256 --ibl-ld=$e/cmld "$data/pano4k.exr")" "$tk"
  [ -z "${CMFT_BIN:-}" ] || line "cmft --filter radiance (phong)" "$(cpu "${cmft[@]}" --input "$data/pano4k.hdr" --filter radiance --srcFaceSize 256 \
      --dstFaceSize 256 --excludeBase false --mipCount 9 --glossScale 10 --glossBias 1 --lightingModel phongbrdf \
      --output0 $e/cmft_rad --output0params dds,rgba16f,cubemap)" "$tk"
  echo "-- SH (9 coefficients) and a 32^2 irradiance cube"
  t=$(cpu build/tools/envbake -q --size 16 --sh $e/sh.json --irradiance $e/irr.exr "$data/pano4k.exr" -o "$e/small.exr"); tk=${t% *}
  line "envbake --sh --irradiance" "$t"
  line "cmgen --sh=3 --ibl-irradiance" "$(cpu cmgen -q --format=exr --size=32 --sh=3 --sh-output=$e/cm_sh.txt --ibl-irradiance=$e/cmirr "$data/pano4k.exr")" "$tk"
  [ -z "${CMFT_BIN:-}" ] || line "cmft --filter irradiance" "$(cpu "${cmft[@]}" --input "$data/pano4k.hdr" --filter irradiance --dstFaceSize 32 --output0 $e/cmft_irr --output0params hdr,rgbe,facelist)" "$tk"
  echo "-- the floor: texkit's own I/O of the first job is bench_env's 'I/O floor' line above"
  rm -rf $e
fi

if [ "$what" = all ] || [ "$what" = uv ]; then
  echo
  echo "== u-v projections, every mesh of ../shared/data/mesh (read, project, write the OBJ; best of 3, s)"
  printf "%-14s %8s %9s %9s\n" mesh faces box sphere
  for m in "$shared"/mesh/*.off; do
    faces=$(awk 'NR == 2 || (NR == 1 && NF > 1) {print $2; exit}' "$m")
    t_box=$(wall build/tools/texuv -q --project box "$m" -o /tmp/b_uv.obj)
    t_sph=$(wall build/tools/texuv -q --project sphere "$m" -o /tmp/b_uv.obj)
    printf "%-14s %8s %9.3f %9.3f\n" "$(basename "$m" .off)" "$faces" "$t_box" "$t_sph"
  done
  echo
  echo "== u-v atlases, padding 2, measured alike (texuv --measure: utilization at 2048^2, Sander L2, flips, overlaps)"
  echo "   texuv: the atlas alone (s); xatlas (XATLAS_BIN=driver IN.obj OUT.obj PADDING, built outside the"
  echo "   project from its source; run once, it takes minutes on bunny00): its Generate alone (s)"
  printf "%-10s %-7s %7s %7s %7s %8s %6s %9s %8s\n" mesh tool faces charts util% L2 flips overlaps seconds
  for m in "$shared"/mesh/*.off; do
    b=$(basename "$m" .off)
    line=$(build/tools/texuv --json "$m" -o /tmp/b_atlas.obj)
    field() { sed "s/.*\"$1\":\([-0-9.]*\).*/\1/" <<<"$2"; }
    printf "%-10s %-7s %7s %7s %7.1f %8s %6s %9s %8s\n" "$b" texuv "$(field faces "$line")" "$(field charts "$line")" \
      "$(awk -v u="$(field utilization "$line")" 'BEGIN { print 100 * u }')" "$(field l2_stretch "$line")" \
      "$(field flips "$line")" "$(field overlaps "$line")" "$(field seconds "$line")"
    if [ -n "${XATLAS_BIN:-}" ]; then
      build/tools/texuv -q --project box "$m" -o /tmp/b_in.obj
      xs=$("$XATLAS_BIN" /tmp/b_in.obj /tmp/b_xatlas.obj 2 | sed 's/.*, \([0-9.]*\) s$/\1/')
      line=$(build/tools/texuv --measure --json /tmp/b_xatlas.obj)
      printf "%-10s %-7s %7s %7s %7.1f %8s %6s %9s %8s\n" "$b" xatlas "$(field faces "$line")" "$(field charts "$line")" \
        "$(awk -v u="$(field utilization "$line")" 'BEGIN { print 100 * u }')" "$(field l2_stretch "$line")" \
        "$(field flips "$line")" "$(field overlaps "$line")" "$xs"
    fi
  done
  echo
  echo "== atlas time against faces: fandisk cut 1-to-4 at edge midpoints (bench_uv; the charts stay the same)"
  build/bench/bench_uv "$shared/mesh/fandisk.off" 3
  rm -f /tmp/b_uv.obj /tmp/b_atlas.obj /tmp/b_in.obj /tmp/b_xatlas.obj /tmp/b_atlas.mtl /tmp/b_uv.mtl /tmp/b_in.mtl
fi

if [ "$what" = all ] || [ "$what" = raster ]; then
  echo
  echo "== rasterizer: a 1024^2 frame of 100352 textured trilinear triangles (~10 px each), depth test"
  echo "   (lib/raster in GL mode against Mesa through OSMesa, the same arrays and texel chain; best of 7 frames)"
  b=build/bench/bench_raster
  t1=$($b texkit 1) t2=$($b texkit 2)
  l1=$(LP_NUM_THREADS=1 $b mesa) l2=$(LP_NUM_THREADS=2 $b mesa) sp=$(GALLIUM_DRIVER=softpipe $b mesa)
  printf '%s\n' "$t1" "$t2" "$l1" "$l2" "$sp"
  ms() { sed 's/.*: \([0-9.]*\) ms.*/\1/' <<< "$1"; }
  awk -v t1="$(ms "$t1")" -v t2="$(ms "$t2")" -v l1="$(ms "$l1")" -v l2="$(ms "$l2")" -v sp="$(ms "$sp")" 'BEGIN {
    printf "ratios (above 1: texkit faster): llvmpipe/texkit 1 thread %.2f, 2 threads %.2f; softpipe/texkit (1 thread) %.2f\n",
      l1 / t1, l2 / t2, sp / t1 }'
  echo "-- a 1024^2 Phong-shaded render of the largest mesh of ../shared/data/mesh (texpreview --json render_seconds)"
  big=$(ls -S "$shared"/mesh/*.off | head -1)
  for j in 1 2; do
    printf "%s, -j %d: " "$(basename "$big")" "$j"
    build/tools/texpreview -j "$j" --json --size 1024x1024 "$big" -o /tmp/b_raster.png | sed 's/.*"triangles":\([0-9]*\).*"render_seconds":\([0-9.]*\).*/\1 triangles, \2 s/'
  done
  rm -f /tmp/b_raster.png
  echo "-- part 2: the same mesh with each map added to a diffuse one, and a cube environment (bench_raster2)"
  build/bench/bench_raster2 "$big" "$shared/env/forest.exr" 1024
fi
