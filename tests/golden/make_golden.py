#!/usr/bin/env python3
"""Golden references from LIGGGHTS 3.8.0 for demlab: single contacts, and a settled bed.

Contact cases (the brief's a-d, e-g for setup forces and for a pair contact that re-closes, h-l for the
optional models and a wall contact that re-closes):
  a_head_on, b_oblique_stick_slip, c_oblique_cdt   two PDMS spheres, no gravity
  d_wall_oblique_cdt                               a sphere on the primitive zplane, no gravity
  e_wall_initial_overlap                           a sphere starting pressed into the zplane, gravity
  f_pair_recontact, g_pair_recontact_rebuild       a sphere bouncing on a sphere resting on the zplane
                                                   (g: with neighbour-list rebuilds meanwhile)
  h_pair_sjkr, i_wall_sjkr_cdt                     b and d with cohesion sjkr
  j_pair_epsd2, k_wall_epsd2_setup                 b and e with rolling_friction epsd2
  l_wall_recontact                                 a sphere bouncing on the zplane (wall history)
For every contact case this writes, into OUT/<case>/:
  setup.txt       the case for demlab: materials, coefficients, dt, steps, particles, walls, tolerance
  particles.data  the LIGGGHTS data file (exact initial state, written with repr() so both codes read
                  the same doubles)
  in.liggghts     the LIGGGHTS input
  reference.csv   per dumped step and particle: x v omega f torque, as LIGGGHTS printed them (%.17g),
                  and LIGGGHTS' neighbour-list build count in a comment line

Case settled_bed (tests/golden/settled_bed_test.cpp) is different: it restarts the settled 3,121-grain
LIGGGHTS bed (tests/data/liggghts/data/settled_3121.dump.gz, no contact history, at rest) with
common_materials.in and the box walls, runs 8,000 steps of 1.2e-5 s and records every 1,000 steps the
rms speed and the vertical force of the floor and of the four side walls on the grains (reference.csv).

The demlab side of the contact cases is tests/golden/liggghts_contact_test.cpp; it reads setup.txt and
reference.csv. When `liggghts` is on PATH, both tests run this script for their case into a temporary
folder and compare against that live output; otherwise they use the committed copy in tests/golden/data/
(tests/golden/golden_case.hpp, DEMLAB_GOLDEN_LIGGGHTS=auto|live|stored).

usage:
  make_golden.py                       # regenerate tests/golden/data/ (every 10th step, 25th for f/g)
  make_golden.py --out DIR --every 1   # what the test does in live mode
  make_golden.py --case b_oblique_stick_slip --out DIR
Needs python3 (stdlib only) and the `liggghts` binary (override with --liggghts or $LIGGGHTS).
"""
import argparse
import gzip
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_OUT = os.path.join(HERE, "data")

# Materials are LIGGGHTS atom types: 1 = PDMS grain, 2 = rigid wall (common_materials.in).
PDMS = {"name": "pdms", "youngs": 21.97e6, "poisson": 0.495, "density": 970.0}
RIGID = {"name": "rigid", "youngs": 2.1e11, "poisson": 0.3, "density": 7800.0}

# Radii: unequal on purpose (R* and the two lever arms R - delta/2 differ).
R1 = 2.0e-3
R2 = 1.5e-3


def unit(v):
    n = sum(c * c for c in v) ** 0.5
    return [c / n for c in v]


