#!/usr/bin/python3
"""The effect of each knob of a sweep on the angle of repose: a table and a tornado plot.

  scripts/sensitivity.py SWEEP [SWEEP ...] [--baseline NAME] [--reading centre|top] [--png FILE]
                         [--csv FILE] [--records FILE] [--only NAME ...]

SWEEP is a merged sweep result (`shapestudy sweep` writes it when every trial has run), the
folder of finished trials of a sweep still running or interrupted (OUT.parts/): then only the
trials done so far are counted, and the table says how many; or a records file (.csv) that
--records wrote: one line per trial (variation, seed, status, device, particles, both AOR readings
to full precision, wall time, code version, source file), small enough to keep with the study
(results/) when the result files are not kept. Several sweeps are read as one: a
knob swept in its own file is compared with the baseline of another (the variations keep their
names; trials of one name from several files are pooled). They must be of one device.
--only NAME (repeatable, as for `shapestudy sweep`) keeps only the trials of those variations, for
the table and the records alike: one records file per variation of a sweep that holds several.

Per variation: the trials that completed with an AOR, their mean, standard deviation and standard
error, and the difference from the baseline variation with its standard error
sqrt(se^2 + se_base^2) and the Welch 95 % interval. The baseline is --baseline, else the variation
whose name holds "default", else the first. --reading top uses the AOR to the top of the apex
sphere (theta_top_deg) instead of its centre (theta_deg); the table always gives both means.
The tornado plot draws each variation's mean against the baseline's (bars sorted by the size of
the effect, whiskers: one standard error and the 95 % interval), with the experiment's mean and
band from data/tc105.toml.
"""
import argparse
import csv
import math
import sys
import tomllib
from pathlib import Path

import h5py
import numpy as np

HERE = Path(__file__).resolve().parent
BENCHMARK = HERE.parent / "data" / "tc105.toml"


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def trial_record(g, variation):
    run = g["run"].attrs
    rec = {"variation": variation, "seed": int(run["seed"]), "status": text(run["status"]),
           "device": text(run["device"]), "wall_time_s": float(run.get("wall_time_s", float("nan"))),
           "particles": int(run["n_generated"]) if "n_generated" in run else None,
           "theta": None, "theta_top": None, "code_version": text(run.get("code_version", ""))}
    if "measure/aor" in g:
        a = g["measure/aor"].attrs
        rec["theta"] = float(a["theta_deg"])
        rec["theta_top"] = float(a["theta_top_deg"]) if "theta_top_deg" in a else None
    return rec


RECORD_FIELDS = ["variation", "seed", "status", "device", "particles", "theta_deg", "theta_top_deg",
                 "wall_time_s", "code_version", "source"]


class RecordsError(ValueError):
    """A records file that cannot be read: the message names the file (and line)."""


def parse_records(p):
    """Trials from a records file (--records): the fields of RECORD_FIELDS, one dict per line (the
    trials that did not complete too, with theta None). Raises RecordsError."""
    out = []
    try:
        with open(p, newline="") as f:
            r = csv.DictReader(f)
            missing = [k for k in RECORD_FIELDS if k not in (r.fieldnames or [])]
            if missing:
                raise RecordsError(f"{p}: not a records file (--records): no column {', '.join(missing)}")
            rows = list(r)
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise RecordsError(f"{p}: cannot read records: {e}") from None

    def num(v):
        return float(v) if v not in ("", None) else None

    for line, row in enumerate(rows, start=2):
        if None in row.values() or None in row:
            raise RecordsError(f"{p}, line {line}: {len(RECORD_FIELDS)} fields expected "
                               "(a line cut short or with extra fields)")
        try:
            out.append({"variation": row["variation"], "seed": int(row["seed"]), "status": row["status"],
                        "device": row["device"], "wall_time_s": float(row["wall_time_s"] or "nan"),
                        "particles": int(row["particles"]) if row["particles"] else None,
                        "theta": num(row["theta_deg"]), "theta_top": num(row["theta_top_deg"]),
                        "code_version": row["code_version"], "source": row["source"], "line": line})
        except ValueError as e:
            raise RecordsError(f"{p}, line {line}: {e}") from None
    return out


def read_records(p):
    """parse_records for this script: a bad file, or one without a trial, ends it with its message."""
    try:
        out = parse_records(p)
    except RecordsError as e:
        sys.exit(f"sensitivity.py: {e}")
    if not out:
        sys.exit(f"sensitivity.py: {p}: no trial")
    return out


def cell(v):
    """A records field: empty for None, repr for a float (every digit, read back exactly)."""
    return "" if v is None else repr(v) if isinstance(v, float) else v


def write_records(trials, path):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(RECORD_FIELDS)
        for t in trials:
            w.writerow([t["variation"], t["seed"], t["status"], t["device"], cell(t["particles"]),
                        cell(t["theta"]), cell(t["theta_top"]), cell(t["wall_time_s"]),
                        t.get("code_version", ""), t.get("source", "")])


