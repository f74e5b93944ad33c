#!/usr/bin/python3
"""demlab figures from a results folder (demlab run) or a sweep folder (demlab sweep).

  demlab_plot.py settlement RUN_DIR [--out FILE]        settlement vs load, failure range, paper/LIGGGHTS marks
  demlab_plot.py chains RUN_DIR [--step K] [--out FILE] force-chain network (x-z), before/after failure
  demlab_plot.py photoelastic RUN_DIR [--step K] [--fringe-kPa F] [--out FILE]   synthetic dark-field image + G^2
  demlab_plot.py strain RUN_DIR [--step K] [--out FILE] maximum shear strain from displacements (DIC-like grid)
  demlab_plot.py all RUN_DIR                            the standard set into RUN_DIR/figures/
  demlab_plot.py sweep SWEEP_DIR [--out FILE]           overlaid settlement curves of every case
  demlab_plot.py report RUN_DIR|SWEEP_DIR [--out FILE]  a self-contained HTML report (figures embedded)
  demlab_plot.py gap GAP_DIR                            gap.json -> overlay.png, residuals.png, report.html

Runs with Debian's python3-matplotlib, python3-h5py and python3-numpy (scripts/install-deps.sh).
Formulas: docs/reference/science.md sections 1-3 (particle stress, photoelastic intensity, best-fit strain).
"""
import argparse
import csv
import json
import math
import os
import sys

import h5py
import matplotlib
import matplotlib.patches

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

PAPER_FAILURE = (266.8, 274.7)     # kPa, the paper's DEM reference
EXPERIMENT = (107.9, 142.25, 20.0) # kPa held, kPa of the failing rapid surcharge, mm settlement at failure (the paper)
LIGGGHTS_FAILURE = {"paper": 79.46, "quick": 61.80}  # kPa, tests/data/liggghts (full, case a)


def fail(msg):
    print("demlab plot: error: " + msg, file=sys.stderr)
    sys.exit(2)


def read_curve(run):
    path = os.path.join(run, "load_settlement.csv")
    if not os.path.exists(path):
        fail(path + ": missing (is this a demlab run results folder?)")
    loads, sett, conv = [], [], []
    with open(path) as f:
        for r in csv.DictReader(f):
            loads.append(float(r["load_kPa"]))
            sett.append(float(r["settlement_mm"]))
            conv.append(r.get("converged", "1") == "1")
    return np.array(loads), np.array(sett), np.array(conv)


def summary(run):
    p = os.path.join(run, "summary.json")
    return json.load(open(p)) if os.path.exists(p) else {}


def scale_of(run):
    try:
        with h5py.File(os.path.join(run, "results.h5"), "r") as h:
            first = sorted(h["snapshots"].keys())[0]
            return "paper" if h["snapshots"][first].attrs["box_width_m"] > 0.2 else "quick"
    except Exception:
        return "quick"


def frame_names(h):
    return sorted(h["snapshots"].keys()) if "snapshots" in h else []


def pick_step(h, step, run=None):
    names = frame_names(h)
    if not names:
        fail("no snapshots in the results file")
    if step is None:
        # default: the last load step before the failure (the paper's pictures at 107.9 kPa are before it)
        f = summary(run).get("failure", {}) if run else {}
        if f.get("detected") and f.get("step_index", 0) >= 1 and "frame_%06d" % (f["step_index"] - 1) in names:
            return "frame_%06d" % (f["step_index"] - 1)
        return names[-1]
    name = "frame_%06d" % step
    if name not in names:
        fail("no snapshot of load step %d (have %s..%s)" % (step, names[0], names[-1]))
    return name


def fig_settlement(run, out, label=None):
    loads, sett, conv = read_curve(run)
    s = summary(run)
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=110)
    ax.plot(loads, sett, "o-", ms=3, lw=1.2, color="C0", label=label or "demlab")
    if (~conv).any():
        ax.plot(loads[~conv], sett[~conv], "x", color="C3", ms=6, label="no equilibrium within the cap")
    f = s.get("failure", {})
    if f.get("detected"):
        ax.axvspan(f["load_before_kPa"], f["load_after_kPa"], color="C3", alpha=0.25,
                   label="demlab failure %.1f-%.1f kPa" % (f["load_before_kPa"], f["load_after_kPa"]))
    scale = scale_of(run)
    ax.axvline(LIGGGHTS_FAILURE[scale], color="0.3", ls="--", lw=1,
               label="LIGGGHTS failure %.1f kPa (same parameters)" % LIGGGHTS_FAILURE[scale])
    if scale == "paper":
        ax.axvspan(*PAPER_FAILURE, color="C2", alpha=0.25, label="paper's DEM failure 266.8-274.7 kPa")
        ax.axvspan(EXPERIMENT[0], EXPERIMENT[1], color="C1", alpha=0.2,
                   label="experiment: held %.1f kPa, failed under the surcharge to %.2f kPa" % EXPERIMENT[:2])
        ax.plot([EXPERIMENT[1]], [EXPERIMENT[2]], "*", color="C1", ms=11, label="experiment at failure: ~%.0f mm" % EXPERIMENT[2])
    ax.set_xlabel("foundation pressure p [kPa]")
    ax.set_ylabel("settlement s [mm] (from the end of the first step)")
    ax.invert_yaxis()
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7 if scale == "paper" else 8, loc="upper right" if scale == "paper" else "lower left")
    ax.set_title("settlement vs load: %s" % s.get("scenario", os.path.basename(run)))
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


