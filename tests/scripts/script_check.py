"""What the script tests share: a list of failed checks, running a script under test with this
interpreter, a file's digest (to show a refused call left it as it was), a minimal observation folder, and the
exit status."""
import hashlib
import os
import subprocess
import sys


class Checks:
    def __init__(self, script):
        self.script = script
        self.failures = []

    def check(self, cond, what):
        if not cond:
            self.failures.append(what)

    def run(self, *args):
        """The script's exit status and its stdout + stderr."""
        p = subprocess.run([sys.executable, self.script, *args], capture_output=True, text=True)
        return p.returncode, p.stdout + p.stderr

    def finish(self):
        """Prints each failed check and exits 1, or says all passed and exits 0."""
        for f in self.failures:
            print("FAIL:", f)
        print("%d checks failed" % len(self.failures) if self.failures else "all checks passed")
        sys.exit(1 if self.failures else 0)


def digest(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def minimal_observation(tmp):
    """TMP/obs with a load_settlement.csv of six steps, 5-30 kPa, 0.1 mm apart: the least a fields
    script needs beside it. Returns the folder."""
    obs = os.path.join(tmp, "obs")
    os.makedirs(obs)
    with open(os.path.join(obs, "load_settlement.csv"), "w") as f:
        f.write("load_kPa,settlement_mm\n")
        for k, p in enumerate([5, 10, 15, 20, 25, 30]):
            f.write("%g,%g\n" % (p, 0.1 * k))
    return obs
