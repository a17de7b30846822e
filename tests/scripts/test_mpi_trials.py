#!/usr/bin/python3
"""Trials spread over MPI ranks give the same results as the same trials in one process, merged
into one file in trial order. Usage: test_mpi_trials.py SHAPESTUDY MPIRUN"""
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import h5py

app, mpirun = sys.argv[1], sys.argv[2]
env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
common = ["--particles", "60", "--trials", "3", "--seed", "11", "--threads", "1", "--quiet"]


def run(cmd):
    r = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if r.returncode != 0:
        print(r.stdout, r.stderr)
        sys.exit(f"failed: {' '.join(cmd)}")


def results(path):
    with h5py.File(path, "r") as f:
        t = f["trials"]
        return [(int(t[k]["run"].attrs["seed"]), float(t[k]["measure/aor"].attrs["theta_deg"]),
                 t[k]["bodies/final/position"][:].tobytes()) for k in sorted(t)], dict(t.attrs)


with tempfile.TemporaryDirectory() as d:
    serial, par = Path(d) / "serial.h5", Path(d) / "mpi.h5"
    run([app, *common, "--out", str(serial)])
    run([mpirun, "--oversubscribe", "--bind-to", "none", "-np", "2", app, *common, "--out", str(par)])
    a, _ = results(serial)
    b, attrs = results(par)
    assert [x[0] for x in b] == [11, 12, 13], b
    assert attrs.get("mpi_ranks") == 2, attrs
    for x, y in zip(a, b):
        assert x[1] == y[1], f"seed {x[0]}: AOR {x[1]} (one process) != {y[1]} (MPI)"
        assert x[2] == y[2], f"seed {x[0]}: final positions differ"
    assert not any(Path(d).glob("mpi.h5.rank*")), "rank files left behind"
print("1 passed, 0 failed")
