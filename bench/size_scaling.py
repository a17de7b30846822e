#!/usr/bin/python3
"""Cost against size: runs ss_bench_size for lattices of 1e3 to 1e6 clumps (one process per size
and thread count), prints a table, fits the log-log slope of the time per step and of the rebuild
against the number of bodies, and draws both with the memory per sphere element.

  bench/size_scaling.py [--app build/release/bench/ss_bench_size] [--n 10,22,46,100]
                        [--threads 1,2] [--png size_scaling.png] [--order row|morton]

Each size runs max(10, 2e6 / bodies) steps. The slope is the least-squares fit of
log(ms per step) on log(bodies) over all sizes (1.00: the cost per body does not grow).
"""
import argparse
import math
import subprocess
import sys


def run(app, n, threads, order="row"):
    bodies = n ** 3
    steps = max(10, int(2e6 / bodies))
    out = subprocess.run([app, "--n", str(n), "--steps", str(steps), "--threads", str(threads), "--order", order],
                         capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"size_scaling.py: {app} --n {n} failed: {out.stderr.strip()}")
    return {k: float(v) for k, v in (kv.split("=") for kv in out.stdout.split())}


def slope(xs, ys):
    lx, ly = [math.log(x) for x in xs], [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    sxx = sum((a - mx) ** 2 for a in lx)
    b = sum((a - mx) * (c - my) for a, c in zip(lx, ly)) / sxx
    res = [c - my - b * (a - mx) for a, c in zip(lx, ly)]
    se = math.sqrt(sum(r * r for r in res) / max(1, len(lx) - 2) / sxx) if len(lx) > 2 else float("nan")
    return b, se


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--app", default="build/release/bench/ss_bench_size")
    ap.add_argument("--n", default="10,22,46,100", help="lattice edges: n^3 clumps each")
    ap.add_argument("--threads", default="1")
    ap.add_argument("--png")
    ap.add_argument("--order", default="row", choices=["row", "morton"],
                    help="body numbering of the lattice: row by row, or along the Z-order curve")
    a = ap.parse_args()
    ns = [int(x) for x in a.n.split(",")]
    results = {}
    print("| threads | bodies | spheres | touching | ms/step | body-steps/s | sphere-steps/s | rebuild (ms) | bytes/sphere "
          "| contact pass, ns/body | body pass, ns/body |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for t in (int(x) for x in a.threads.split(",")):
        rows = []
        for n in ns:
            r = run(a.app, n, t, a.order)
            rows.append(r)
            print(f"| {t} | {r['bodies']:.0f} | {r['spheres']:.0f} | {r['touching']:.0f} | {r['ms_per_step']:.4g} | "
                  f"{r['body_steps_per_s']:.3g} | {r['sphere_steps_per_s']:.3g} | {r['rebuild_ms']:.4g} | "
                  f"{r['bytes_per_sphere']:.0f} | {1e6 * r['contacts_ms'] / r['bodies']:.0f} | "
                  f"{1e6 * r['bodies_ms'] / r['bodies']:.0f} |", flush=True)
        results[t] = rows
    for t, rows in results.items():
        b, se = slope([r["bodies"] for r in rows], [r["ms_per_step"] for r in rows])
        br, ser = slope([r["bodies"] for r in rows], [r["rebuild_ms"] for r in rows])
        print(f"threads {t}: slope of the step {b:.3f} +- {se:.3f}, of the rebuild {br:.3f} +- {ser:.3f}; "
              f"memory {min(r['bytes_per_sphere'] for r in rows):.0f} to {max(r['bytes_per_sphere'] for r in rows):.0f} "
              "bytes per sphere element")
    if a.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, (ax, am) = plt.subplots(1, 2, figsize=(10, 4))
        for t, rows in results.items():
            x = [r["bodies"] for r in rows]
            for key, mark, name in (("ms_per_step", "o-", "step"), ("rebuild_ms", "s--", "rebuild")):
                y = [r[key] for r in rows]
                b, _ = slope(x, y)
                ax.loglog(x, y, mark, label=f"{name}, {t} thread(s): slope {b:.3f}")
            am.semilogx(x, [r["bytes_per_sphere"] for r in rows], "o-", label=f"{t} thread(s)")
        ax.set_xlabel("clumps (4 spheres each)")
        ax.set_ylabel("wall time (ms)")
        ax.set_title("Cost against size (TC105 clump lattice)")
        ax.legend(fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
        am.axhline(1024, color="r", lw=1, label="1 KB")
        am.set_ylim(0, 1200)
        am.set_xlabel("clumps")
        am.set_ylabel("resident memory per sphere element (bytes)")
        am.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(a.png, dpi=120)
        print(f"plot        {a.png}")


if __name__ == "__main__":
    main()
