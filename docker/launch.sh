#!/usr/bin/env bash
# The compose file's topology without containers: the same three programs with the same arguments,
# on 127.0.0.1 instead of the service names, ports PORT_BASE..PORT_BASE+2 (default 5555-5557).
#   docker/launch.sh SCENARIO.toml OUT_DIR        (programs from build/, or DEMLAB_BIN_DIR)
# Exit code: the load-controller's. Logs in OUT_DIR/logs/.
set -euo pipefail
if [ $# -ne 2 ]; then echo "usage: $0 SCENARIO.toml OUT_DIR" >&2; exit 2; fi
scenario=$1 out=$2
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${DEMLAB_BIN_DIR:-}
find_bin() { if [ -n "$bin" ]; then echo "$bin/$1"; else echo "$root/build/$2/$1"; fi; }
solver=$(find_bin dem-solver solver) controller=$(find_bin load-controller controller) analyzer=$(find_bin analyzer analyzer)
for p in "$solver" "$controller" "$analyzer"; do
  [ -x "$p" ] || { echo "launch.sh: $p not found; build first (scripts/build.sh) or set DEMLAB_BIN_DIR" >&2; exit 2; }
done
base=${PORT_BASE:-5555}
host=127.0.0.1
mkdir -p "$out/logs"
"$solver" --bind-control "tcp://$host:$base" --bind-data "tcp://$host:$((base + 1))" \
  --lost-checkpoint "$(cd "$out" && pwd)/lost.ckpt" >> "$out/logs/dem-solver.log" 2>&1 &
solver_pid=$!
"$analyzer" --connect-data "tcp://$host:$((base + 1))" --bind "tcp://$host:$((base + 2))" >> "$out/logs/analyzer.log" 2>&1 &
analyzer_pid=$!
trap 'kill $solver_pid $analyzer_pid 2>/dev/null || true' EXIT
set +e
"$controller" "$scenario" --connect-control "tcp://$host:$base" --connect-data "tcp://$host:$((base + 1))" \
  --connect-chains "tcp://$host:$((base + 2))" --out "$out" >> "$out/logs/load-controller.log" 2>&1
code=$?
set -e
wait $solver_pid 2>/dev/null || true
kill $analyzer_pid 2>/dev/null || true
exit $code