def load_frame(h, name):
    g = h["snapshots"][name]
    c = g["contacts"]
    return {
        "pos": g["position"][()], "radius": g["radius"][()], "disp": g["displacement"][()],
        "ci": c["i"][()], "cj": c["j"][()], "force": c["force"][()], "point": c["point"][()], "fn": c["normal_force"][()],
        "load": g.attrs["load_kPa"], "k": int(g.attrs["load_index"]), "zf": g.attrs["foundation_z_m"],
        "xc": g.attrs["foundation_x_center_m"], "B": g.attrs["foundation_width_m"], "W": g.attrs["box_width_m"],
        "settle": g.attrs["settlement_m"],
    }


def draw_foundation(ax, fr, mm=True):
    k = 1e3 if mm else 1.0
    x0 = (fr["xc"] - fr["B"] / 2) * k
    ax.add_patch(plt.Rectangle((x0, fr["zf"] * k), fr["B"] * k, 0.01 * k, color="0.55", zorder=5))


def chain_panel(ax, fr, title):
    m = fr["cj"] >= 0
    i, j, fn = fr["ci"][m], fr["cj"][m], fr["fn"][m]
    p = fr["pos"] * 1e3
    segs = np.stack([p[i][:, [0, 2]], p[j][:, [0, 2]]], axis=1)
    mean = fn.mean() if len(fn) else 1.0
    strong = fn > mean
    w = np.clip(fn / mean, 0, 6)
    lc = LineCollection(segs[strong], linewidths=0.3 + 0.45 * w[strong], colors=plt.cm.inferno(np.clip(0.25 + 0.12 * w[strong], 0, 1)))
    ax.set_facecolor("black")
    ax.add_collection(lc)
    draw_foundation(ax, fr)
    ax.set_xlim(0, fr["W"] * 1e3)
    ax.set_ylim(0, max(p[:, 2].max() + 5, fr["zf"] * 1e3 + 15))
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title(title, fontsize=9)


def fig_chains(run, out, step=None):
    with h5py.File(os.path.join(run, "results.h5"), "r") as h:
        names = frame_names(h)
        s = summary(run)
        f = s.get("failure", {})
        if step is None and f.get("detected") and f.get("step_index", 0) >= 1:
            before, after = "frame_%06d" % (f["step_index"] - 1), pick_step(h, None)
            panels = [before, after]
            titles = ["before failure", "after failure"]
        else:
            panels = [pick_step(h, step)]
            titles = [""]
        fig, axes = plt.subplots(1, len(panels), figsize=(6.2 * len(panels), 4.2), dpi=110, squeeze=False)
        for ax, name, t in zip(axes[0], panels, titles):
            fr = load_frame(h, name)
            chain_panel(ax, fr, "%s: %.2f kPa, footing drop %.1f mm\ncontacts with f_n > <f_n>, width and colour ~ f_n/<f_n>"
                        % (t or "force chains", fr["load"], fr["settle"] * 1e3))
        fig.tight_layout()
        fig.savefig(out)
        plt.close(fig)


def particle_stress_2d(fr):
    """In-plane (x, z) stress of every grain: sigma = (1/V) sum f (x) l, compression negative."""
    n = len(fr["radius"])
    sxx, szz, sxz = np.zeros(n), np.zeros(n), np.zeros(n)
    F, P, I, J = fr["force"], fr["point"], fr["ci"], fr["cj"]
    for who, sign in ((I, 1.0), (J, -1.0)):
        m = who >= 0
        p = who[m]
        l = P[m] - fr["pos"][p]
        f = sign * F[m]
        np.add.at(sxx, p, f[:, 0] * l[:, 0])
        np.add.at(szz, p, f[:, 2] * l[:, 2])
        np.add.at(sxz, p, 0.5 * (f[:, 0] * l[:, 2] + f[:, 2] * l[:, 0]))
    v = 4.0 / 3.0 * math.pi * fr["radius"] ** 3
    return sxx / v, szz / v, sxz / v


