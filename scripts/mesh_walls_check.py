#!/usr/bin/python3
"""The devices on mesh walls against the same devices on analytic walls: same seeds, same size.

Writes the mesh cases for the given particle count (scripts/device_meshes.py), runs each seed on
analytic walls (`shapestudy --device D --particles N`) and on mesh walls (`shapestudy --case
deviceN_mesh.toml`), alternating, one process at a time, and prints per device the AOR (apex centre
and apex top) mean +- sd over the seeds, the mesh-minus-analytic difference with its Welch 95 %
interval, and the wall time per trial.

  scripts/mesh_walls_check.py --particles 500 --seeds 5 --work runs/mesh500
"""
import argparse
import os
import subprocess
import sys
import time

import h5py

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
from sensitivity import stats, welch  # noqa: E402  (n, mean, sd, se; difference b - a, se, half-width)


def aor(path):
    with h5py.File(path, "r") as h:
        a = h["measure/aor"].attrs
        return float(a["theta_deg"]), float(a["theta_top_deg"])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles", type=int, default=500)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--devices", default="II,I")
    ap.add_argument("--shape", default="clump")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="an override for both runs of every seed (repeatable), e.g. shape.levelset.node_count=500")
    ap.add_argument("--work", default="runs/mesh-check")
    ap.add_argument("--shapestudy", default=os.path.join(ROOT, "build", "release", "apps", "shapestudy"))
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    rows = []
    for dev in a.devices.split(","):
        num = "1" if dev == "I" else "2"
        subprocess.run([sys.executable, os.path.join(HERE, "device_meshes.py"), "--device", dev,
                        "--particles", str(a.particles), "--out", a.work], check=True, capture_output=True)
        res = {"analytic": [], "mesh": []}
        wall = {"analytic": [], "mesh": []}
        for seed in range(1, a.seeds + 1):
            for kind in ("analytic", "mesh"):
                out = os.path.join(a.work, f"d{num}-{kind}-{a.shape}-s{seed}.h5")
                if kind == "analytic":
                    cmd = [a.shapestudy, "--device", dev, "--particles", str(a.particles)]
                else:
                    cmd = [a.shapestudy, "--case", os.path.join(a.work, f"device{num}_mesh.toml")]
                cmd += ["--shape", a.shape, "--seed", str(seed), "--threads", "1", "--quiet", "--out", out]
                for kv in a.set:
                    cmd += ["--set", kv]
                t0 = time.time()
                if not os.path.exists(out):
                    r = subprocess.run(cmd, capture_output=True, text=True)
                    if r.returncode != 0:
                        sys.exit(f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stdout}{r.stderr}")
                    wall[kind].append(time.time() - t0)
                res[kind].append(aor(out))
                print(f"Device {dev} seed {seed} {kind:8s}: {res[kind][-1][0]:.2f} deg "
                      f"(top {res[kind][-1][1]:.2f})", flush=True)
        rows.append((dev, res, wall))
    print(f"\n| device | walls | AOR, apex centre (deg) | AOR, apex top (deg) | wall time per trial |")
    print("|---|---|---|---|---|")
    for dev, res, wall in rows:
        for kind in ("analytic", "mesh"):
            c = stats([r[0] for r in res[kind]])[1:3]
            t = stats([r[1] for r in res[kind]])[1:3]
            w = f"{sum(wall[kind]) / len(wall[kind]):.1f} s" if wall[kind] else "(reused)"
            print(f"| {dev} | {kind} | {c[0]:.2f} +- {c[1]:.2f} | {t[0]:.2f} +- {t[1]:.2f} | {w} |")
    print()
    for dev, res, wall in rows:
        for i, name in ((0, "apex centre"), (1, "apex top")):
            d, se, half = welch(stats([r[i] for r in res["analytic"]]), stats([r[i] for r in res["mesh"]]))
            print(f"Device {dev}, {name}: mesh - analytic = {d:+.2f} +- {se:.2f} deg (se), "
                  f"Welch 95 % [{d - half:+.2f}, {d + half:+.2f}]")


if __name__ == "__main__":
    main()
