#!/usr/bin/env python3
"""The co-simulation in containers (scripts/containers.sh): the Debian 12 base image from debootstrap,
the three service images built with podman, docker/compose.yaml run by podman-compose to failure on
scenarios/quick.toml with the results on a volume, and the same run through `demlab run` beside it.
Asserted: both runs complete, their load_settlement.csv are byte-identical (the engine is bitwise
deterministic), the failure interval agrees, results.h5 holds every load step, and a scenario outside
the images' scenarios/ is refused by name.

usage: containers_test.py SOURCE_DIR BUILD_DIR DEMLAB_BINARY   (exit 0 = pass, 77 = not root)"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

src, build, demlab = (os.path.abspath(a) for a in sys.argv[1:4])
if os.geteuid() != 0:
    print("SKIP: rootful podman and debootstrap need root")
    sys.exit(77)
for tool in ("podman", "podman-compose", "debootstrap", "runc"):
    if shutil.which(tool) is None:
        print("FAIL: %s is missing; bash scripts/install-deps.sh installs it" % tool)
        sys.exit(1)

failures, passed = [], []


def check(ok, msg):
    print(("ok: " if ok else "FAIL: ") + msg)
    (passed if ok else failures).append(msg)


def run(cmd, env=None, log=None):
    t0 = time.time()
    with open(log, "w") if log else open(os.devnull, "w") as out:
        p = subprocess.run(cmd, cwd=src, env=env, stdout=out, stderr=subprocess.STDOUT)
    return p.returncode, time.time() - t0


tmp = tempfile.mkdtemp(prefix="demlab_containers_")
env = dict(os.environ, DEMLAB_BUILD_DIR=build, DEMLAB_COMPOSE_PROJECT="demlabtest")
ctr, ref = os.path.join(tmp, "containers"), os.path.join(tmp, "reference")
code, t_ctr = run(["bash", "scripts/containers.sh", "run", "scenarios/quick.toml", ctr], env, os.path.join(tmp, "containers.log"))
check(code == 0, "containers.sh run exits 0 (got %d, %.0f s; log %s)" % (code, t_ctr, os.path.join(tmp, "containers.log")))
code, t_ref = run([demlab, "run", "scenarios/quick.toml", "--out", ref, "--quiet", "--no-figures"], None, os.path.join(tmp, "reference.log"))
check(code == 0, "demlab run exits 0 (got %d, %.0f s)" % (code, t_ref))
print("wall time: containers %.0f s (images included), demlab run %.0f s" % (t_ctr, t_ref))


def read(path):
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError:
        return None


a, b = read(os.path.join(ctr, "load_settlement.csv")), read(os.path.join(ref, "load_settlement.csv"))
check(a is not None and b is not None, "both runs wrote load_settlement.csv")
if a is not None and b is not None:
    rows = a.decode().strip().count("\n")
    check(a == b, "load_settlement.csv byte-identical in containers and through demlab run (%d load steps)" % rows)
    try:
        sa = json.loads(read(os.path.join(ctr, "summary.json")))
        sb = json.loads(read(os.path.join(ref, "summary.json")))
        fa, fb = sa["failure"], sb["failure"]
        check(sa["complete"] and fa["detected"], "the containers' run completed with a failure detected")
        check((fa["load_before_kPa"], fa["load_after_kPa"]) == (fb["load_before_kPa"], fb["load_after_kPa"]),
              "failure interval %s-%s kPa, as through demlab run" % (fa["load_before_kPa"], fa["load_after_kPa"]))
    except (TypeError, KeyError, ValueError) as e:
        check(False, "summary.json readable in both runs (%s)" % e)
    try:
        import h5py
        with h5py.File(os.path.join(ctr, "results.h5"), "r") as h:
            check(len(h["load_steps"]["load_kPa"]) == rows, "results.h5 on the volume holds every load step")
    except Exception as e:  # noqa: BLE001 - any failure to read the file is the finding
        check(False, "results.h5 from the volume readable (%s)" % e)

code, _ = run(["bash", "scripts/containers.sh", "run", "/etc/passwd", os.path.join(tmp, "bad")], env, os.path.join(tmp, "bad.log"))
msg = read(os.path.join(tmp, "bad.log")) or b""
check(code == 2 and b"/etc/passwd" in msg, "a scenario outside scenarios/ is refused by name (exit %d)" % code)

if not failures:
    shutil.rmtree(tmp, ignore_errors=True)
print("%d passed, %d failed" % (len(passed), len(failures)))
sys.exit(1 if failures else 0)
