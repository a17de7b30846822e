#!/usr/bin/python3
"""Pictures of the final pile of a shapestudy result (also run by `shapestudy plot RESULT`).

  scripts/plot_pile.py RESULT.h5 [--out PNG] [--trial K] [--dpi 120]

One trial: a PNG with the side view (x-z) and the top view (x-y) of every reference sphere
(shaded by height), the walls of the device, the apex sphere, the line(s) of the AOR measure
(Eq. 1: toe to apex; Eq. 2: the apex to the points of the smallest and largest theta_i), the AOR
in the title, and the force on each wall over time (the plate or floor load beside the weight of
the bodies in the device). Several trials: one contact sheet of their side views, and the
per-trial picture with --trial K. A failed trial is drawn with its reason in the title.
Prints the PNG written. Uses numpy, matplotlib and h5py (Debian's python3-* packages).
"""
import argparse
import math
import sys
import tomllib
from pathlib import Path

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def trial_groups(f):
    if "run" in f:
        return [("", f)]
    return [(k, f["trials"][k]) for k in sorted(f["trials"])]


def text(a):
    return a.decode() if isinstance(a, bytes) else str(a)


class Trial:
    """What the pictures need of one trial."""

    def __init__(self, g):
        run = g["run"].attrs
        self.case = tomllib.loads(text(run["case_toml"]))
        self.device = text(run["device"])
        self.shape = text(run["shape"])
        self.label = text(run.get("label", self.shape))
        self.seed = int(run["seed"])
        self.scale = float(run.get("scale", 1.0))
        self.status = text(run.get("status", "completed"))
        self.failure = text(run.get("failure", ""))
        self.spheres = g["spheres/final"][:] if "spheres/final" in g else np.zeros((0, 3))
        self.sphere_body = g["spheres/body"][:] if "spheres/body" in g else np.zeros(0, int)
        self.radius = float(self.case.get("particle", {}).get("sphere_radius", 0.003))
        self.aor = None
        if "measure/aor" in g:
            m = g["measure/aor"]
            self.aor = dict(theta=float(m.attrs["theta_deg"]), apex=np.array(m.attrs["apex"]),
                            theta_i=m["theta_i_deg"][:] if "theta_i_deg" in m else None)
        s = g["series"] if "series" in g else None
        self.time = s["time"][:] if s is not None else np.zeros(0)
        self.bodies = s["bodies"][:] if s is not None else np.zeros(0)
        self.wall_force = s["wall_force"][:] if s is not None and "wall_force" in s else None
        self.wall_names = (text(s["wall_force"].attrs["walls"]).split("\n")
                           if self.wall_force is not None else [])
        self.mass = float(run.get("particle_mass", 0.0))
        if self.mass == 0.0 and "mass" in run:
            self.mass = float(run["mass"])

    def dev(self, key, default=0.0):
        v = self.case.get("device", {}).get(key, default)
        return float(v) if not isinstance(v, str) else default

    def title(self):
        t = f"Device {self.device}, {self.label}, seed {self.seed}"
        if self.status == "failed":
            return t + "\nFAILED: " + (self.failure[:90] + "..." if len(self.failure) > 90 else self.failure)
        if self.aor is not None:
            t += f": AOR {self.aor['theta']:.2f} deg"
        return t


def draw_side(ax, t, small=False):
    p = t.spheres
    if len(p):
        order = np.argsort(p[:, 1])  # far spheres first
        ax.scatter(p[order, 0] * 1e3, p[order, 2] * 1e3, s=(2 if small else 6), c=p[order, 1],
                   cmap="viridis", linewidths=0)
    if t.device == "I":
        L, ext = t.scale * t.dev("length", 0.12), t.scale * t.dev("floor_extension", 0.15)
        H = t.scale * t.dev("lower_height", 0.18)
        ax.plot([0, (L + ext) * 1e3], [0, 0], "k-", lw=1.5)
        ax.plot([0, 0], [0, H * 1e3], "k-", lw=1.5)
        ax.plot([L * 1e3, L * 1e3], [0, H * 1e3], "k--", lw=0.8)
        if t.aor is not None:
            a = t.aor["apex"]
            ax.plot([L * 1e3, a[0] * 1e3], [0, a[2] * 1e3], "r-", lw=1.2, label="Eq. 1")
    elif t.device == "II":
        R = 0.5 * t.scale * t.dev("plate_diameter", 0.16)
        ax.plot([-R * 1e3, R * 1e3], [0, 0], "k-", lw=1.5)
        below = t.scale * t.dev("wall_below", 0.03)
        clear = t.dev("wall_clearance", 0.015)
        for sgn in (-1, 1):
            ax.plot([sgn * R * 1e3] * 2, [-below * 1e3 - clear * 1e3, -clear * 1e3], "k--", lw=0.8)
        if t.aor is not None and t.aor["theta_i"] is not None:
            a, th = t.aor["apex"], t.aor["theta_i"]
            for i, col in ((int(np.argmin(th)), "b"), (int(np.argmax(th)), "r")):
                phi = math.radians(i)
                ax.plot([a[0] * 1e3, R * math.cos(phi) * 1e3], [a[2] * 1e3, 0], col + "-", lw=1.0,
                        label=f"theta_{'min' if col == 'b' else 'max'} {th[i]:.1f} deg")
    if t.aor is not None:
        a = t.aor["apex"]
        ax.add_patch(plt.Circle((a[0] * 1e3, a[2] * 1e3), t.radius * 1e3, fill=False, ec="r", lw=1.5))
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("z (mm)")
    if not small and ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper right")


