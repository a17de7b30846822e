#!/usr/bin/python3
"""Times two (or more) commands as whole processes, alternating A B A B ..., optionally with one
busy process beside them, and prints each wall time, the medians and the median of the pairwise
ratios. A ratio is only meaningful when both sides ran in the same script, interleaved: this
machine's speed drifts.

  bench/ab.py [--rounds N] [--load] [--label A --label B] -- 'CMD A' 'CMD B' [...]

--load: a spin loop at normal priority runs beside every timed command (one busy core).
Prints one line per run and a summary; exit status 1 if a command failed.
"""
import argparse
import os
import shlex
import signal
import statistics
import subprocess
import sys
import time


def busy_start():
    pid = os.fork()
    if pid == 0:
        x = 0
        while True:
            x += 1
    time.sleep(0.2)
    return pid


def busy_stop(pid):
    os.kill(pid, signal.SIGKILL)
    os.waitpid(pid, 0)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--load", action="store_true", help="one busy core beside every run")
    ap.add_argument("--label", action="append", default=[])
    ap.add_argument("commands", nargs="+")
    a = ap.parse_args()
    labels = a.label + [f"cmd{i}" for i in range(len(a.label), len(a.commands))]
    times = {l: [] for l in labels}
    failed = False
    with open(os.devnull, "wb") as null:
        for r in range(a.rounds):
            for label, cmd in zip(labels, a.commands):
                pid = busy_start() if a.load else None
                t0 = time.monotonic()
                rc = subprocess.call(shlex.split(cmd), stdout=null, stderr=null)
                dt = time.monotonic() - t0
                if pid:
                    busy_stop(pid)
                times[label].append(dt)
                failed = failed or rc != 0
                print(f"round {r + 1} {label}: {dt:.2f} s (exit {rc}){' [one busy core beside]' if a.load else ''}",
                      flush=True)
    print("summary" + (" (one busy core beside every run)" if a.load else " (idle)"))
    for l in labels:
        print(f"  {l}: median {statistics.median(times[l]):.2f} s, min {min(times[l]):.2f}, max {max(times[l]):.2f}")
    base = labels[0]
    for l in labels[1:]:
        ratios = [x / y for x, y in zip(times[l], times[base])]
        print(f"  {l} / {base}: median ratio {statistics.median(ratios):.3f} (pairs: "
              + ", ".join(f"{x:.3f}" for x in ratios) + ")")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
