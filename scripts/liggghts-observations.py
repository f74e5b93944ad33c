#!/usr/bin/env python3
"""Turn a LIGGGHTS footing run into observations for `demlab gap --observed`.

usage: liggghts-observations.py DETAIL.csv OUT_DIR [--chunk-s 0.003] [--tol-um 1.0]
                                [--history HISTORY.txt [--chunk-steps 250]]

DETAIL.csv is what tests/data/liggghts/parse_footing.py writes (results/case_<case>_detail.csv):
one row per load step with load_kPa, settlement_mm (zeroed at the first step), dz_last_chunk_um
(the footing's travel in the step's last hold chunk) and chunks (hold chunks the step took).

OUT_DIR gets
  load_settlement.csv  load_kPa, settlement_mm, hold_s (= chunks x chunk-s), converged (1 when the
                       last chunk moved less than tol-um: the hold came to rest; 0 when it was
                       still moving at the chunk limit, or plunged)
  failure.json         the failure interval: from the last load before the final step to the final
                       step's load, when the run ended on a step that did not come to rest (LIGGGHTS's
                       driver stops at a settlement of B/2); otherwise {"failure": "none", "max_load_kPa"}
With --history (the footing's `fix print` history of tests/data/liggghts/in.footing,
logs/footing_<case>_history.txt: "step zbottom Fz_N" every 100 steps), and DETAIL.csv's end_step and
z_bottom_m columns, also
  hold_course.csv      each step's settlement over its hold, a row per history sample within it:
                       load_kPa, time_s (since the step began: the previous step's end_step, at
                       chunk-s / chunk-steps per step), drop_mm (the previous step's z_bottom less the
                       sample's); the first step, the zero, is left out
and load_settlement.csv gets first_chunk_mm (the drop one chunk into each hold, interpolated between
the samples) and first_chunk_s (= chunk-s).
Nothing in OUT_DIR is replaced: an existing load_settlement.csv, failure.json or hold_course.csv is an
error.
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
    opts = {"--chunk-s": 0.003, "--tol-um": 1.0, "--chunk-steps": 250}
    history = None
    pos = []
    i = 0
    while i < len(args):
        if args[i] == "--history":
            if i + 1 >= len(args):
                fail("--history needs a file")
            history = args[i + 1]
            i += 2
        elif args[i] in opts:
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
            fail("unknown option '%s' (usage: DETAIL.csv OUT_DIR [--chunk-s S] [--tol-um U] [--history FILE [--chunk-steps N]])" % args[i])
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

    course = first = None
    if history is not None:
        course, first = hold_courses(src, rows, steps, history, opts)
    for name in ("load_settlement.csv", "failure.json") + (("hold_course.csv",) if course is not None else ()):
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
            f.write("load_kPa,settlement_mm,hold_s,converged%s\n" % (",first_chunk_mm,first_chunk_s" if first else ""))
            for k, ((p, s, _, ch), ok) in enumerate(zip(steps, at_rest)):
                f.write("%.3f,%.4f,%.3f,%d" % (p, s, ch * opts["--chunk-s"], 1 if ok else 0))
                f.write(",%.5f,%.6g\n" % (first[k], opts["--chunk-s"]) if first else "\n")
        if course is not None:
            with open(os.path.join(out, "hold_course.csv"), "w") as f:
                f.write("load_kPa,time_s,drop_mm\n")
                for p, t, d in course:
                    f.write("%.3f,%.6g,%.5f\n" % (p, t, d))
        with open(os.path.join(out, "failure.json"), "w") as f:
            f.write(json.dumps(failure) + "\n")
    except OSError as e:
        fail("%s: %s" % (e.filename or out, e.strerror))
    if course is not None:
        print("%s: hold_course.csv, %d readings over %d steps" % (out, len(course), len({p for p, _, _ in course})))
    moving = sum(1 for ok in at_rest[:-1] if not ok)
    print("%s: %d load steps, %.3f-%.3f kPa, %d steps before the last not at rest (converged = 0); failure %s"
          % (out, len(steps), steps[0][0], steps[-1][0], moving, json.dumps(failure)))


def hold_courses(src, rows, steps, history, opts):
    """The readings of each step's hold from the footing history, and each step's drop one chunk in."""
    if opts["--chunk-steps"] != int(opts["--chunk-steps"]):
        fail("--chunk-steps must be a whole number of steps: %g" % opts["--chunk-steps"])
    for c in ("end_step", "z_bottom_m"):
        if c not in rows[0]:
            fail("%s: no column '%s' (--history needs end_step and z_bottom_m)" % (src, c))
    try:
        end = [int(r["end_step"]) for r in rows]
        zb = [float(r["z_bottom_m"]) for r in rows]
    except (TypeError, ValueError):
        fail("%s: a value of end_step/z_bottom_m is not a number" % src)
    samples = []
    try:
        with open(history) as f:
            for n, line in enumerate(f, start=1):
                cells = line.split()
                if not cells or line.startswith("#") or cells[0] == "step":
                    continue
                try:
                    samples.append((int(cells[0]), float(cells[1])))
                except (IndexError, ValueError):
                    fail("%s line %d: '%s' is not 'step zbottom Fz'" % (history, n, line.strip()))
    except OSError as e:
        fail("%s: %s" % (history, e.strerror))
    samples.sort()
    for a, b in zip(samples, samples[1:]):
        if a[0] == b[0]:
            fail("%s: step %d appears twice (a history appended by a rerun?)" % (history, a[0]))
    dt = opts["--chunk-s"] / opts["--chunk-steps"]
    course, first = [], [0.0]
    for k in range(1, len(steps)):
        start = end[k] - steps[k][3] * int(opts["--chunk-steps"])
        if start != end[k - 1]:
            fail("%s line %d: the hold starts at step %d (end_step %d less %d chunks of %d), not at the previous step's end %d"
                 % (src, k + 2, start, end[k], steps[k][3], int(opts["--chunk-steps"]), end[k - 1]))
        pts = [((s - start) * dt, (zb[k - 1] - z) * 1e3) for s, z in samples if start < s <= end[k]]
        if not pts:
            fail("%s: no sample between steps %d and %d (the hold at %.4g kPa)" % (history, start, end[k], steps[k][0]))
        if pts[-1][0] < steps[k][3] * opts["--chunk-s"] - 1e-12:   # the hold's end, from DETAIL.csv, when not sampled
            pts.append((steps[k][3] * opts["--chunk-s"], (zb[k - 1] - zb[k]) * 1e3))
        course += [(steps[k][0], t, d) for t, d in pts]
        # the drop one chunk in, interpolated from (0, 0)
        t1, prev = opts["--chunk-s"], (0.0, 0.0)
        for t, d in pts:
            if t >= t1:
                first.append(prev[1] + (t1 - prev[0]) / (t - prev[0]) * (d - prev[1]))
                break
            prev = (t, d)
        else:
            first.append(pts[-1][1])
    return course, first


if __name__ == "__main__":
    main(sys.argv)