def read_trials(path):
    """Every trial of a merged sweep file, of a folder of finished parts, or of a records file."""
    p = Path(path)
    out = []
    if p.suffix == ".csv" and p.is_file():
        out = read_records(p)
        return out, f"{len(out)} trials recorded in {p}"
    if p.is_dir():
        for f in sorted(p.glob("trial-*.h5")):
            with h5py.File(f, "r") as h:
                out.append(dict(trial_record(h, text(h["run"].attrs["label"])), source=f"{p.name}/{f.name}"))
        if not out:
            sys.exit(f"sensitivity.py: {p}: no finished trial (trial-*.h5) yet")
        return out, f"{len(out)} finished trials in {p}"
    with h5py.File(p, "r") as h:
        if "trials" not in h:
            sys.exit(f"sensitivity.py: {p}: not a merged sweep result (no /trials)")
        for k in sorted(h["trials"]):
            g = h["trials"][k]
            out.append(dict(trial_record(g, text(g.attrs["variation"])), source=f"{p.name}:/trials/{k}"))
    return out, f"{len(out)} trials in {p}"


def t_quantile(p, df):
    """Quantile of Student's t (two-sided use: p = 0.975) by bisection on its CDF, the CDF from
    Simpson's rule on the density (no SciPy on the stack)."""
    c = math.exp(math.lgamma((df + 1) / 2) - math.lgamma(df / 2)) / math.sqrt(df * math.pi)

    def cdf(x):
        n = 2000
        xs = np.linspace(0.0, x, n + 1)
        ys = c * (1 + xs * xs / df) ** (-(df + 1) / 2)
        h = x / n
        return 0.5 + h / 3 * (ys[0] + ys[-1] + 4 * ys[1:-1:2].sum() + 2 * ys[2:-1:2].sum())

    lo, hi = 0.0, 1000.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if cdf(mid) < p else (lo, mid)
    return 0.5 * (lo + hi)


def stats(values):
    v = np.asarray(values, dtype=float)
    n = len(v)
    mean = float(v.mean()) if n else float("nan")
    sd = float(v.std(ddof=1)) if n > 1 else float("nan")
    return n, mean, sd, sd / math.sqrt(n) if n > 1 else float("nan")


def welch_df(a, b):
    """Welch-Satterthwaite degrees of freedom of two stats() tuples (nan when undefined)."""
    na, _, _, ea = a
    nb, _, _, eb = b
    if not (na > 1 and nb > 1) or ea * ea + eb * eb == 0:
        return float("nan")
    return (ea ** 2 + eb ** 2) ** 2 / (ea ** 4 / (na - 1) + eb ** 4 / (nb - 1))


def welch(a, b):
    """Difference of means b - a, its standard error and the Welch 95 % half-width."""
    d = b[1] - a[1]
    se = math.sqrt(a[3] ** 2 + b[3] ** 2)
    df = welch_df(a, b)
    return d, se, t_quantile(0.975, df) * se if math.isfinite(df) else float("nan")


def analyse(trials, baseline=None, reading="centre"):
    key = "theta" if reading == "centre" else "theta_top"
    names = []
    for t in trials:
        if t["variation"] not in names:
            names.append(t["variation"])
    if baseline is None:
        baseline = next((n for n in names if "default" in n), names[0])
    if baseline not in names:
        sys.exit(f"sensitivity.py: baseline '{baseline}' is not a variation of the sweep "
                 f"(variations: {', '.join(names)})")
    rows = []
    for n in names:
        ts = [t for t in trials if t["variation"] == n]
        ok = [t for t in ts if t["status"] == "completed" and t[key] is not None]
        rows.append({"variation": n, "trials": len(ts), "failed": len(ts) - len(ok),
                     "s": stats([t[key] for t in ok]),
                     "centre": stats([t["theta"] for t in ok]),
                     "top": stats([t["theta_top"] for t in ok if t["theta_top"] is not None]),
                     "wall": float(np.mean([t["wall_time_s"] for t in ok])) if ok else float("nan")})
    base = next(r for r in rows if r["variation"] == baseline)
    for r in rows:
        r["d"], r["se"], r["ci"] = welch(base["s"], r["s"])
    return rows, baseline


def fmt(x, nd=2):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{nd}f}"


