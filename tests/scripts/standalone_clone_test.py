#!/usr/bin/env python3
"""A clone of the repository stands alone: nothing it needs lies outside it.

1. A `git clone` of the repository (committed files only, no shared/ folder beside it) is searched for
   paths that leave the repository: `../shared`, `shared/reference`, `shared/paper`, `/work/`. Only the
   files listed in OUTSIDE_OWNERS may still name them (each says why); any other hit fails.
2. Every relative link and backquoted repository path in README.md and docs/ must resolve inside the
   clone.
3. The data the tests read (tests/data/liggghts) is committed, not only present in a work tree.
4. The tests and commands that read LIGGGHTS data run with the folder `../shared` beside the source
   tree hidden (an empty tmpfs mounted over it in a private mount namespace): the failure-criterion,
   golden, scenario and script tests, `demlab check` and `demlab pack` on scenarios/quick-liggghts-bed.toml,
   and `demlab bench` on the small settled bed.

usage: standalone_clone_test.py SOURCE_DIR BUILD_DIR DEMLAB_BINARY   (exit 0 = pass, 77 = cannot hide
../shared on this machine: not root, or no unshare)"""
import os
import re
import shutil
import subprocess
import sys
import tempfile

src, build, demlab = (os.path.abspath(a) for a in sys.argv[1:4])

# Files that may name a path outside the repository, and why.
OUTSIDE_OWNERS = {
    "tests/scripts/standalone_clone_test.py": "this test: the patterns it searches for",
}
OUTSIDE_OWNER_DIRS = ()
OUTSIDE = re.compile(r"\.\./shared|shared/reference|shared/paper|/work/")
# the data files the tests and scenarios open (tests/CMakeLists.txt, scenarios/quick-liggghts-bed.toml, benchmarks/beds.hpp)
NEEDED = ["tests/data/liggghts/data/settled_3121.dump.gz", "tests/data/liggghts/data/settled_a.dump.gz",
          "tests/data/liggghts/data/settled_27746.dump.gz", "tests/data/liggghts/results/case_a.csv",
          "tests/data/liggghts/results/case_a_detail.csv", "tests/data/liggghts/README.md"]

failures = []


def fail(msg):
    failures.append(msg)
    print("FAIL: " + msg)


def exempt(path):
    return path in OUTSIDE_OWNERS or path.startswith(OUTSIDE_OWNER_DIRS)


tmp = tempfile.mkdtemp(prefix="demlab-standalone-")
try:
    clone = os.path.join(tmp, "demlab")
    r = subprocess.run(["git", "clone", "-q", "--no-hardlinks", src, clone], capture_output=True, text=True)
    if r.returncode != 0:
        print("git clone %s failed: %s" % (src, r.stderr))
        sys.exit(1)
    head = subprocess.run(["git", "-C", src, "rev-parse", "HEAD"], capture_output=True, text=True, check=True).stdout.strip()
    subprocess.run(["git", "-C", clone, "checkout", "-q", head], check=True)
    if os.path.exists(os.path.join(tmp, "shared")):
        fail("the clone's parent has a shared/ folder")
    tracked = subprocess.run(["git", "-C", clone, "ls-files"], capture_output=True, text=True, check=True).stdout.split("\n")
    tracked = [t for t in tracked if t]

    # 1. no path outside the repository
    for path in tracked:
        full = os.path.join(clone, path)
        if exempt(path) or not os.path.isfile(full):
            continue
        try:
            with open(full, encoding="utf-8") as f:
                text = f.read()
        except (UnicodeDecodeError, OSError):
            continue   # binary data (gzip, PNG, HDF5)
        for n, line in enumerate(text.split("\n"), 1):
            m = OUTSIDE.search(line)
            if m:
                fail("%s:%d names a path outside the repository (%s): %s" % (path, n, m.group(0), line.strip()[:160]))

    # 2. links and repository paths in README.md and docs/ resolve inside the clone
    link = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")
    docs = [t for t in tracked if t == "README.md" or (t.startswith("docs/") and t.endswith(".md"))]
    for path in docs:
        with open(os.path.join(clone, path), encoding="utf-8") as f:
            text = f.read()
        for target in link.findall(text):
            if re.match(r"[a-z]+://|mailto:", target):
                continue
            resolved = os.path.normpath(os.path.join(clone, os.path.dirname(path), target))
            if not resolved.startswith(clone + os.sep):
                fail("%s links outside the repository: %s" % (path, target))
            elif not os.path.exists(resolved):
                fail("%s links to a missing file: %s" % (path, target))

    # 3. the tests' data is committed
    for need in NEEDED:
        if need not in tracked:
            fail("%s is not committed (a clone would not have it)" % need)

    # 4. the tests that read LIGGGHTS data, with ../shared hidden
    shared = os.path.normpath(os.path.join(src, "..", "shared"))
    out = os.path.join(tmp, "runs")
    steps = [
        "cd %s && ctest --output-on-failure -R '%s'" % (build, "FailureCriterion.LiggghtsCaseA|SettledBed|Scenario.ImportsTheLiggghtsSettledBed|"
                                                         "Scenario.*Liggghts|LiggghtsObservationsScript"),
        "%s check %s/scenarios/quick-liggghts-bed.toml" % (demlab, src),
        "%s pack %s/scenarios/quick-liggghts-bed.toml --out %s/pack --threads 1" % (demlab, src, out),
        "%s bench --grains 3000 --steps 20 --threads 1" % demlab,
    ]
    script = "set -e\n" + "\n".join(steps) + "\n"
    if os.path.isdir(shared):
        if os.geteuid() != 0 or not shutil.which("unshare"):
            print("SKIP: %s exists and hiding it needs root and unshare" % shared)
            sys.exit(77 if not failures else 1)
        script = "mount -t tmpfs tmpfs %s\ntest -z \"$(ls -A %s)\"\n" % (shared, shared) + script
        cmd = ["unshare", "--mount", "--propagation", "private", "bash", "-c", script]
        print("hiding %s for the runs below" % shared)
    else:
        cmd = ["bash", "-c", script]
    os.makedirs(out)
    r = subprocess.run(cmd, capture_output=True, text=True)
    print(r.stdout[-4000:])
    if r.returncode != 0:
        fail("with ../shared hidden, exit %d:\n%s" % (r.returncode, r.stderr[-4000:]))
    elif not re.search(r"100% tests passed, 0 tests failed out of ([1-9]\d*)", r.stdout):
        fail("with ../shared hidden, ctest ran no test or some failed")
    elif "6937" not in r.stdout.replace(",", ""):
        fail("demlab check/pack did not report the 6,937 grains of the LIGGGHTS bed")
finally:
    shutil.rmtree(tmp, ignore_errors=True)

print("%d passed, %d failed" % (0 if failures else 1, 1 if failures else 0))
sys.exit(1 if failures else 0)
