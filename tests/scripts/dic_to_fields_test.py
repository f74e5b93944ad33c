#!/usr/bin/python3
"""scripts/dic-to-fields.py: a DIC export's points land in the right cells (x from the centre line,
depth below the base, y up or down), strain components give e1 - e2, `demlab gap observations` reads
the result as shear_strain rows with the right region means, and bad input is named and leaves an
existing fields.h5 as it was.

usage: dic_to_fields_test.py SOURCE_DIR DEMLAB   (exit 0 = pass)"""
import csv
import os
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from script_check import Checks, digest, minimal_observation  # noqa: E402

src_dir, demlab = sys.argv[1], sys.argv[2]
checks = Checks(os.path.join(src_dir, "scripts", "dic-to-fields.py"))
check, run = checks.check, checks.run


def strain(x, d):
    """the field: 1.5 % under the 20 mm footing (|x| < 10, depth < 20), 0.3 % elsewhere"""
    return 1.5 if abs(x) < 10 and d < 20 else 0.3


def write_csv(path, y_down=False, header=("x_mm", "y_mm", "max_shear_strain"), value=None, extra=()):
    """points every 5 mm in an export whose origin is at (100, 200) mm: x - 100 from -47.5 to 47.5,
    depth from -7.5 (above the base) to 57.5; one point without a value"""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for d in np.arange(-7.5, 60, 5.0):
            for x in np.arange(-47.5, 50, 5.0):
                y = 200 + d if y_down else 200 - d
                e = strain(x, d)
                if abs(x - 22.5) < 1e-9 and abs(d - 32.5) < 1e-9:
                    w.writerow([x + 100, y] + [""] * (len(header) - 2))
                    continue
                w.writerow([x + 100, y] + (value(e) if value else [e]))
        for row in extra:
            w.writerow(row)


