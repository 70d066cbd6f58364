#!/usr/bin/env bash
# Builds the parsers' libFuzzer targets with clang (ASan+UBSan) and runs each
# for SECONDS, starting from the real OBJ/MTL files, our PNG files, the kept
# PNG corpus and PNGs with stored image data (png_seeds). usage: fuzz.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-60}
shared=${TK_SHARED_DATA:-$(cd .. && pwd)/shared/data}
out=build-fuzz
mkdir -p "$out"
flags="-g -O1 -std=c11 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -Ilib/include -Ilib/core -Ilib/mesh -Ilib/io -Ilib/io/mesh -Ilib/io/codec -Ilib/io/bridge"
srcs="lib/core/*.c lib/mesh/*.c lib/io/file.c lib/io/mesh/text.c lib/io/mesh/obj.c lib/io/mesh/mtl.c"
for t in obj mtl; do
  # the parsers need no bridge: compile them alone, with stand-ins for the rest
  clang $flags $srcs tests/fuzz/fuzz_$t.c -lm -o "$out/fuzz_$t"
  corpus="$out/corpus_$t"
  mkdir -p "$corpus"
  cp "$shared"/obj/*."$t" data/*."$t" tests/fuzz/corpus/"$t"/* "$corpus"/ 2>/dev/null || true
  "$out/fuzz_$t" -max_total_time="$secs" -max_len=65536 -rss_limit_mb=2048 "$corpus"
done
# the PNG reader, from the project's own PNG files
clang $flags -DTK_HAVE_OIIO=0 lib/core/*.c lib/io/file.c lib/io/codec/png.c tests/fuzz/fuzz_png.c -ldeflate -lm \
      -o "$out/fuzz_png"
mkdir -p "$out/corpus_png"
cp data/*.png tests/fuzz/corpus/png/* "$out/corpus_png"/
# and small files with stored (not compressed) image data, whose filter bytes and pixels mutations can reach
clang -O1 tests/fuzz/png_seeds.c -ldeflate -o "$out/png_seeds"
"$out/png_seeds" "$out/corpus_png"
"$out/fuzz_png" -max_total_time="$secs" -max_len=262144 -rss_limit_mb=2048 "$out/corpus_png"
# the kept corpus (tests/fuzz/corpus/png, small files, minimized) grows with
#   $out/fuzz_png -merge=1 -max_len=8192 tests/fuzz/corpus/png "$out/corpus_png"
# the DDS header check, from the kept corpus (headers of each layout it knows)
clang $flags lib/core/*.c lib/io/file.c lib/io/codec/dds_read.c tests/fuzz/fuzz_dds.c -lm -o "$out/fuzz_dds"
mkdir -p "$out/corpus_dds"
cp tests/fuzz/corpus/dds/* "$out/corpus_dds"/
"$out/fuzz_dds" -max_total_time="$secs" -max_len=512 "$out/corpus_dds"
# the TIFF header reading of attr.c (-u's Software tag), from our own .tx files
clang $flags -DTK_HAVE_OPENEXR=0 lib/core/*.c lib/io/file.c lib/io/codec/attr.c tests/fuzz/fuzz_attr.c -lm -o "$out/fuzz_attr"
mkdir -p "$out/corpus_attr"
cp tests/fuzz/corpus/attr/* "$out/corpus_attr"/
"$out/fuzz_attr" -max_total_time="$secs" -max_len=4096 "$out/corpus_attr"
# the scene-file parser (lib/raster/scene.c: the core alone; lib/env and lib/mip for raster's environments)
clang $flags lib/core/*.c lib/mesh/*.c lib/texture/*.c lib/raster/*.c lib/env/*.c lib/mip/*.c tests/fuzz/fuzz_scene.c -lm -o "$out/fuzz_scene"
mkdir -p "$out/corpus_scene"
cp tests/fuzz/corpus/scene/* "$out/corpus_scene"/
"$out/fuzz_scene" -max_total_time="$secs" -max_len=8192 "$out/corpus_scene"
echo "fuzz: no crash in ${secs}s per target"
