#!/usr/bin/python3
"""Kills shapestudy runs at random moments (SIGKILL, checkpoints being written included) and
checks that running the same command again resumes them: every trial ends bit for bit where the
uninterrupted run ends, finished trials are kept, and no temporary file is left behind.

  scripts/fault_injection.py [--app build/release/apps/shapestudy] [--kills 50] [--particles 60]
                             [--trials 3] [--seed 1] [--workdir DIR]

Prints one line per kill and a summary; exit status 1 when any check failed. A run of several
trials writes its finished trials to OUT.parts/ and its checkpoint to OUT.ckpt (here every
0.05 s of wall time, so kills land during writes too).
"""
import argparse
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np


def trial_data(path):
    """(seed, status, final positions bytes, AOR) per trial of a result file."""
    out = []
    with h5py.File(path, "r") as f:
        groups = [f["trials"][k] for k in sorted(f["trials"])] if "trials" in f else [f]
        for g in groups:
            run = g["run"]
            aor = float(g["measure/aor"].attrs["theta_deg"]) if "measure/aor" in g else None
            out.append((int(run.attrs["seed"]), str(run.attrs["status"]),
                        g["bodies/final/position"][:].tobytes(), aor))
    return out


def leftovers(d: Path):
    return sorted(str(p.relative_to(d)) for p in d.rglob("*") if p.name.endswith(".tmp"))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--app", default="build/release/apps/shapestudy")
    ap.add_argument("--kills", type=int, default=50)
    ap.add_argument("--particles", type=int, default=60)
    ap.add_argument("--trials", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rng", type=int, default=2026, help="seed of the kill times")
    ap.add_argument("--workdir", default=None)
    a = ap.parse_args()
    app = str(Path(a.app).resolve())
    rnd = random.Random(a.rng)
    work = Path(a.workdir or tempfile.mkdtemp(prefix="ss_faults_"))
    work.mkdir(parents=True, exist_ok=True)
    base = [app, "--particles", str(a.particles), "--trials", str(a.trials), "--seed", str(a.seed),
            "--quiet", "--set", "output.checkpoint_interval=0.05"]

    ref = work / "reference.h5"
    t0 = time.monotonic()
    subprocess.run(base + ["--out", str(ref)], check=True, capture_output=True)
    t_ref = time.monotonic() - t0
    reference = trial_data(ref)
    print(f"reference: {len(reference)} trials in {t_ref:.1f} s; AOR "
          + ", ".join(f"{x[3]:.4f}" if x[3] is not None else "none" for x in reference), flush=True)

    failures = 0
    during_write = 0
    for k in range(a.kills):
        d = work / f"k{k:03d}"
        shutil.rmtree(d, ignore_errors=True)
        d.mkdir()
        out = d / "r.h5"
        cmd = base + ["--out", str(out), "--checkpoint", str(d / "r.ckpt")]
        # Kill at a random moment of the run, then run the same command again (killed again,
        # sometimes) until it completes.
        kills_here = 0
        for attempt in range(6):
            p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            if attempt < 2:
                time.sleep(rnd.uniform(0.05, max(0.1, 0.9 * t_ref)))
                if p.poll() is None:
                    os.kill(p.pid, signal.SIGKILL)
                    p.wait()
                    kills_here += 1
                    if leftovers(d):
                        during_write += 1
                    continue
            _, err = p.communicate()
            if p.returncode == 0:
                break
            print(f"kill {k}: rerun exited {p.returncode}: {err.decode()[-400:]}")
            failures += 1
            break
        ok = out.exists()
        problems = []
        if ok:
            got = trial_data(out)
            if [g[0] for g in got] != [r[0] for r in reference]:
                problems.append(f"seeds {[g[0] for g in got]} != {[r[0] for r in reference]}")
            for g, r in zip(got, reference):
                if g[2] != r[2] or g[3] != r[3] or g[1] != r[1]:
                    problems.append(f"seed {g[0]}: result differs from the uninterrupted run")
        else:
            problems.append("no result file")
        left = leftovers(d) + [str(p.relative_to(d)) for p in d.iterdir() if p.name.endswith(".parts")]
        if (d / "r.ckpt").exists():
            left.append("r.ckpt")
        if left:
            problems.append(f"left behind: {left}")
        failures += bool(problems)
        print(f"kill {k:2d}: {kills_here} kill(s), {'ok' if not problems else '; '.join(problems)}", flush=True)
        if not problems:
            shutil.rmtree(d, ignore_errors=True)
    print(f"summary: {a.kills} runs killed at random moments, {during_write} kills left a write "
          f"half done (a .tmp file), {failures} failed checks")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
