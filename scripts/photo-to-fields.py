#!/usr/bin/python3
"""Add a photoelastic photograph to an observation's fields.h5, as `demlab gap` reads it (docs/gap.md,
"Photoelastic images").

usage: photo-to-fields.py IMAGE FIELDS.h5 --load-kPa P --foundation-width-mm B --fringe-kPa F
                          --centre-px COL,ROW --mm-per-px S [--channel gray|r|g|b] [--mask MASK]
                          [--peak V] [--intensity-noise N] [--sigma-share S] [--name NAME]

IMAGE      the dark-field photograph: a PNG (8 or 16 bit, grey or colour) or a NumPy .npy array (rows
           from the top of the box down). Square pixels, the box's glass face-on (rectify it first).
FIELDS.h5  the observation folder's fields.h5; created when missing, otherwise a group is added to it.
           The file is rewritten through a temporary copy, so an error leaves it as it was.
--load-kPa         the load the photograph was taken at (a load step of load_settlement.csv)
--foundation-width-mm  B
--fringe-kPa       the grains' fringe value: sigma1 - sigma2 of one fringe through a grain's diameter
--centre-px COL,ROW    where the foundation's centre line meets its base at the first load step, in
                   pixel coordinates (0,0 is the top-left corner of the top-left pixel; fractions allowed)
--mm-per-px        the pixels' size on the glass [mm]
--channel          gray (the mean of the colour channels; default), r, g or b
--mask MASK        a PNG or .npy of the same size; pixels above half its full scale are masked (NaN):
                   the foundation, the frame, glare
--peak V           the image's value at a fringe's peak, so intensity_noise is a fraction of it
--intensity-noise N  the pixels' noise sigma in the image's own units (needs --peak)
--sigma-share S    one measurement sigma for every region's G^2 share
--name NAME        the group's name under /photoelastic (default at_<load>_kPa)

Only the part of the image below the base is kept (depth > 0). The script needs Debian's python3-h5py,
python3-numpy and python3-matplotlib (scripts/install-deps.sh); check the result with
`demlab gap observations OBS_DIR`.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fields_h5 import Tool  # noqa: E402

tool = Tool("photo-to-fields")
fail = tool.fail

try:
    import numpy as np
    import h5py  # noqa: F401 - fields_h5 writes with it
    import matplotlib.image as mpimg
except ImportError as e:  # pragma: no cover - depends on the machine
    fail("needs python3-numpy, python3-h5py and python3-matplotlib (scripts/install-deps.sh): %s" % e)


def read_image(path, channel, what):
    if not os.path.exists(path):
        fail("%s %s: no such file" % (what, path))
    try:
        a = np.load(path) if path.endswith(".npy") else mpimg.imread(path)
    except Exception as e:  # noqa: BLE001 - any reader error is the file's fault
        fail("%s %s: not a readable PNG or .npy image (%s)" % (what, path, e))
    a = np.asarray(a, dtype=float)
    if a.ndim == 3:
        if a.shape[2] not in (3, 4):
            fail("%s %s: %d channels; expected grey, RGB or RGBA" % (what, path, a.shape[2]))
        a = a[:, :, :3].mean(axis=2) if channel == "gray" else a[:, :, "rgb".index(channel)]
    elif a.ndim != 2:
        fail("%s %s: a %d-D array is not an image" % (what, path, a.ndim))
    elif channel != "gray":
        fail("%s %s: a grey image has no channel '%s'" % (what, path, channel))
    if a.shape[0] < 3 or a.shape[1] < 3:
        fail("%s %s: %d x %d pixels is too small" % (what, path, a.shape[0], a.shape[1]))
    if not np.all(np.isfinite(a) | np.isnan(a)):
        fail("%s %s: infinite values" % (what, path))
    return a


def main(argv):
    opts = {"--load-kPa": None, "--foundation-width-mm": None, "--fringe-kPa": None, "--centre-px": None, "--mm-per-px": None,
            "--channel": "gray", "--mask": None, "--peak": None, "--intensity-noise": None, "--sigma-share": None, "--name": None}
    _, pos = tool.parse(argv, opts)
    if len(pos) != 2:
        fail("needs IMAGE and FIELDS.h5 (usage: IMAGE FIELDS.h5 --load-kPa P --foundation-width-mm B --fringe-kPa F "
             "--centre-px COL,ROW --mm-per-px S)")
    image_path, out = pos

    def number(key, positive=True, required=True):
        return tool.number(opts, key, positive, required)

    load, width, fringe, mmpx = number("--load-kPa"), number("--foundation-width-mm"), number("--fringe-kPa"), number("--mm-per-px")
    peak = number("--peak", required=False)
    noise = number("--intensity-noise", positive=False, required=False)
    sigma_share = number("--sigma-share", positive=False, required=False)
    if noise is not None and peak is None:
        fail("--intensity-noise needs --peak (the noise is stored as a fraction of a fringe's peak)")
    if opts["--channel"] not in ("gray", "r", "g", "b"):
        fail("--channel %s: use gray, r, g or b" % opts["--channel"])
    col0, row0 = tool.pair(opts, "--centre-px", "COL,ROW in pixels")

    img = read_image(image_path, opts["--channel"], "IMAGE")
    nz_all, nx = img.shape
    if not (0 <= col0 <= nx and 0 <= row0 < nz_all):
        fail("--centre-px %s lies outside the %d x %d image" % (opts["--centre-px"], nx, nz_all))
    if opts["--mask"]:
        m = read_image(opts["--mask"], "gray", "--mask")
        if m.shape != img.shape:
            fail("--mask %s: %d x %d pixels, the image %d x %d" % (opts["--mask"], m.shape[1], m.shape[0], nx, nz_all))
        full = 1.0 if np.nanmax(m) <= 1.0 else np.nanmax(m)
        img = np.where(m > 0.5 * full, np.nan, img)
    x_mm = (np.arange(nx) + 0.5 - col0) * mmpx
    depth_all = (np.arange(nz_all) + 0.5 - row0) * mmpx
    keep = depth_all > 0
    if keep.sum() < 3:
        fail("--centre-px %s: fewer than 3 pixel rows below the base" % opts["--centre-px"])
    depth_mm, img = depth_all[keep], img[keep, :]
    if peak is not None:
        img = img / peak
    name = opts["--name"] or "at_%.3f_kPa" % load

    def fill(g):
        g.create_dataset("x_mm", data=x_mm)
        g.create_dataset("depth_mm", data=depth_mm)
        g.create_dataset("intensity", data=img, compression="gzip", compression_opts=1, shuffle=True)
        g.attrs["load_kPa"] = load
        g.attrs["foundation_width_mm"] = width
        g.attrs["fringe_kPa"] = fringe
        if noise is not None:
            g.attrs["intensity_noise"] = noise / peak
        if sigma_share is not None:
            g.attrs["sigma_share"] = sigma_share
        g.attrs["source"] = os.path.abspath(image_path)

    tool.add_group(out, "photoelastic", name, fill)
    print("photo-to-fields: %s: /photoelastic/%s, %d x %d pixels of %.4g mm, x %.4g to %.4g mm, depth %.4g to %.4g mm, %d masked"
          % (out, name, len(depth_mm), nx, mmpx, x_mm[0], x_mm[-1], depth_mm[0], depth_mm[-1], int(np.isnan(img).sum())))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