def draw_top(ax, t):
    p = t.spheres
    if len(p):
        order = np.argsort(p[:, 2])
        ax.scatter(p[order, 0] * 1e3, p[order, 1] * 1e3, s=6, c=p[order, 2], cmap="viridis", linewidths=0)
    if t.device == "I":
        L, D = t.scale * t.dev("length", 0.12), t.scale * t.dev("depth", 0.08)
        ax.plot(np.array([0, L, L, 0, 0]) * 1e3, np.array([0, 0, D, D, 0]) * 1e3, "k-", lw=1)
    elif t.device == "II":
        R = 0.5 * t.scale * t.dev("plate_diameter", 0.16)
        phi = np.linspace(0, 2 * np.pi, 361)
        ax.plot(R * np.cos(phi) * 1e3, R * np.sin(phi) * 1e3, "k-", lw=1)
        if t.aor is not None and t.aor["theta_i"] is not None:
            th = t.aor["theta_i"]
            ph = np.radians(np.arange(len(th)))
            sc = ax.scatter(R * np.cos(ph) * 1e3, R * np.sin(ph) * 1e3, c=th, s=8, cmap="coolwarm")
            plt.colorbar(sc, ax=ax, label="theta_i (deg)", shrink=0.7)
    if t.aor is not None:
        a = t.aor["apex"]
        ax.plot(a[0] * 1e3, a[1] * 1e3, "r+", ms=12, mew=2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")


def draw_forces(ax, t):
    if t.wall_force is None or len(t.time) == 0:
        ax.text(0.5, 0.5, "no wall forces in this result", ha="center", transform=ax.transAxes)
        return
    fz = t.wall_force[:, :, 2]
    for k, name in enumerate(t.wall_names):
        if np.max(np.abs(t.wall_force[:, k, :])) > 0:
            ax.plot(t.time, fz[:, k], lw=1, label=f"{name} (z)")
    if t.mass > 0:
        g = 9.81
        ax.plot(t.time, -t.bodies * t.mass * g, "k:", lw=1, label="-(weight of the bodies left)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("force on wall, z (N)")
    ax.legend(fontsize=6, loc="lower left")


def one(t, out, dpi):
    fig = plt.figure(figsize=(13, 4.4))
    draw_side(fig.add_subplot(1, 3, 1), t)
    draw_top(fig.add_subplot(1, 3, 2), t)
    draw_forces(fig.add_subplot(1, 3, 3), t)
    fig.suptitle(t.title(), fontsize=11)
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)


def sheet(trials, out, dpi):
    n = len(trials)
    cols = min(5, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, t in zip(axes.flat, trials):
        ax.axis("on")
        draw_side(ax, t, small=True)
        ax.set_title(f"seed {t.seed}: " + ("FAILED" if t.status == "failed" else
                     f"{t.aor['theta']:.1f} deg" if t.aor else "no AOR"), fontsize=8)
        ax.tick_params(labelsize=6)
        ax.set_xlabel("")
        ax.set_ylabel("")
    thetas = [t.aor["theta"] for t in trials if t.aor]
    head = f"Device {trials[0].device}, {trials[0].label}: {n} trials"
    if thetas:
        head += f", AOR {np.mean(thetas):.2f} +- {np.std(thetas, ddof=1) if len(thetas) > 1 else 0:.2f} deg"
    fig.suptitle(head, fontsize=11)
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("result")
    ap.add_argument("--out", help="PNG to write (default: RESULT with .png)")
    ap.add_argument("--trial", type=int, help="the picture of one trial of several")
    ap.add_argument("--dpi", type=int, default=120)
    a = ap.parse_args(argv)
    res = Path(a.result)
    out = Path(a.out) if a.out else res.with_suffix(".png")
    try:
        f = h5py.File(res, "r")
    except OSError as e:
        print(f"plot_pile: cannot read {res}: {e}", file=sys.stderr)
        return 2
    with f:
        groups = trial_groups(f)
        trials = [Trial(g) for _, g in groups]
    if a.trial is not None:
        if not 0 <= a.trial < len(trials):
            print(f"plot_pile: --trial {a.trial}: the file has trials 0 to {len(trials) - 1}", file=sys.stderr)
            return 2
        one(trials[a.trial], out, a.dpi)
    elif len(trials) == 1:
        one(trials[0], out, a.dpi)
    else:
        sheet(trials, out, a.dpi)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
