#!/usr/bin/env bash
# The README's first command: install what is missing, build, and run the main job on the default
# scenario: `demlab run scenarios/quick.toml`, the co-simulation (dem-solver, analyzer, load-controller)
# loading the half-scale box to bearing failure. Extra arguments go to `demlab run`
# (e.g. scenarios/paper.toml, --out DIR). The results folder is replaced if it exists (--overwrite).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
if [ $# -eq 0 ]; then set -- scenarios/quick.toml; fi
exec ./build/cli/demlab run "$@" --overwrite
