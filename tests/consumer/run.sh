#!/usr/bin/env bash
# Installs the build tree into a scratch prefix, then builds an outside
# project against it twice: with find_package(texkit) and with pkg-config.
# usage: run.sh BUILD_DIR SOURCE_DIR SCRATCH IMAGES (1: OpenImageIO built)
set -eu
build=$1 src=$2 scratch=$3/consumer.$$ images=${4:-0}
rm -rf "$scratch"
cmake --install "$build" --prefix "$scratch/prefix" >/dev/null
cmake -S "$src/tests/consumer" -B "$scratch/build" -DCMAKE_PREFIX_PATH="$scratch/prefix" >/dev/null
cmake --build "$scratch/build" >/dev/null
LD_LIBRARY_PATH="$scratch/prefix/lib:${LD_LIBRARY_PATH:-}" "$scratch/build/consumer" "$images"
libdir=$(ls -d "$scratch"/prefix/lib*/pkgconfig | head -1)
cc $(PKG_CONFIG_PATH="$libdir" pkg-config --cflags texkit) "$src/tests/consumer/main.c" -o "$scratch/pc_consumer" \
   $(PKG_CONFIG_PATH="$libdir" pkg-config --libs texkit)
LD_LIBRARY_PATH="$(dirname "$libdir"):${LD_LIBRARY_PATH:-}" "$scratch/pc_consumer" "$images"
rm -rf "$scratch"
echo "consumer: find_package and pkg-config both link texkit::texkit"
