#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite three ways:
#   build/       the normal build (RelWithDebInfo)
#   build-asan/  AddressSanitizer + UBSan
#   build-core/  every bridge off: the core and the C parts of io alone
# then replays the parsers under libFuzzer for a short while when clang is
# there. Needs ../shared/data (TK_SHARED_DATA overrides).
set -uo pipefail
cd "$(dirname "$0")/.."
shared=${TK_SHARED_DATA:-$(cd .. && pwd)/shared/data}
[ -d "$shared" ] || { echo "test: $shared not found (the tests read ../shared/data)"; exit 1; }
jobs=$(nproc)
# setup.sh installs libosmesa6-dev: a build without it fails the GL conformance tests here instead of skipping them
export TK_REQUIRE_OSMESA=1
status=0
results=()

run() { # name build-dir cmake-args...
  local name=$1 dir=$2
  shift 2
  echo "== $name"
  if ! scripts/setup.sh "$dir" -DTEXKIT_SHARED_DATA="$shared" "$@" >"$dir.log" 2>&1; then
    tail -30 "$dir.log"
    results+=("$name: build failed")
    status=1
    return
  fi
  if (cd "$dir" && ctest -j"$jobs" --output-on-failure); then
    results+=("$name: passed")
  else
    results+=("$name: FAILED")
    status=1
  fi
}

mkdir -p build build-asan build-core
run "normal build" build
run "sanitizers (ASan+UBSan)" build-asan -DTEXKIT_SANITIZE=ON -DCMAKE_BUILD_TYPE=Debug
run "bridges off (pure core)" build-core -DTEXKIT_WITH_OIIO=OFF -DTEXKIT_WITH_OCIO=OFF -DTEXKIT_WITH_OPENMESH=OFF -DTEXKIT_WITH_OPENEXR=OFF

if command -v clang >/dev/null && [ -z "${TK_NO_FUZZ:-}" ]; then
  echo "== libFuzzer (OBJ, MTL and PNG readers, ${TK_FUZZ_SECONDS:-20} s each)"
  if scripts/fuzz.sh "${TK_FUZZ_SECONDS:-20}" >build-fuzz.log 2>&1; then
    results+=("fuzz: passed")
  else
    tail -40 build-fuzz.log
    results+=("fuzz: FAILED (see build-fuzz.log)")
    status=1
  fi
fi

echo
printf '%s\n' "${results[@]}"
passed=$(printf '%s\n' "${results[@]}" | grep -c ': passed$')
echo "test.sh: $passed passed, $(( ${#results[@]} - passed )) failed"
exit $status
