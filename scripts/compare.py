#!/usr/bin/python3
"""Compare the angle of repose (AOR) of shapestudy result files with the TC105 benchmark.

Usage:
    compare.py [--out DIR] [--by label|shape] [--tc105 data/tc105.toml] [--rename OLD=NEW]...
               FILE_OR_GLOB...

Reads every trial of every HDF5 result file (single-trial files with /run and
/measure/aor at the root, and sweep files with /trials/<nnn>/run and
/trials/<nnn>/measure/aor) and of every study records file (.csv, one line per
trial as `sensitivity.py --records` writes them, e.g. results/*.csv: a study run
over several sessions is drawn without its result files), groups the trials into
cases (by the run's `label` when it has one, else by its `shape`; a record by its
variation; always split by device I / II) and writes into DIR (default
runs/compare):

    aor_hist_device_I.png, aor_hist_device_II.png   histogram of theta per case with the
                                                    experiment (mean, mean +- sd band) and
                                                    the round-robin DEM mean (cf. Fig. 15)
    aor_box.png                                     box plot of theta per case, one panel
                                                    per device (cf. Fig. 16)
    aor_cost.png                                    case mean +- sd against the mean wall
                                                    time per trial (log): what accuracy costs
    aor_summary.csv                                 the table printed on stdout
    aor_differences.csv                             with --baseline CASE: every other case
                                                    minus CASE per device, its standard error
                                                    and Welch 95 % interval

The summary gives per case n, mean, sd, median, the 95 % confidence interval of the mean
(Student's t, mean +- t sd / sqrt(n)), min, max and the mean wall time per trial. The
figures draw the experiment's mean and mean +- sd band and the round-robin DEM's mean and
mean +- sd band (data/tc105.toml).

A device's figure is drawn only if it has trials.  sd is the sample standard
deviation (ddof = 1; empty for a case with one trial).  diff_to_exp_deg is the
case mean minus the experimental mean (positive: the DEM pile is steeper).

Trials without /measure/aor (failed runs) and records of trials that did not
complete are skipped with a warning on stderr. A trial given twice, as a record
and again in a result file or another records file (the same device, case, seed
and particle count), is refused rather than counted twice.
Exit status: 0 on success, 2 on bad input (no file matched, not HDF5, wrong
layout, missing or incomplete tc105 file, no usable trial).

Only Debian's numpy, matplotlib (Agg) and h5py are used.
"""

from __future__ import annotations

import argparse
import csv
import glob
import math
import os
import sys
import textwrap
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sensitivity import RecordsError, parse_records, stats, t_quantile, welch, welch_df  # noqa: E402  (Student's t without SciPy)

PROG = "compare.py"
DEVICES = ("I", "II")
DEFAULT_TC105 = Path(__file__).resolve().parent.parent / "data" / "tc105.toml"
DEFAULT_OUT = Path("runs/compare")
CSV_NAME = "aor_summary.csv"
BOX_NAME = "aor_box.png"
COST_NAME = "aor_cost.png"
CSV_COLUMNS = ["device", "case", "n", "mean_deg", "sd_deg", "median_deg", "mean_ci95_lo_deg",
               "mean_ci95_hi_deg", "mean_top_deg", "min_deg", "max_deg", "wall_time_mean_s", "diff_to_exp_deg"]
DIFF_NAME = "aor_differences.csv"
DIFF_COLUMNS = ["device", "case", "baseline", "n", "n_baseline", "diff_deg", "se_deg",
                "welch_df", "ci95_lo_deg", "ci95_hi_deg"]


def hist_name(device: str) -> str:
    return f"aor_hist_device_{device}.png"


class InputError(Exception):
    """Bad input: reported as one line on stderr, exit status 2."""


def warn(msg: str) -> None:
    print(f"{PROG}: warning: {msg}", file=sys.stderr)


# --------------------------------------------------------------------------- reference data

@dataclass
class Reference:
    exp_mean: dict[str, float]
    exp_sd: dict[str, float]
    rr_mean: dict[str, float]
    rr_sd: dict[str, float]


