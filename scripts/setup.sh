#!/usr/bin/env bash
# Installs what texkit needs (Debian 12 packages) when it is missing, then
# configures and builds. usage: scripts/setup.sh [BUILD_DIR [CMAKE_ARGS...]]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
shift || true

packages=(build-essential cmake pkg-config
          libopenimageio-dev libopencolorio-dev libopenexr-dev libopenmesh-dev libdeflate-dev libtiff-dev libkissfft-dev
          openimageio-tools imagemagick libnvtt-bin libtiff-tools openexr python3-pil libfilament-tools  # readers and peers the tests check our files with (Pillow: DX10 DDS; cmgen: envbake's presets)
          libosmesa6-dev  # Mesa's llvmpipe and softpipe: the rasterizer's conformance tests and bench (never linked into the library)
          chromium)  # headless, opens the demo's index.html in cli.demo_html (a test tool, never linked)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" >/dev/null
cmake --build "$build" -j"$(nproc)"