def pair_cases():
    """Two-sphere cases. The line of centres is a generic direction, so no component is trivially zero."""
    u = unit([0.6, 0.48, 0.64])          # line of centres at the start, from 2 to 1
    # Surface gap at step 0 [m]: no contact during setup, and the first touching step falls in the middle
    # of a step's approach (a: 200.5 steps, b/c: 250.6 steps). A contact that opens at an overlap of
    # 1e-18 m would make the first force a rounding artefact of r = |x_i - x_j| in either code.
    gap = 20.05e-6
    dist = R1 + R2 + gap
    x1 = [0.5 * dist * c for c in u]
    x2 = [-0.5 * dist * c for c in u]
    # a tangent direction t perpendicular to u, and the third axis b = u x t
    t = unit([u[1], -u[0], 0.0])
    b = [u[1] * t[2] - u[2] * t[1], u[2] * t[0] - u[0] * t[2], u[0] * t[1] - u[1] * t[0]]

    def comb(a, va, bb, vb, cc=None, vc=None):
        return [a * va[k] + bb * vb[k] + (cc * vc[k] if cc is not None else 0.0) for k in range(3)]

    mats = [PDMS, RIGID]
    coeff = {(1, 1): (0.59, 0.6, 0.0), (1, 2): (0.5, 0.7, 0.0), (2, 2): (0.5, 0.7, 0.0)}

    cases = {}
    # a. head-on: velocities along the line of centres, no spin.
    cases["a_head_on"] = {
        "title": "head-on sphere-sphere impact, PDMS, unequal radii",
        "dt": 2e-7, "steps": 1500, "rolling": "off", "materials": mats, "coeff": coeff,
        "particles": [
            (1, 1, R1, x1, comb(-0.3, u, 0, u), [0.0, 0.0, 0.0]),
            (2, 1, R2, x2, comb(0.2, u, 0, u), [0.0, 0.0, 0.0]),
        ],
        "walls": [], "gravity": [0.0, 0.0, 0.0],
    }
    # b. oblique with spins: the contact sticks (its dashpot force may exceed mu Fn early on: the cap
    #    tests the spring part only), slips while it unloads, and sticks again at the end.
    v1 = comb(-0.25, u, 0.15, t, 0.05, b)
    v2 = comb(0.15, u, -0.10, t, 0.0, b)
    w1 = comb(10.0, u, 20.0, t, -60.0, b)
    w2 = comb(-30.0, u, 15.0, t, 40.0, b)
    cases["b_oblique_stick_slip"] = {
        "title": "oblique sphere-sphere impact with spins, mu 0.59: stick, slip while unloading, stick",
        "dt": 2e-7, "steps": 1500, "rolling": "off", "materials": mats, "coeff": coeff,
        "particles": [(1, 1, R1, x1, v1, w1), (2, 1, R2, x2, v2, w2)],
        "walls": [], "gravity": [0.0, 0.0, 0.0],
    }
    # c. b with CDT rolling friction
    coeff_c = {k: (mu, e, 0.1) for k, (mu, e, _) in coeff.items()}
    c = dict(cases["b_oblique_stick_slip"])
    c.update({"title": "case b with rolling_friction cdt, mu_r 0.1", "rolling": "cdt", "coeff": coeff_c})
    cases["c_oblique_cdt"] = c
    return cases