tmp = tempfile.mkdtemp(prefix="demlab-dic-")
try:
    obs = minimal_observation(tmp)
    fields = os.path.join(obs, "fields.h5")
    dic = os.path.join(tmp, "dic.csv")
    write_csv(dic)
    base = ["--load-kPa", "20", "--foundation-width-mm", "20", "--origin-mm", "100,200", "--sigma-percent", "0.05"]
    rc, msg = run(dic, fields, *base)
    check(rc == 0, "a good export is written: " + msg)
    with h5py.File(fields, "r") as h:
        g = h["strain/at_20.000_kPa"]
        x, d, e = g["x_mm"][()], g["depth_mm"][()], g["max_shear_strain"][()]
        check(len(x) == 20 and abs(x[0] + 47.5) < 1e-9, "x from the centre line: %s" % x[:2])
        check(len(d) == 12 and abs(d[0] - 2.5) < 1e-9, "depth below the base, the points above it dropped: %s" % d[:2])
        check(e.shape == (12, 20), "(depth, x): %s" % (e.shape,))
        check(e[0, 9] == 1.5 and e[0, 0] == 0.3 and e[4, 9] == 0.3, "under the footing near the base, at the side, below 20 mm")
        check(np.isnan(e[6, 14]) and np.isfinite(e).sum() == 239, "the empty point (x 22.5, depth 32.5) has no value")
        check(g.attrs["sigma_percent"] == 0.05 and "cell_mm" not in g.attrs, "attributes; the cell size is the grid's")

    p = subprocess.run([demlab, "gap", "observations", obs], capture_output=True, text=True)
    out = p.stdout + p.stderr
    check(p.returncode == 0, "demlab gap observations reads it: " + out)
    rows = {l.split()[1]: float(l.split()[3]) for l in out.splitlines() if l.strip().startswith("shear_strain")}
    check(len(rows) == 5, "five regions: " + out)
    check(abs(rows.get("under_foundation", 0) - 1.5) < 1e-9, "the region mean under the footing: %s" % rows)
    check(abs(rows.get("sides", 0) - 0.3) < 1e-9 and abs(rows.get("depth_1B_2B", 0) - 0.3) < 1e-9, "elsewhere: %s" % rows)

    # y down, strain components as fractions with the engineering shear: the same field
    comp = os.path.join(tmp, "comp.csv")
    write_csv(comp, y_down=True, header=("X", "Y", "exx", "eyy", "gxy"),
              value=lambda e: [0.3 * e / 100, -0.3 * e / 100, 2 * 0.4 * e / 100 * 0.5 * 2])
    # exx - eyy = 0.6 e, the tensor shear exy = gxy / 2 = 0.4 e: e1 - e2 = sqrt(0.36 + 0.64) e = e
    rc, msg = run(comp, fields, *base[:4], "--origin-mm", "100,200", "--y-down", "--x-col", "X", "--y-col", "Y",
                  "--components", "exx,eyy,gxy", "--engineering-shear", "--fraction", "--name", "components")
    check(rc == 0, "components: " + msg)
    with h5py.File(fields, "r") as h:
        check(set(h["strain"].keys()) == {"at_20.000_kPa", "components"}, "both fields: %s" % list(h["strain"].keys()))
        e2 = h["strain/components/max_shear_strain"][()]
        with np.errstate(invalid="ignore"):
            check(np.allclose(e2, e, equal_nan=True), "the components give e1 - e2: %s vs %s" % (e2[0, 8:11], e[0, 8:11]))

    before = digest(fields)
    bad = os.path.join(tmp, "bad.csv")
    with open(bad, "w") as f:
        f.write("x_mm,y_mm,max_shear_strain\n100,190,0.5\n105,190,abc\n")
    dup = os.path.join(tmp, "dup.csv")
    write_csv(dup, extra=[(102.5, 197.5, 0.1)])
    sparse = os.path.join(tmp, "sparse.csv")
    with open(sparse, "w") as f:
        f.write("x_mm,y_mm,max_shear_strain\n" + "".join("%g,%g,0.1\n" % (100 + k * 1.1, 199 - k * 1.3) for k in range(20)))
    uneven = os.path.join(tmp, "uneven.csv")
    with open(uneven, "w") as f:
        f.write("x_mm,y_mm,max_shear_strain\n" + "".join("%g,%g,0.1\n" % (100 + x, 199 - z) for x in (0, 1, 3) for z in (0, 1, 2)))
    for args, words in [
        ([dic, fields] + base, "/strain/at_20.000_kPa exists"),
        ([dic, fields] + base[:4] + base[6:], "--origin-mm X0,Y0 is required"),
        ([dic, fields] + base[:4] + ["--origin-mm", "100,100", "--name", "n1"], "no point below the base"),
        ([dic, fields] + base + ["--value-col", "e12", "--name", "n2"], "no column 'e12' (columns: x_mm, y_mm, max_shear_strain)"),
        ([bad, fields] + base + ["--name", "n3"], "line 3: column max_shear_strain = 'abc' is not a number"),
        ([dup, fields] + base + ["--name", "n4"], "two points at x 2.5 mm, depth 2.5 mm"),
        ([sparse, fields] + base + ["--name", "n5"], "do not form a grid"),
        ([uneven, fields] + base + ["--name", "n6"], "not evenly spaced; give --cell-mm"),
        ([os.path.join(tmp, "none.csv"), fields] + base, "no such file"),
        ([dic, fields] + base + ["--components", "a,b", "--name", "n7"], "needs three columns"),
    ]:
        rc, msg = run(*args)
        check(rc == 2 and words in msg, "%s -> rc %d: %s" % (words, rc, msg))
    check(digest(fields) == before, "fields.h5 unchanged by the refused calls")
    check(not os.path.exists(fields + ".tmp"), "no temporary file left")
    rc, msg = run(uneven, fields, *base, "--name", "n6", "--cell-mm", "1")
    check(rc == 0, "an uneven grid with its cell size: " + msg)
finally:
    shutil.rmtree(tmp)

checks.finish()
