#!/usr/bin/env bash
# Runs `demlab bench --liggghts` for the three bed sizes at 1 and 2 threads and appends one CSV row per
# (size, threads) to benchmarks/results/<machine>/bench.csv. Takes about 10 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
machine="${1:-$(hostname)-$(nproc)core}"
out="benchmarks/results/$machine/bench.csv"
mkdir -p "$(dirname "$out")"
[ -f "$out" ] || echo "date,commit,grains,threads,steps,repeat,demlab_particle_steps_per_s,liggghts_particle_steps_per_s,ratio,bytes_per_grain,pairs_per_grain,contacts_per_grain" > "$out"
commit=$(git rev-parse --short=12 HEAD)
for spec in "3121 5000" "27746 3000" "110984 1000"; do
  set -- $spec
  ./build/cli/demlab bench --grains "$1" --threads 1,2 --steps "$2" --repeat 3 --liggghts --json | python3 -c '
import json, sys, datetime
d = json.load(sys.stdin)
for r in d["runs"]:
    print(",".join(str(x) for x in [datetime.date.today(), sys.argv[1], d["grains"], r["threads"], d["steps"], d["repeat"],
          "%.4g" % r["particle_steps_per_s"], "%.4g" % r["liggghts_particle_steps_per_s"], "%.3f" % r["ratio_vs_liggghts"],
          round(d["bytes_per_grain"]), "%.2f" % r["pairs_per_grain"], "%.2f" % r["contacts_per_grain"]]))
' "$commit" | tee -a "$out"
done
