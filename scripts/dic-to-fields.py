#!/usr/bin/python3
"""Add a DIC strain field to an observation's fields.h5, as `demlab gap` reads it (docs/gap.md, "Field
observations").

usage: dic-to-fields.py DIC.csv FIELDS.h5 --load-kPa P --foundation-width-mm B --origin-mm X0,Y0
                        [--y-down] [--x-col X] [--y-col Y] [--value-col V | --components EXX,EYY,EXY]
                        [--engineering-shear] [--fraction] [--sigma-percent S] [--cell-mm C] [--name NAME]

DIC.csv    a DIC export on a regular grid of the reference (first load step) configuration: one row per
           point with its x and y [mm] and either the maximum shear strain e1 - e2 (--value-col) or the
           in-plane strain components (--components; e1 - e2 = sqrt((exx - eyy)^2 + 4 exy^2), exy the
           tensor shear, or half the engineering shear with --engineering-shear). Empty or NaN values
           are points without a value.
FIELDS.h5  the observation folder's fields.h5; created when missing, otherwise a group is added to it,
           through a temporary copy, so an error leaves it as it was.
--origin-mm X0,Y0  where the foundation's centre line meets its base at the first load step, in the
                   export's coordinates
--y-down           the export's y grows downwards (default: upwards)
--x-col, --y-col   the columns of x and y (default x_mm, y_mm)
--value-col        the column of e1 - e2 (default max_shear_strain)
--fraction         the strains are fractions, not percent (they are multiplied by 100)
--sigma-percent S  one measurement sigma for every cell [% strain]
--cell-mm C        the cells' size (default: the grid's spacing; needed when the grid is uneven)
--name NAME        the group's name under /strain (default at_<load>_kPa)

Only the points below the base (depth > 0) are kept. Needs Debian's python3-h5py and python3-numpy
(scripts/install-deps.sh); check the result with `demlab gap observations OBS_DIR`.
"""
import csv
import math
import os
import shutil
import sys


def fail(msg):
    sys.stderr.write("dic-to-fields: " + msg + "\n")
    sys.exit(2)


try:
    import numpy as np
    import h5py
except ImportError as e:  # pragma: no cover - depends on the machine
    fail("needs python3-numpy and python3-h5py (scripts/install-deps.sh): %s" % e)


