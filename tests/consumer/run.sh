#!/usr/bin/env bash
# Installs the build tree into a scratch prefix, moves the prefix elsewhere
# (the install must not depend on where it went), then, with no
# LD_LIBRARY_PATH: runs every installed tool, and builds an outside project
# against the prefix twice, with find_package(texkit) and with pkg-config,
# and runs both.
# usage: run.sh BUILD_DIR SOURCE_DIR SCRATCH IMAGES (1: OpenImageIO built)
set -eu
build=$1 src=$2 scratch=$3/consumer.$$ images=${4:-0}
rm -rf "$scratch"
cmake --install "$build" --prefix "$scratch/installed" >/dev/null
mv "$scratch/installed" "$scratch/prefix"
prefix=$scratch/prefix
unset LD_LIBRARY_PATH
# every tool starts from the prefix (RUNPATH $ORIGIN/../lib)
tools=0
for t in "$prefix"/bin/*; do
  [ -x "$t" ] || continue
  "$t" -V >/dev/null || { echo "consumer: installed $(basename "$t") -V failed"; exit 1; }
  tools=$((tools + 1))
done
# and texconv loads the OpenImageIO module installed beside libtexkit_io
# (a TIFF is written through it)
if [ "$images" = 1 ] && [ -x "$prefix/bin/texconv" ]; then
  "$prefix/bin/texconv" -q "$src/data/checker.png" -o "$scratch/checker.tif" ||
    { echo "consumer: installed texconv could not write a TIFF through OpenImageIO"; exit 1; }
fi
cmake -S "$src/tests/consumer" -B "$scratch/build" -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$scratch/build" >/dev/null
"$scratch/build/consumer" "$images"
libdir=$(ls -d "$prefix"/lib*/pkgconfig | head -1)
libdir=$(dirname "$libdir")
# a program outside the system's folders records where its libraries are
cc $(PKG_CONFIG_PATH="$libdir/pkgconfig" pkg-config --cflags texkit) "$src/tests/consumer/main.c" \
   -o "$scratch/pc_consumer" $(PKG_CONFIG_PATH="$libdir/pkgconfig" pkg-config --libs texkit) -Wl,-rpath,"$libdir"
"$scratch/pc_consumer" "$images"
rm -rf "$scratch"
echo "consumer: $tools installed tools run from a moved prefix; find_package and pkg-config both link texkit::texkit"
