#!/usr/bin/env python3
"""Merge the selftest.json files of one selftest split with `--only` (over machines, Slurm jobs or
sessions) into one, with the confusion matrix and summary of all their trials (docs/gap.md,
"`demlab gap selftest`").

usage: selftest-merge.py OUT.json SELFTEST.json [SELFTEST.json ...]

Every input must be a `demlab.gap-selftest/1` file of the same selftest: the same `seed`,
`trials_drawn`, `noise_mm`, `seeds`, `field_fractions`, `field_noise_percent`, `hold_course`,
`hold_course_error_mm` and scenario file name, since a trial's number names its draw only under
those. A trial may appear in one input only. The trials keep their own `commit` (the inputs'
commits may differ: the merged file lists each trial's, so a mix of methods is visible); an input
that is itself a merged file (no `commit` of its own, `merged_from` instead) keeps its trials'
commits and sources, so merges can be merged again. The
summary is computed over all of them as `demlab gap selftest` computes it. `runs`, `run_seconds`
and `wall_time_s` are the inputs' summed: a run that several inputs took from one cache counts in
each. OUT.json is written only when every input is read and agrees, through a temporary file, so an
error leaves an existing OUT.json as it was.
"""
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fields_h5 import Tool  # noqa: E402 - the scripts' shared error line (exit 2, the tool's name first)

PROG = "selftest-merge"
fail = Tool(PROG).fail
SCHEMA = "demlab.gap-selftest/1"
# the settings under which a trial number names the same draw (cause, magnitude, packing, noise)
SAME = ("seed", "trials_drawn", "noise_mm", "seeds", "field_fractions", "field_noise_percent", "hold_course",
        "hold_course_error_mm")


def median(v):
    """As demlab's median_of: of the defined values (an undefined figure is JSON null, None here); None
    when there are none."""
    v = sorted(x for x in v if x is not None)
    if not v:
        return None
    n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def at_least(v, bar):
    return sum(1 for x in v if x is not None and x >= bar)


def read(path):
    try:
        with open(path) as f:
            doc = json.load(f)
    except OSError as e:
        fail("%s: cannot read it: %s" % (path, e.strerror))
    except ValueError as e:
        fail("%s: not JSON: %s" % (path, e))
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        fail("%s: schema is %r, not %r (a selftest.json of demlab gap selftest)" %
             (path, doc.get("schema") if isinstance(doc, dict) else None, SCHEMA))
    merged = "commit" not in doc and "merged_from" in doc
    for key in SAME + ("scenario", "trials") + (() if merged else ("commit",)):
        if key not in doc:
            fail("%s: has no key '%s'" % (path, key))
    if not isinstance(doc["trials"], list):
        fail("%s: 'trials' is not a list" % path)
    drawn = doc["trials_drawn"]
    for i, t in enumerate(doc["trials"]):
        for key in ("trial", "hidden", "named", "correct", "detectable"):
            if not isinstance(t, dict) or key not in t:
                fail("%s: trials[%d] has no key '%s'" % (path, i, key))
        if merged and not isinstance(t.get("commit"), str):   # a merge's trials carry the commit they ran at
            fail("%s: a merged file (no 'commit', 'merged_from' instead) whose trials[%d] has no 'commit'" % (path, i))
        n = t["trial"]
        if not isinstance(n, int) or isinstance(n, bool) or not isinstance(drawn, int) or not 0 <= n < drawn:
            fail("%s: trials[%d]: trial %s is not a trial number 0-%s (trials_drawn %s)" %
                 (path, i, json.dumps(n), drawn - 1 if isinstance(drawn, int) else "?", json.dumps(drawn)))
    return doc


