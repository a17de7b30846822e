#!/usr/bin/python3
"""Runs the stability suite and prints a table of every case and its measured figures.

Each case of tests/stability/ prints one line
    STABILITY name=<Suite.Case>/<Representation> key=value key=value ...
This script runs build/release/tests/ss_tests --gtest_filter='Stability*' (or reads a saved log
with --log), collects those lines and the gtest verdicts, and prints one table per case with a
row per representation.

    scripts/stability_table.py                      # run the suite, print the tables
    scripts/stability_table.py --filter 'Stability*Slope*'
    scripts/stability_table.py --log saved.txt      # a log of an earlier run
    scripts/stability_table.py --csv out.csv        # also write every figure as CSV
"""
import argparse
import csv
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LINE = re.compile(r"^STABILITY name=(\S+)(.*)$")
VERDICT = re.compile(r"^\[\s*(OK|FAILED|SKIPPED)\s*\]\s+([^\s,]+)")


def run(binary, gfilter):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    proc = subprocess.run([binary, "--gtest_filter=" + gfilter], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, universal_newlines=True, env=env)
    return proc.stdout, proc.returncode


RUN = re.compile(r"^\[\s*RUN\s*\]\s+(\S+)")


def parse(text):
    """STABILITY lines with the gtest test that printed them, and each test's verdict."""
    rows, verdicts, current = [], {}, None
    for line in text.splitlines():
        line = line.strip()
        r = RUN.match(line)
        if r:
            current = r.group(1)
            continue
        m = LINE.match(line)
        if m:
            metrics = {}
            for item in m.group(2).split():
                if "=" in item:
                    k, v = item.split("=", 1)
                    metrics[k] = v
            rows.append((m.group(1), metrics, current))
            continue
        v = VERDICT.match(line)
        if v and "(" in line:  # the verdict with its time, not the summary list
            verdicts[v.group(2)] = v.group(1)
    return rows, verdicts


def fmt(v):
    try:
        x = float(v)
    except ValueError:
        return v
    if x == 0:
        return "0"
    if abs(x) >= 1e4 or abs(x) < 1e-3:
        return "%.2e" % x
    return "%.4g" % x


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "release", "tests", "ss_tests"))
    ap.add_argument("--filter", default="Stability*")
    ap.add_argument("--log", help="parse this saved output instead of running the suite")
    ap.add_argument("--csv", help="also write all figures to this CSV file")
    args = ap.parse_args()
    if args.log:
        with open(args.log) as f:
            text, rc = f.read(), 0
    else:
        if not os.path.exists(args.binary):
            sys.exit("no test binary at %s (cmake --build --preset release)" % args.binary)
        text, rc = run(args.binary, args.filter)
    rows, verdicts = parse(text)
    if not rows:
        sys.stdout.write(text)
        sys.exit("no STABILITY lines found")
    cases = {}
    for name, metrics, test in rows:
        case, _, rep = name.partition("/")
        cases.setdefault(case, []).append((rep, metrics, verdicts.get(test, "?")))
    for case in sorted(cases):
        entries = cases[case]
        keys = []
        for _, m, _ in entries:
            for k in m:
                if k not in keys:
                    keys.append(k)
        header = ["representation", "result"] + keys
        table = [header] + [[rep, res] + [fmt(m.get(k, "")) for k in keys] for rep, m, res in entries]
        widths = [max(len(r[i]) for r in table) for i in range(len(header))]
        print(case)
        for i, r in enumerate(table):
            print("  " + "  ".join(c.ljust(widths[j]) for j, c in enumerate(r)))
            if i == 0:
                print("  " + "  ".join("-" * w for w in widths))
        print()
    failed = sorted(k for k, v in verdicts.items() if v == "FAILED")
    print("%d lines, %d tests: %d passed, %d failed, %d skipped" % (
        len(rows), len(verdicts), sum(v == "OK" for v in verdicts.values()), len(failed),
        sum(v == "SKIPPED" for v in verdicts.values())))
    for k in failed:
        print("  FAILED " + k)
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["case", "representation", "result", "metric", "value"])
            for case in sorted(cases):
                for rep, m, res in cases[case]:
                    for k, v in m.items():
                        w.writerow([case, rep, res, k, v])
    sys.exit(1 if failed or rc not in (0, 1) else 0)


if __name__ == "__main__":
    main()
