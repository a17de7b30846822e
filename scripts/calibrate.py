#!/usr/bin/python3
"""Calibrate the rolling friction of the sphere model on one device, then test it on the other.

Group 14 of the TC105 round robin replaced the tetrahedral particle by one sphere with rolling
resistance. This script asks whether a rolling coefficient calibrated on one device predicts the
other:

1. target: the AOR of the clump model on the calibration device (run here, or --target-aor, or
   the mean of --target-file results);
2. find mu_r for which the sphere model gives that AOR (bracketing secant / bisection on the mean
   AOR of --trials seeds);
3. run both models on the other device with that mu_r and report the difference, beside the
   experiment (data/tc105.toml).

Every run is an ordinary `shapestudy` run whose result file stays in --out, so
scripts/compare.py can plot them. Example (reduced size, a few minutes per point on 2 cores):

    /usr/bin/python3 scripts/calibrate.py --device I --particles 500 --trials 3
"""
import argparse
import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def fail(msg):
    print(f"calibrate.py: error: {msg}", file=sys.stderr)
    sys.exit(2)


def read_thetas(path):
    """AOR (reference points) and AOR (body centres) of every trial of a result file."""
    out = []
    with h5py.File(path, "r") as f:
        roots = [f] if "run" in f else [f["trials"][k] for k in sorted(f["trials"])]
        for g in roots:
            if "measure/aor" not in g:
                print(f"calibrate.py: warning: {path}: a trial has no AOR", file=sys.stderr)
                continue
            a = g["measure/aor"].attrs
            out.append((float(a["theta_deg"]), float(a["theta_body_deg"])))
    if not out:
        fail(f"{path}: no trial with an AOR")
    return out


