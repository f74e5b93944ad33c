#!/usr/bin/env python3
"""scripts/liggghts-observations.py on LIGGGHTS's own case-a run (shared/reference/liggghts): it must
give the observations folder made by hand from the same run (observations/liggghts-case-a), plus the
failing step marked converged = 0; the failure interval between the last step at rest and the plunge;
`failure: none` for a run that ended at rest; and clear errors, with nothing replaced.

usage: liggghts_observations_test.py SOURCE_DIR SHARED_DIR   (exit 0 = pass)"""
import csv
import json
import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from script_check import Checks  # noqa: E402

src_dir, shared = sys.argv[1], sys.argv[2]
script = os.path.join(src_dir, "scripts", "liggghts-observations.py")
detail = os.path.join(shared, "reference", "liggghts", "results", "case_a_detail.csv")
checks = Checks(script)
check, run = checks.check, checks.run


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


tmp = tempfile.mkdtemp(prefix="demlab-ligobs-")
try:
    out = os.path.join(tmp, "a")
    rc, msg = run(detail, out)
    check(rc == 0, "case a: exit %d: %s" % (rc, msg))
    made = rows(os.path.join(out, "load_settlement.csv"))
    ref = rows(os.path.join(src_dir, "observations", "liggghts-case-a", "load_settlement.csv"))
    # the hand-made folder leaves the failing step out; every other row must agree
    check(len(made) == len(ref) + 1, "case a: %d rows, the hand-made folder %d + the failing step" % (len(made), len(ref)))
    for m, r in zip(made, ref):
        for k in ("load_kPa", "settlement_mm", "hold_s"):
            check(abs(float(m[k]) - float(r[k])) < 1e-9, "case a at %s kPa: %s %s against %s" % (r["load_kPa"], k, m[k], r[k]))
        check(m["converged"] == "1", "case a at %s kPa: a step at rest marked %s" % (m["load_kPa"], m["converged"]))
    check(made[-1]["converged"] == "0" and abs(float(made[-1]["load_kPa"]) - 61.803) < 1e-9,
          "case a: the last row should be the plunge at 61.803 kPa, marked 0: %s" % made[-1])
    check(abs(float(made[-1]["hold_s"]) - 0.180) < 1e-9, "case a: the plunge held 60 chunks = 0.180 s: %s" % made[-1]["hold_s"])
    with open(os.path.join(out, "failure.json")) as f:
        fj = json.load(f)
    with open(os.path.join(src_dir, "observations", "liggghts-case-a", "failure.json")) as f:
        ref_f = json.load(f)   # 59.841-61.803 kPa
    check(fj == ref_f, "case a: failure %s against the hand-made %s" % (fj, ref_f))

    # a second run into the same folder is refused and replaces nothing
    before = open(os.path.join(out, "load_settlement.csv")).read()
    rc, msg = run(detail, out)
    check(rc == 2 and "load_settlement.csv already exists" in msg, "rerun: exit %d: %s" % (rc, msg))
    check(open(os.path.join(out, "load_settlement.csv")).read() == before, "rerun: load_settlement.csv changed")

    # a run that ended at rest (the plunge cut off): no failure, the last load held
    cut = os.path.join(tmp, "cut.csv")
    with open(detail) as f:
        lines = f.read().splitlines()
    with open(cut, "w") as f:
        f.write("\n".join(lines[:-1]) + "\n")
    rc, msg = run(cut, os.path.join(tmp, "cut"))
    fj = json.load(open(os.path.join(tmp, "cut", "failure.json")))
    check(rc == 0 and fj == {"failure": "none", "max_load_kPa": 59.841}, "cut run: exit %d, failure %s" % (rc, fj))

    # bad input: the error names the file and the fault, and nothing is written
    bad = os.path.join(tmp, "bad.csv")
    with open(bad, "w") as f:
        f.write(lines[0].replace("chunks", "chunkz") + "\n" + lines[1] + "\n")
    rc, msg = run(bad, os.path.join(tmp, "bad"))
    check(rc == 2 and bad in msg and "no column 'chunks'" in msg, "missing column: exit %d: %s" % (rc, msg))
    check(not os.path.exists(os.path.join(tmp, "bad")), "missing column: the output folder was made")
    with open(bad, "w") as f:
        f.write(lines[0] + "\n" + lines[2] + "\n" + lines[1] + "\n")
    rc, msg = run(bad, os.path.join(tmp, "bad"))
    check(rc == 2 and "line 3" in msg and "does not increase" in msg, "decreasing load: exit %d: %s" % (rc, msg))
    rc, msg = run(os.path.join(tmp, "missing.csv"), os.path.join(tmp, "bad"))
    check(rc == 2 and "missing.csv" in msg, "missing file: exit %d: %s" % (rc, msg))
    rc, msg = run(detail, os.path.join(tmp, "x"), "--chunk-s", "-1")
    check(rc == 2 and "--chunk-s must be > 0" in msg, "negative chunk: exit %d: %s" % (rc, msg))
finally:
    shutil.rmtree(tmp)

checks.finish()
