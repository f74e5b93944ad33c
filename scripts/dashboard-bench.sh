#!/usr/bin/env bash
# The dashboard's cost to a run, for docs/dashboard.md: the run's wall time (summary.json's
# wall_time_s, the load-controller's clock) with no dashboard, with the dashboard and no page, with one
# headless Chromium page open, and with five pages; REPEAT runs of each, interleaved, medians and
# ratios. The pages render on the same cores as the run: the no-page case is the dashboard's own cost.
# Usage: scripts/dashboard-bench.sh [SCENARIO (tests/data/tiny.toml)] [REPEAT (3)]
# Needs build/cli/demlab and /usr/bin/chromium (scripts/install-deps.sh). Loopback only.
set -euo pipefail
cd "$(dirname "$0")/.."
SCENARIO=${1:-tests/data/tiny.toml}
REPEAT=${2:-3}
TMP=$(mktemp -d /tmp/demlab-dash-bench.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
CHROME_FLAGS=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking
              --disable-component-update --disable-sync --window-size=1400,1100)

one_run() {  # $1 = browsers (-1: no dashboard); prints wall_time_s
  local n=$1 out="$TMP/run" pids=()
  rm -rf "$out"
  if [ "$n" -lt 0 ]; then
    build/cli/demlab run "$SCENARIO" --out "$out" --no-figures --quiet > "$TMP/log" 2>&1
  else
    build/cli/demlab run "$SCENARIO" --out "$out" --no-figures --quiet --dashboard 0 > "$TMP/log" 2>&1 &
    local run=$!
    for _ in $(seq 1 200); do [ -s "$out/logs/dashboard.url" ] && break; sleep 0.05; done
    local url; url=$(head -1 "$out/logs/dashboard.url")
    for k in $(seq 1 "$n"); do
      rm -rf "$TMP/profile-$k"
      /usr/bin/chromium "${CHROME_FLAGS[@]}" --user-data-dir="$TMP/profile-$k" "$url" > /dev/null 2>&1 &
      pids+=($!)
    done
    wait "$run"
    for p in "${pids[@]}"; do kill "$p" 2> /dev/null || true; done
    for p in "${pids[@]}"; do wait "$p" 2> /dev/null || true; done
  fi
  python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['wall_time_s'])" "$out/summary.json"
}

declare -A times
for r in $(seq 1 "$REPEAT"); do
  for n in -1 0 1 5; do
    t=$(one_run "$n")
    times[$n]+="$t "
    echo "repeat $r, browsers $n: $t s" >&2
  done
done
python3 - "${times[-1]}" "${times[0]}" "${times[1]}" "${times[5]}" <<'PY'
import statistics, sys
base, none, one, five = ([float(x) for x in a.split()] for a in sys.argv[1:5])
mb = statistics.median(base)
print(f"no dashboard:            median {mb:.2f} s  {base}")
for name, v in (("dashboard, no browser", none), ("dashboard + 1 browser", one), ("dashboard + 5 browsers", five)):
    m = statistics.median(v)
    print(f"{name}: median {m:.2f} s  ratio {m / mb:.3f}  {v}")
PY
