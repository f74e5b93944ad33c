#!/usr/bin/env python3
"""Turn a LIGGGHTS footing run into observations for `demlab gap --observed`.

usage: liggghts-observations.py DETAIL.csv OUT_DIR [--chunk-s 0.003] [--tol-um 1.0]

DETAIL.csv is what shared/reference/liggghts/parse_footing.py writes (results/case_<case>_detail.csv):
one row per load step with load_kPa, settlement_mm (zeroed at the first step), dz_last_chunk_um
(the footing's travel in the step's last hold chunk) and chunks (hold chunks the step took).

OUT_DIR gets
  load_settlement.csv  load_kPa, settlement_mm, hold_s (= chunks x chunk-s), converged (1 when the
                       last chunk moved less than tol-um: the hold came to rest; 0 when it was
                       still moving at the chunk limit, or plunged)
  failure.json         the failure interval: from the last load before the final step to the final
                       step's load, when the run ended on a step that did not come to rest (LIGGGHTS's
                       driver stops at a settlement of B/2); otherwise {"failure": "none", "max_load_kPa"}
Nothing in OUT_DIR is replaced: an existing load_settlement.csv or failure.json is an error.
"""
import csv
import json
import os
import sys


def fail(msg):
    sys.stderr.write("liggghts-observations: " + msg + "\n")
    sys.exit(2)


def main(argv):
    args = argv[1:]
    opts = {"--chunk-s": 0.003, "--tol-um": 1.0}
    pos = []
    i = 0
    while i < len(args):
        if args[i] in opts:
            if i + 1 >= len(args):
                fail(args[i] + " needs a value")
            try:
                opts[args[i]] = float(args[i + 1])
            except ValueError:
                fail("%s = '%s' is not a number" % (args[i], args[i + 1]))
            if not opts[args[i]] > 0:
                fail("%s must be > 0" % args[i])
            i += 2
        elif args[i].startswith("-"):
            fail("unknown option '%s' (usage: DETAIL.csv OUT_DIR [--chunk-s S] [--tol-um U])" % args[i])
        else:
            pos.append(args[i])
            i += 1
    if len(pos) != 2:
        fail("usage: liggghts-observations.py DETAIL.csv OUT_DIR [--chunk-s 0.003] [--tol-um 1.0]")
    src, out = pos
    try:
        with open(src, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        fail("%s: %s" % (src, e.strerror))
    need = ("load_kPa", "settlement_mm", "dz_last_chunk_um", "chunks")
    if not rows:
        fail("%s: no data rows" % src)
    for c in need:
        if c not in rows[0]:
            fail("%s: no column '%s' (need %s)" % (src, c, ", ".join(need)))
    steps = []
    for n, r in enumerate(rows, start=2):
        try:
            steps.append((float(r["load_kPa"]), float(r["settlement_mm"]), float(r["dz_last_chunk_um"]), int(r["chunks"])))
        except (TypeError, ValueError):
            fail("%s line %d: a value of %s is not a number" % (src, n, "/".join(need)))
    for k in range(1, len(steps)):
        if not steps[k][0] > steps[k - 1][0]:
            fail("%s line %d: load %.4g kPa does not increase" % (src, k + 2, steps[k][0]))

    for name in ("load_settlement.csv", "failure.json"):
        if os.path.exists(os.path.join(out, name)):
            fail("%s already exists; not replaced" % os.path.join(out, name))
    at_rest = [dz < opts["--tol-um"] for (_, _, dz, _) in steps]
    if not at_rest[-1] and len(steps) >= 2:
        failure = {"failure_kPa_min": steps[-2][0], "failure_kPa_max": steps[-1][0]}
    else:
        failure = {"failure": "none", "max_load_kPa": steps[-1][0]}
    try:
        os.makedirs(out, exist_ok=True)
        with open(os.path.join(out, "load_settlement.csv"), "w") as f:
            f.write("load_kPa,settlement_mm,hold_s,converged\n")
            for (p, s, _, ch), ok in zip(steps, at_rest):
                f.write("%.3f,%.4f,%.3f,%d\n" % (p, s, ch * opts["--chunk-s"], 1 if ok else 0))
        with open(os.path.join(out, "failure.json"), "w") as f:
            f.write(json.dumps(failure) + "\n")
    except OSError as e:
        fail("%s: %s" % (e.filename or out, e.strerror))
    moving = sum(1 for ok in at_rest[:-1] if not ok)
    print("%s: %d load steps, %.3f-%.3f kPa, %d steps before the last not at rest (converged = 0); failure %s"
          % (out, len(steps), steps[0][0], steps[-1][0], moving, json.dumps(failure)))


if __name__ == "__main__":
    main(sys.argv)