def fig_photoelastic(run, out, step=None, fringe_kpa=None, px_per_mm=4):
    with h5py.File(os.path.join(run, "results.h5"), "r") as h:
        fr = load_frame(h, pick_step(h, step, run))
    sxx, szz, sxz = particle_stress_2d(fr)
    dsig = np.sqrt((sxx - szz) ** 2 + 4 * sxz ** 2)  # sigma1 - sigma2 [Pa]
    fs = fringe_kpa * 1e3 if fringe_kpa else max(np.percentile(dsig, 99) / 1.5, 1.0)
    W = fr["W"] * 1e3
    H = max(fr["pos"][:, 2].max() * 1e3 + 5, fr["zf"] * 1e3 + 12)
    nx, nz = int(W * px_per_mm), int(H * px_per_mm)
    img = np.zeros((nz, nx))
    front = np.full((nz, nx), np.inf)   # each pixel shows the grain whose surface is nearest the camera (y = 0), as demlab gap does (its fringe value is its own: --fringe-kPa, else p99/1.5)
    xs, ys, zs, rs = fr["pos"][:, 0] * 1e3, fr["pos"][:, 1] * 1e3, fr["pos"][:, 2] * 1e3, fr["radius"] * 1e3
    for x, y, z, r, d in zip(xs, ys, zs, rs, dsig):
        i0, i1 = int((x - r) * px_per_mm), int((x + r) * px_per_mm) + 1
        j0, j1 = int((z - r) * px_per_mm), int((z + r) * px_per_mm) + 1
        ii, jj = np.meshgrid(np.arange(max(i0, 0), min(i1, nx)), np.arange(max(j0, 0), min(j1, nz)))
        rr2 = ((ii + 0.5) / px_per_mm - x) ** 2 + ((jj + 0.5) / px_per_mm - z) ** 2
        inside = rr2 < r * r
        # sphere: the optical path is the local chord 2 sqrt(R^2 - r^2) (docs/reference/science.md 2.3)
        chord = np.sqrt(np.clip(1 - rr2 / (r * r), 0, 1))
        val = np.sin(math.pi * d * chord / fs) ** 2
        seen = inside & (y - r * chord < front[jj, ii])
        front[jj[seen], ii[seen]] = (y - r * chord)[seen]
        img[jj[seen], ii[seen]] = val[seen]
    # G^2 (docs/reference/science.md 2.4)
    g = np.zeros_like(img)
    c = img
    g[1:-1, 1:-1] = 0.25 * (((c[1:-1, :-2] - c[1:-1, 2:]) / 2) ** 2 + ((c[:-2, 1:-1] - c[2:, 1:-1]) / 2) ** 2
                            + ((c[:-2, :-2] - c[2:, 2:]) / (2 * math.sqrt(2))) ** 2 + ((c[2:, :-2] - c[:-2, 2:]) / (2 * math.sqrt(2))) ** 2)
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 2 * 7.0 * H / W + 1.2), dpi=110)
    for ax, im, title in ((axes[0], img, "synthetic photoelastic image, dark-field circular polariscope, "
                           "I = sin^2(pi (s1 - s2) d/(2R) / f_s), f_s = %.3g kPa" % (fs / 1e3)),
                          (axes[1], g, "G^2 (gradient squared) of the image")):
        ax.imshow(im, origin="lower", extent=(0, W, 0, H), cmap="gray", vmin=0, vmax=im.max() if im.max() > 0 else 1)
        draw_foundation(ax, fr)
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("z [mm]")
        ax.set_title(title + "\nat %.2f kPa" % fr["load"], fontsize=8)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


def fig_strain(run, out, step=None, cell_mm=5.0):
    with h5py.File(os.path.join(run, "results.h5"), "r") as h:
        fr = load_frame(h, pick_step(h, step, run))
    x = fr["pos"][:, [0, 2]] - fr["disp"][:, [0, 2]]   # reference positions (end of step 0)
    u = fr["disp"][:, [0, 2]]
    W, H = fr["W"], x[:, 1].max()
    h_ = cell_mm * 1e-3
    gx = np.arange(h_ / 2, W, h_)
    gz = np.arange(h_ / 2, H, h_)
    gam = np.full((len(gz), len(gx)), np.nan)
    rc = 1.5 * h_
    for a, zc in enumerate(gz):
        near_z = np.abs(x[:, 1] - zc) < rc
        for b, xc in enumerate(gx):
            m = near_z & (np.abs(x[:, 0] - xc) < rc)
            if m.sum() < 6:
                continue
            dx = x[m] - x[m].mean(axis=0)
            du = u[m] - u[m].mean(axis=0)
            A = dx.T @ dx
            if np.linalg.cond(A) > 1e6:
                continue
            L = (du.T @ dx) @ np.linalg.inv(A)   # Cundall best-fit displacement gradient
            e = 0.5 * (L + L.T)
            gam[a, b] = 100 * math.sqrt((e[0, 0] - e[1, 1]) ** 2 + 4 * e[0, 1] ** 2)  # e1 - e2 [%]
    fig, ax = plt.subplots(figsize=(7.0, 7.0 * H / W + 1.0), dpi=110)
    vmax = np.nanpercentile(gam, 98) if np.isfinite(gam).any() else 1
    cs = ax.contourf(gx * 1e3, gz * 1e3, gam, levels=np.linspace(0, max(vmax, 1e-3), 12), cmap="jet", extend="max")
    fig.colorbar(cs, ax=ax, label="maximum shear strain e1 - e2 [%]")
    draw_foundation(ax, fr)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title("maximum shear strain since the first load step, at %.2f kPa\n(best-fit strain on a %.0f mm grid, as DIC)"
                 % (fr["load"], cell_mm), fontsize=9)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


def fig_sweep(sweep_dir, out):
    agg = os.path.join(sweep_dir, "aggregate.csv")
    if not os.path.exists(agg):
        fail(agg + ": missing (is this a demlab sweep folder?)")
    rows = list(csv.DictReader(open(agg)))
    fixed = {"case", "status", "failure_detected", "failure_load_before_kPa", "failure_load_after_kPa", "failure_settlement_mm",
             "last_load_kPa", "last_settlement_mm", "wall_time_s"}
    params = [k for k in rows[0].keys() if k not in fixed and not k.startswith("settlement_mm_at_")] if rows else []
    # a parameter that changes between cases names the curves
    varying = [p for p in params if len({r[p] for r in rows}) > 1] or params
    fig, ax = plt.subplots(figsize=(6.6, 4.6), dpi=110)
    scale = "quick"
    for k, r in enumerate(rows):
        run = os.path.join(sweep_dir, "cases", r["case"], "run")
        if not os.path.exists(os.path.join(run, "load_settlement.csv")):
            continue
        scale = scale_of(run)
        loads, sett, _ = read_curve(run)
        lab = ", ".join("%s = %s" % (p, r[p]) for p in varying)
        if r["failure_detected"] == "true":
            lab += " (fails %.1f-%.1f kPa)" % (float(r["failure_load_before_kPa"]), float(r["failure_load_after_kPa"]))
        ax.plot(loads, sett, "o-", ms=2.5, lw=1.1, color="C%d" % k, label=lab)
    ax.axvline(LIGGGHTS_FAILURE[scale], color="0.3", ls="--", lw=1, label="LIGGGHTS reference failure %.1f kPa (mu = 0.59)" % LIGGGHTS_FAILURE[scale])
    if scale == "paper":
        ax.axvspan(*PAPER_FAILURE, color="C2", alpha=0.2, label="paper's DEM failure 266.8-274.7 kPa")
    ax.set_xlabel("foundation pressure p [kPa]")
    ax.set_ylabel("settlement s [mm]")
    ax.invert_yaxis()
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("settlement vs load: %s" % os.path.basename(os.path.normpath(sweep_dir)))
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