def load_tc105(path: Path) -> Reference:
    if not path.is_file():
        raise InputError(f"tc105 file not found: {path}")
    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"cannot read tc105 file {path}: {exc}") from None
    ref = Reference({}, {}, {}, {})
    for table, mean, sd in (("experiment", ref.exp_mean, ref.exp_sd),
                            ("round_robin_dem", ref.rr_mean, ref.rr_sd)):
        tab = doc.get(table)
        if not isinstance(tab, dict):
            raise InputError(f"tc105 file {path} lacks the [{table}] table")
        for dev in DEVICES:
            for key, dst in ((f"device_{dev}_mean_deg", mean), (f"device_{dev}_sd_deg", sd)):
                val = tab.get(key)
                if isinstance(val, bool) or not isinstance(val, (int, float)):
                    raise InputError(f"tc105 file {path}: [{table}] lacks a number '{key}'")
                dst[dev] = float(val)
    return ref


# --------------------------------------------------------------------------- result files

@dataclass
class Trial:
    file: str
    trial: str          # "" for a single-trial file, else the child name under /trials
    device: str
    shape: str
    label: str
    seed: int | None
    theta: float
    wall_time: float
    theta_top: float = math.nan  # to the top of the apex sphere (theta_top_deg), where stored
    particles: int | None = None  # /run n_generated, where stored
    recorded: bool = False        # read from a records file

    def where(self) -> str:
        return f"{self.file} (trial {self.trial})" if self.trial else self.file


def _scalar(value):
    """An HDF5 attribute as a Python scalar (str for strings, decoded)."""
    if isinstance(value, np.ndarray):
        if value.size != 1:
            return value
        value = value.reshape(()).item()
    elif isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bytes):
        value = value.decode("utf-8", errors="replace")
    return value


def _str_attr(attrs, key: str, where: str, required: bool) -> str:
    if key not in attrs:
        if required:
            raise InputError(f"{where}: /run lacks the attribute '{key}' (not a shapestudy result file?)")
        return ""
    val = _scalar(attrs[key])
    if not isinstance(val, str):
        raise InputError(f"{where}: attribute /run/{key} is not a string")
    return val.strip()


def _float_attr(attrs, key: str) -> float:
    if key not in attrs:
        return math.nan
    try:
        return float(_scalar(attrs[key]))
    except (TypeError, ValueError):
        return math.nan


def _read_trial(grp, file: str, trial: str) -> Trial | None:
    """One trial below `grp` (the file root or /trials/<nnn>); None if it failed."""
    where = f"{file} (trial {trial})" if trial else file
    run = grp.get("run")
    if not isinstance(run, h5py.Group):
        raise InputError(f"{where}: no group 'run' (not a shapestudy result file?)")
    attrs = run.attrs
    device = _str_attr(attrs, "device", where, required=True)
    if device not in DEVICES:
        raise InputError(f"{where}: /run/device is '{device}', expected 'I' or 'II'")
    shape = _str_attr(attrs, "shape", where, required=True)
    label = _str_attr(attrs, "label", where, required=False)
    seed = _scalar(attrs["seed"]) if "seed" in attrs else None
    seed = int(seed) if isinstance(seed, (int, float)) and not isinstance(seed, bool) else None

    aor = grp.get("measure/aor") if isinstance(grp.get("measure"), h5py.Group) else None
    if not isinstance(aor, h5py.Group):
        warn(f"{where}: no /measure/aor (failed trial?), skipped")
        return None
    if "theta_deg" not in aor.attrs:
        warn(f"{where}: /measure/aor lacks the attribute 'theta_deg', skipped")
        return None
    theta = _float_attr(aor.attrs, "theta_deg")
    if not math.isfinite(theta):
        warn(f"{where}: /measure/aor theta_deg is not a finite number, skipped")
        return None
    particles = _scalar(attrs["n_generated"]) if "n_generated" in attrs else None
    particles = int(particles) if isinstance(particles, (int, float)) and not isinstance(particles, bool) else None
    return Trial(file=file, trial=trial, device=device, shape=shape, label=label, seed=seed,
                 theta=theta, wall_time=_float_attr(attrs, "wall_time_s"),
                 theta_top=_float_attr(aor.attrs, "theta_top_deg"), particles=particles)