def main(argv):
    opts = {"--load-kPa": None, "--foundation-width-mm": None, "--origin-mm": None, "--x-col": "x_mm", "--y-col": "y_mm",
            "--value-col": None, "--components": None, "--sigma-percent": None, "--cell-mm": None, "--name": None}
    flags = {"--y-down": False, "--fraction": False, "--engineering-shear": False}
    pos = []
    i = 1
    while i < len(argv):
        a = argv[i]
        if a in opts:
            if i + 1 >= len(argv):
                fail(a + " needs a value")
            opts[a] = argv[i + 1]
            i += 2
        elif a in flags:
            flags[a] = True
            i += 1
        elif a.startswith("-"):
            fail("unknown option '%s' (see the usage at the top of %s)" % (a, argv[0]))
        else:
            pos.append(a)
            i += 1
    if len(pos) != 2:
        fail("needs DIC.csv and FIELDS.h5 (usage: DIC.csv FIELDS.h5 --load-kPa P --foundation-width-mm B --origin-mm X0,Y0)")
    src, out = pos

    def number(key, positive=True, required=True):
        v = opts[key]
        if v is None:
            if required:
                fail(key + " is required")
            return None
        try:
            x = float(v)
        except ValueError:
            fail("%s = '%s' is not a number" % (key, v))
        if not math.isfinite(x) or (x <= 0 if positive else x < 0):
            fail("%s = %s must be %s" % (key, v, "> 0" if positive else ">= 0"))
        return x

    load, width = number("--load-kPa"), number("--foundation-width-mm")
    sigma = number("--sigma-percent", positive=False, required=False)
    cell = number("--cell-mm", required=False)
    if opts["--origin-mm"] is None:
        fail("--origin-mm X0,Y0 is required")
    try:
        x0, y0 = (float(v) for v in opts["--origin-mm"].split(","))
    except ValueError:
        fail("--origin-mm %s: needs X0,Y0 in mm" % opts["--origin-mm"])
    if opts["--value-col"] and opts["--components"]:
        fail("give --value-col or --components, not both")
    comps = opts["--components"].split(",") if opts["--components"] else None
    if comps is not None and len(comps) != 3:
        fail("--components %s: needs three columns EXX,EYY,EXY" % opts["--components"])
    value_col = opts["--value-col"] or "max_shear_strain"

    if not os.path.exists(src):
        fail("%s: no such file" % src)
    with open(src, newline="") as f:
        reader = csv.DictReader(f)
        cols = reader.fieldnames or []
        need = [opts["--x-col"], opts["--y-col"]] + (comps if comps else [value_col])
        for c in need:
            if c not in cols:
                fail("%s: no column '%s' (columns: %s)" % (src, c, ", ".join(cols)))
        pts = []
        for line, row in enumerate(reader, start=2):
            def val(c, allow_empty):
                t = (row.get(c) or "").strip()
                if t == "" or t.lower() == "nan":
                    if allow_empty:
                        return float("nan")
                    fail("%s: line %d: column %s is empty" % (src, line, c))
                try:
                    v = float(t)
                except ValueError:
                    fail("%s: line %d: column %s = '%s' is not a number" % (src, line, c, t))
                if math.isinf(v):
                    fail("%s: line %d: column %s is infinite" % (src, line, c))
                return v
            x, y = val(opts["--x-col"], False), val(opts["--y-col"], False)
            if comps:
                exx, eyy, exy = (val(c, True) for c in comps)
                if flags["--engineering-shear"]:
                    exy *= 0.5
                e = math.sqrt((exx - eyy) ** 2 + 4 * exy ** 2)
            else:
                e = val(value_col, True)
            pts.append((x - x0, (y - y0) if flags["--y-down"] else (y0 - y), e * (100.0 if flags["--fraction"] else 1.0)))
    pts = [p for p in pts if p[1] > 0]
    if not pts:
        fail("%s: no point below the base (depth > 0); check --origin-mm and --y-down" % src)
    P = np.array(pts)
    rx, rd = np.round(P[:, 0], 9), np.round(P[:, 1], 9)
    xs, ds = np.unique(rx), np.unique(rd)
    jj, ii = np.searchsorted(xs, rx), np.searchsorted(ds, rd)
    grid = np.full((len(ds), len(xs)), np.nan)
    seen = np.zeros(grid.shape, dtype=bool)
    for k in range(len(P)):
        if seen[ii[k], jj[k]]:
            fail("%s: two points at x %.6g mm, depth %.6g mm (a regular grid has one)" % (src, P[k, 0], P[k, 1]))
        seen[ii[k], jj[k]] = True
        grid[ii[k], jj[k]] = P[k, 2]
    if len(xs) * len(ds) > 4 * len(pts):
        fail("%s: %d points do not form a grid (%d x-values by %d depths); resample the export on a regular grid" % (src, len(pts), len(xs), len(ds)))

    def even(v):
        return len(v) < 2 or np.allclose(np.diff(v), (v[-1] - v[0]) / (len(v) - 1), rtol=1e-6, atol=1e-9)

    if cell is None and not (even(xs) and even(ds)):
        fail("%s: the grid is not evenly spaced; give --cell-mm" % src)
    if cell is None and len(xs) < 2 and len(ds) < 2:
        fail("%s: a single point has no spacing; give --cell-mm" % src)
    name = opts["--name"] or "at_%.3f_kPa" % load
    if "/" in name:
        fail("--name '%s' is not a group name" % name)

    tmp = out + ".tmp"
    try:
        if os.path.exists(out):
            try:
                with h5py.File(out, "r") as h:
                    if "strain" in h and name in h["strain"]:
                        fail("%s: /strain/%s exists; give another --name" % (out, name))
            except OSError as e:
                fail("%s: not an HDF5 file (%s)" % (out, e))
            shutil.copyfile(out, tmp)
        with h5py.File(tmp, "a") as h:
            g = h.require_group("strain").create_group(name)
            g.create_dataset("x_mm", data=xs)
            g.create_dataset("depth_mm", data=ds)
            g.create_dataset("max_shear_strain", data=grid)
            g.attrs["load_kPa"] = load
            g.attrs["foundation_width_mm"] = width
            if cell is not None:
                g.attrs["cell_mm"] = cell
            if sigma is not None:
                g.attrs["sigma_percent"] = sigma
            g.attrs["source"] = os.path.abspath(src)
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    print("dic-to-fields: %s: /strain/%s, %d x %d cells, x %.4g to %.4g mm, depth %.4g to %.4g mm, %d with a value"
          % (out, name, len(ds), len(xs), xs[0], xs[-1], ds[0], ds[-1], int(np.isfinite(grid).sum())))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
