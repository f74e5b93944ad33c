#!/usr/bin/env bash
# The README's first command: install what is missing, build, and run the main job on the default
# scenario. Extra arguments go to `demlab pack` (e.g. scenarios/paper.toml, --out DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
if [ $# -eq 0 ]; then set -- scenarios/quick.toml; fi
exec ./build/cli/demlab pack "$@"