def read_records_file(path: str) -> list[Trial]:
    """The trials of a records file (sensitivity.py --records, read by its parse_records); those
    that did not complete, or have no finite angle, are skipped with a warning."""
    try:
        rows = parse_records(path)
    except RecordsError as exc:
        raise InputError(str(exc)) from None
    out: list[Trial] = []
    for row in rows:
        where = f"{path}, line {row['line']}"
        if row["device"] not in DEVICES:
            raise InputError(f"{where}: device is '{row['device']}', expected 'I' or 'II'")
        if not row["variation"]:
            raise InputError(f"{where}: the variation is empty")
        theta = row["theta"] if row["theta"] is not None else math.nan
        if row["status"] != "completed" or not math.isfinite(theta):
            warn(f"{where}: trial {row['variation']!r} seed {row['seed']} has status "
                 f"'{row['status']}' and no angle, skipped")
            continue
        out.append(Trial(file=path, trial=row["source"] or f"line {row['line']}", device=row["device"],
                         shape="", label=row["variation"], seed=row["seed"], theta=theta,
                         wall_time=row["wall_time_s"],
                         theta_top=row["theta_top"] if row["theta_top"] is not None else math.nan,
                         particles=row["particles"], recorded=True))
    if not out:
        warn(f"{path}: no completed trial recorded")
    return out


def refuse_twice_read(trials: list[Trial], by: str, rename: dict[str, str] | None = None) -> None:
    """A recorded trial met again (same device, case after --rename, seed, particles) is an
    error. A trial whose particle count is not stored matches any count."""
    seen: dict[tuple, list[Trial]] = {}
    for t in trials:
        name = t.label or t.shape
        key = (t.device, (rename or {}).get(name, name), t.seed)
        for first in seen.get(key, []):
            same_size = first.particles is None or t.particles is None or first.particles == t.particles
            if same_size and (first.recorded or t.recorded):
                raise InputError(f"trial {key[1]!r} seed {t.seed} on device {t.device} is read twice: "
                                 f"{first.where()} and {t.where()}")
        seen.setdefault(key, []).append(t)
    if by == "shape" and any(t.recorded for t in trials):
        raise InputError("records carry no shape: group them by variation (--by label)")


def read_file(path: str) -> list[Trial]:
    if not os.path.isfile(path):
        raise InputError(f"{path}: not a regular file")
    if path.endswith(".csv"):
        return read_records_file(path)
    try:
        is_h5 = h5py.is_hdf5(path)
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc}") from None
    if not is_h5:
        raise InputError(f"{path}: not an HDF5 file")
    try:
        with h5py.File(path, "r") as fh:
            trials_grp = fh.get("trials")
            if isinstance(trials_grp, h5py.Group):
                names = sorted(k for k in trials_grp.keys()
                               if isinstance(trials_grp.get(k), h5py.Group))
                if not names:
                    raise InputError(f"{path}: /trials holds no trial groups")
                found = [_read_trial(trials_grp[k], path, k) for k in names]
            elif "run" in fh:
                found = [_read_trial(fh, path, "")]
            else:
                raise InputError(f"{path}: neither /run nor /trials found "
                                 "(not a shapestudy result file?)")
    except OSError as exc:  # truncated or otherwise unreadable HDF5
        raise InputError(f"{path}: cannot read HDF5 file: {exc}") from None
    return [t for t in found if t is not None]


def expand_inputs(patterns: list[str]) -> list[str]:
    files: list[str] = []
    seen: set[str] = set()
    for pat in patterns:
        if glob.has_magic(pat):
            matches = sorted(glob.glob(pat, recursive=True))
        else:
            matches = [pat] if os.path.exists(pat) else []
        if not matches:
            raise InputError(f"no files matched: {pat}")
        for m in matches:
            if os.path.isdir(m):
                raise InputError(f"{m}: is a directory (give files or a glob such as '{m}/*.h5')")
            key = os.path.realpath(m)
            if key not in seen:          # a file named twice is read once
                seen.add(key)
                files.append(m)
    if not files:
        raise InputError("no files matched")
    return files


