#!/usr/bin/python3
"""What accuracy costs, in one figure: every representation and knob of a sweep, its error
against a reference beside its wall time per trial, with the Pareto front marked (issue 9, item 5).

  scripts/accuracy_front.py SWEEP_TOML [--result FILE_OR_PARTS] [--baseline clump] [--poses 24]
                            [--out DIR] [--app shapestudy]

SWEEP_TOML names the variations (representation and knob values, each a `--set` list). Its
merged result (or OUT.parts/ while it runs; default: the sweep's `out`) gives per variation the
mean wall time per trial and the AOR. Three errors per variation:

* single contact, particle against particle (`pair`): --poses pairs of the particle in random
  orientations, moved together along x until the deepest pair of reference spheres overlaps by
  delta, held still for one step. Two overlaps: an impact's, delta = v sqrt(m / k_n) (the
  largest overlap of an undamped linear impact at v = 0.5 m/s, m the baseline's particle; the
  figure's), and rest's, delta = representative_force / k_n (data/tc105.toml; in the CSV). The force on
  each particle is m v / dt after that step (symplectic Euler, from rest, no gravity, no
  tangential force yet: the normal spring alone). The reference is the analytic answer of the
  particle it stands for, the union of the four TC105 spheres at the same pose: k_n times the
  overlap of every pair of spheres, along the line of their centres. Error: the RMS over the
  poses of |F - F_ref| / |F_ref|. The reference spheres' pose comes from the program's own
  output (/spheres/final: every representation writes the four sphere centres it stands for),
  so a representation's body frame needs no knowledge here.
* single contact, particle against a plate (`plate`): the same, the lowest sphere delta into a
  panel.
* a sphere thrown at a plate (`impact`, scripts/accuracy_cost.py's scene, with the variation's
  `time.` keys): the error of its coefficient of restitution against the case's. This is the one
  that the time step moves; a shape knob leaves it as it is.
* the AOR against the baseline variation (default: the one named clump) of the same sweep, same
  size and seeds: |mean - mean_baseline| with the Welch standard error of the difference.

Where the representation overlaps so much deeper than the spheres at a pose (a convex shape in
a concave pose) that the program refuses the placed start (more than 5 % of the contact radius),
the error is not measured but bounded: the worst pose's error is at least (overlap - delta) /
delta, from the overlap the program names. The CSV stores such a bound as a negative number and
the figure draws it as an open marker with an arrow up.

Writes DIR/accuracy_front.csv and DIR/accuracy_front.png (two panels: single-contact error and
AOR error against wall time per trial, log axes, the Pareto front of each panel drawn).
"""
import argparse
import csv
import math
import re
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import h5py
import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
from accuracy_cost import FREE_CASE, IMPACT_SPEED, impact_restitution_error  # noqa: E402
from sensitivity import read_trials, stats, welch  # noqa: E402

BENCHMARK = ROOT / "data" / "tc105.toml"

STILL_CASE = FREE_CASE.replace("{duration}", "1e-12")  # one step

SPACING = 0.03  # m between the pairs (or bodies over the plate): far beyond a particle's size


def fail(msg):
    print(f"accuracy_front.py: error: {msg}", file=sys.stderr)
    sys.exit(2)


class Refused(Exception):
    """The program refused a placed scene (a start-up overlap beyond its limit)."""


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode == 2 and "at the start" in r.stderr and "place the bodies apart" in r.stderr:
        raise Refused(r.stderr.strip().splitlines()[-1])
    if r.returncode != 0:
        fail(f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stdout}{r.stderr}")


def random_quaternions(n, seed):
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1)[:, None]


def body_toml(x, q):
    return ("[[scene.bodies]]\n"
            f"position = [{x[0]!r}, {x[1]!r}, {x[2]!r}]\n"
            f"orientation = [{q[0]!r}, {q[1]!r}, {q[2]!r}, {q[3]!r}]\n")


