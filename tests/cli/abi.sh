#!/usr/bin/env bash
# The shared libraries export the tk_ API and nothing else: no tk__ internal,
# no C++ library instance of the bridges; the OpenImageIO module exports its
# one entry point. usage: abi.sh LIBTEXKIT_CORE LIBTEXKIT_IO [OIIO_MODULE]
set -u
status=0
exported() { nm -D --defined-only "$1" | awk '$2 ~ /^[TtDdBbRrVvWwiu]$/ {print $3}' | sed 's/@.*//'; }
for lib in "$1" "$2"; do
  n=$(exported "$lib" | grep -c '^tk_[a-z]')
  bad=$(exported "$lib" | grep -v '^tk_[a-z]' | head -5)
  if [ -n "$bad" ]; then echo "$lib exports more than the API:"; echo "$bad"; status=1; fi
  [ "$n" -gt 10 ] || { echo "$lib: only $n tk_ symbols exported"; status=1; }
  echo "$lib: $n API symbols, nothing else"
done
if [ -n "${3:-}" ]; then
  got=$(exported "$3" | tr '\n' ' ')
  [ "$got" = "tk__oiio_api_get " ] || { echo "$3 exports: $got"; status=1; }
fi
exit $status