# --------------------------------------------------------------------------- statistics

@dataclass
class Case:
    device: str
    name: str
    thetas: list[float] = field(default_factory=list)
    walls: list[float] = field(default_factory=list)
    tops: list[float] = field(default_factory=list)

    @property
    def n(self) -> int:
        return len(self.thetas)

    def stats(self, ref: Reference) -> dict:
        th = np.asarray(self.thetas, dtype=float)
        wall = np.asarray(self.walls, dtype=float)
        wall = wall[np.isfinite(wall)]
        top = np.asarray(self.tops, dtype=float)
        top = top[np.isfinite(top)]
        mean = float(np.mean(th))
        sd = float(np.std(th, ddof=1)) if self.n > 1 else math.nan
        half = t_quantile(0.975, self.n - 1) * sd / math.sqrt(self.n) if self.n > 1 else math.nan
        return {
            "device": self.device,
            "case": self.name,
            "n": self.n,
            "mean_deg": mean,
            "sd_deg": sd,
            "median_deg": float(np.median(th)),
            "mean_ci95_lo_deg": mean - half,
            "mean_ci95_hi_deg": mean + half,
            "mean_top_deg": float(np.mean(top)) if top.size == self.n else math.nan,
            "min_deg": float(np.min(th)),
            "max_deg": float(np.max(th)),
            "wall_time_mean_s": float(np.mean(wall)) if wall.size else math.nan,
            "diff_to_exp_deg": mean - ref.exp_mean[self.device],
        }


def group_cases(trials: list[Trial], by: str,
                rename: dict[str, str] | None = None) -> dict[str, list[Case]]:
    cases: dict[tuple[str, str], Case] = {}
    for t in trials:
        name = (t.label or t.shape) if by == "label" else t.shape
        if not name:
            name = "(unnamed)"
        name = (rename or {}).get(name, name)
        case = cases.setdefault((t.device, name), Case(t.device, name))
        case.thetas.append(t.theta)
        case.walls.append(t.wall_time)
        case.tops.append(t.theta_top)
    out: dict[str, list[Case]] = {}
    for dev in DEVICES:
        lst = sorted((c for (d, _), c in cases.items() if d == dev), key=lambda c: c.name)
        if lst:
            out[dev] = lst
    return out


# --------------------------------------------------------------------------- output

def _fmt(x, digits: int) -> str:
    if isinstance(x, float):
        return "" if not math.isfinite(x) else f"{x:.{digits}f}"
    return str(x)


def write_csv(path: Path, rows: list[dict], columns: list[str] = CSV_COLUMNS) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for r in rows:
            w.writerow([_fmt(r[c], 3 if c in ("wall_time_mean_s", "welch_df") else 4)
                        for c in columns])


def differences(by_dev: dict[str, list[Case]], baseline: str) -> list[dict]:
    """Every case minus the baseline case of the same device: difference of the means, its
    standard error sqrt(sd_a^2/n_a + sd_b^2/n_b), the Welch-Satterthwaite degrees of freedom and
    the 95 % interval."""
    if not any(c.name == baseline for cases in by_dev.values() for c in cases):
        names = sorted({c.name for cases in by_dev.values() for c in cases})
        raise InputError(f"--baseline {baseline!r} is not a case (cases: {', '.join(names)})")
    out = []
    for dev, cases in by_dev.items():
        base = next((c for c in cases if c.name == baseline), None)
        if base is None:
            warn(f"device {dev} has no case {baseline!r}: no differences for it")
            continue
        b = stats(base.thetas)
        for c in cases:
            if c is base:
                continue
            a = stats(c.thetas)
            d, se, half = welch(b, a)
            row = {"device": dev, "case": c.name, "baseline": baseline, "n": a[0],
                   "n_baseline": b[0], "diff_deg": d, "se_deg": se, "welch_df": welch_df(b, a),
                   "ci95_lo_deg": d - half, "ci95_hi_deg": d + half}
            out.append(row)
    return out


