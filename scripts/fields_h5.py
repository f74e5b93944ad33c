"""What scripts/photo-to-fields.py and scripts/dic-to-fields.py share: their command lines, the checks
of their numbers, and adding one group to an observation's fields.h5 through a temporary copy, so an
error leaves the file as it was. Every error exits with status 2 and a line naming what is wrong
(`Tool.fail`, which scripts/selftest-merge.py uses too; h5py is imported only where a file is written)."""
import math
import os
import shutil
import sys


class Tool:
    def __init__(self, prog):
        self.prog = prog

    def fail(self, msg):
        sys.stderr.write(self.prog + ": " + msg + "\n")
        sys.exit(2)

    def parse(self, argv, opts, flags=()):
        """Options with a value (`opts`, updated in place), flags (returned as a set) and positionals."""
        pos, seen = [], set()
        i = 1
        while i < len(argv):
            a = argv[i]
            if a in opts:
                if i + 1 >= len(argv):
                    self.fail(a + " needs a value")
                opts[a] = argv[i + 1]
                i += 2
            elif a in flags:
                seen.add(a)
                i += 1
            elif a.startswith("-"):
                self.fail("unknown option '%s' (see the usage at the top of %s)" % (a, argv[0]))
            else:
                pos.append(a)
                i += 1
        return seen, pos

    def number(self, opts, key, positive=True, required=True):
        """opts[key] as a finite number, > 0 (or >= 0 when not `positive`); None when absent and not required."""
        v = opts[key]
        if v is None:
            if required:
                self.fail(key + " is required")
            return None
        try:
            x = float(v)
        except ValueError:
            self.fail("%s = '%s' is not a number" % (key, v))
        if not math.isfinite(x) or (x <= 0 if positive else x < 0):
            self.fail("%s = %s must be %s" % (key, v, "> 0" if positive else ">= 0"))
        return x

    def pair(self, opts, key, what):
        """opts[key] = 'A,B' as two numbers; `what` names them in the messages ('COL,ROW in pixels')."""
        if opts[key] is None:
            self.fail("%s %s is required" % (key, what.split()[0]))
        try:
            a, b = (float(v) for v in opts[key].split(","))
        except ValueError:
            self.fail("%s %s: needs %s" % (key, opts[key], what))
        return a, b

    def add_group(self, out, top, name, fill):
        """Creates the group /top/name in the HDF5 file `out` (the file too when missing) and lets `fill`
        write it; through a temporary copy, replaced only when everything is written."""
        import h5py

        if "/" in name or not name:
            self.fail("--name '%s' is not a group name" % name)
        tmp = out + ".tmp"
        try:
            if os.path.exists(out):
                try:
                    with h5py.File(out, "r") as h:
                        if top in h and name in h[top]:
                            self.fail("%s: /%s/%s exists; give another --name" % (out, top, name))
                except OSError as e:
                    self.fail("%s: not an HDF5 file (%s)" % (out, e))
                shutil.copyfile(out, tmp)
            with h5py.File(tmp, "a") as h:
                fill(h.require_group(top).create_group(name))
            os.replace(tmp, out)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
