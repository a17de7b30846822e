#!/usr/bin/python3
"""shapestudy against LIGGGHTS-PUBLIC on the same settled scene, side by side.

  bench/liggghts_compare.py [--bench build/release/bench/ss_bench_run] [--liggghts liggghts]
                            [--steps 5000] [--rounds 3] [--state FILE] [--work DIR]

The scene: the full-size Device II fill of single spheres (2700, the volume-equivalent radius)
settled in the hopper by shapestudy, Hertz contacts with the tangential spring and EPSD rolling
resistance (mu_r = 0.1, eta_r = 0.3; and, the second pair, the constant torque model that
LIGGGHTS calls cdt), dt = 1e-5 s, gravity. Its state after settling is written
once (--state) with one frame; the script writes LIGGGHTS's deck from that frame: every sphere
with its position, velocity and spin, the two walls it rests on (the hopper plate as a plane and
the hopper as a cylinder, LIGGGHTS's mesh-free primitives), the same materials from
data/tc105.toml (E = 2 G (1 + nu), nu = 0.3; restitution and static friction of resin on resin
and of resin on acrylic), the same skin (a quarter of the radius). Then it runs both for the same
number of steps, one thread each, alternating, and prints the time per step of each and their
ratio per round. Both start from the same state; neither writes output during the timed steps.

Needs Debian's `liggghts` (3.8): bash scripts/install-deps.sh --with-liggghts.
"""
import argparse
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import h5py

ROOT = Path(__file__).resolve().parent.parent
SETS = ['contact.normal="hertz"', "contact.particle_particle.rolling_friction=0.1",
        "contact.particle_wall.rolling_friction=0.1", "time.dt=1e-5"]
# The rolling models side by side: ours and LIGGGHTS's name for the same model. LIGGGHTS 3.8 as
# packaged runs epsd through its generic (not whitelisted, "up to 20 % slower") code path; cdt,
# the constant directional torque, is whitelisted: both pairs are timed.
MODELS = [("epsd", "epsd", ['contact.rolling="epsd"', "contact.rolling_damping=0.3"]),
          ("constant_torque", "cdt", ['contact.rolling="constant_torque"'])]


def ours(bench, state, steps, extra, frame=None):
    cmd = [bench, "--device", "II", "--shape", "sphere", "--state", state, "--steps", str(steps), "--threads", "1"]
    for s in SETS + extra:
        cmd += ["--set", s]
    if frame:
        cmd += ["--frame", frame]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    out = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if out.returncode != 0:
        sys.exit(f"liggghts_compare.py: {bench} failed:\n{out.stdout}{out.stderr}")
    m = re.search(r"threads 1: (\d+) steps in ([0-9.]+) s", out.stdout)
    return float(m.group(2)) / int(m.group(1)), out.stdout