def print_differences(rows: list[dict]) -> None:
    print("\ncase minus baseline, per device (Welch: se = sqrt(sd_a^2/n_a + sd_b^2/n_b))")
    for r in rows:
        ci = ("" if not math.isfinite(r["ci95_lo_deg"])
              else f", 95 % [{r['ci95_lo_deg']:+.2f}, {r['ci95_hi_deg']:+.2f}]")
        se = "" if not math.isfinite(r["se_deg"]) else f" +- {r['se_deg']:.2f}"
        print(f"device {r['device']}: {r['case']} - {r['baseline']}: {r['diff_deg']:+.2f}{se} deg"
              f"{ci} (n {r['n']} / {r['n_baseline']})")


def print_table(rows: list[dict], ref: Reference) -> None:
    heads = ["device", "case", "n", "mean", "sd", "median", "95% lo", "95% hi", "top", "min", "max",
             "wall/trial [s]", "mean-exp"]
    keys = CSV_COLUMNS
    digits = {k: 2 for k in keys}
    digits["wall_time_mean_s"] = 1
    body = []
    for r in rows:
        cells = []
        for k in keys:
            v = r[k]
            if k == "diff_to_exp_deg" and math.isfinite(v):
                cells.append(f"{v:+.2f}")
            else:
                s = _fmt(v, digits.get(k, 0))
                cells.append(s if s else "-")
        body.append(cells)
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(heads)]
    left = {0, 1}

    def line(cells):
        return "  ".join(c.ljust(widths[i]) if i in left else c.rjust(widths[i])
                         for i, c in enumerate(cells))

    print("AOR theta [deg] per case, apex sphere centre (sd: sample sd; 95%: interval of the mean, "
          "Student's t; top: mean to the top of the apex sphere; mean-exp: case mean minus "
          "experiment)")
    print(line(heads))
    print("  ".join("-" * w for w in widths))
    for b in body:
        print(line(b))
    for dev in DEVICES:
        print(f"device {dev}: experiment {ref.exp_mean[dev]:.1f} +- {ref.exp_sd[dev]:.1f} deg, "
              f"round-robin DEM {ref.rr_mean[dev]:.1f} +- {ref.rr_sd[dev]:.1f} deg")


def _reference_artists(ax, ref: Reference, dev: str, vertical: bool) -> None:
    m, s, rr = ref.exp_mean[dev], ref.exp_sd[dev], ref.rr_mean[dev]
    span = ax.axvspan if vertical else ax.axhspan
    line = ax.axvline if vertical else ax.axhline
    span(m - s, m + s, color="0.6", alpha=0.3, zorder=0,
         label=f"experiment mean $\\pm$ sd ({m:.1f} $\\pm$ {s:.1f}$^\\circ$)")
    line(m, color="black", lw=1.8, zorder=3, label="experiment mean")
    span(rr - ref.rr_sd[dev], rr + ref.rr_sd[dev], facecolor="none", edgecolor="tab:red",
         hatch="//", alpha=0.35, lw=0, zorder=0, label="round-robin DEM mean $\\pm$ sd")
    line(rr, color="tab:red", lw=1.5, ls="--", zorder=3,
         label=f"round-robin DEM mean ({rr:.1f}$^\\circ$, sd {ref.rr_sd[dev]:.1f})")


