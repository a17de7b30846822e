#!/usr/bin/python3
"""What accuracy costs in time: error against a reference beside wall time, per representation
and knob (DESIGN section 8).

Two measures per knob value:
  * a single contact: a particle of --impact-shape (default sphere: one contact, no rotation, so
    the rebound is the law's alone) thrown at a plate (custom scene, gravity off); the error of its
    normal coefficient of restitution against the case's particle-wall restitution;
  * the AOR of a reduced device run (mean over --trials seeds), whose error is taken against the
    finest setting of the knob (the reference), beside the wall time per trial and per step.

Writes <out>/accuracy_cost.csv, accuracy_cost.md and accuracy_cost.png.

    /usr/bin/python3 scripts/accuracy_cost.py --shape clump --knob time.dt_fraction \\
        --values 0.05 0.1 0.2 0.4 --particles 300 --trials 3
"""
import argparse
import csv
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

ROOT = Path(__file__).resolve().parent.parent

# A custom scene of the TC105 particle without gravity, the normal spring and dashpot alone (no
# tangential force): a plate and a body are appended for the impact; scripts/accuracy_front.py
# appends its own still bodies.
FREE_CASE = """
[run]
device = "custom"
shape = "{shape}"
[particle]
sphere_radius = "tc105:particle.sphere_radius"
sphere_centres = "tc105:particle.sphere_centres"
density = "tc105:particle.density"
[contact]
tangential = "none"
kt_over_kn = 0.8235
shear_modulus = "tc105:material.resin_stiffness.shear_modulus"
[contact.particle_particle]
kn = "tc105:material.resin_stiffness.normal_spring"
friction_deg = "tc105:material.resin_resin.static_friction_deg"
restitution = "tc105:material.resin_resin.restitution"
[contact.particle_wall]
kn = "tc105:material.resin_stiffness.normal_spring"
friction_deg = "tc105:material.acrylic_resin.static_friction_deg"
restitution = "tc105:material.acrylic_resin.restitution"
[gravity]
g = [0.0, 0.0, 0.0]
[rest]
speed = 0.005
[scene]
duration = {duration}
"""

IMPACT_SPEED = 0.5  # m/s, onto the plate
IMPACT_CASE = FREE_CASE.replace("{duration}", "0.01") + f"""
[[scene.walls]]
name = "plate"
kind = "panel"
centre = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
half_size = [0.05, 0.05]
[[scene.bodies]]
position = [0.0, 0.0, 0.0045]
velocity = [0.0, 0.0, {-IMPACT_SPEED}]
"""


def fail(msg):
    print(f"accuracy_cost.py: error: {msg}", file=sys.stderr)
    sys.exit(2)


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        fail(f"{' '.join(cmd)} failed:\n{r.stdout}{r.stderr}")


def impact_restitution_error(app, shape, sets, result, extra=()):
    """Relative error of the normal restitution of IMPACT_CASE's particle (representation
    `shape`, `--set` overrides `sets`) against the case's particle-wall restitution
    (data/tc105.toml); the run's result is written to `result`."""
    case = Path(str(result) + ".toml")
    case.write_text(IMPACT_CASE.format(shape=shape))
    cmd = [app, "--case", str(case), "--quiet", "--threads", "1", "--out", str(result), *extra]
    for s in sets:
        cmd += ["--set", s]
    run(cmd)
    case.unlink()
    with h5py.File(result, "r") as f:
        vz = float(f["bodies/final/velocity"][0, 2])
    e_case = tomllib.loads((ROOT / "data" / "tc105.toml").read_text())["material"]["acrylic_resin"]["restitution"]
    return abs(vz / IMPACT_SPEED - e_case) / e_case