def html_escape(s):
    return str(s).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def img_tag(path, alt):
    import base64
    if not os.path.exists(path):
        return "<p><em>(%s: not drawn)</em></p>" % html_escape(alt)
    data = base64.b64encode(open(path, "rb").read()).decode()
    return '<figure><img alt="%s" src="data:image/png;base64,%s"><figcaption>%s</figcaption></figure>' % (alt, data, html_escape(alt))


def chain_rows(run):
    rows = []
    try:
        with h5py.File(os.path.join(run, "results.h5"), "r") as h:
            if "chains" not in h:
                return rows
            for name in sorted(h["chains"].keys()):
                a = h["chains"][name].attrs
                rows.append((int(name.split("_")[1]), float(a["load_kPa"]), int(a["chains"]), float(a["mean_length"]),
                             float(a["mean_orientation_deg"]), float(a["load_share"]), float(a["strong_load_share"]),
                             float(a["bulb_depth_m"]) * 1e3, float(a["bulb_half_width_m"]) * 1e3, int(a["chains_created"]),
                             int(a["chains_broken"]), int(a["chains_persisting"])))
    except OSError:
        pass
    return rows


def linearity(loads, sett, before):
    m = loads < before if before else np.ones_like(loads, dtype=bool)
    if m.sum() < 4:
        return float("nan")
    c = np.polyfit(loads[m], sett[m], 1)
    res = sett[m] - np.polyval(c, loads[m])
    ss = ((sett[m] - sett[m].mean()) ** 2).sum()
    return 1 - (res ** 2).sum() / ss if ss > 0 else float("nan")


def report(run, out):
    d = os.path.join(run, "figures")
    os.makedirs(d, exist_ok=True)
    for name, fn in (("settlement", fig_settlement), ("chains", fig_chains), ("photoelastic", fig_photoelastic), ("strain", fig_strain)):
        p = os.path.join(d, name + ".png")
        if not os.path.exists(p):
            fn(run, p)
    s = summary(run)
    f = s.get("failure", {})
    loads, sett, conv = read_curve(run)
    scale = scale_of(run)
    r2 = linearity(loads, sett, f.get("load_before_kPa") if f.get("detected") else None)
    chains = chain_rows(run)
    scen = open(os.path.join(run, "scenario.toml")).read() if os.path.exists(os.path.join(run, "scenario.toml")) else ""
    demlab_fail = ("%.2f-%.2f kPa" % (f["load_before_kPa"], f["load_after_kPa"])) if f.get("detected") else "none up to %.1f kPa" % loads.max()
    ratio = (" (%.2fx the paper's)" % (f["load_after_kPa"] / PAPER_FAILURE[1])) if f.get("detected") and scale == "paper" else ""
    bulb = [c for c in chains if f.get("detected") and c[0] == f.get("step_index", 0) - 1] or chains[-1:]
    comp = [
        ("failure range", "266.8-274.7 kPa (DEM reference); the experiment failed under the rapid surcharge to 142.25 kPa",
         "79.46 kPa (paper size) / 61.80 kPa (half scale)" , demlab_fail + ratio,
         "demlab agrees with LIGGGHTS on the same parameters; both fail far below the paper's figure" if f.get("detected") and scale == "paper" else ""),
        ("linearity below failure", "roughly linear", "", "R^2 of a straight line below failure: %.3f" % r2, ""),
        ("bulb under the foundation", "bulb-shaped zone; vertical under the centre, turning outward with depth",
         "", ("chains from the foundation reach %.0f mm deep and %.0f mm from the centre line" % (bulb[0][7], bulb[0][8])) if bulb else "no chain report", ""),
        ("chain orientation", "vertical under the centre", "", ("mean chain axis %.0f degrees from the vertical" % bulb[0][4]) if bulb else "", ""),
    ]
    html = ["<!doctype html><html><head><meta charset='utf-8'><title>demlab report: %s</title>" % html_escape(s.get("scenario", run)),
            "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}table{border-collapse:collapse;font-size:13px}"
            "td,th{border:1px solid #bbb;padding:3px 7px;text-align:right}th{background:#eee}td.l{text-align:left}"
            "img{max-width:100%}pre{background:#f6f6f6;padding:1em;max-height:25em;overflow:auto;font-size:12px}</style></head><body>",
            "<h1>demlab report: %s</h1>" % html_escape(s.get("scenario", "")),
            "<p>%d grains, seed %s, %d load steps, wall time %.0f s, demlab %s (commit %s). Results folder: <code>%s</code>.</p>" % (
                s.get("grains", 0), s.get("seed", "?"), s.get("load_steps", 0), s.get("wall_time_s", 0), s.get("software_version", "?"),
                s.get("commit", "?"), html_escape(os.path.abspath(run))),
            "<h2>The paper's findings beside demlab's</h2><table><tr><th>what</th><th>paper</th><th>LIGGGHTS, same stated parameters</th><th>demlab</th><th>note</th></tr>"]
    for row in comp:
        html.append("<tr>" + "".join("<td class='l'>%s</td>" % html_escape(c) for c in row) + "</tr>")
    html.append("</table>")
    if f.get("detected"):
        html.append("<p>Failure criterion: %s.</p>" % html_escape(f.get("reason", "")))
    html.append("<h2>Figures</h2>")
    for name, alt in (("settlement", "settlement vs load"), ("chains", "force-chain network before and after failure"),
                      ("photoelastic", "synthetic photoelastic image and G^2"), ("strain", "maximum shear strain (DIC-like)")):
        html.append(img_tag(os.path.join(d, name + ".png"), alt))
    html.append("<h2>Load-settlement table</h2><table><tr><th>step</th><th>load [kPa]</th><th>settlement [mm]</th><th>equilibrium</th></tr>")
    for k, (p, sv, c) in enumerate(zip(loads, sett, conv)):
        html.append("<tr><td>%d</td><td>%.3f</td><td>%.3f</td><td>%s</td></tr>" % (k, p, sv, "yes" if c else "no"))
    html.append("</table><h2>Force chains per load step</h2><table><tr><th>step</th><th>load [kPa]</th><th>chains</th><th>mean length</th>"
                "<th>orientation [deg]</th><th>load share</th><th>strong-network share</th><th>bulb depth [mm]</th><th>bulb half width [mm]</th>"
                "<th>created</th><th>broken</th><th>persisting</th></tr>")
    for c in chains:
        html.append("<tr>" + "".join("<td>%s</td>" % (("%.3g" % v) if isinstance(v, float) else v) for v in c) + "</tr>")
    html.append("</table><h2>Scenario</h2><pre>%s</pre></body></html>" % html_escape(scen))
    open(out, "w").write("\n".join(html))