class Runner:
    def __init__(self, args):
        self.args = args
        self.out = Path(args.out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.log = []

    def run(self, device, shape, mu_r=None, label=None):
        a = self.args
        name = f"device{device}-{shape}" + ("" if mu_r is None else f"-mur{mu_r:.4f}")
        path = self.out / f"{name}.h5"
        cmd = [a.app, "--device", device, "--shape", shape, "--trials", str(a.trials),
               "--seed", str(a.seed), "--quiet", "--out", str(path),
               "--set", f'run.label="{label or name}"']
        if a.particles:
            cmd += ["--particles", str(a.particles)]
        if a.threads:
            cmd += ["--threads", str(a.threads)]
        if mu_r is not None:
            cmd += ["--set", f'contact.rolling="{a.model}"',
                    "--set", f"contact.particle_particle.rolling_friction={mu_r}",
                    "--set", f"contact.particle_wall.rolling_friction={a.wall_mu_r if a.wall_mu_r is not None else mu_r}"]
        for s in a.set or []:
            cmd += ["--set", s]
        if not (path.exists() and a.reuse):
            print("+ " + " ".join(cmd), flush=True)
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                fail(f"shapestudy failed ({r.returncode}):\n{r.stdout}{r.stderr}")
        th = read_thetas(path)
        mean = float(np.mean([t[0] for t in th]))
        sd = float(np.std([t[0] for t in th], ddof=1)) if len(th) > 1 else float("nan")
        body = float(np.mean([t[1] for t in th]))
        rec = dict(device=device, shape=shape, mu_r=mu_r, file=str(path), n=len(th), mean=mean,
                   sd=sd, mean_body=body)
        self.log.append(rec)
        print(f"  device {device} {shape}" + ("" if mu_r is None else f" mu_r={mu_r:.4f}") +
              f": AOR {mean:.2f} deg (sd {sd:.2f}, n {len(th)}; body centres {body:.2f})", flush=True)
        return mean


def calibrate(runner, device, target, lo, hi, iters, tol):
    f_lo = runner.run(device, "sphere", lo) - target
    f_hi = runner.run(device, "sphere", hi) - target
    if f_lo > 0 or f_hi < 0:
        print(f"  target {target:.2f} deg is not bracketed by mu_r in [{lo}, {hi}] "
              f"(AOR - target: {f_lo:+.2f}, {f_hi:+.2f})", flush=True)
        return (lo if abs(f_lo) < abs(f_hi) else hi), False
    best = (lo, f_lo) if abs(f_lo) < abs(f_hi) else (hi, f_hi)
    side = 0  # which end was kept last time (-1 lo, +1 hi): the Illinois rule halves a stale end
    for _ in range(iters):
        mid = lo - f_lo * (hi - lo) / (f_hi - f_lo)  # regula falsi inside the bracket
        if not (lo + 0.05 * (hi - lo) < mid < hi - 0.05 * (hi - lo)):
            mid = 0.5 * (lo + hi)
        mid = round(mid, 4)
        f_mid = runner.run(device, "sphere", mid) - target
        if abs(f_mid) < abs(best[1]):
            best = (mid, f_mid)
        if abs(f_mid) <= tol:
            break
        if f_mid < 0:
            lo, f_lo = mid, f_mid
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi = mid, f_mid
            if side == +1:
                f_lo *= 0.5
            side = +1
    return best[0], True


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--device", choices=["I", "II"], default="I", help="calibration device")
    p.add_argument("--target", choices=["clump"], default="clump", help="model whose AOR is the target")
    p.add_argument("--target-aor", type=float, help="target AOR in degrees (skips the target runs)")
    p.add_argument("--target-file", help="result file whose mean AOR is the target")
    p.add_argument("--particles", type=int, default=0, help="particles per run (0: full size)")
    p.add_argument("--trials", type=int, default=3, help="seeds per point")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--model", choices=["epsd", "constant_torque"], default="epsd")
    p.add_argument("--lo", type=float, default=0.0, help="lower end of the mu_r bracket")
    p.add_argument("--hi", type=float, default=0.5, help="upper end of the mu_r bracket")
    p.add_argument("--wall-mu-r", type=float, default=None, help="rolling friction at walls (default: same as particles)")
    p.add_argument("--iters", type=int, default=5)
    p.add_argument("--tol", type=float, default=0.5, help="stop when |AOR - target| <= tol degrees")
    p.add_argument("--threads", type=int, default=0)
    p.add_argument("--set", action="append", help="extra --set for every run")
    p.add_argument("--reuse", action="store_true", help="reuse result files already in --out")
    p.add_argument("--calibrate-only", action="store_true",
                   help="stop after the calibration (the other device is run elsewhere, e.g. a sweep)")
    p.add_argument("--out", default="runs/calibrate")
    p.add_argument("--app", default=str(ROOT / "build" / "release" / "apps" / "shapestudy"))
    a = p.parse_args()
    if not Path(a.app).exists():
        fail(f"{a.app} not found: build first (cmake --build --preset release)")
    if not 0 <= a.lo < a.hi:
        fail("need 0 <= --lo < --hi")
    tc105 = tomllib.loads((ROOT / "data" / "tc105.toml").read_text())
    exp = tc105["experiment"]
    other = "II" if a.device == "I" else "I"

    r = Runner(a)
    if a.target_aor is not None:
        target = a.target_aor
    elif a.target_file:
        target = float(np.mean([t[0] for t in read_thetas(a.target_file)]))
    else:
        target = r.run(a.device, a.target)
    print(f"target: AOR {target:.2f} deg on device {a.device}", flush=True)
    mu, bracketed = calibrate(r, a.device, target, a.lo, a.hi, a.iters, a.tol)
    print(f"calibrated mu_r = {mu:.4f} on device {a.device}" + ("" if bracketed else " (not bracketed)"), flush=True)
    summary = dict(calibration_device=a.device, target_model=a.target, target_aor=target, mu_r=mu,
                   bracketed=bracketed, model=a.model, particles=a.particles or "full",
                   trials=a.trials, runs=r.log)
    if a.calibrate_only:
        (r.out / "calibration.json").write_text(json.dumps(summary, indent=2))
        print(f"summary: {r.out / 'calibration.json'}")
        return
    sphere_other = r.run(other, "sphere", mu)
    clump_other = r.run(other, a.target)
    summary = dict(calibration_device=a.device, validation_device=other, target_model=a.target,
                   target_aor=target, mu_r=mu, bracketed=bracketed, model=a.model,
                   particles=a.particles or "full", trials=a.trials,
                   sphere_on_validation=sphere_other, clump_on_validation=clump_other,
                   difference_on_validation=sphere_other - clump_other,
                   experiment={"I": exp["device_I_mean_deg"], "II": exp["device_II_mean_deg"]},
                   runs=r.log)
    (r.out / "calibration.json").write_text(json.dumps(summary, indent=2))
    print(f"\ndevice {other}: sphere (mu_r = {mu:.4f}) {sphere_other:.2f} deg, clump {clump_other:.2f} deg, "
          f"difference {sphere_other - clump_other:+.2f} deg; experiment {exp[f'device_{other}_mean_deg']} deg")
    print(f"summary: {r.out / 'calibration.json'}")


if __name__ == "__main__":
    main()
