#!/usr/bin/python3
"""Cost per body-step of several representations in their own settled Device II pile, timed
alternately in one script (clump, hull, potential, clump, ...), one thread, and the median ratio to
the clump. Each shape's pile is settled once and stored (ss_bench_run --state).

  bench/shape_cost.py [--bench build/release/bench/ss_bench_run] [--particles 500] [--steps 1000]
                      [--rounds 3] [--shapes clump,hull,potential] [--dir /tmp]
                      [--variant LABEL=SHAPE[,KEY=VALUE...]]...

A --variant is a representation with case settings of its own (ss_bench_run --set), timed in the
same rotation after the --shapes, e.g. the level set at d/20 with 500 nodes:
  --variant "ls20=levelset,shape.levelset.voxel_fraction=0.05,shape.levelset.node_count=500"
The first of the --shapes is the reference of the ratios.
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
    a = ap.parse_args()
    runs = {s: (s, []) for s in a.shapes.split(",")}
    for v in a.variant:
        label, sep, spec = v.partition("=")
        if not sep or not label or label in runs:
            ap.error(f"--variant {v!r}: give LABEL=SHAPE[,KEY=VALUE...] with a label of its own")
        shape, *sets = spec.split(",")
        runs[label] = (shape, sets)
    shapes = list(runs)
    ms = {s: [] for s in shapes}
    for r in range(a.rounds):
        for s in shapes:
            shape, sets = runs[s]
            state = f"{a.dir}/shape_cost_{s}_{a.particles}.ckpt"
            cmd = [a.bench, "--device", "II", "--particles", str(a.particles), "--shape", shape,
                   "--threads", "1", "--steps", str(a.steps), "--state", state]
            for kv in sets:
                cmd += ["--set", kv]
            out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
            m = re.search(r"([0-9.]+) ms/step", out)
            ms[s].append(float(m.group(1)))
            print(f"round {r + 1} {s}: {ms[s][-1]:.3f} ms/step", flush=True)
    base = shapes[0]
    for s in shapes:
        ratios = [x / y for x, y in zip(ms[s], ms[base])]
        print(f"{s}: median {statistics.median(ms[s]):.3f} ms/step, {s} / {base} = "
              f"{statistics.median(ratios):.2f} (per round {', '.join(f'{x:.2f}' for x in ratios)})")


if __name__ == "__main__":
    main()
