#!/usr/bin/python3
"""How much of a trial's work is spent on bodies at rest: from the frames of a result file
(`--set output.frame_interval=...`), the share of the live body-seconds in which a body's fastest
point moves slower than a given speed, per stage and over the whole trial. It bounds what putting
resting bodies to sleep (deactivation) could save: a body that never falls below the speed could
never sleep (issue 12, item 3).

  scripts/rest_fraction.py RESULT.h5 [--speeds 1e-3,5e-4,1e-4]

A body's fastest point moves at |v| + |w| L, L the reference particle's lever arm (data/tc105.toml:
the largest distance from its centroid to the surface of one of its spheres). The body-seconds are
the trapezoid rule over the frames; the first frame is left out when it is the start (t = 0, where
every body is placed at rest by construction, which no step has computed).
"""
import argparse
import sys
import tomllib
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def fail(msg):
    print(f"rest_fraction.py: error: {msg}", file=sys.stderr)
    sys.exit(2)


def lever_arm():
    p = tomllib.loads((ROOT / "data" / "tc105.toml").read_text())["particle"]
    c = np.array(p["sphere_centres"], dtype=float)
    return float(np.max(np.linalg.norm(c - c.mean(axis=0), axis=1)) + p["sphere_radius"])


def frames(path):
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        fail(f"{path}: {e}")
    if "frames" not in f or len(f["frames"]) < 2:
        fail(f"{path}: fewer than two frames: run the trial with --set output.frame_interval=T")
    out = []
    for k in sorted(f["frames"].keys()):
        g = f["frames"][k]
        b = g["bodies"]
        alive = b["alive"][:].astype(bool)
        out.append((float(g.attrs["time"]), int(g.attrs["stage"]), alive, b["velocity"][:],
                    b["angular_velocity"][:]))
    raw = f["profile"].attrs.get("stages", "") if "profile" in f else ""
    stages = (raw.decode() if isinstance(raw, bytes) else str(raw)).split("\n") if raw else []
    return out, stages


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("result")
    ap.add_argument("--speeds", default="1e-3,5e-4,1e-4", help="m/s, comma-separated")
    a = ap.parse_args()
    try:
        speeds = [float(s) for s in a.speeds.split(",")]
    except ValueError:
        fail(f"--speeds {a.speeds!r}: give numbers in m/s, e.g. 1e-3,1e-4")
    if not speeds or any(not (s > 0) for s in speeds):
        fail(f"--speeds {a.speeds!r}: every speed must be > 0")
    fr, names = frames(a.result)
    if fr[0][0] == 0.0:
        fr = fr[1:]
    if len(fr) < 2:
        fail(f"{a.result}: fewer than two frames after the start: write frames more often "
             "(output.frame_interval)")
    L = lever_arm()
    # Per frame: live bodies and the live bodies slower than each speed.
    counts = []
    for t, stage, alive, v, w in fr:
        sp = (np.linalg.norm(v, axis=1) + np.linalg.norm(w, axis=1) * L)[alive]
        counts.append((t, stage, alive.sum(), [int(np.sum(sp < s)) for s in speeds]))
    total, slow = {}, {}
    for (t0, s0, n0, c0), (t1, _, n1, c1) in zip(counts, counts[1:]):
        dt = t1 - t0
        for key in (s0, "all"):
            total[key] = total.get(key, 0.0) + dt * (n0 + n1) / 2
            acc = slow.setdefault(key, [0.0] * len(speeds))
            for i in range(len(speeds)):
                acc[i] += dt * (c0[i] + c1[i]) / 2
    print(f"{a.result}: {len(fr)} frames from t = {fr[0][0]:g} s; lever arm {L * 1e3:.3f} mm")
    head = " | ".join(f"slower than {s:g} m/s" for s in speeds)
    print(f"| stage | live body-seconds | {head} |")
    print("|---|---|" + "---|" * len(speeds))
    for key in sorted((k for k in total if k != "all")) + ["all"]:
        name = names[key] if isinstance(key, int) and key < len(names) else str(key)
        cells = " | ".join(f"{x / total[key]:.3f}" if total[key] > 0 else "-" for x in slow[key])
        print(f"| {name} | {total[key]:.2f} | {cells} |")


if __name__ == "__main__":
    main()