def table(rows, baseline, reading, source):
    lines = [f"AOR by variation ({source}; difference from '{baseline}', reading: apex sphere "
             f"{'centre' if reading == 'centre' else 'top'})", "",
             "| variation | trials (failed) | AOR centre (deg) | AOR top (deg) | difference (deg) | "
             "95 % interval | wall time per trial |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        c, t = r["centre"], r["top"]
        diff = "baseline" if r["variation"] == baseline else f"{r['d']:+.2f} +- {fmt(r['se'])}"
        ci = "" if r["variation"] == baseline or math.isnan(r["ci"]) else \
            f"[{r['d'] - r['ci']:+.2f}, {r['d'] + r['ci']:+.2f}]"
        lines.append(f"| {r['variation']} | {r['trials']} ({r['failed']}) | {fmt(c[1])} +- {fmt(c[2])} "
                     f"(se {fmt(c[3])}) | {fmt(t[1])} +- {fmt(t[2])} | {diff} | {ci} | "
                     f"{fmt(r['wall'], 0)} s |")
    return "\n".join(lines)


def tornado(rows, baseline, reading, device, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    base = next(r for r in rows if r["variation"] == baseline)
    others = sorted((r for r in rows if r["variation"] != baseline and r["s"][0] > 0),
                    key=lambda r: abs(r["d"]))
    m0 = base["s"][1]
    fig, ax = plt.subplots(figsize=(9.5, 1.4 + 0.55 * max(1, len(others))))
    for i, r in enumerate(others):
        m = r["s"][1]
        ax.barh(i, m - m0, left=m0, color="tab:red" if m < m0 else "tab:blue", alpha=0.6, height=0.6)
        if not math.isnan(r["ci"]):
            ax.errorbar(m, i, xerr=r["ci"], fmt="none", ecolor="k", elinewidth=0.8, capsize=2)
        if not math.isnan(r["se"]):
            ax.errorbar(m, i, xerr=r["se"], fmt="o", color="k", ms=3, elinewidth=2.2, capsize=0)
        ax.text(m, i + 0.32, f"{r['d']:+.2f}", ha="center", fontsize=8)
    ax.set_yticks(range(len(others)), [f"{r['variation']} (n={r['s'][0]})" for r in others])
    ax.axvline(m0, color="k", lw=1)
    ax.text(m0, len(others) - 0.35, f" {baseline}: {m0:.2f}", fontsize=8, va="bottom")
    try:
        exp = tomllib.loads(BENCHMARK.read_text())["experiment"]
        em, es = exp[f"device_{device}_mean_deg"], exp[f"device_{device}_sd_deg"]
        ax.axvspan(em - es, em + es, color="tab:green", alpha=0.15)
        ax.axvline(em, color="tab:green", lw=1.2, label=f"experiment {em} +- {es} deg")
        ax.legend(loc="lower right", fontsize=8)
    except (OSError, KeyError):
        pass
    ax.set_xlabel(f"AOR, apex sphere {'centre' if reading == 'centre' else 'top'} (deg): mean, "
                  "standard error (thick),\nWelch 95 % interval of the difference (thin)")
    ax.set_title(f"Device {device}: effect of each knob on the AOR")
    ax.set_ylim(-0.6, len(others) - 0.1)
    fig.tight_layout()
    fig.savefig(png, dpi=130)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep", nargs="+",
                    help="merged sweep result (.h5) or its folder of parts (OUT.parts/); several are read as one")
    ap.add_argument("--baseline", help="variation the others are compared with")
    ap.add_argument("--reading", choices=["centre", "top"], default="centre")
    ap.add_argument("--png", help="tornado plot to write")
    ap.add_argument("--csv", help="the table as CSV")
    ap.add_argument("--records", help="every trial read, one line each, as CSV (read back as a SWEEP)")
    ap.add_argument("--only", action="append", metavar="NAME",
                    help="keep only the trials of this variation (repeatable)")
    a = ap.parse_args()
    trials, sources = [], []
    for path in a.sweep:
        t, src = read_trials(path)
        trials += t
        sources.append(src)
    if a.only:
        names = sorted({t["variation"] for t in trials})
        for n in a.only:
            if n not in names:
                sys.exit(f"sensitivity.py: --only '{n}': no trial of that variation was read; the "
                         f"variations read: {', '.join(repr(x) for x in names)}")
        trials = [t for t in trials if t["variation"] in a.only]
    source = "; ".join(sources)
    seen = {}
    for t in trials:
        k = (t["variation"], t["seed"])
        if k in seen:
            sys.exit(f"sensitivity.py: variation '{k[0]}' seed {k[1]} is read twice ({seen[k]} and "
                     f"{t.get('source', '?')}): give each trial once")
        seen[k] = t.get("source", "?")
    devices = sorted({t["device"] for t in trials})
    if len(devices) > 1:
        sys.exit(f"sensitivity.py: the sweeps are of more than one device ({', '.join(devices)}): "
                 "compare one device at a time")
    if a.records:
        write_records(trials, a.records)
    rows, baseline = analyse(trials, a.baseline, a.reading)
    print(table(rows, baseline, a.reading, source))
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["variation", "trials", "failed", "n", "mean_deg", "sd_deg", "se_deg",
                        "mean_top_deg", "sd_top_deg", "diff_deg", "diff_se_deg", "diff_ci95_deg",
                        "wall_time_s"])
            for r in rows:
                w.writerow([r["variation"], r["trials"], r["failed"], r["s"][0], r["s"][1], r["s"][2],
                            r["s"][3], r["top"][1], r["top"][2], r["d"], r["se"], r["ci"], r["wall"]])
    if a.png:
        tornado(rows, baseline, a.reading, devices[0], a.png)
        print(f"\ntornado     {a.png}")


if __name__ == "__main__":
    main()
