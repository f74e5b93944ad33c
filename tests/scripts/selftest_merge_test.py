#!/usr/bin/env python3
"""scripts/selftest-merge.py: each selftest.json that `demlab gap selftest` wrote (docs/runs/), merged
alone, must give back its own confusion matrix and summary (the script scores as demlab does); the
halves of a synthetic selftest split with --only must merge into the summary of the whole; and a file
of another selftest, a trial in two files, a file that is not a selftest.json or a missing one are
refused by name, with an existing output left as it was.

usage: selftest_merge_test.py SOURCE_DIR   (exit 0 = pass)"""
import copy
import glob
import json
import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from script_check import Checks, digest  # noqa: E402

src_dir = sys.argv[1]
script = os.path.join(src_dir, "scripts", "selftest-merge.py")
checks = Checks(script)
check, run = checks.check, checks.run


def load(path):
    with open(path) as f:
        return json.load(f)


def save(path, doc):
    with open(path, "w") as f:
        json.dump(doc, f)


def close(a, b):
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= 1e-12 * max(1.0, abs(a), abs(b))


SCORES = ("trials", "correct", "detectable", "correct_or_undetectable_named_none", "within_25_percent", "named_effects",
          "truth_in_interval", "truth_resolved_from_named", "shrink_at_least_60_percent",
          "excess_shrink_at_least_60_percent", "excess_shrink_defined", "truth_shrink_at_least_60_percent",
          "signature_shrink_at_least_60_percent")
MEDIANS = ("median_magnitude_error", "median_shrink", "median_excess_shrink", "median_truth_shrink",
           "median_signature_shrink")


def same_scores(got, want, what):
    """The scores of `want` (a file written before a score was added lacks it) found in `got`."""
    check(all(k in want for k in ("trials", "correct", "median_shrink")), "%s: no scores to compare" % what)
    for k in (k for k in SCORES if k in want):
        check(got.get(k) == want.get(k), "%s: summary %s %s, expected %s" % (what, k, got.get(k), want.get(k)))
    for k in (k for k in MEDIANS if k in want):
        check(close(got.get(k), want.get(k)), "%s: summary %s %s, expected %s" % (what, k, got.get(k), want.get(k)))


def trial(n, hidden, named, err=None, shrink=None, excess=None, truth_shrink=None, signature=None, detectable=True,
          in_interval=False, resolved=False):
    t = {"trial": n, "hidden": hidden, "named": named, "correct": hidden == named, "detectable": detectable,
         "magnitude_error": err, "shrink": shrink, "excess_shrink": excess, "truth_in_interval": in_interval,
         "runs": 30 + n, "run_seconds": 1000.0 * n}
    if hidden != "none":
        t["truth"] = {"shrink": truth_shrink, "signature_shrink": signature, "resolved": resolved}
    return t


BASE = {"schema": "demlab.gap-selftest/1", "software_version": "0.1.0", "commit": "aaaaaaaaaaaa",
        "scenario": "/somewhere/scenarios/quick.toml", "seed": 1, "noise_mm": 0.03, "field_fractions": [],
        "field_noise_percent": 0.0, "hold_course": False, "hold_course_error_mm": 0.0, "seeds": 3, "complete": True,
        "trials_drawn": 10}
TRIALS = [trial(0, "friction", "friction", 0.09, 0.55, 0.81, 0.52, 0.63, in_interval=False, resolved=True),
          trial(1, "wall_friction", "unexplained", truth_shrink=0.32),
          trial(2, "fluid_drag", "fluid_drag", 0.09, -0.26, None, -0.64, 0.81, in_interval=True),
          trial(3, "none", "none", detectable=False),
          trial(5, "fluid_drag", "fluid_drag", 0.032, 0.28, 1.0, 0.15, 0.84, in_interval=True),
          trial(6, "viscoelastic_creep", "none", truth_shrink=0.2, detectable=False)]
# the whole selftest's scores, worked by hand from TRIALS by the rules in docs/gap.md
WHOLE = {"trials": 6, "correct": 4, "detectable": 4, "correct_or_undetectable_named_none": 5, "within_25_percent": 3,
         "named_effects": 3, "truth_in_interval": 2, "truth_resolved_from_named": 1, "shrink_at_least_60_percent": 0,
         "excess_shrink_at_least_60_percent": 2, "excess_shrink_defined": 2, "truth_shrink_at_least_60_percent": 0,
         "signature_shrink_at_least_60_percent": 3, "median_magnitude_error": 0.09, "median_shrink": 0.28,
         "median_excess_shrink": 0.905, "median_truth_shrink": 0.2, "median_signature_shrink": 0.81}