def plate_toml(n):
    half = 0.5 * SPACING * (n + 1)
    return ("[[scene.walls]]\nname = \"plate\"\nkind = \"panel\"\ncentre = [0.0, "
            f"{half - 0.5 * SPACING!r}, 0.0]\nnormal = [0.0, 0.0, 1.0]\nhalf_size = [0.03, {half!r}]\n")


class Still:
    """One-step runs of a variation's representation in a still scene."""

    def __init__(self, app, shape, sets, work):
        self.app, self.shape, self.sets, self.work = app, shape, sets, work
        self.k = 0

    def step(self, bodies, walls=""):
        self.k += 1
        case = self.work / f"still{self.k}.toml"
        case.write_text(STILL_CASE.format(shape=self.shape) + walls +
                        "".join(body_toml(x, q) for x, q in bodies))
        out = self.work / f"still{self.k}.h5"
        cmd = [self.app, "--case", str(case), "--quiet", "--threads", "1", "--out", str(out)]
        for s in self.sets:
            cmd += ["--set", s]
        run(cmd)
        with h5py.File(out, "r") as f:
            pos = f["bodies/final/position"][:]
            vel = f["bodies/final/velocity"][:]
            sph = f["spheres/final"][:]
            owner = f["spheres/body"][:]
            m = float(f["run"].attrs["particle_mass"])
            dt = float(f["run"].attrs["dt"])
        self.mass = m
        rel = [sph[owner == b] - pos[b] for b in range(len(bodies))]
        return rel, m * vel / dt


def pair_overlaps(ca, cb, r):
    """Every pair of spheres (centres ca of A, cb of B): overlap and unit normal from B to A."""
    out = []
    for a in ca:
        for b in cb:
            d = a - b
            n = np.linalg.norm(d)
            if 2 * r - n > 0:
                out.append((2 * r - n, d / n))
    return out


def rms_relative(force, want):
    return math.sqrt(np.mean([np.square(np.linalg.norm(f - w) / np.linalg.norm(w))
                              for f, w in zip(force, want)]))


def error_or_bound(forces, want, delta, what):
    """RMS relative error of the forces a still step gives against `want`; where the program
    refuses the start (a convex representation in a concave pose overlaps far deeper than the
    spheres), minus the bound (overlap - delta) / delta from the overlap it names: reported as a
    bound, not hidden."""
    try:
        return rms_relative(forces(), want)
    except Refused as e:
        b = bound_from(e, delta)
        print(f"  {what} poses refused ({e}): worst pose error at least {b:.3g}", flush=True)
        return -b


def contact_errors(app, shape, sets, poses, seed, r, kn, deltas, work):
    """Per overlap delta of `deltas`: the RMS relative force error of particle-particle and
    particle-plate contacts against the union of the four spheres (a negative value: a lower
    bound, see the module text). None where the representation has no four reference spheres."""
    still = Still(app, shape, sets, work)
    q = random_quaternions(2 * poses, seed)
    far = [((0.0, SPACING * k, 0.0), q[2 * k]) for k in range(poses)] + \
          [((SPACING / 2, SPACING * k, 0.0), q[2 * k + 1]) for k in range(poses)]
    rel, _ = still.step(far)
    if any(len(x) != 4 for x in rel):
        return None
    out = {}
    for delta in deltas:
        # Particle against particle: B moves along x onto A until the deepest pair of spheres
        # overlaps by delta.
        seps = pair_separations(rel, poses, 2 * r - delta)
        bodies_a, bodies_b, want = [], [], []
        for k in range(poses):
            xa, xb = np.array([0.0, SPACING * k, 0.0]), np.array([seps[k], SPACING * k, 0.0])
            bodies_a.append((xa, q[2 * k]))
            bodies_b.append((xb, q[2 * k + 1]))
            want.append(sum(kn * ov * n for ov, n in pair_overlaps(rel[k] + xa, rel[poses + k] + xb, r)))
        pair = error_or_bound(lambda: still.step(bodies_a + bodies_b)[1][:poses], want, delta,
                              f"{shape}: pair")
        # Particle against a plate at z = 0: the lowest sphere delta below its surface.
        bodies, want = [], []
        for k in range(poses):
            z = r - delta - rel[k][:, 2].min()
            bodies.append(((0.0, SPACING * k, z), q[2 * k]))
            depth = np.clip(r - (z + rel[k][:, 2]), 0.0, None)
            want.append(np.array([0.0, 0.0, kn * depth.sum()]))
        plate = error_or_bound(lambda: still.step(bodies, plate_toml(poses))[1], want, delta,
                               f"{shape}: plate")
        out[delta] = (pair, plate)
    return out


