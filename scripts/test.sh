#!/usr/bin/env bash
# The README's second command: install what is missing, build, and run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
(cd build && ctest --output-on-failure -j "$(nproc)" --timeout 900 "$@")
# libFuzzer on envelope decoding + validation, bounded (FUZZ_SECONDS, default 20); skipped when
# ctest was given a filter (e.g. -L unit)
if [ $# -eq 0 ]; then bash scripts/fuzz.sh; fi