def plot_hist(path: Path, dev: str, cases: list[Case], ref: Reference) -> None:
    import matplotlib.pyplot as plt

    allv = np.concatenate([np.asarray(c.thetas) for c in cases])
    m, s = ref.exp_mean[dev], ref.exp_sd[dev]
    lo = min(float(allv.min()), m - s, ref.rr_mean[dev])
    hi = max(float(allv.max()), m + s, ref.rr_mean[dev])
    pad = max(0.5, 0.05 * (hi - lo))
    lo, hi = lo - pad, hi + pad
    nbins = int(np.clip(2 * math.sqrt(allv.size), 10, 40))
    bins = np.linspace(lo, hi, nbins + 1)

    fig, ax = plt.subplots(figsize=(10, 5), layout="constrained")
    _reference_artists(ax, ref, dev, vertical=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, c in enumerate(cases):
        ax.hist(c.thetas, bins=bins, alpha=0.45, color=colors[i % len(colors)],
                edgecolor=colors[i % len(colors)], linewidth=1.0, zorder=2,
                label=f"{c.name} (n={c.n}, mean {np.mean(c.thetas):.1f}$^\\circ$)")
    ax.set_xlim(lo, hi)
    ax.set_xlabel("angle of repose $\\theta$ [deg]")
    ax.set_ylabel("number of trials")
    ax.yaxis.get_major_locator().set_params(integer=True)
    kind = "plane-strain box" if dev == "I" else "cylinder"
    ax.set_title(f"TC105 angle of repose, device {dev} ({kind}): histogram per case")
    # outside the axes, so that it never hides a bar
    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_box(path: Path, by_dev: dict[str, list[Case]], ref: Reference) -> None:
    import matplotlib.pyplot as plt

    devs = [d for d in DEVICES if d in by_dev]
    widths = [max(2.5, 1.1 * len(by_dev[d]) + 1.5) for d in devs]
    fig, axes = plt.subplots(1, len(devs), figsize=(sum(widths) + 1, 5.5), squeeze=False,
                             width_ratios=widths, layout="constrained")
    rng = np.random.default_rng(0)
    for ax, dev in zip(axes[0], devs):
        cases = by_dev[dev]
        _reference_artists(ax, ref, dev, vertical=False)
        pos = np.arange(1, len(cases) + 1)
        ax.boxplot([c.thetas for c in cases], positions=pos, widths=0.5, showmeans=True,
                   medianprops={"color": "tab:blue", "lw": 1.5},
                   meanprops={"marker": "D", "markerfacecolor": "white",
                              "markeredgecolor": "black", "markersize": 5},
                   flierprops={"marker": "", "linestyle": "none"}, zorder=4)
        for p, c in zip(pos, cases):
            jitter = rng.uniform(-0.12, 0.12, size=c.n)
            ax.plot(p + jitter, c.thetas, "o", ms=3.5, color="tab:blue", alpha=0.6, zorder=5)
        ax.set_xticks(pos, [textwrap.fill(c.name, 16) + f"\n(n={c.n})" for c in cases],
                      rotation=20 if len(cases) > 4 else 0, fontsize="small")
        ax.set_xlim(0.4, len(cases) + 0.6)
        ax.set_xlabel("case")
        ax.set_ylabel("angle of repose $\\theta$ [deg]")
        kind = "plane-strain box" if dev == "I" else "cylinder"
        ax.set_title(f"device {dev} ({kind})")
        handles, labels = ax.get_legend_handles_labels()
        handles.append(plt.Line2D([], [], marker="D", ls="none", markerfacecolor="white",
                                  markeredgecolor="black"))
        labels.append("case mean (box: quartiles, line: median)")
        ax.legend(handles, labels, fontsize="x-small", loc="best", framealpha=0.9)
    fig.suptitle("TC105 angle of repose per case")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_cost(path: Path, by_dev: dict[str, list[Case]], ref: Reference) -> bool:
    """AOR (case mean +- sd) against the mean wall time per trial: what accuracy costs.

    Returns False (and writes nothing) when no case has a wall time."""
    import matplotlib.pyplot as plt

    devs = [d for d in DEVICES if d in by_dev
            and any(np.isfinite(c.walls).any() for c in by_dev[d] if c.walls)]
    if not devs:
        return False
    fig, axes = plt.subplots(1, len(devs), figsize=(6.0 * len(devs), 4.8), squeeze=False,
                             layout="constrained")
    for ax, dev in zip(axes[0], devs):
        _reference_artists(ax, ref, dev, vertical=False)
        for i, c in enumerate(by_dev[dev]):
            w = np.asarray(c.walls, dtype=float)
            w = w[np.isfinite(w)]
            if w.size == 0:
                continue
            th = np.asarray(c.thetas, dtype=float)
            sd = float(np.std(th, ddof=1)) if th.size > 1 else 0.0
            ax.errorbar(float(np.mean(w)), float(np.mean(th)), yerr=sd, fmt="o", ms=6, capsize=4,
                        color=f"C{i % 10}", zorder=5, label=f"{c.name} (n={c.n})")
        ax.set_xscale("log")
        ax.margins(x=0.25)
        ax.set_xlabel("wall time per trial [s] (log scale)")
        ax.set_ylabel("angle of repose $\\theta$ [deg] (mean $\\pm$ sd)")
        kind = "plane-strain box" if dev == "I" else "cylinder"
        ax.set_title(f"device {dev} ({kind})")
        ax.legend(fontsize="x-small", loc="best", framealpha=0.9)
    fig.suptitle("TC105 angle of repose against its cost")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


# --------------------------------------------------------------------------- main

def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Compare the angle of repose of shapestudy result files (HDF5) "
                    "with the TC105 experiment and round robin.")
    p.add_argument("inputs", nargs="+", metavar="FILE_OR_GLOB",
                   help="result files (.h5) or study records (.csv, sensitivity.py --records); "
                        "quoted globs are expanded (** recursive)")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, metavar="DIR",
                   help=f"output directory (default: {DEFAULT_OUT})")
    p.add_argument("--by", choices=("label", "shape"), default="label",
                   help="group trials into cases by the run label (falling back to the "
                        "shape when a run has none) or by shape (default: label)")
    p.add_argument("--tc105", type=Path, default=DEFAULT_TC105, metavar="TOML",
                   help=f"benchmark facts (default: {DEFAULT_TC105})")
    p.add_argument("--rename", action="append", default=[], metavar="OLD=NEW",
                   help="show case OLD as NEW (repeatable); cases that end up with the same "
                        "name on one device are pooled, e.g. --rename deviceI-clump=clump "
                        "--rename deviceII-clump=clump")
    p.add_argument("--baseline", metavar="CASE",
                   help="also give every other case minus CASE per device, with its standard "
                        f"error and Welch 95 %% interval (printed and in {DIFF_NAME})")
    args = p.parse_args(argv)
    args.rename_map = {}
    for item in args.rename:
        old, sep, new = item.partition("=")
        if not sep or not old or not new:
            p.error(f"--rename {item!r}: expected OLD=NEW with both names non-empty")
        args.rename_map[old] = new
    return args


