#!/usr/bin/env python3
"""scripts/liggghts-observations.py on LIGGGHTS's own case-a run (tests/data/liggghts): it must
give the observations folder made by hand from the same run (observations/liggghts-case-a), plus the
failing step marked converged = 0; the failure interval between the last step at rest and the plunge;
`failure: none` for a run that ended at rest; with --history, each hold's course from the footing's
history (a synthetic exponential approach to rest, sampled every 100 steps as in.footing's fix print
does) and the drop one chunk in; and clear errors, with nothing replaced.

usage: liggghts_observations_test.py SOURCE_DIR LIGGGHTS_DATA_DIR (tests/data/liggghts)   (exit 0 = pass)"""
import csv
import json
import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from script_check import Checks  # noqa: E402

src_dir, liggghts = sys.argv[1], sys.argv[2]
script = os.path.join(src_dir, "scripts", "liggghts-observations.py")
detail = os.path.join(liggghts, "results", "case_a_detail.csv")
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
    # --history: 3 steps (the zero and two holds of 3 and 2 chunks of 250 steps, 3 ms each), the
    # footing sampled every 100 steps; each hold an exponential approach to the step's end position
    import math
    hist_detail = os.path.join(tmp, "hist.csv")
    ends, chunks, zb = [1000, 1750, 2250], [4, 3, 2], [0.08, 0.0799, 0.07985]
    with open(hist_detail, "w") as f:
        f.write("load_kPa,settlement_mm,z_bottom_m,dz_last_chunk_um,chunks,end_step\n")
        for k in range(3):
            f.write("%.3f,%.4f,%.6f,0.2,%d,%d\n" % (5 + k, (zb[0] - zb[k]) * 1e3, zb[k], chunks[k], ends[k]))
    dt, tau = 0.003 / 250, 0.002

    def z_at(s):
        for k in (1, 2):
            if ends[k - 1] < s <= ends[k]:
                t, T = (s - ends[k - 1]) * dt, (ends[k] - ends[k - 1]) * dt
                return zb[k - 1] - (zb[k - 1] - zb[k]) * (1 - math.exp(-t / tau)) / (1 - math.exp(-T / tau))
        return zb[0]
    hist = os.path.join(tmp, "history.txt")
    with open(hist, "w") as f:
        f.write("# Fix print output for fix hist\nstep zbottom Fz_N\n")
        for s in range(0, 2250, 100):   # 2250, the last hold's end, is not a sample: DETAIL.csv gives it
            f.write("%d %.9f 1.0\n" % (s, z_at(s)))
    out = os.path.join(tmp, "hist")
    rc, msg = run(hist_detail, out, "--history", hist)
    check(rc == 0 and "14 readings over 2 steps" in msg, "history: exit %d: %s" % (rc, msg))
    hc = rows(os.path.join(out, "hold_course.csv")) if rc == 0 else []
    first_step = [r for r in hc if r["load_kPa"] == "6.000"]
    check([float(r["time_s"]) for r in first_step] == [0.0012, 0.0024, 0.0036, 0.0048, 0.006, 0.0072, 0.0084, 0.009],
          "history: the first hold (steps 1000-1750): the samples 1100-1700, then its end from DETAIL.csv: %s" % first_step)
    last = [r for r in hc if r["load_kPa"] == "7.000"]
    check(len(last) == 6 and abs(float(last[-1]["time_s"]) - 0.006) < 1e-12 and abs(float(last[-1]["drop_mm"]) - 0.05) < 1e-9,
          "history: the last hold ends with DETAIL.csv's end position, 2 chunks in, 0.05 mm down: %s" % last)
    for r in hc:
        t = float(r["time_s"])
        k = 1 if r["load_kPa"] == "6.000" else 2
        T = chunks[k] * 0.003
        want = (zb[k - 1] - zb[k]) * 1e3 * (1 - math.exp(-t / tau)) / (1 - math.exp(-T / tau))
        check(abs(float(r["drop_mm"]) - want) < 2e-5, "history: drop at %s s of the hold at %s kPa: %s, exponential %.5f" % (r["time_s"], r["load_kPa"], r["drop_mm"], want))
    ls = rows(os.path.join(out, "load_settlement.csv")) if rc == 0 else []
    if len(ls) == 3:
        # one chunk (3 ms) into the first hold: between the samples at 2.4 and 3.6 ms
        d = [(zb[0] - z_at(1000 + s)) * 1e3 for s in (200, 300)]
        check(abs(float(ls[1]["first_chunk_mm"]) - 0.5 * (d[0] + d[1])) < 2e-5 and ls[1]["first_chunk_s"] == "0.003",
              "history: first_chunk_mm %s, interpolated %.5f" % (ls[1]["first_chunk_mm"], 0.5 * (d[0] + d[1])))
    else:
        check(False, "history: load_settlement.csv has %d rows" % len(ls))
    # the history's faults are named, and nothing is written
    with open(hist, "w") as f:
        f.write("step zbottom Fz_N\n0 0.08 1\n1100 0.0799 1\n")
    rc, msg = run(hist_detail, os.path.join(tmp, "h2"), "--history", hist)
    check(rc == 2 and hist in msg and "no sample between steps 1750 and 2250" in msg, "history without a hold's samples: exit %d: %s" % (rc, msg))
    check(not os.path.exists(os.path.join(tmp, "h2")), "history without a hold's samples: the output folder was made")
    rc, msg = run(detail, os.path.join(tmp, "h3"), "--history", hist)
    check(rc == 2 and "no sample between steps 24000 and 25500 (the hold at 6.867 kPa)" in msg, "case a with a foreign history: exit %d: %s" % (rc, msg))
    rc, msg = run(hist_detail, os.path.join(tmp, "h4"), "--history", os.path.join(tmp, "nohistory.txt"))
    check(rc == 2 and "nohistory.txt" in msg, "missing history: exit %d: %s" % (rc, msg))
    check(not os.path.exists(os.path.join(tmp, "h4")), "missing history: the output folder was made")
    with open(hist, "w") as f:
        f.write("step zbottom Fz_N\n1100 0.0799 1\n1100 0.0799 1\n")
    rc, msg = run(hist_detail, os.path.join(tmp, "h6"), "--history", hist)
    check(rc == 2 and "step 1100 appears twice" in msg, "a history with a repeated step: exit %d: %s" % (rc, msg))
    rc, msg = run(hist_detail, os.path.join(tmp, "h7"), "--history", hist, "--chunk-steps", "2.5")
    check(rc == 2 and "--chunk-steps must be a whole number" in msg, "fractional --chunk-steps: exit %d: %s" % (rc, msg))
    with open(hist, "w") as f:
        f.write("step zbottom Fz_N\n0 x 1\n")
    rc, msg = run(hist_detail, os.path.join(tmp, "h5"), "--history", hist)
    check(rc == 2 and "line 2" in msg and "is not 'step zbottom Fz'" in msg, "bad history line: exit %d: %s" % (rc, msg))
finally:
    shutil.rmtree(tmp)

checks.finish()