def sweep_report(sweep_dir, out):
    agg = os.path.join(sweep_dir, "aggregate.csv")
    if not os.path.exists(agg):
        fail(agg + ": missing (is this a demlab sweep folder?)")
    png = os.path.join(sweep_dir, "settlement.png")
    fig_sweep(sweep_dir, png)
    rows = list(csv.DictReader(open(agg)))
    man = json.load(open(os.path.join(sweep_dir, "manifest.json"))) if os.path.exists(os.path.join(sweep_dir, "manifest.json")) else {}
    html = ["<!doctype html><html><head><meta charset='utf-8'><title>demlab sweep: %s</title>" % html_escape(man.get("sweep", sweep_dir)),
            "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto}table{border-collapse:collapse;font-size:13px}"
            "td,th{border:1px solid #bbb;padding:3px 7px}th{background:#eee}img{max-width:100%}</style></head><body>",
            "<h1>demlab sweep: %s</h1>" % html_escape(man.get("sweep", "")),
            "<p>Base scenario <code>%s</code>, %s of the parameters, %d cases, demlab %s (commit %s), executor %s.</p>" % (
                html_escape(man.get("base", "?")), html_escape(man.get("combine", "?")), len(rows), man.get("software_version", "?"),
                man.get("commit", "?"), man.get("executor", "?")),
            img_tag(png, "settlement vs load, every case"),
            "<h2>Aggregate</h2><table><tr>" + "".join("<th>%s</th>" % html_escape(k) for k in (rows[0].keys() if rows else [])) + "</tr>"]
    for r in rows:
        cells = []
        for k, v in r.items():
            if k == "case" and os.path.exists(os.path.join(sweep_dir, "cases", v, "run", "report.html")):
                v = "<a href='cases/%s/run/report.html'>%s</a>" % (v, v)
            else:
                try:
                    v = "%.4g" % float(v)
                except ValueError:
                    v = html_escape(v)
            cells.append("<td>%s</td>" % v)
        html.append("<tr>" + "".join(cells) + "</tr>")
    html.append("</table><p>Paper: lower friction gives more settlement at the same load and failure at a lower pressure; "
                "with CDT rolling resistance (mu_r = 0.1-0.2) no failure up to 400 kPa. Compare the table above.</p></body></html>")
    open(out, "w").write("\n".join(html))