def summarise(trials):
    """The confusion matrix and summary of `trials`, by the rules of demlab gap selftest."""
    confusion = {}
    correct = detectable = consistent = covered = resolvable = 0
    mag_err, shrink, excess, truth_shrink, signature = [], [], [], [], []
    for t in trials:
        row = confusion.setdefault(t["hidden"], {})
        row[t["named"]] = row.get(t["named"], 0) + 1
        ok = bool(t["correct"])
        truth = t.get("truth")
        correct += ok
        detectable += bool(t["detectable"])
        consistent += ok or (t["hidden"] != "none" and not t["detectable"] and t["named"] == "none")
        if truth:
            truth_shrink.append(truth.get("shrink"))
            if ok:
                signature.append(truth.get("signature_shrink"))
        if ok and t["hidden"] != "none":
            covered += bool(t.get("truth_in_interval"))
            resolvable += bool(truth and truth.get("resolved"))
            mag_err.append(t.get("magnitude_error"))
            shrink.append(t.get("shrink"))
            excess.append(t.get("excess_shrink"))
    summary = {
        "trials": len(trials),
        "correct": correct,
        "detectable": detectable,
        "correct_or_undetectable_named_none": consistent,
        "median_magnitude_error": median(mag_err),
        "within_25_percent": sum(1 for e in mag_err if e is not None and e <= 0.25),
        "named_effects": len(mag_err),
        "truth_in_interval": covered,
        "truth_resolved_from_named": resolvable,
        "median_shrink": median(shrink),
        "shrink_at_least_60_percent": at_least(shrink, 0.6),
        "median_excess_shrink": median(excess),
        "excess_shrink_at_least_60_percent": at_least(excess, 0.6),
        "excess_shrink_defined": sum(1 for x in excess if x is not None),
        "median_truth_shrink": median(truth_shrink),
        "truth_shrink_at_least_60_percent": at_least(truth_shrink, 0.6),
        "median_signature_shrink": median(signature),
        "signature_shrink_at_least_60_percent": at_least(signature, 0.6),
    }
    return confusion, summary


def main(argv):
    if len(argv) < 3 or any(a.startswith("-") for a in argv[1:]):
        fail("usage: selftest-merge.py OUT.json SELFTEST.json [SELFTEST.json ...] (see the top of %s)" % argv[0])
    out, inputs = argv[1], argv[2:]
    docs = [read(p) for p in inputs]
    first = docs[0]
    for path, doc in zip(inputs[1:], docs[1:]):
        for key in SAME:
            if doc[key] != first[key]:
                fail("%s: %s is %s, but %s in %s: not the same selftest, so its trial numbers name other draws" %
                     (path, key, json.dumps(doc[key]), json.dumps(first[key]), inputs[0]))
        if os.path.basename(doc["scenario"]) != os.path.basename(first["scenario"]):
            fail("%s: scenario %s, but %s in %s" % (path, doc["scenario"], first["scenario"], inputs[0]))
    seen = {}
    trials = []
    for path, doc in zip(inputs, docs):
        for t in doc["trials"]:
            n = t["trial"]
            if n in seen:
                fail("trial %s is in both %s and %s: keep one (a trial run twice is the same draw)" % (n, seen[n], path))
            seen[n] = path
            if "commit" in doc:
                trials.append(dict(t, commit=doc["commit"], software_version=doc.get("software_version"), source=path))
            else:   # from a merged file: the trial keeps the commit and source it already names
                trials.append(dict(t, source=t.get("source", path)))
    trials.sort(key=lambda t: t["trial"])
    confusion, summary = summarise(trials)

    def summed(key):
        vals = [d.get("summary", {}).get(key) for d in docs]
        return sum(v for v in vals if isinstance(v, (int, float)) and math.isfinite(v))

    summary["wall_time_s"] = summed("wall_time_s")
    summary["runs"] = int(summed("runs"))
    summary["run_seconds"] = summed("run_seconds")
    merged = {key: first[key] for key in ("schema",) + SAME}
    merged.update({
        "scenario": min(d["scenario"] for d in docs),   # the same file name in all; the paths may differ by machine
        "scenarios": sorted({d["scenario"] for d in docs}),
        "merged_from": [os.path.abspath(p) for p in inputs],
        "commits": sorted({t["commit"] for t in trials}),
        "complete": all(bool(d.get("complete")) for d in docs),
        "only": [t["trial"] for t in trials],
        "trials": trials,
        "confusion": confusion,
        "summary": summary,
        "summary_note": "runs, run_seconds and wall_time_s are the inputs' summed",
    })
    tmp = out + ".tmp"
    try:
        with open(tmp, "w") as f:
            json.dump(merged, f, indent=1, allow_nan=False)
            f.write("\n")
        os.replace(tmp, out)
    except (OSError, ValueError) as e:
        if os.path.exists(tmp):
            os.remove(tmp)
        fail("%s: cannot write it: %s" % (out, e))
    s = summary
    print("%s: %d trials (%s) from %d files, %d commit(s): %d named the hidden cause; magnitudes within 25 %%: %d of %d; "
          "held-out shrink >= 60 %%: %d of %d; %s" %
          (PROG, s["trials"], ",".join(str(t["trial"]) for t in trials), len(docs), len(merged["commits"]), s["correct"],
           s["within_25_percent"], s["named_effects"], s["shrink_at_least_60_percent"], s["named_effects"], out))


if __name__ == "__main__":
    main(sys.argv)