def particle_mass(app, shape, sets, work):
    still = Still(app, shape, sets, work)
    still.step([((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))])
    return still.mass


def bound_from(refusal, delta0):
    """(overlap - delta0) / delta0 from the program's refusal 'overlaps ... by X mm at the start'."""
    m = re.search(r"by ([0-9.eE+-]+) mm at the start", str(refusal))
    if not m:
        fail(f"cannot read the overlap from: {refusal}")
    return (float(m.group(1)) * 1e-3 - delta0) / delta0


def pair_separations(rel, poses, s):
    """Per pair k (A = body k, B = body poses + k, reference spheres rel relative to the body
    centres): the x offset of B at which the first pair of spheres comes within s, the largest
    root over the sphere pairs of |rel_a - rel_b - d e_x| = s."""
    out = []
    for k in range(poses):
        ra, rb = rel[k], rel[poses + k]
        out.append(max(dx + math.sqrt(s * s - dy * dy - dz * dz)
                       for dx, dy, dz in (a - b for a in ra for b in rb) if dy * dy + dz * dz < s * s))
    return out


def fmt_err(v):
    return "-" if v is None else (f">= {-v:.3g}" if v < 0 else f"{v:.3g}")


def pareto(points):
    """Indices of the points no other point beats in both cost and error (lower is better)."""
    idx = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in idx:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def plot(rows, baseline, png, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(14, 5.6), layout="constrained")
    # One colour per variation (tab20: up to 20 distinct), the same in both panels.
    colour = [matplotlib.colormaps["tab20"](i % 20) for i in range(len(rows))]
    floor = 1e-9  # an exact answer (the clump against its own spheres) is drawn here
    pts = []
    for i, r in enumerate(rows):
        c = colour[i]
        x = r["wall_per_trial_s"]
        if not math.isfinite(x):
            continue
        ax[0].plot([], [], "o", color=c, label=r["variation"])
        for key, mk in (("pair_error", "o"), ("plate_error", "s"), ("restitution_error", "^")):
            v = r[key]
            if v is None:
                continue
            if v < 0:  # a lower bound: open marker, arrow up
                ax[0].scatter(x, -v, marker=mk, facecolors="none", edgecolors=c, s=40, zorder=4)
                ax[0].annotate("", xy=(x, -v * 3), xytext=(x, -v),
                               arrowprops={"arrowstyle": "->", "color": c}, zorder=4)
            else:
                ax[0].scatter(x, max(v, floor), marker=mk, color=c, s=40, zorder=4)
        pts.append((x, max(r["contact_error"], floor)))
    if pts:
        front = pareto(pts)
        ax[0].step([pts[i][0] for i in front], [pts[i][1] for i in front], where="post",
                   color="k", lw=1.2, zorder=3, label="Pareto front (largest of the three)")
        ax[0].scatter([pts[i][0] for i in front], [pts[i][1] for i in front], s=160,
                      facecolors="none", edgecolors="k", lw=1.2, zorder=5)
    ax[0].axhline(floor, color="0.5", ls=":", lw=1, zorder=1,
                  label=f"exact to rounding (drawn at {floor:g})")
    ax[0].set_yscale("log")
    ax[0].set_ylabel("single-contact error, relative (o pair, s plate, ^ impact; open: at least)")
    pts = []
    for i, r in enumerate(rows):
        if r["variation"] == baseline or not math.isfinite(r["aor_error_deg"]):
            continue
        ax[1].errorbar(r["wall_per_trial_s"], r["aor_error_deg"], yerr=r["aor_error_se_deg"],
                       fmt="o", color=colour[i], capsize=3, zorder=4)
        pts.append((r["wall_per_trial_s"], r["aor_error_deg"]))
    if pts:
        front = pareto(pts)
        ax[1].step([pts[i][0] for i in front], [pts[i][1] for i in front], where="post",
                   color="k", lw=1.2, zorder=3)
        ax[1].scatter([pts[i][0] for i in front], [pts[i][1] for i in front], s=160,
                      facecolors="none", edgecolors="k", lw=1.2, zorder=5, label="on the Pareto front")
    ax[1].set_ylabel(f"|AOR - AOR of {baseline}| (deg), bar: standard error")
    for a in ax:
        a.set_xscale("log")
        a.set_xlabel("wall time per device trial (s)")
        a.grid(True, which="both", alpha=0.25)
    # The variations' colours (and the marks of both panels) in one legend beside the panels.
    h0, l0 = ax[0].get_legend_handles_labels()
    h1, l1 = ax[1].get_legend_handles_labels()
    fig.legend(h0 + h1, l0 + l1, loc="upper left", bbox_to_anchor=(1.0, 0.95), fontsize="x-small")
    fig.suptitle(title)
    fig.savefig(png, dpi=120, bbox_inches="tight")
    plt.close(fig)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("sweep", help="the sweep file (TOML) whose variations are the points")
    p.add_argument("--result", help="its merged result or OUT.parts folder (default: the sweep's out, "
                                    "else OUT.parts)")
    p.add_argument("--baseline", default="clump", help="variation whose AOR is the reference")
    p.add_argument("--poses", type=int, default=24, help="random orientations per contact test")
    p.add_argument("--seed", type=int, default=1, help="seed of the orientations")
    p.add_argument("--out", default="runs/accuracy_front")
    p.add_argument("--png", help="figure (default: OUT/accuracy_front.png)")
    p.add_argument("--app", default=str(ROOT / "build" / "release" / "apps" / "shapestudy"))
    a = p.parse_args()
    if a.poses < 1:
        fail("--poses must be at least 1")
    if not Path(a.app).exists():
        fail(f"{a.app} not found: build first (cmake --build --preset release)")
    try:
        sw = tomllib.loads(Path(a.sweep).read_text())
    except (OSError, tomllib.TOMLDecodeError) as e:
        fail(f"{a.sweep}: {e}")
    top = sw.get("sweep", {})
    variations = sw.get("variation", [])
    if not variations:
        fail(f"{a.sweep}: no [[variation]]")
    names = [v["name"] for v in variations]
    if a.baseline not in names:
        fail(f"--baseline '{a.baseline}' is not a variation of {a.sweep} (variations: {', '.join(names)})")
    result = a.result
    if result is None:
        out = top.get("out")
        if not out:
            fail(f"{a.sweep}: no sweep.out: give --result")
        result = out if Path(out).exists() else out + ".parts"
    if not Path(result).exists():
        fail(f"{result}: no result yet: run `shapestudy sweep {a.sweep}` first")
    trials, source = read_trials(result)

    bench = tomllib.loads(BENCHMARK.read_text())
    r_s = float(bench["particle"]["sphere_radius"])
    kn = float(bench["material"]["resin_stiffness"]["normal_spring"])
    delta_rest = float(bench["material"]["resin_stiffness"]["representative_force"]) / kn
    base_shape = top.get("shape", "clump")

    def resolve(v):
        sets = list(top.get("set", [])) + list(v.get("set", []))
        shape = base_shape
        for s in sets:
            if s.startswith("run.shape="):
                shape = s.split("=", 1)[1].strip().strip('"').strip("'")
        return shape, [s for s in sets if s.startswith(("shape.", "particle."))], \
            [s for s in sets if s.startswith("time.")]

    # The impact overlap: the largest overlap of an undamped linear impact of the baseline's
    # particle at the impact test's speed, v sqrt(m / k_n).
    b_shape, b_geom, _ = resolve(variations[names.index(a.baseline)])
    with tempfile.TemporaryDirectory() as d:
        delta_imp = IMPACT_SPEED * math.sqrt(particle_mass(a.app, b_shape, b_geom, Path(d)) / kn)
    print(f"overlaps: at rest {delta_rest * 1e6:.3f} um (representative force / k_n), "
          f"impact {delta_imp * 1e6:.2f} um ({IMPACT_SPEED} m/s)", flush=True)

    ok = [t for t in trials if t["status"] == "completed" and t["theta"] is not None]
    base = stats([t["theta"] for t in ok if t["variation"] == a.baseline])
    if base[0] == 0:
        print(f"accuracy_front.py: warning: the baseline '{a.baseline}' has no completed trial yet: "
              "no AOR errors", file=sys.stderr)
    rows = []
    outdir = Path(a.out)
    outdir.mkdir(parents=True, exist_ok=True)
    for v in variations:
        shape, geom_sets, time_sets = resolve(v)
        with tempfile.TemporaryDirectory() as d:
            ce = contact_errors(a.app, shape, geom_sets, a.poses, a.seed, r_s, kn,
                                (delta_rest, delta_imp), Path(d))
            e_imp = impact_restitution_error(a.app, "sphere", time_sets, Path(d) / "impact.h5")
        (pair_r, plate_r), (pair, plate) = (ce[delta_rest], ce[delta_imp]) if ce else ((None, None),) * 2
        mine = [t for t in ok if t["variation"] == v["name"]]
        st = stats([t["theta"] for t in mine])
        d_aor, se, _ = welch(base, st) if mine and base[0] else (math.nan, math.nan, math.nan)
        errs = [abs(x) for x in (pair, plate, e_imp) if x is not None]
        rows.append({"variation": v["name"], "shape": shape, "trials": len(mine),
                     "wall_per_trial_s": float(np.mean([t["wall_time_s"] for t in mine])) if mine else math.nan,
                     "pair_error": pair, "plate_error": plate,
                     "pair_error_rest": pair_r, "plate_error_rest": plate_r,
                     "restitution_error": e_imp, "contact_error": max(errs) if errs else None,
                     "aor_mean_deg": st[1], "aor_error_deg": abs(d_aor), "aor_error_se_deg": se})
        r = rows[-1]
        print(f"{v['name']}: impact overlap pair {fmt_err(pair)}, plate {fmt_err(plate)}; rest overlap "
              f"pair {fmt_err(pair_r)}, plate {fmt_err(plate_r)}; restitution {e_imp:.3g}; "
              f"AOR {st[1]:.2f} (n {st[0]}), error {abs(d_aor):.2f} +- {se:.2f} deg; "
              f"{r['wall_per_trial_s']:.1f} s per trial", flush=True)
    keys = list(rows[0].keys())
    with open(outdir / "accuracy_front.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r[k] is None else r[k]) for k in keys})
    png = Path(a.png) if a.png else outdir / "accuracy_front.png"
    dev = top.get("device", "?")
    parts = top.get("particles", "full size")
    plot(rows, a.baseline, png, f"What accuracy costs: Device {dev}, {parts} particles "
         f"({source}); contact errors at the impact overlap {delta_imp * 1e6:.1f} um")
    print(f"wrote {outdir / 'accuracy_front.csv'}, {png}")


if __name__ == "__main__":
    main()