def gap_figures(gap_dir):
    g = json.load(open(os.path.join(gap_dir, "gap.json")))
    rows = [r for r in g["where"]["rows"] if r["observable"] == "settlement"]
    best = g["diagnosis"].get("best_candidate") or (g.get("gap_after") or {}).get("effect")
    p = np.array([r["load_kPa"] for r in rows])
    obs = np.array([r["observed"] for r in rows])
    sig = np.array([r["sigma"] for r in rows])
    base = np.array([r["baseline"] for r in rows])
    held = np.array([r["held_out"] for r in rows])
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.fill_between(p, base - sig, base + sig, color="0.85", label="baseline +/- 1 sigma (seeds + observation)")
    ax.plot(p, base, "-", color="0.3", label="baseline (mean of %d seeds)" % g.get("seeds", 1))
    if best and "best" in rows[0]:
        retained = g["diagnosis"]["effect"] == best
        ax.plot(p, [r["best"] for r in rows], "-" if retained else "--", color="tab:red",
                label=("with %s (fitted)" if retained else "best candidate %s (not retained)") % best)
    ax.errorbar(p[~held], obs[~held], fmt="o", color="tab:blue", ms=4, label="observed, fitted")
    ax.errorbar(p[held], obs[held], fmt="s", mfc="none", color="tab:blue", ms=5, label="observed, held out")
    fl = [r for r in g["where"]["rows"] if r["observable"] == "failure_load"]
    if fl:
        ax.axvline(fl[0]["observed"], color="tab:blue", ls=":", label="observed failure %.1f kPa" % fl[0]["observed"])
        ax.axvline(fl[0]["baseline"], color="0.3", ls=":", label="baseline failure %.1f kPa" % fl[0]["baseline"])
    ax.set_xlabel("foundation pressure [kPa]")
    ax.set_ylabel("settlement [mm]")
    ax.set_title("observed vs simulated: diagnosis %s" % g["diagnosis"]["effect"])
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(gap_dir, "overlay.png"), dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 3.2))
    z = (obs - base) / sig
    ax.bar(p, z, width=0.6 * (p[1] - p[0]) if len(p) > 1 else 1, color=["tab:orange" if h else "tab:blue" for h in held])
    if best and "best" in rows[0]:
        zb = (obs - np.array([r["best"] for r in rows])) / sig
        ax.plot(p, zb, "o-", color="tab:red", ms=3, label="after adding %s" % best)
        ax.legend(fontsize=7)
    ax.axhline(0, color="k", lw=0.5)
    for y in (-2, 2):
        ax.axhline(y, color="0.6", lw=0.5, ls="--")
    ax.set_xlabel("foundation pressure [kPa]")
    ax.set_ylabel("z = (observed - baseline) / sigma")
    ax.set_title("residuals (blue: fitted rows, orange: held out)")
    fig.tight_layout()
    fig.savefig(os.path.join(gap_dir, "residuals.png"), dpi=110)
    plt.close(fig)
    # the time-course rows: hold times, early and course shares, the fitted and the held-out steps: observed,
    # baseline (+/- sigma) and the best candidate
    kinds = [("hold_time", 1e3, "hold time [ms]", "time each load step took to come to rest (interquartile mean of the steps)"),
             ("early_share", 1.0, "share in the first chunk", "share of each step's settlement in its first hold chunk (interquartile mean)"),
             ("course_share", 1.0, "share of the final drop", "share of each step's final drop reached by the time given (interquartile mean)"),
             ("course_spread", 1.0, "t75 / t25", "spread of each step's hold course: time to 3/4 of its final drop over time to 1/4 (interquartile mean)")]
    panels = [(k, [r for r in g["where"]["rows"] if r["observable"] == k[0]]) for k in kinds]
    panels = [(k, rows_k) for k, rows_k in panels if rows_k]
    if panels:
        fig, axes = plt.subplots(len(panels), 1, figsize=(7, 3.2 * len(panels)), squeeze=False)
        for ax, ((name, scale, ylabel, title), rows_k) in zip(axes[:, 0], panels):
            x = np.arange(len(rows_k))
            val = lambda key: np.array([scale * r[key] for r in rows_k])
            ax.errorbar(x - 0.1, val("baseline"), yerr=val("sigma"), fmt="s", color="0.3", label="baseline +/- 1 sigma")
            if best and "best" in rows_k[0]:
                ax.plot(x + 0.1, val("best"), "D", color="tab:red", label="with %s" % best)
            for i, r in enumerate(rows_k):
                ax.plot(i, scale * r["observed"], "o", color="tab:orange" if r["held_out"] else "tab:blue", ms=7,
                        mfc="none" if r["held_out"] else None, label=None)
            ax.plot([], [], "o", color="tab:blue", label="observed, fitted")
            ax.plot([], [], "o", color="tab:orange", mfc="none", label="observed, held out")
            ax.set_xticks(x)
            ax.set_xticklabels(["%.0f-%.0f kPa%s\n%s" % (r.get("load_from_kPa", r["load_kPa"]), r["load_kPa"],
                                                          " at %.3g ms" % (1e3 * r["time_s"]) if "time_s" in r else "", r["stage"])
                                for r in rows_k], fontsize=7)
            ax.set_ylabel(ylabel)
            ax.set_title(title, fontsize=9)
            ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(gap_dir, "holds.png"), dpi=110)
        plt.close(fig)
    region_map(g, gap_dir)
    return g


def region_map(g, gap_dir):
    """regions.png: per field observation (a strain grid or a photoelastic image), the observed field with each
    region of the box outlined and coloured by the baseline's z-score there (observed - baseline) / sigma; the best
    candidate's z beside it."""
    rows = [r for r in g["where"]["rows"] if r["observable"] in ("shear_strain", "g2_share")]
    if not rows:
        return
    geo = {r["region"]: r for r in g["where"]["regions"]}
    key = lambda r: (r["observable"], r.get("field") or r.get("image"))
    panels = sorted({key(r) + (r["load_kPa"],) for r in rows}, key=lambda f: (f[2], f[0]))
    path = os.path.join(g["observed"], "fields.h5")
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.2), squeeze=False)
    cmap = plt.get_cmap("RdBu_r")
    for ax, (kind, name, load) in zip(axes[0], panels):
        if os.path.exists(path):
            with h5py.File(path, "r") as h:
                grp = h["strain" if kind == "shear_strain" else "photoelastic"][name]
                B = float(grp.attrs["foundation_width_mm"])
                x, d = grp["x_mm"][()] / B, grp["depth_mm"][()] / B
                v = grp["max_shear_strain" if kind == "shear_strain" else "intensity"][()]
                im = ax.pcolormesh(x, d, v, cmap="Greys" if kind == "shear_strain" else "gray", shading="nearest")
                fig.colorbar(im, ax=ax, label="observed e1 - e2 [%]" if kind == "shear_strain" else "observed intensity")
        mine = [r for r in rows if key(r) == (kind, name)]
        for r in mine:
            (x0, x1), (d0, d1) = geo[r["region"]]["x_over_B"], geo[r["region"]]["depth_over_B"]
            z = (r["observed"] - r["baseline"]) / r["sigma"]
            colour = cmap(0.5 + max(-3.0, min(3.0, z)) / 6.0)
            for sgn in ((1,) if x0 == 0 else (1, -1)):
                lo, hi = (-x1, x1) if x0 == 0 else ((x0, x1) if sgn > 0 else (-x1, -x0))
                ax.add_patch(matplotlib.patches.Rectangle((lo, d0), hi - lo, d1 - d0, fill=False, lw=2.5, ec=colour))
            label = "z %.1f" % z
            if "best" in r:
                label += "\n%.1f" % ((r["observed"] - r["best"]) / r["sigma"])
            ax.text(0.5 * (x0 + x1) if x0 > 0 else 0.0, 0.5 * (d0 + d1), label, ha="center", va="center", fontsize=7, color="k",
                    bbox=dict(fc="white", ec="none", alpha=0.7, pad=1))
        ax.set_xlim(-2.2, 2.2)
        ax.set_ylim(3.2, 0)
        ax.set_xlabel("x / B from the foundation's centre line")
        ax.set_ylabel("depth / B below its base")
        ax.set_title("%s at %.4g kPa%s: baseline z by region (below: after the best candidate)" % (
            "shear strain" if kind == "shear_strain" else "G\u00b2 share", load, " (held out)" if any(r["held_out"] for r in mine) else ""),
            fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(gap_dir, "regions.png"), dpi=110)
    plt.close(fig)


