#!/usr/bin/python3
"""scripts/photo-to-fields.py: a photograph's pixels land at the right x and depth, in the right
orientation, with its mask; `demlab gap observations` reads the result as g2_share rows; bad input is
named and leaves an existing fields.h5 as it was.

usage: photo_to_fields_test.py SOURCE_DIR DEMLAB   (exit 0 = pass)"""
import os
import shutil
import subprocess
import sys
import tempfile

import h5py
import matplotlib.image as mpimg
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from script_check import Checks, digest, minimal_observation  # noqa: E402

src_dir, demlab = sys.argv[1], sys.argv[2]
checks = Checks(os.path.join(src_dir, "scripts", "photo-to-fields.py"))
check, run = checks.check, checks.run


tmp = tempfile.mkdtemp(prefix="demlab-photo-")
try:
    obs = minimal_observation(tmp)
    # a 200 x 300 photograph, the base 40 pixel rows from the top, the centre line at column 150;
    # fringes under the footing and a ramp elsewhere, so every pixel has a gradient
    rows, cols = np.mgrid[0:200, 0:300]
    img = 0.2 + 0.001 * cols
    under = (np.abs(cols + 0.5 - 150) < 20) & (rows >= 40) & (rows < 80)
    img[under] = 0.5 + 0.5 * np.sin(rows[under] * 1.3) * np.cos(cols[under] * 0.7)
    img[60, 170] = 0.987
    photo = os.path.join(tmp, "photo.npy")
    np.save(photo, img)
    fields = os.path.join(obs, "fields.h5")
    base = ["--load-kPa", "20", "--foundation-width-mm", "20", "--fringe-kPa", "30", "--centre-px", "150,40", "--mm-per-px", "0.5"]
    rc, msg = run(photo, fields, *base, "--peak", "2", "--intensity-noise", "0.02")
    check(rc == 0, "a good photograph is written: " + msg)
    with h5py.File(fields, "r") as h:
        g = h["photoelastic/at_20.000_kPa"]
        x, d, v = g["x_mm"][()], g["depth_mm"][()], g["intensity"][()]
        check(abs(x[0] - (0.5 - 150) * 0.5) < 1e-12, "x from the centre line: %g" % x[0])
        check(abs(d[0] - 0.25) < 1e-12 and len(d) == 160, "depth below the base, the rows above it dropped: %g, %d" % (d[0], len(d)))
        check(v.shape == (160, 300), "(depth, x): %s" % (v.shape,))
        check(abs(v[20, 170] - 0.987 / 2) < 1e-12, "row 60, column 170 is at depth 10.25 mm, x 10.25 mm, scaled by the peak")
        check(abs(d[20] - 10.25) < 1e-12 and abs(x[170] - 10.25) < 1e-12, "its coordinates")
        check(abs(g.attrs["intensity_noise"] - 0.01) < 1e-15, "the noise as a fraction of the peak")
        check(g.attrs["fringe_kPa"] == 30 and g.attrs["load_kPa"] == 20 and g.attrs["foundation_width_mm"] == 20, "the attributes")

    # demlab reads it: one g2_share row per region, the image's under_foundation share the largest
    p = subprocess.run([demlab, "gap", "observations", obs], capture_output=True, text=True)
    out = p.stdout + p.stderr
    check(p.returncode == 0, "demlab gap observations reads it: " + out)
    share_rows = [l for l in out.splitlines() if l.strip().startswith("g2_share")]
    check(len(share_rows) == 5, "five regions: " + out)
    shares = {l.split()[1]: float(l.split()[3]) for l in share_rows}
    check(shares.get("under_foundation", 0) > max(v for k, v in shares.items() if k != "under_foundation"),
          "the fringes under the footing hold the largest share: %s" % shares)
    check(sum(shares.values()) <= 1 + 1e-9, "shares of one total")

    # a second image in the same file, from a PNG with a mask; the first stays
    png = os.path.join(tmp, "photo.png")
    mpimg.imsave(png, np.clip(img, 0, 1), cmap="gray", vmin=0, vmax=1)
    mask = np.zeros((200, 300))
    mask[:, :30] = 1.0
    mpng = os.path.join(tmp, "mask.png")
    mpimg.imsave(mpng, mask, cmap="gray", vmin=0, vmax=1)
    rc, msg = run(png, fields, *(base[:1] + ["30"] + base[2:]), "--mask", mpng)
    check(rc == 0, "a PNG with a mask: " + msg)
    with h5py.File(fields, "r") as h:
        check(set(h["photoelastic"].keys()) == {"at_20.000_kPa", "at_30.000_kPa"}, "both images: %s" % list(h["photoelastic"].keys()))
        v2 = h["photoelastic/at_30.000_kPa/intensity"][()]
        check(np.isnan(v2[:, :30]).all() and not np.isnan(v2[:, 30:]).any(), "the mask's white pixels are NaN, the rest not")
        check(abs(v2[20, 170] - 0.987) < 2.0 / 255, "the PNG's grey value, no peak scaling: %g" % v2[20, 170])

    # bad input: named, and the file as it was
    before = digest(fields)
    for args, words in [
        ([photo, fields] + base[:4] + base[6:], "--fringe-kPa is required"),
        ([photo, fields] + base[:7] + ["400,40"] + base[8:], "outside the 300 x 200 image"),
        ([photo, fields] + base, "/photoelastic/at_20.000_kPa exists"),
        ([photo, fields] + base + ["--name", "n2", "--intensity-noise", "0.1"], "--intensity-noise needs --peak"),
        ([photo, fields] + base + ["--name", "n3", "--mask", photo.replace("photo.npy", "none.png")], "no such file"),
        ([photo, fields] + base[:3] + ["-3"] + base[4:] + ["--name", "n4"], "--foundation-width-mm = -3 must be > 0"),
        ([os.path.join(tmp, "x.npy"), fields] + base, "IMAGE"),
        ([photo, fields] + base + ["--channel", "r", "--name", "n5"], "a grey image has no channel 'r'"),
    ]:
        rc, msg = run(*args)
        check(rc == 2 and words in msg, "%s -> rc %d: %s" % (words, rc, msg))
    np.save(os.path.join(tmp, "small.npy"), np.zeros((200, 100)))
    rc, msg = run(photo, fields, *base, "--name", "n6", "--mask", os.path.join(tmp, "small.npy"))
    check(rc == 2 and "100 x 200 pixels, the image 300 x 200" in msg, "a mask of another size: " + msg)
    check(digest(fields) == before, "fields.h5 unchanged by the refused calls")
    check(not os.path.exists(fields + ".tmp"), "no temporary file left")
    bad = os.path.join(tmp, "bad.h5")
    with open(bad, "w") as f:
        f.write("not hdf5\n")
    rc, msg = run(photo, bad, *base)
    check(rc == 2 and "not an HDF5 file" in msg, "a damaged fields.h5: " + msg)
    with open(bad) as f:
        check(f.read() == "not hdf5\n", "left as it was")
finally:
    shutil.rmtree(tmp)

checks.finish()
