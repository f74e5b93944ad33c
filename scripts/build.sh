#!/usr/bin/env bash
# Configures and builds demlab in build/ (Release, warnings as errors when CI=true).
set -euo pipefail
cd "$(dirname "$0")/.."
WERROR=OFF
ASSERTS=OFF
if [ "${CI:-}" = "true" ] || [ "${DEMLAB_STRICT:-}" = "1" ]; then WERROR=ON; ASSERTS=ON; fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DDEMLAB_WERROR=$WERROR -DDEMLAB_ASSERTS=$ASSERTS > build.log 2>&1 \
  || { cat build.log; exit 1; }
cmake --build build -j "$(nproc)" >> build.log 2>&1 || { tail -60 build.log; exit 1; }
echo "build: ok (build/cli/demlab)"
