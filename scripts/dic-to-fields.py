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
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fields_h5 import Tool  # noqa: E402

tool = Tool("dic-to-fields")
fail = tool.fail

try:
    import numpy as np
    import h5py  # noqa: F401 - fields_h5 writes with it
except ImportError as e:  # pragma: no cover - depends on the machine
    fail("needs python3-numpy and python3-h5py (scripts/install-deps.sh): %s" % e)


def main(argv):
    opts = {"--load-kPa": None, "--foundation-width-mm": None, "--origin-mm": None, "--x-col": "x_mm", "--y-col": "y_mm",
            "--value-col": None, "--components": None, "--sigma-percent": None, "--cell-mm": None, "--name": None}
    flags, pos = tool.parse(argv, opts, ("--y-down", "--fraction", "--engineering-shear"))
    if len(pos) != 2:
        fail("needs DIC.csv and FIELDS.h5 (usage: DIC.csv FIELDS.h5 --load-kPa P --foundation-width-mm B --origin-mm X0,Y0)")
    src, out = pos

    def number(key, positive=True, required=True):
        return tool.number(opts, key, positive, required)

    load, width = number("--load-kPa"), number("--foundation-width-mm")
    sigma = number("--sigma-percent", positive=False, required=False)
    cell = number("--cell-mm", required=False)
    x0, y0 = tool.pair(opts, "--origin-mm", "X0,Y0 in mm")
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
                if "--engineering-shear" in flags:
                    exy *= 0.5
                e = math.sqrt((exx - eyy) ** 2 + 4 * exy ** 2)
            else:
                e = val(value_col, True)
            pts.append((x - x0, (y - y0) if "--y-down" in flags else (y0 - y), e * (100.0 if "--fraction" in flags else 1.0)))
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

    def fill(g):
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

    tool.add_group(out, "strain", name, fill)
    print("dic-to-fields: %s: /strain/%s, %d x %d cells, x %.4g to %.4g mm, depth %.4g to %.4g mm, %d with a value"
          % (out, name, len(ds), len(xs), xs[0], xs[-1], ds[0], ds[-1], int(np.isfinite(grid).sum())))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