def deck(frame, work, steps, rolling):
    bench = tomllib.loads((ROOT / "data" / "tc105.toml").read_text())
    case = tomllib.loads((ROOT / "cases" / "device2.toml").read_text())
    mat = bench["material"]
    nu = case["contact"]["poisson"]
    E = 2.0 * mat["resin_stiffness"]["shear_modulus"] * (1.0 + nu)
    e_pp, e_pw = mat["resin_resin"]["restitution"], mat["acrylic_resin"]["restitution"]
    mu_pp = math.tan(math.radians(mat["resin_resin"]["static_friction_deg"]))
    mu_pw = math.tan(math.radians(mat["acrylic_resin"]["static_friction_deg"]))
    rho = bench["particle"]["density"]
    zh = bench["device_II"]["wall_top_initial_height"] + case["device"]["hopper_gap"]
    Rh = 0.5 * bench["device_II"]["hopper_diameter"]
    with h5py.File(frame, "r") as f:
        x = f["elements/position"][:]
        r = f["elements/radius"][:]
        v = f["bodies/velocity"][:]
        w = f["bodies/angular_velocity"][:]
    skin = 0.25 * float(r.max())
    lo, hi = x.min(axis=0) - 4 * r.max(), x.max(axis=0) + 4 * r.max()
    lo[2] = min(lo[2], zh - 0.01)
    lines = ["LIGGGHTS data file: shapestudy's settled Device II sphere fill", "",
             f"{len(r)} atoms", "2 atom types", "",
             f"{lo[0]:.9g} {hi[0]:.9g} xlo xhi", f"{lo[1]:.9g} {hi[1]:.9g} ylo yhi",
             f"{lo[2]:.9g} {hi[2]:.9g} zlo zhi", "", "Atoms", ""]
    lines += [f"{i + 1} 1 {2 * r[i]:.17g} {rho:.17g} {x[i, 0]:.17g} {x[i, 1]:.17g} {x[i, 2]:.17g}" for i in range(len(r))]
    lines += ["", "Velocities", ""]
    lines += [f"{i + 1} {v[i, 0]:.17g} {v[i, 1]:.17g} {v[i, 2]:.17g} {w[i, 0]:.17g} {w[i, 1]:.17g} {w[i, 2]:.17g}"
              for i in range(len(r))]
    (work / f"data.{rolling}").write_text("\n".join(lines) + "\n")
    model = f"model hertz tangential history rolling_friction {rolling}"
    script = f"""# Written by bench/liggghts_compare.py from shapestudy's settled state (same scene, same law)
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
hard_particles yes
read_data data.{rolling}
neighbor {skin:.9g} bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype {E:.9g} {E:.9g}
fix m2 all property/global poissonsRatio peratomtype {nu} {nu}
fix m3 all property/global coefficientRestitution peratomtypepair 2 {e_pp} {e_pw} {e_pw} {e_pw}
fix m4 all property/global coefficientFriction peratomtypepair 2 {mu_pp:.9g} {mu_pw:.9g} {mu_pw:.9g} {mu_pw:.9g}
fix m5 all property/global coefficientRollingFriction peratomtypepair 2 0.1 0.1 0.1 0.1
fix m6 all property/global coefficientRollingViscousDamping peratomtypepair 2 0.3 0.3 0.3 0.3
pair_style gran {model}
pair_coeff * *
timestep 1e-5
fix grav all gravity 9.81 vector 0.0 0.0 -1.0
fix plate all wall/gran {model} primitive type 2 zplane {zh:.9g}
fix hopper all wall/gran {model} primitive type 2 zcylinder {Rh:.9g} 0.0 0.0
fix integr all nve/sphere
thermo_style custom step atoms ke
thermo {steps}
run {steps}
"""
    (work / f"in.{rolling}").write_text(script)


def theirs(liggghts, work, rolling):
    out = subprocess.run([liggghts, "-in", f"in.{rolling}", "-log", f"log.{rolling}"], cwd=work, capture_output=True, text=True,
                         env=dict(os.environ, OMP_NUM_THREADS="1"))
    m = re.search(r"Loop time of ([0-9.eE+-]+) on (\d+) procs? for (\d+) steps with (\d+) atoms", out.stdout)
    if out.returncode != 0 or not m:
        sys.exit(f"liggghts_compare.py: LIGGGHTS failed (see {work}/log.{rolling}):\n{out.stdout[-3000:]}{out.stderr[-2000:]}")
    return float(m.group(1)) / int(m.group(3)), int(m.group(4)), out.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bench", default=str(ROOT / "build" / "release" / "bench" / "ss_bench_run"))
    ap.add_argument("--liggghts", default="liggghts")
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--state", help="settled state (made on the first run; default: in --work)")
    ap.add_argument("--work", help="folder for the deck and logs (default: a temporary one, removed)")
    a = ap.parse_args()
    lig = shutil.which(a.liggghts)
    if not lig:
        sys.exit("liggghts_compare.py: LIGGGHTS is not installed (apt-get install liggghts)")
    work = Path(a.work) if a.work else Path(tempfile.mkdtemp(prefix="ss_liggghts_"))
    work.mkdir(parents=True, exist_ok=True)
    state = a.state or str(work / "d2sphere.ckpt")
    print(f"decks       {work}/in.*, {work}/data.*; {a.steps} steps per run, one thread each")
    for mine, rolling, extra in MODELS:
        # Each law has its own history layout: its own settled state (made once), frame and deck.
        st, frame = f"{state}.{mine}", str(work / f"frame.{rolling}.h5")
        _, log = ours(a.bench, st, 10, extra, frame)
        print(f"{mine}: {log.splitlines()[0]}")
        deck(frame, work, a.steps, rolling)
        ratios = []
        for k in range(a.rounds):
            ms, _ = ours(a.bench, st, a.steps, extra)
            ml, atoms, _ = theirs(lig, work, rolling)
            ratios.append(ml / ms)
            print(f"{mine} / {rolling}, round {k + 1}: shapestudy {1e3 * ms:.4f} ms/step, LIGGGHTS "
                  f"{1e3 * ml:.4f} ms/step ({atoms} atoms at the end): LIGGGHTS / shapestudy = {ml / ms:.2f}",
                  flush=True)
        print(f"{mine} / {rolling}: median ratio LIGGGHTS / shapestudy {statistics.median(ratios):.2f} "
              f"(rounds: {', '.join(f'{x:.2f}' for x in ratios)})")
    if not a.work:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
