#!/usr/bin/python3
"""The angle of repose against the particle count: how a reduced run reads against full size.

  scripts/size_effect.py SWEEP [SWEEP ...] [--reading centre|top] [--png FILE] [--csv FILE]

Each SWEEP is a merged sweep result or its folder of finished parts (OUT.parts/), as
scripts/sensitivity.py reads them (cases/sweeps/size_effect_d1.toml and _d2.toml). The trials are
grouped by device and by the number of particles generated (the run's n_generated), whatever the
variations are called. Per group: trials, mean, standard deviation, standard error, the difference
from the largest count of the same device with its Welch 95 % interval, and the mean wall time per
trial. The plot draws the mean and its 95 % interval of the mean against N (log scale), one panel
per device, with the experiment's mean and band and the round-robin DEM band from
data/tc105.toml.
"""
import argparse
import csv
import math
import sys
import tomllib
from pathlib import Path


HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from sensitivity import BENCHMARK, fmt, read_trials, stats, t_quantile, welch  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweeps", nargs="+")
    ap.add_argument("--reading", choices=["centre", "top"], default="centre")
    ap.add_argument("--png")
    ap.add_argument("--csv")
    a = ap.parse_args()
    key = "theta" if a.reading == "centre" else "theta_top"

    groups = {}  # (device, n) -> trials
    for s in a.sweeps:
        trials, _ = read_trials(s)
        for t in trials:
            groups.setdefault((t["device"], t["particles"]), []).append(t)
    if not groups:
        sys.exit("size_effect.py: no trials")

    rows = []
    for dev in sorted({d for d, _ in groups}):
        ns = sorted(n for d, n in groups if d == dev)
        ok = {n: [t for t in groups[(dev, n)] if t["status"] == "completed" and t[key] is not None] for n in ns}
        ref = stats([t[key] for t in ok[ns[-1]]])
        for n in ns:
            st = stats([t[key] for t in ok[n]])
            d, se, ci = welch(ref, st)
            wall = [t["wall_time_s"] for t in ok[n]]
            rows.append({"device": dev, "particles": n, "trials": len(groups[(dev, n)]), "completed": st[0],
                         "mean": st[1], "sd": st[2], "se": st[3], "minus_largest": d, "se_diff": se,
                         "ci95_diff": ci, "wall_s": sum(wall) / len(wall) if wall else float("nan"),
                         "seeds": [t["seed"] for t in ok[n]], "values": [t[key] for t in ok[n]]})

    print(f"AOR against the particle count (apex sphere {a.reading}); differences from each device's largest count")
    print("| device | particles | trials | AOR mean +- sd (se) | minus largest N | Welch 95 % | wall per trial (s) |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        lo, hi = r["minus_largest"] - r["ci95_diff"], r["minus_largest"] + r["ci95_diff"]
        diff = "baseline" if r["particles"] == max(q["particles"] for q in rows if q["device"] == r["device"]) \
            else f"{r['minus_largest']:+.2f} +- {fmt(r['se_diff'])}"
        ci = "" if diff == "baseline" or math.isnan(r["ci95_diff"]) else f"[{lo:+.2f}, {hi:+.2f}]"
        print(f"| {r['device']} | {r['particles']} | {r['completed']}/{r['trials']} | {fmt(r['mean'])} +- "
              f"{fmt(r['sd'])} ({fmt(r['se'])}) | {diff} | {ci} | {fmt(r['wall_s'], 0)} |")

    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["device", "particles", "trials", "completed", "mean_deg", "sd_deg", "se_deg",
                        "minus_largest_deg", "se_diff_deg", "ci95_diff_deg", "wall_s"])
            for r in rows:
                w.writerow([r["device"], r["particles"], r["trials"], r["completed"], r["mean"], r["sd"],
                            r["se"], r["minus_largest"], r["se_diff"], r["ci95_diff"], r["wall_s"]])

    if a.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import matplotlib.ticker
        facts = tomllib.loads(BENCHMARK.read_text())
        devs = sorted({r["device"] for r in rows})
        fig, axes = plt.subplots(1, len(devs), figsize=(5.2 * len(devs), 4.2), squeeze=False)
        for ax, dev in zip(axes[0], devs):
            rs = [r for r in rows if r["device"] == dev]
            for r in rs:
                ax.plot([r["particles"]] * len(r["values"]), r["values"], ".", color="0.6", ms=4)
            half = [t_quantile(0.975, r["completed"] - 1) * r["se"] if r["completed"] > 1 else float("nan") for r in rs]
            ax.errorbar([r["particles"] for r in rs], [r["mean"] for r in rs], yerr=half, fmt="o-",
                        color="tab:blue", capsize=3, label="clump: mean, 95 % interval of the mean")
            e = facts["experiment"]
            em, es = e[f"device_{dev}_mean_deg"], e[f"device_{dev}_sd_deg"]
            ax.axhspan(em - es, em + es, color="tab:green", alpha=0.15)
            ax.axhline(em, color="tab:green", lw=1.2, label=f"experiment {em} +- {es}")
            d = facts["round_robin_dem"]
            dm, ds = d[f"device_{dev}_mean_deg"], d[f"device_{dev}_sd_deg"]
            ax.axhspan(dm - ds, dm + ds, color="tab:orange", alpha=0.10)
            ax.axhline(dm, color="tab:orange", lw=1, ls="--", label=f"round-robin DEM {dm} +- {ds}")
            ax.set_xscale("log")
            ax.set_xticks([r["particles"] for r in rs], [str(r["particles"]) for r in rs])
            ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
            ax.set_xlabel("particles (device scaled by (N / N_full)^(1/3))")
            ax.set_ylabel(f"AOR, apex sphere {a.reading} (deg)")
            ax.set_title(f"Device {dev}")
            ax.legend(fontsize=7, loc="best")
        fig.tight_layout()
        fig.savefig(a.png, dpi=130)
        plt.close(fig)
        print(f"plot: {a.png}")


if __name__ == "__main__":
    main()