def run(args: argparse.Namespace) -> None:
    ref = load_tc105(args.tc105)
    files = expand_inputs(args.inputs)
    trials: list[Trial] = []
    for f in files:
        trials.extend(read_file(f))
    if not trials:
        raise InputError(f"no usable trial (with /measure/aor) in {len(files)} file(s)")
    refuse_twice_read(trials, args.by, args.rename_map)
    by_dev = group_cases(trials, args.by, args.rename_map)
    diffs = differences(by_dev, args.baseline) if args.baseline else None

    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create output directory {args.out}: {exc}") from None

    import matplotlib
    matplotlib.use("Agg")

    rows = [c.stats(ref) for dev in DEVICES for c in by_dev.get(dev, [])]
    write_csv(args.out / CSV_NAME, rows)
    written = [args.out / CSV_NAME]
    for dev in DEVICES:
        target = args.out / hist_name(dev)
        if dev in by_dev:
            plot_hist(target, dev, by_dev[dev], ref)
            written.append(target)
        elif target.exists():  # do not leave a figure of an earlier call next to this CSV
            target.unlink()
            warn(f"device {dev} has no trials: removed the stale {target}")
    plot_box(args.out / BOX_NAME, by_dev, ref)
    written.append(args.out / BOX_NAME)
    if plot_cost(args.out / COST_NAME, by_dev, ref):
        written.append(args.out / COST_NAME)

    if diffs is not None:
        write_csv(args.out / DIFF_NAME, diffs, DIFF_COLUMNS)
        written.append(args.out / DIFF_NAME)

    print_table(rows, ref)
    if diffs:
        print_differences(diffs)
    print(f"{len(trials)} trial(s) from {len(files)} file(s); wrote "
          + ", ".join(str(w) for w in written))


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        run(args)
    except InputError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
