#!/usr/bin/env bash
# The core is pure C: libtexkit_core has no C++ symbols and needs no C++
# runtime. usage: pure_c.sh PATH_TO_LIBTEXKIT_CORE
set -u
lib=$1
bad=$(nm -A "$lib" 2>/dev/null | grep -E ' [TtDdBbRrUuWw] (_Z|__cxa|__gxx)' | grep -v '@GLIBC_' | head -5)
if [ -n "$bad" ]; then echo "C++ symbols in $lib:"; echo "$bad"; exit 1; fi
case "$lib" in
  *.so*) if readelf -d "$lib" | grep -E 'NEEDED.*(stdc\+\+|c\+\+)'; then echo "$lib needs a C++ runtime"; exit 1; fi ;;
esac
echo "$lib: pure C (no C++ symbols, no C++ runtime)"