def cost_line(g):
    """The diagnosis's cost: its runs, their wall times summed, and that in baseline runs (any host)."""
    if g.get("cost_in_baseline_runs") is None:   # gap.json written before 2026-12-19
        return "<p>%d runs, %.0f run-seconds.</p>" % (g.get("runs", 0), g.get("run_seconds", 0))
    return "<p>%d runs, %.0f run-seconds: %.1f times a baseline run (%.0f s, the median of its seeds).</p>" % (
        g["runs"], g["run_seconds"], g["cost_in_baseline_runs"], g["baseline_run_seconds"])


def gap_report(gap_dir, out):
    g = gap_figures(gap_dir)
    d = g["diagnosis"]
    e = html_escape
    html = ["<!doctype html><html><head><meta charset='utf-8'><title>demlab gap</title>",
            "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto}table{border-collapse:collapse;font-size:13px}"
            "td,th{border:1px solid #bbb;padding:3px 7px}th{background:#eee}img{max-width:100%}</style></head><body>",
            "<h1>demlab gap diagnosis</h1>",
            "<p>Observed <code>%s</code> (%s); baseline <code>%s</code> on %d packing seeds; held out: <code>%s</code>; "
            "demlab %s (commit %s); %.0f s.</p>" % (e(g["observed"]), e(g["observed_source"]), e(g["scenario"]), g["seeds"], e(g["holdout"]),
                                                    e(g["software_version"]), e(g["commit"]), g["wall_time_s"]),
            cost_line(g),
            "<h2>Diagnosis: %s (%s), confidence %.2f</h2>" % (e(d["effect"]), e(d["kind"]), d["confidence"])]
    if d.get("parameters"):
        pr = d["parameters"]
        html.append("<p>Fitted magnitude %.4g %s (interval %.4g-%.4g; baseline %.4g).</p>" % (
            pr["magnitude"], e(pr["unit"]), pr["interval"][0], pr["interval"][1], pr["baseline"]))
    if d.get("indistinguishable_from"):
        html.append("<p>Cannot be told apart on these observables from: %s.</p>" % e(", ".join(d["indistinguishable_from"])))
    ga = g.get("gap_after") or {}
    html.append("<p>Held-out gap (rms z): before %.2f, after %s.</p>" % (
        g["gap_before"]["heldout_rms_z"], ("%.2f with %s (shrink %.0f %%)" % (ga["heldout_rms_z"], e(ga["effect"]), 100 * ga["shrink"])) if ga else "-"))
    html.append(img_tag(os.path.join(gap_dir, "overlay.png"), "observed and simulated settlement"))
    html.append(img_tag(os.path.join(gap_dir, "residuals.png"), "residual z-scores by load"))
    if any(r["observable"] in ("hold_time", "early_share", "course_share", "course_spread") for r in g["where"]["rows"]):
        html.append(img_tag(os.path.join(gap_dir, "holds.png"), "hold times, early and course shares and course spreads of the fitted and the held-out load steps"))
    html.append("<h2>Where</h2><p>Baseline chi2 %.1f on %d rows, p = %.3g; with the largest single |z|, p = %.3g (%s).</p>"
                "<table><tr><th>stage</th><th>observable</th>"
                "<th>rows</th><th>mean residual</th><th>rms z</th><th>max |z|</th><th>share of chi2</th></tr>" % (
                    g["where"]["chi2"], g["where"]["n_rows"], g["where"]["p_value"], g["where"].get("omnibus_p_value", g["where"]["p_value"]),
                    "within noise" if g["where"]["within_noise"] else "a significant gap"))
    for w in g["where"]["by_stage"]:
        html.append("<tr><td>%s</td><td>%s</td><td>%d</td><td>%.3g %s</td><td>%.2f</td><td>%.2f</td><td>%.0f %%</td></tr>" % (
            e(w["stage"]), e(w["observable"]), w["rows"], w["mean_residual"], e(w["unit"]), w["rms_z"], w["max_abs_z"], 100 * w["chi2_share"]))
    html.append("</table><p>%s</p>" % e(g["where"]["regions_note"]))
    if g["where"].get("regions"):
        html.append("<table><tr><th>region</th><th>observable</th><th>|x| / B</th><th>depth / B</th><th>rows (held out)</th><th>mean residual</th>"
                    "<th>rms z</th><th>max |z|</th><th>share of chi2</th></tr>")
        for w in g["where"]["regions"]:
            html.append("<tr><td>%s</td><td>%s</td><td>%g-%g</td><td>%g-%g</td><td>%d (%d)</td><td>%.3g %s</td><td>%.2f</td><td>%.2f</td><td>%.0f %%</td></tr>" % (
                e(w["region"]), e(w.get("observable", "shear_strain")), w["x_over_B"][0], w["x_over_B"][1], w["depth_over_B"][0], w["depth_over_B"][1], w["rows"], w["held_out_rows"],
                w["mean_residual"], e(w["unit"]), w["rms_z"], w["max_abs_z"], 100 * w["chi2_share"]))
        html.append("</table>")
        html.append(img_tag(os.path.join(gap_dir, "regions.png"), "residual map: the baseline's z-score in each region of the box"))
    html.append("<h2>Ranking</h2><table><tr><th>candidate</th><th>kind</th><th>score LM</th><th>p</th><th>one-step</th>"
                "<th>fitted</th><th>interval</th><th>held-out rms z</th><th>explained (held out)</th><th>dAIC</th><th>confirmed</th></tr>")
    for r in g["ranking"]:
        sc = r["score"]
        if r["refit"]:
            fit = "%.4g" % r["parameters"]["magnitude"]
            iv = "%.4g-%.4g" % tuple(r["interval"])
            ho = "%.2f" % r["heldout_error"]
            ex = "%.0f %%" % (100 * r["explained_share"])
            aic = "%.1f" % r["delta_aic"]
        else:
            fit = iv = ho = ex = aic = "-"
        html.append("<tr><td>%s</td><td>%s</td><td>%.2f</td><td>%.2g</td><td>%.4g</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td></tr>" % (
            e(r["effect"]), e(r["kind"]), sc["lm"], sc["p_value"], sc["one_step_magnitude"], fit, iv, ho, ex, aic, "yes" if r["confirmed"] else "no"))
    html.append("</table>")
    if g.get("hypotheses"):
        html.append("<h2>Evaluated magnitudes (--evaluate)</h2><p>Run on every seed after the diagnosis, judged on the same rows; "
                    "they change nothing above.</p><table><tr><th>candidate</th><th>magnitude</th><th>fitted-row chi2</th>"
                    "<th>held-out chi2</th><th>held-out rms z</th><th>shrink</th></tr>")
        for h in g["hypotheses"]:
            html.append("<tr><td>%s</td><td>%.4g</td><td>%.1f</td><td>%.1f</td><td>%.2f</td><td>%.0f %%</td></tr>" % (
                e(h["effect"]), h["magnitude"], h["fit_chi2"], h["heldout_chi2"], h["heldout_rms_z"], 100 * h["shrink"]))
        html.append("</table>")
    html.append("<p>Score test: the candidate's sensitivity from its screening run against the baseline on the same packing "
                "seed, with what recalibrating friction and stiffness absorbs projected out (science.md 6.3), on the fitted rows. "
                "Leaders are refitted in 1-D on the fitted rows and confirmed on every seed; the held-out error is on rows the fit never saw. "
                "Schema and method: docs/gap.md.</p></body></html>")
    open(out, "w").write("\n".join(html))