def plot(rows, a, out):
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for r in rows:
        ax[0].scatter(r["wall_per_trial_s"], max(r["restitution_rel_error"], 1e-12), label=f"{r['value']}")
        sd = 0.0 if math.isnan(r["aor_sd"]) else r["aor_sd"]
        ax[1].errorbar(r["wall_per_trial_s"], r["aor_mean"], yerr=sd, fmt="o", label=f"{r['value']}")
    ax[0].set_yscale("log")
    ax[0].set_xlabel("wall time per device trial (s)")
    ax[0].set_ylabel("single contact: relative restitution error")
    ax[1].set_xlabel("wall time per device trial (s)")
    ax[1].set_ylabel("AOR (deg), mean +- sd")
    for x in ax:
        x.legend(title=a.knob, fontsize=8)
    fig.suptitle(f"What accuracy costs: {a.shape}, {a.knob}")
    fig.tight_layout()
    fig.savefig(out / "accuracy_cost.png", dpi=120)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--shape", default="clump")
    p.add_argument("--knob", default="time.dt_fraction", help="case key to vary")
    p.add_argument("--impact-shape", default="sphere", help="representation of the single-contact scene")
    p.add_argument("--values", nargs="+", required=True, help="knob values, finest first or last")
    p.add_argument("--reference", help="knob value taken as the reference (default: the first)")
    p.add_argument("--device", default="II")
    p.add_argument("--particles", type=int, default=300)
    p.add_argument("--trials", type=int, default=3)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--force", action="store_true", help="pass --force (time steps above the stable one)")
    p.add_argument("--out", default="runs/accuracy_cost")
    p.add_argument("--app", default=str(ROOT / "build" / "release" / "apps" / "shapestudy"))
    p.add_argument("--replot", action="store_true", help="only redraw from <out>/accuracy_cost.csv")
    a = p.parse_args()
    if a.replot:
        with open(Path(a.out) / "accuracy_cost.csv") as f:
            rows = [{k: (v if k == "value" else float(v)) for k, v in r.items()} for r in csv.DictReader(f)]
        plot(rows, a, Path(a.out))
        return
    if not Path(a.app).exists():
        fail(f"{a.app} not found: build first")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    ref_value = a.reference or a.values[0]
    extra = ["--force"] if a.force else []
    rows = []
    for v in a.values:
        # single contact
        e_err = impact_restitution_error(a.app, a.impact_shape, [f"{a.knob}={v}"],
                                         out / f"impact-{a.impact_shape}-{v}.h5", extra)
        # device runs
        res = out / f"device{a.device}-{a.shape}-{v}.h5"
        run([a.app, "--device", a.device, "--shape", a.shape, "--particles", str(a.particles),
             "--trials", str(a.trials), "--threads", str(a.threads), "--quiet",
             "--set", f"{a.knob}={v}", "--set", f'run.label="{a.knob}={v}"', "--out", str(res), *extra])
        th, wall, steps = [], [], []
        with h5py.File(res, "r") as f:
            groups = [f] if "run" in f else [f["trials"][k] for k in sorted(f["trials"])]
            for g in groups:
                if "measure/aor" in g:
                    th.append(float(g["measure/aor"].attrs["theta_deg"]))
                wall.append(float(g["run"].attrs["wall_time_s"]))
                steps.append(int(g["run"].attrs["steps"]))
        rows.append(dict(value=v, restitution_rel_error=e_err, aor_mean=float(np.mean(th)),
                         aor_sd=float(np.std(th, ddof=1)) if len(th) > 1 else float("nan"),
                         wall_per_trial_s=float(np.mean(wall)),
                         wall_per_step_ms=1e3 * float(np.sum(wall)) / float(np.sum(steps))))
        print(rows[-1], flush=True)
    ref = next(r for r in rows if r["value"] == ref_value)
    for r in rows:
        r["aor_error_deg"] = abs(r["aor_mean"] - ref["aor_mean"])
    keys = ["value", "restitution_rel_error", "aor_mean", "aor_sd", "aor_error_deg",
            "wall_per_trial_s", "wall_per_step_ms"]
    with open(out / "accuracy_cost.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k in keys})
    md = [f"{a.shape}, knob `{a.knob}`, device {a.device}, {a.particles} particles, {a.trials} trials "
          f"per value; AOR error against {a.knob} = {ref_value}", "",
          "| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        md.append("| " + " | ".join(f"{r[k]:.4g}" if isinstance(r[k], float) else str(r[k]) for k in keys) + " |")
    (out / "accuracy_cost.md").write_text("\n".join(md) + "\n")
    plot(rows, a, out)
    print("\n".join(md))
    print(f"wrote {out / 'accuracy_cost.csv'}, {out / 'accuracy_cost.png'}")


if __name__ == "__main__":
    main()
