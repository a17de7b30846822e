#!/usr/bin/python3
"""Cost per body-step of several representations in their own settled Device II pile, timed
alternately in one script (clump, hull, potential, clump, ...), one thread, and the median ratio to
the clump. Each shape's pile is settled once and stored (ss_bench_run --state).

  bench/shape_cost.py [--bench build/release/bench/ss_bench_run] [--particles 500] [--steps 1000]
                      [--rounds 3] [--shapes clump,hull,potential] [--dir /tmp]
                      [--variant LABEL=SHAPE[,KEY=VALUE...]]... [--against OTHER_BENCH] [--cpu]

A --variant is a representation with case settings of its own (ss_bench_run --set), timed in the
same rotation after the --shapes, e.g. the level set at d/20 with 500 nodes:
  --variant "ls20=levelset,shape.levelset.voxel_fraction=0.05,shape.levelset.node_count=500"
The first of the --shapes is the reference of the ratios.

--against OTHER_BENCH: another build's ss_bench_run (e.g. the commit before a change) runs every
shape too, in the same rotation (this build, the other, next shape, ...), each build on a pile it
settled and stored itself (..._other.ckpt; the same pile where the two builds give the same
bits); printed are both builds' ratios to the reference shape and, per shape, this build's time
over the other's (a change that makes no difference gives 1 to within the noise).

--cpu: compare the CPU time the process used per step (ss_bench_run prints it in brackets)
instead of the wall time: on a machine where other work runs, a one-thread timing's CPU time
moves much less with that work than its wall time does.
"""
import argparse
import re
import statistics
import subprocess


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bench", default="build/release/bench/ss_bench_run")
    ap.add_argument("--particles", type=int, default=500)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--shapes", default="clump,hull,potential")
    ap.add_argument("--dir", default="/tmp")
    ap.add_argument("--variant", action="append", default=[], help="LABEL=SHAPE[,KEY=VALUE...]")
    ap.add_argument("--against", help="another build's ss_bench_run, timed in the same rotation")
    ap.add_argument("--cpu", action="store_true", help="CPU ms per step instead of wall ms per step")
    a = ap.parse_args()
    runs = {s: (s, []) for s in a.shapes.split(",")}
    for v in a.variant:
        label, sep, spec = v.partition("=")
        if not sep or not label or label in runs:
            ap.error(f"--variant {v!r}: give LABEL=SHAPE[,KEY=VALUE...] with a label of its own")
        shape, *sets = spec.split(",")
        runs[label] = (shape, sets)
    shapes = list(runs)
    builds = [("", a.bench)] + ([("other ", a.against)] if a.against else [])
    ms = {(b, s): [] for b, _ in builds for s in shapes}
    for r in range(a.rounds):
        for s in shapes:
            for b, exe in builds:
                shape, sets = runs[s]
                # Each build settles and keeps its own pile: a checkpoint holds the kernels' state,
                # whose layout may differ between builds (a build refuses another's).
                tag = "_other" if b else ""
                state = f"{a.dir}/shape_cost_{s}_{a.particles}{tag}.ckpt"
                cmd = [exe, "--device", "II", "--particles", str(a.particles), "--shape", shape,
                       "--threads", "1", "--steps", str(a.steps), "--state", state]
                for kv in sets:
                    cmd += ["--set", kv]
                out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
                m = re.search(r"\(([0-9.]+) ms CPU\)" if a.cpu else r"([0-9.]+) ms/step", out)
                ms[(b, s)].append(float(m.group(1)))
                print(f"round {r + 1} {b}{s}: {ms[(b, s)][-1]:.3f} ms/step", flush=True)
    base = shapes[0]
    for b, exe in builds:
        for s in shapes:
            ratios = [x / y for x, y in zip(ms[(b, s)], ms[(b, base)])]
            print(f"{b}{s}: median {statistics.median(ms[(b, s)]):.3f} ms/step, {s} / {base} = "
                  f"{statistics.median(ratios):.2f} (per round {', '.join(f'{x:.2f}' for x in ratios)})")
    if a.against:
        for s in shapes:
            ratios = [x / y for x, y in zip(ms[("", s)], ms[("other ", s)])]
            print(f"{s}: this build / the other = {statistics.median(ratios):.3f} "
                  f"(per round {', '.join(f'{x:.3f}' for x in ratios)})")


if __name__ == "__main__":
    main()