def main():
    ap = argparse.ArgumentParser(prog="demlab plot", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("kind", choices=["settlement", "chains", "photoelastic", "strain", "all", "sweep", "report", "gap"])
    ap.add_argument("dir")
    ap.add_argument("--out")
    ap.add_argument("--step", type=int)
    ap.add_argument("--fringe-kPa", type=float, dest="fringe")
    a = ap.parse_args()
    if not os.path.isdir(a.dir):
        fail(a.dir + ": not a folder")
    if a.kind == "gap":
        out = a.out or os.path.join(a.dir, "report.html")
        gap_report(a.dir, out)
        print(out)
        return
    if a.kind == "report":
        out = a.out or os.path.join(a.dir, "report.html")
        if os.path.exists(os.path.join(a.dir, "aggregate.csv")):
            sweep_report(a.dir, out)
        else:
            report(a.dir, out)
        print(out)
        return
    if a.kind == "sweep":
        out = a.out or os.path.join(a.dir, "settlement.png")
        fig_sweep(a.dir, out)
        print(out)
        return
    if a.kind == "all":
        d = os.path.join(a.dir, "figures")
        os.makedirs(d, exist_ok=True)
        jobs = [("settlement", lambda o: fig_settlement(a.dir, o)), ("chains", lambda o: fig_chains(a.dir, o)),
                ("photoelastic", lambda o: fig_photoelastic(a.dir, o, a.step, a.fringe)), ("strain", lambda o: fig_strain(a.dir, o, a.step))]
        for name, fn in jobs:
            o = os.path.join(d, name + ".png")
            fn(o)
            print(o)
        return
    out = a.out or os.path.join(a.dir, a.kind + ".png")
    {"settlement": lambda: fig_settlement(a.dir, out), "chains": lambda: fig_chains(a.dir, out, a.step),
     "photoelastic": lambda: fig_photoelastic(a.dir, out, a.step, a.fringe), "strain": lambda: fig_strain(a.dir, out, a.step)}[a.kind]()
    print(out)


if __name__ == "__main__":
    main()
