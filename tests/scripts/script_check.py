"""What the script tests share: a list of failed checks, running a script under test with this
interpreter, a file's digest (to show a refused call left it as it was), and the exit status."""
import hashlib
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