def wall_cases():
    """Cases with the primitive plane z = 0 (rigid type 2)."""
    gap = 10e-6   # first touching step after 111.1 steps of approach (see pair_cases)
    coeff = {(1, 1): (0.59, 0.6, 0.1), (1, 2): (0.5, 0.7, 0.1), (2, 2): (0.5, 0.7, 0.1)}
    # f: sphere 2 starts 3 um above touching sphere 1, off-centre by (0.35, 0.1) mm
    z2 = R1 - 0.3e-6 + ((R1 + R2) ** 2 - 0.35e-3 ** 2 - 0.1e-3 ** 2) ** 0.5 + 3e-6
    cases = {
        # d. one sphere against the plane, oblique with spin, CDT
        "d_wall_oblique_cdt": {
            "title": "sphere on primitive zplane (E 2.1e11, nu 0.3), e 0.7, mu 0.5, cdt mu_r 0.1, oblique with spin",
            "dt": 2e-7, "steps": 1500, "rolling": "cdt", "materials": [PDMS, RIGID], "coeff": coeff,
            "particles": [(1, 1, R1, [0.3e-3, -0.2e-3, R1 + gap], [0.35, -0.05, -0.45], [30.0, 40.0, -25.0])],
            "walls": [("zplane", 0.0, 2)], "gravity": [0.0, 0.0, 0.0],
        },
        # e. not in the brief's list: a sphere that starts pressed 0.5 um into the floor (equilibrium
        # overlap under its weight: 0.32 um), under gravity, sliding with backspin: the step-0 forces come
        # from LIGGGHTS' setup (history not integrated), then it slips until it rolls and sticks.
        "e_wall_initial_overlap": {
            "title": "sphere starting in contact with the zplane, gravity, sliding then rolling (setup forces)",
            "dt": 1e-6, "steps": 2000, "store_every": 10, "rolling": "off", "materials": [PDMS, RIGID],
            "coeff": {k: (mu, e, 0.0) for k, (mu, e, _) in coeff.items()},
            "particles": [(1, 1, R1, [0.1e-3, 0.2e-3, R1 - 0.5e-6], [0.03, 0.004, 0.0], [-2.0, 10.0, 5.0])],
            "walls": [("zplane", 0.0, 2)], "gravity": [0.0, 0.0, -9.81],
        },
        # f. not in the brief's list: a small sphere dropped off-centre onto a large one resting on the
        # floor, under gravity: it bounces on the same pair contact, which opens and closes again long
        # before any neighbour-list rebuild (what happens to the pair's history in between).
        "f_pair_recontact": {
            "title": "sphere bouncing off-centre on a sphere resting on the zplane: pair contact re-closing",
            "dt": 1e-6, "steps": 6000, "store_every": 25, "rolling": "off", "materials": [PDMS, RIGID],
            "coeff": {k: (mu, e, 0.0) for k, (mu, e, _) in coeff.items()},
            "particles": [(1, 1, R1, [0.0, 0.0, R1 - 0.3e-6], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
                          (2, 1, R2, [0.35e-3, 0.1e-3, z2], [0.002, 0.0, -0.01], [0.0, 0.0, 0.0])],
            "walls": [("zplane", 0.0, 2)], "gravity": [0.0, 0.0, -9.81],
        },
    }
    # g. f plus a free grain flying past at 2 m/s, far from the others: it moves skin/2 every 250 steps,
    # so the neighbour lists are rebuilt several times while the pair contact is open (its history is
    # dropped at a rebuild)
    g = dict(cases["f_pair_recontact"])
    g["title"] = "f with neighbour-list rebuilds while the pair contact is open (a far grain flies past)"
    g["particles"] = g["particles"] + [(3, 1, R2, [-6e-3, 5e-3, 6e-3], [2.0, 0.0, 0.0], [0.0, 0.0, 0.0])]
    cases["g_pair_recontact_rebuild"] = g
    return cases


# cohesion energy density of the SJKR cases [J/m^3]: large enough that the attraction is a third of the Hertz
# force at the peak overlap (so a wrong cap, area or order shows at 1e-2), small enough that the grains
# still separate
COHESION = 2.0e5


def effect_cases(base):
    """Cases of the optional models: SJKR cohesion, EPSD2 rolling, a wall contact that re-closes."""
    cases = {}
    # h. b with `cohesion sjkr` (tangential_reduce off: the Coulomb cap uses the Hertz force without the
    #    cohesion, which acts along n after the normal model and before the tangential one)
    h = dict(base["b_oblique_stick_slip"])
    # mu 0.3 between the grains: with cohesion the contact slips over many steps while it unloads
    h.update({"title": "case b with cohesion sjkr, 2e5 J/m^3 (tangential_reduce off), mu 0.3", "cohesion": COHESION,
              "coeff": {k: (0.3 if k == (1, 1) else mu, e, mur) for k, (mu, e, mur) in h["coeff"].items()}})
    cases["h_pair_sjkr"] = h
    # i. d with `cohesion sjkr`: the wall's contact area pi (R^2 - d^2), and CDT's torque on the Hertz
    #    force without the cohesion
    i = dict(base["d_wall_oblique_cdt"])
    i.update({"title": "case d with cohesion sjkr, 2e5 J/m^3, on the primitive zplane, mu 0.2", "cohesion": COHESION,
              "coeff": {k: (0.2 if k == (1, 2) else mu, e, mur) for k, (mu, e, mur) in i["coeff"].items()}})
    cases["i_wall_sjkr_cdt"] = i
    # j. b with `rolling_friction epsd2` (mu_r 0.1): the spring torque k_t R*^2 w_t dt accumulated and
    #    capped at mu_r |F_n| R*, kept in the contact history
    j = dict(base["b_oblique_stick_slip"])
    j.update({"title": "case b with rolling_friction epsd2, mu_r 0.1", "rolling": "epsd2",
              "coeff": {k: (mu, e, 0.1) for k, (mu, e, _) in j["coeff"].items()}})
    cases["j_pair_epsd2"] = j
    # k. e with `rolling_friction epsd2`: the step-0 torque comes from setup, where LIGGGHTS does not
    #    store the spring torque; the wall's rolling velocity (R - delta/2)/(R - delta) w_i sets its size
    k = dict(base["e_wall_initial_overlap"])
    k.update({"title": "case e with rolling_friction epsd2, mu_r 0.1 (setup, wall rolling velocity)",
              "rolling": "epsd2", "coeff": {key: (mu, e, 0.1) for key, (mu, e, _) in k["coeff"].items()}})
    cases["k_wall_epsd2_setup"] = k
    # l. a sphere dropped obliquely with spin onto the zplane bounces (7 ms of flight, 60 um high) and lands
    #    again long before any neighbour-list rebuild: what a wall contact's history does while it is open
    #    (mu 0.15, so that both landings slip for many steps)
    cases["l_wall_recontact"] = {
        "title": "sphere bouncing obliquely on the zplane: wall contact re-closing before a list build",
        "dt": 1e-6, "steps": 9000, "store_every": 25, "rolling": "off", "materials": [PDMS, RIGID],
        "coeff": {(1, 1): (0.59, 0.6, 0.0), (1, 2): (0.15, 0.7, 0.0), (2, 2): (0.5, 0.7, 0.0)},
        "particles": [(1, 1, R1, [0.1e-3, -0.2e-3, R1 + 3e-6], [0.03, -0.02, -0.05], [-9.0, -14.0, 3.0])],
        "walls": [("zplane", 0.0, 2)], "gravity": [0.0, 0.0, -9.81],
    }
    return cases


def all_cases():
    c = pair_cases()
    c.update(wall_cases())
    c.update(effect_cases(c))
    return c


BOX = 0.01   # the box is [-BOX, BOX]^3, boundary f f f


def r(x):
    """Shortest decimal that reads back as the same double."""
    return repr(float(x))


def write_data(path, case):
    ps = case["particles"]
    lines = ["LIGGGHTS data file written by tests/golden/make_golden.py", "",
             "%d atoms" % len(ps), "%d atom types" % len(case["materials"]), ""]
    for ax in "xyz":
        lines.append("%s %s %slo %shi" % (r(-BOX), r(BOX), ax, ax))
    lines += ["", "Atoms", ""]
    for (pid, typ, rad, x, v, w) in ps:
        dens = case["materials"][typ - 1]["density"]
        # atom_style granular: id type diameter density x y z
        lines.append("%d %d %s %s %s %s %s" % (pid, typ, r(2.0 * rad), r(dens), r(x[0]), r(x[1]), r(x[2])))
    lines += ["", "Velocities", ""]
    for (pid, typ, rad, x, v, w) in ps:
        lines.append("%d %s %s %s %s %s %s" % (pid, r(v[0]), r(v[1]), r(v[2]), r(w[0]), r(w[1]), r(w[2])))
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def matrix(case, idx):
    n = len(case["materials"])
    vals = []
    for i in range(1, n + 1):
        for j in range(1, n + 1):
            vals.append(r(case["coeff"][(min(i, j), max(i, j))][idx]))
    return " ".join(vals)


def write_input(path, case, every):
    mats = case["materials"]
    n = len(mats)
    rolling = case["rolling"]
    L = [
        "# %s (tests/golden/make_golden.py)" % case["title"],
        "atom_style granular", "atom_modify map array", "boundary f f f", "newton off",
        "communicate single vel yes", "units si", "processors 1 1 1",
        "read_data particles.data",
        "neighbor 1.0e-3 bin", "neigh_modify delay 0",
        "hard_particles yes",
        "fix m1 all property/global youngsModulus peratomtype " + " ".join(r(m["youngs"]) for m in mats),
        "fix m2 all property/global poissonsRatio peratomtype " + " ".join(r(m["poisson"]) for m in mats),
        "fix m3 all property/global coefficientRestitution peratomtypepair %d %s" % (n, matrix(case, 1)),
        "fix m4 all property/global coefficientFriction peratomtypepair %d %s" % (n, matrix(case, 0)),
        "fix m5 all property/global coefficientRollingFriction peratomtypepair %d %s" % (n, matrix(case, 2)),
    ]
    cohesion = ""
    if case.get("cohesion"):
        cohesion = " cohesion sjkr"
        L.append("fix m6 all property/global cohesionEnergyDensity peratomtypepair %d %s"
                 % (n, " ".join([r(case["cohesion"])] * (n * n))))
    L += [
        "pair_style gran model hertz tangential history%s rolling_friction %s" % (cohesion, rolling),
        "pair_coeff * *",
        "timestep %s" % r(case["dt"]),
    ]
    g = case["gravity"]
    gm = sum(c * c for c in g) ** 0.5
    if gm > 0:
        L.append("fix grav all gravity %s vector %s %s %s" % (r(gm), r(g[0] / gm), r(g[1] / gm), r(g[2] / gm)))
    for k, (style, offset, typ) in enumerate(case["walls"]):
        L.append("fix w%d all wall/gran model hertz tangential history%s rolling_friction %s primitive type %d %s %s"
                 % (k, cohesion, rolling, typ, style, r(offset)))
    L += [
        "fix integr all nve/sphere",
        "dump d all custom %d out.dump id x y z vx vy vz omegax omegay omegaz fx fy fz tqx tqy tqz" % every,
        'dump_modify d sort id format "%d' + " %.17g" * 15 + '"',
        "thermo %d" % case["steps"],
        "run %d" % case["steps"],
    ]
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")


def write_setup(path, case, every):
    L = ["# demlab golden case: %s" % case["title"],
         "# generated by tests/golden/make_golden.py; LIGGGHTS types are 1-based material ids",
         "dt %s" % r(case["dt"]), "steps %d" % case["steps"], "every %d" % every,
         "rolling %s" % ("none" if case["rolling"] == "off" else case["rolling"]),
         "gravity %s %s %s" % tuple(r(c) for c in case["gravity"]),
         # relative tolerance of the force/torque histories (see liggghts_contact_test.cpp for the norm)
         "tolerance 1e-6"]
    if case.get("cohesion"):
        L.append("cohesion_energy_density %s" % r(case["cohesion"]))
    for k, m in enumerate(case["materials"], start=1):
        L.append("material %d %s %s %s %s" % (k, m["name"], r(m["youngs"]), r(m["poisson"]), r(m["density"])))
    for (i, j), (mu, e, mur) in sorted(case["coeff"].items()):
        L.append("pair %d %d %s %s %s" % (i, j, r(mu), r(e), r(mur)))
    for (pid, typ, rad, x, v, w) in case["particles"]:
        L.append("particle %d %d %s  %s %s %s  %s %s %s  %s %s %s"
                 % ((pid, typ, r(rad)) + tuple(r(c) for c in x) + tuple(r(c) for c in v) + tuple(r(c) for c in w)))
    for (style, offset, typ) in case["walls"]:
        L.append("wall %s %s %d" % (style, r(offset), typ))
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")


COLUMNS = "step,id,x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz,tx,ty,tz"


def dump_to_csv(dump_path, csv_path, version, builds):
    out = ["# LIGGGHTS reference (%s), tests/golden/make_golden.py; values as dumped with %%.17g" % version,
           "# neighbor_list_builds %s (LIGGGHTS 'Neighbor list builds' of the run, setup excluded)" % builds,
           COLUMNS]
    with open(dump_path) as f:
        lines = f.read().split("\n")
    i = 0
    while i < len(lines):
        if lines[i].startswith("ITEM: TIMESTEP"):
            step = int(lines[i + 1])
            natoms = int(lines[i + 3])
            j = i + 4
            while not lines[j].startswith("ITEM: ATOMS"):
                j += 1
            for a in range(natoms):
                out.append("%d,%s" % (step, ",".join(lines[j + 1 + a].split())))
            i = j + 1 + natoms
        else:
            i += 1
    with open(csv_path, "w") as f:
        f.write("\n".join(out) + "\n")


def liggghts_version(exe):
    # the Debian package version names the exact build; fall back to the banner
    try:
        real = os.path.realpath(shutil.which(exe) or exe)
        owner = subprocess.run(["dpkg", "-S", real], capture_output=True, text=True).stdout.split(":")[0]
        if owner:
            ver = subprocess.run(["dpkg-query", "-W", "-f=${Version}", owner], capture_output=True, text=True).stdout
            if ver:
                return "LIGGGHTS 3.8.0, Debian %s %s" % (owner, ver)
    except OSError:
        pass
    return "LIGGGHTS 3.8.0"


def run_case(name, case, out_dir, every, exe, version):
    cdir = os.path.join(out_dir, name)
    os.makedirs(cdir, exist_ok=True)
    write_setup(os.path.join(cdir, "setup.txt"), case, every)
    write_data(os.path.join(cdir, "particles.data"), case)
    write_input(os.path.join(cdir, "in.liggghts"), case, every)
    with tempfile.TemporaryDirectory(prefix="demlab_golden_") as tmp:
        shutil.copy(os.path.join(cdir, "particles.data"), tmp)
        shutil.copy(os.path.join(cdir, "in.liggghts"), tmp)
        p = subprocess.run([exe, "-in", "in.liggghts", "-log", "log.liggghts", "-echo", "none"],
                           cwd=tmp, capture_output=True, text=True)
        if p.returncode != 0 or not os.path.exists(os.path.join(tmp, "out.dump")):
            sys.stderr.write(p.stdout[-3000:] + p.stderr[-3000:])
            raise SystemExit("make_golden.py: liggghts failed on case %s (exit %d)" % (name, p.returncode))
        if "ERROR" in p.stdout:
            sys.stderr.write(p.stdout[-3000:])
            raise SystemExit("make_golden.py: liggghts reported an error on case %s" % name)
        builds = [l.split("=")[1].strip() for l in p.stdout.split("\n") if l.startswith("Neighbor list builds")]
        dump_to_csv(os.path.join(tmp, "out.dump"), os.path.join(cdir, "reference.csv"), version,
                    builds[-1] if builds else "?")


# ---- settled bed (tests/golden/settled_bed_test.cpp) ----
BED = {"dump": "data/settled_3121.dump.gz", "materials": "common_materials.in",
       "W": 0.03375, "T": 0.02, "dt": 1.2e-5, "steps": 8000, "every": 1000}


def bed_data_from_dump(dump_gz, out_path):
    """LIGGGHTS data file from a dump with columns id type radius x y z (values copied as printed)."""
    with gzip.open(dump_gz, "rt") as f:
        lines = f.read().split("\n")
    n = int(lines[lines.index("ITEM: NUMBER OF ATOMS") + 1])
    b = lines.index([l for l in lines if l.startswith("ITEM: BOX BOUNDS")][0])
    box = [lines[b + 1 + k].split() for k in range(3)]
    a = lines.index([l for l in lines if l.startswith("ITEM: ATOMS")][0])
    if lines[a].split()[2:8] != ["id", "type", "radius", "x", "y", "z"]:
        raise SystemExit("make_golden.py: %s: expected columns id type radius x y z" % dump_gz)
    out = ["LIGGGHTS data file from %s (tests/golden/make_golden.py)" % os.path.basename(dump_gz), "",
           "%d atoms" % n, "3 atom types", ""]
    for ax, (lo, hi) in zip("xyz", box):
        out.append("%s %s %slo %shi" % (lo, hi, ax, ax))
    out += ["", "Atoms", ""]
    for l in lines[a + 1:a + 1 + n]:
        pid, typ, rad, x, y, z = l.split()[:6]
        # atom_style granular: id type diameter density x y z; 2 x radius is exact in binary
        out.append("%s %s %s 970 %s %s %s" % (pid, typ, r(2.0 * float(rad)), x, y, z))
    with open(out_path, "w") as f:
        f.write("\n".join(out) + "\n")


def write_bed_input(path):
    L = [
        "# settled_3121 restarted without history, common_materials.in, box walls; tests/golden/make_golden.py",
        "atom_style granular", "atom_modify map array", "boundary f f f", "newton off",
        "communicate single vel yes", "units si", "processors 1 1 1",
        "read_data bed.data",
        "neighbor 1.0e-3 bin", "neigh_modify delay 0",
        "include common_materials.in",
        "timestep %s" % r(BED["dt"]),
        "fix grav all gravity 9.81 vector 0.0 0.0 -1.0",
    ]
    walls = [("wx0", "xplane", 0.0), ("wx1", "xplane", BED["W"]), ("wy0", "yplane", 0.0),
             ("wy1", "yplane", BED["T"]), ("wz0", "zplane", 0.0)]
    for name, style, off in walls:
        L.append("fix %s all wall/gran model hertz tangential history primitive type 2 %s %s store_force yes"
                 % (name, style, r(off)))
    L += [
        "fix integr all nve/sphere",
        "compute ke all ke",
        "variable vrms equal sqrt(2.0*c_ke/mass(all))",
        "variable weight equal mass(all)*9.81",
    ]
    for name, _, _ in walls:
        L.append("compute f%s all reduce sum f_force_%s[3]" % (name, name))
    L += [
        "variable side equal c_fwx0+c_fwx1+c_fwy0+c_fwy1",
        "thermo_style custom step v_vrms v_weight c_fwz0 v_side",
        "thermo_modify format float %.17g norm no",
        "thermo %d" % BED["every"],
        "run %d" % BED["steps"],
    ]
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")


def run_bed(out_dir, exe, version, data):
    cdir = os.path.join(out_dir, "settled_bed")
    os.makedirs(cdir, exist_ok=True)
    write_bed_input(os.path.join(cdir, "in.liggghts"))
    with tempfile.TemporaryDirectory(prefix="demlab_golden_") as tmp:
        bed_data_from_dump(os.path.join(data, BED["dump"]), os.path.join(tmp, "bed.data"))
        shutil.copy(os.path.join(data, BED["materials"]), os.path.join(tmp, "common_materials.in"))
        shutil.copy(os.path.join(cdir, "in.liggghts"), tmp)
        p = subprocess.run([exe, "-in", "in.liggghts", "-log", "log.liggghts", "-echo", "none"],
                           cwd=tmp, capture_output=True, text=True)
        if p.returncode != 0 or "ERROR" in p.stdout:
            sys.stderr.write(p.stdout[-3000:] + p.stderr[-3000:])
            raise SystemExit("make_golden.py: liggghts failed on settled_bed (exit %d)" % p.returncode)
        rows, on = [], False
        for line in p.stdout.split("\n"):
            t = line.split()
            if t[:1] == ["Step"]:
                on = True
                continue
            if on and t and t[0] == "Loop":
                break
            if on and len(t) == 5:
                rows.append(",".join(t))
    out = ["# LIGGGHTS reference (%s), tests/golden/make_golden.py: settled_3121 restarted at rest without" % version,
           "# history, dt %s; weight = sum m g, base = floor z-force on the grains, side = z-force of the four side"
           % r(BED["dt"]),
           "# walls (fix wall/gran store_force), all [N]; vrms = sqrt(2 KE / M) [m/s]",
           "step,vrms,weight,base,side"] + rows
    with open(os.path.join(cdir, "reference.csv"), "w") as f:
        f.write("\n".join(out) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=DEFAULT_OUT, help="output folder (default: tests/golden/data)")
    ap.add_argument("--every", type=int, default=None,
                    help="dump every N steps (default: the case's store_every, 10 unless set, to keep data/ small)")
    ap.add_argument("--case", action="append", help="only this case (repeatable)")
    ap.add_argument("--liggghts", default=os.environ.get("LIGGGHTS", "liggghts"), help="LIGGGHTS executable")
    ap.add_argument("--liggghts-data", default=os.path.normpath(os.path.join(HERE, "..", "data", "liggghts")),
                    help="the LIGGGHTS reference data (default: tests/data/liggghts)")
    ap.add_argument("--list", action="store_true", help="print the case names and exit")
    a = ap.parse_args()
    cases = all_cases()
    known = sorted(cases) + ["settled_bed"]
    if a.list:
        print("\n".join(known))
        return
    names = a.case or known
    for n in names:
        if n not in known:
            raise SystemExit("make_golden.py: unknown case '%s'; known: %s" % (n, ", ".join(known)))
    if shutil.which(a.liggghts) is None and not os.path.exists(a.liggghts):
        raise SystemExit("make_golden.py: '%s' not found; install the Debian package liggghts or pass --liggghts"
                         % a.liggghts)
    version = liggghts_version(a.liggghts)
    for n in names:
        if n == "settled_bed":
            run_bed(a.out, a.liggghts, version, a.liggghts_data)
        else:
            run_case(n, cases[n], a.out, a.every or cases[n].get("store_every", 10), a.liggghts, version)
        print("make_golden.py: %s -> %s" % (n, os.path.join(a.out, n)))


if __name__ == "__main__":
    main()