tmp = tempfile.mkdtemp(prefix="demlab-stmerge-")
try:
    # what demlab wrote: merged alone, each file must score as demlab scored it
    real = sorted(glob.glob(os.path.join(src_dir, "docs", "runs", "*_selftest.json")))
    check(real, "no selftest.json under docs/runs to check the scoring against")
    for path in real:
        out = os.path.join(tmp, "one.json")
        rc, msg = run(out, path)
        check(rc == 0, "%s alone: exit %d: %s" % (path, rc, msg))
        if rc == 0:
            got, want = load(out), load(path)
            same_scores(got["summary"], want["summary"], os.path.basename(path))
            check(got["confusion"] == want["confusion"], "%s: confusion %s, demlab's %s" %
                  (path, got["confusion"], want["confusion"]))
            check(got["summary"]["runs"] == want["summary"]["runs"], "%s: runs changed" % path)

    # a selftest split in two with --only, merged: the whole's scores, the trials in order, each with its commit
    a, b = copy.deepcopy(BASE), copy.deepcopy(BASE)
    a.update(trials=[TRIALS[i] for i in (0, 3, 4)], only=[0, 3, 5], summary={"runs": 100, "run_seconds": 10.0,
                                                                          "wall_time_s": 5.0})
    b.update(trials=[TRIALS[i] for i in (1, 2, 5)], only=[1, 2, 6], commit="bbbbbbbbbbbb", complete=False,
             scenario="/elsewhere/scenarios/quick.toml", summary={"runs": 50, "run_seconds": 20.0, "wall_time_s": None})
    pa, pb = os.path.join(tmp, "a.json"), os.path.join(tmp, "b.json")
    save(pa, a)
    save(pb, b)
    out = os.path.join(tmp, "merged.json")
    rc, msg = run(out, pa, pb)
    check(rc == 0, "split: exit %d: %s" % (rc, msg))
    if rc == 0:
        m = load(out)
        same_scores(m["summary"], WHOLE, "split")
        check([t["trial"] for t in m["trials"]] == [0, 1, 2, 3, 5, 6], "split: trials %s" % [t["trial"] for t in m["trials"]])
        check(m["only"] == [0, 1, 2, 3, 5, 6], "split: only %s" % m["only"])
        check(m["confusion"] == {"friction": {"friction": 1}, "wall_friction": {"unexplained": 1},
                                 "fluid_drag": {"fluid_drag": 2}, "none": {"none": 1},
                                 "viscoelastic_creep": {"none": 1}}, "split: confusion %s" % m["confusion"])
        check(m["commits"] == ["aaaaaaaaaaaa", "bbbbbbbbbbbb"], "split: commits %s" % m["commits"])
        check(m["trials"][1]["commit"] == "bbbbbbbbbbbb" and m["trials"][0]["commit"] == "aaaaaaaaaaaa",
              "split: each trial keeps its own file's commit")
        check(m["complete"] is False, "split: one input incomplete, yet complete = %s" % m["complete"])
        check(m["summary"]["runs"] == 150 and m["summary"]["run_seconds"] == 30.0, "split: runs and run-s summed: %s" %
              m["summary"])
        check("4 named the hidden cause" in msg, "split: the printed line: %s" % msg)
        # the reverse order gives the same file but for merged_from
        out2 = os.path.join(tmp, "merged2.json")
        run(out2, pb, pa)
        m2 = load(out2)
        m.pop("merged_from")
        m2.pop("merged_from")
        for t in m["trials"] + m2["trials"]:
            t.pop("source")
        check(m == m2, "split: the inputs' order changed the merge")

    # a merge merged again: a selftest in three parts, two merged first, then the third added to that merge
    a1, a2 = copy.deepcopy(a), copy.deepcopy(a)
    a1.update(trials=[TRIALS[i] for i in (0, 3)], only=[0, 3])
    a2.update(trials=[TRIALS[4]], only=[5], commit="cccccccccccc")
    pa1, pa2, pab = (os.path.join(tmp, n) for n in ("a1.json", "a2.json", "ab.json"))
    save(pa1, a1)
    save(pa2, a2)
    rc, msg = run(pab, pa1, pb)
    check(rc == 0, "a1 + b: exit %d: %s" % (rc, msg))
    out3 = os.path.join(tmp, "merged3.json")
    rc, msg = run(out3, pab, pa2)
    check(rc == 0, "(a1 + b) + a2: exit %d: %s" % (rc, msg))
    if rc == 0:
        m3 = load(out3)
        same_scores(m3["summary"], WHOLE, "merge of a merge")
        check([(t["trial"], t["commit"]) for t in m3["trials"]] ==
              [(0, "aaaaaaaaaaaa"), (1, "bbbbbbbbbbbb"), (2, "bbbbbbbbbbbb"), (3, "aaaaaaaaaaaa"), (5, "cccccccccccc"),
               (6, "bbbbbbbbbbbb")], "merge of a merge: the trials' commits %s" %
              [(t["trial"], t["commit"]) for t in m3["trials"]])
        check(m3["commits"] == ["aaaaaaaaaaaa", "bbbbbbbbbbbb", "cccccccccccc"], "merge of a merge: commits %s" %
              m3["commits"])
        check(os.path.basename(m3["trials"][0]["source"]) == "a1.json", "merge of a merge: trial 0's source %s" %
              m3["trials"][0]["source"])
        # a merged file whose trial lost its commit cannot say what method ran it
        bad = load(pab)
        del bad["trials"][1]["commit"]
        pbad = os.path.join(tmp, "ab-bad.json")
        save(pbad, bad)
        rc, msg = run(out3 + ".x", pbad, pa2)
        check(rc == 2 and "ab-bad.json" in msg and "trials[1]" in msg and "commit" in msg,
              "merged file, a trial without commit: exit %d: %s" % (rc, msg))

    # refusals, each naming the file and key at fault; the existing output left as it was
    before = digest(out)
    c = copy.deepcopy(b)
    c["seed"] = 2
    pc = os.path.join(tmp, "c.json")
    save(pc, c)
    rc, msg = run(out, pa, pc)
    check(rc == 2 and "c.json" in msg and "seed" in msg, "another seed: exit %d: %s" % (rc, msg))
    c = copy.deepcopy(b)
    c["scenario"] = "/x/scenarios/paper.toml"
    save(pc, c)
    rc, msg = run(out, pa, pc)
    check(rc == 2 and "paper.toml" in msg, "another scenario: exit %d: %s" % (rc, msg))
    c = copy.deepcopy(b)
    c["trials"][0] = copy.deepcopy(TRIALS[3])
    save(pc, c)
    rc, msg = run(out, pa, pc)
    check(rc == 2 and "trial 3" in msg and "a.json" in msg and "c.json" in msg, "a trial twice: exit %d: %s" % (rc, msg))
    save(pc, {"schema": "demlab.gap/1"})
    rc, msg = run(out, pa, pc)
    check(rc == 2 and "c.json" in msg and "schema" in msg, "a gap.json: exit %d: %s" % (rc, msg))
    with open(pc, "w") as f:
        f.write("{ not json")
    rc, msg = run(out, pa, pc)
    check(rc == 2 and "c.json" in msg and "not JSON" in msg, "broken JSON: exit %d: %s" % (rc, msg))
    c = copy.deepcopy(b)
    del c["trials"][1]["detectable"]
    save(pc, c)
    rc, msg = run(out, pa, pc)
    check(rc == 2 and "trials[1]" in msg and "detectable" in msg, "a trial without a key: exit %d: %s" % (rc, msg))
    c = copy.deepcopy(b)
    c["trials"][2]["trial"] = 10
    save(pc, c)
    rc, msg = run(out, pa, pc)
    check(rc == 2 and "trials[2]" in msg and "0-9" in msg, "a trial beyond the draws: exit %d: %s" % (rc, msg))
    rc, msg = run(out, pa, os.path.join(tmp, "missing.json"))
    check(rc == 2 and "missing.json" in msg, "a missing input: exit %d: %s" % (rc, msg))
    rc, msg = run(out)
    check(rc == 2 and "usage" in msg, "no input: exit %d: %s" % (rc, msg))
    check(digest(out) == before, "a refused merge changed the existing output")
    check(not os.path.exists(out + ".tmp"), "a refused merge left its temporary file")
finally:
    shutil.rmtree(tmp)
checks.finish()
