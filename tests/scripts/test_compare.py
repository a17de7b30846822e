#!/usr/bin/python3
"""Test of scripts/compare.py on synthetic result files.

Run:  /usr/bin/python3 tests/scripts/test_compare.py
Self-contained (unittest, numpy, h5py); writes only into a temporary directory.
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys
import tempfile
import tomllib
import unittest
from pathlib import Path

import h5py
import numpy as np

REPO = Path(__file__).resolve().parent.parent.parent
SCRIPT = REPO / "scripts" / "compare.py"
REPO_TC105 = REPO / "data" / "tc105.toml"

# Known theta values [deg] per (device, shape, label); label "" = no label attribute.
SINGLE = {
    ("I", "clump", ""): [40.2, 41.7, 39.9, 42.3, 40.8],
    ("I", "potential", ""): [36.1, 37.4, 35.2, 36.9],
    ("II", "potential", ""): [31.0, 32.5, 30.2],
    ("II", "clump", ""): [34.8, 36.0],
}
SWEEP = {  # all in one sweep file, each trial with label "clump dt=0.2"
    ("II", "clump", "clump dt=0.2"): [33.1, 34.9, 35.5, 32.8, 36.2, 34.0],
}
TOP_OFFSET = 1.5   # theta_top_deg - theta_deg of every fixture trial
SWEEP_FAILED_TRIAL = "006"   # a trial of the sweep without /measure/aor
FAILED_SINGLE = "single_failed.h5"


def wall_time(device: str, shape: str, i: int) -> float:
    return 100.0 + 10.0 * i + (50.0 if device == "II" else 0.0) + (7.0 if shape == "clump" else 0.0)


def write_trial(grp: h5py.Group, *, device: str, shape: str, label: str, seed: int,
                theta: float | None, wall: float) -> None:
    run = grp.create_group("run")
    run.attrs["code_version"] = "test-0.0"
    run.attrs["case_toml"] = f"[case]\nshape = '{shape}'\ndevice = '{device}'\n"
    run.attrs["seed"] = np.int64(seed)
    run.attrs["shape"] = shape
    run.attrs["device"] = device
    if label:
        run.attrs["label"] = label
    run.attrs["threads"] = np.int64(4)
    run.attrs["wall_time_s"] = float(wall)
    run.attrs["steps"] = np.int64(200000)
    run.attrs["dt"] = 1e-5
    run.attrs["dt_over_dtcr"] = 0.2
    run.attrs["n_generated"] = np.int64(2150 if device == "I" else 2700)
    run.attrs["n_left"] = np.int64(1500)
    run.attrs["n_sunk"] = np.int64(0)
    if theta is None:
        return
    aor = grp.create_group("measure/aor")
    aor.attrs["theta_deg"] = float(theta)
    aor.attrs["theta_body_deg"] = float(theta) - 1.0
    aor.attrs["theta_top_deg"] = float(theta) + TOP_OFFSET
    aor.attrs["apex"] = np.array([0.0, 0.0, 0.05])
    if device == "II":
        ti = theta + np.sin(np.deg2rad(np.arange(360.0)))
        aor.create_dataset("theta_i_deg", data=ti)


class CompareTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls._tmp = tempfile.TemporaryDirectory(prefix="test_compare_")
        cls.tmp = Path(cls._tmp.name)
        cls.data = cls.tmp / "results"
        cls.data.mkdir()
        cls.walls = {}
        seed = 0
        for (dev, shape, label), thetas in SINGLE.items():
            walls = []
            for i, th in enumerate(thetas):
                seed += 1
                w = wall_time(dev, shape, i)
                walls.append(w)
                with h5py.File(cls.data / f"single_{dev}_{shape}_{i}.h5", "w") as fh:
                    write_trial(fh, device=dev, shape=shape, label=label, seed=seed,
                                theta=th, wall=w)
            cls.walls[(dev, shape, label)] = walls
        with h5py.File(cls.data / FAILED_SINGLE, "w") as fh:
            write_trial(fh, device="I", shape="clump", label="", seed=999, theta=None, wall=5.0)
        with h5py.File(cls.data / "sweep_clump.h5", "w") as fh:
            trials = fh.create_group("trials")
            k = 0
            for (dev, shape, label), thetas in SWEEP.items():
                walls = []
                for i, th in enumerate(thetas):
                    w = wall_time(dev, shape, i) + 3.0
                    walls.append(w)
                    write_trial(trials.create_group(f"{k:03d}"), device=dev, shape=shape,
                                label=label, seed=k, theta=th, wall=w)
                    k += 1
                cls.walls[(dev, shape, label)] = walls
            assert f"{k:03d}" == SWEEP_FAILED_TRIAL
            write_trial(trials.create_group(SWEEP_FAILED_TRIAL), device="II", shape="clump",
                        label="clump dt=0.2", seed=k, theta=None, wall=1.0)
        (cls.tmp / "not_hdf5.h5").write_text("this is not an HDF5 file\n")
        with h5py.File(cls.tmp / "no_layout.h5", "w") as fh:
            fh.create_dataset("x", data=np.arange(3))
        with open(REPO_TC105, "rb") as fh:
            cls.tc105 = tomllib.load(fh)
        cls.out = cls.tmp / "out_label"
        cls.res = cls.run_compare("--out", str(cls.out), str(cls.data / "*.h5"))

    @classmethod
    def tearDownClass(cls):
        cls._tmp.cleanup()

    @staticmethod
    def run_compare(*args: str) -> subprocess.CompletedProcess:
        env = dict(os.environ, MPLBACKEND="Agg")
        env.setdefault("MPLCONFIGDIR", tempfile.gettempdir())
        return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True,
                              text=True, timeout=60, env=env)

    @staticmethod
    def read_csv(path: Path) -> dict[tuple[str, str], dict]:
        with open(path, newline="") as fh:
            return {(r["device"], r["case"]): r for r in csv.DictReader(fh)}

    def expected(self, by: str) -> dict[tuple[str, str], tuple[list[float], list[float]]]:
        exp: dict[tuple[str, str], tuple[list[float], list[float]]] = {}
        for src in (SINGLE, SWEEP):
            for (dev, shape, label), thetas in src.items():
                name = (label or shape) if by == "label" else shape
                th, wl = exp.setdefault((dev, name), ([], []))
                th.extend(thetas)
                wl.extend(self.walls[(dev, shape, label)])
        return exp

    def check_csv(self, path: Path, by: str) -> None:
        rows = self.read_csv(path)
        exp = self.expected(by)
        self.assertEqual(set(rows), set(exp))
        for key, (th, wl) in exp.items():
            r = rows[key]
            th = np.asarray(th)
            with self.subTest(case=key):
                self.assertEqual(int(r["n"]), th.size)
                self.assertAlmostEqual(float(r["mean_deg"]), np.mean(th), places=3)
                self.assertAlmostEqual(float(r["sd_deg"]), np.std(th, ddof=1), places=3)
                self.assertAlmostEqual(float(r["min_deg"]), np.min(th), places=3)
                self.assertAlmostEqual(float(r["mean_top_deg"]), np.mean(th) + TOP_OFFSET, places=3)
                self.assertAlmostEqual(float(r["max_deg"]), np.max(th), places=3)
                self.assertAlmostEqual(float(r["wall_time_mean_s"]), np.mean(wl), places=2)
                exp_mean = self.tc105["experiment"][f"device_{key[0]}_mean_deg"]
                self.assertAlmostEqual(float(r["diff_to_exp_deg"]), np.mean(th) - exp_mean,
                                       places=3)

    # ------------------------------------------------------------------ good input

    def test_exit_zero(self):
        self.assertEqual(self.res.returncode, 0, self.res.stderr)
        self.assertNotIn("Traceback", self.res.stderr)

    def test_pngs_written(self):
        for name in ("aor_hist_device_I.png", "aor_hist_device_II.png", "aor_box.png",
                     "aor_cost.png"):
            p = self.out / name
            with self.subTest(png=name):
                self.assertTrue(p.is_file(), f"{p} missing")
                self.assertGreater(p.stat().st_size, 1000)
                self.assertEqual(p.read_bytes()[:8], b"\x89PNG\r\n\x1a\n")

    def test_csv_by_label(self):
        self.check_csv(self.out / "aor_summary.csv", "label")

    def test_printed_table(self):
        for name in ("clump", "potential", "clump dt=0.2"):
            self.assertIn(name, self.res.stdout)

    def test_failed_trials_skipped_with_warning(self):
        err = self.res.stderr
        self.assertIn("warning", err)
        sweep_lines = [ln for ln in err.splitlines() if "sweep_clump.h5" in ln]
        self.assertTrue(any(SWEEP_FAILED_TRIAL in ln for ln in sweep_lines), err)
        self.assertTrue(any(FAILED_SINGLE in ln for ln in err.splitlines()), err)

    def test_by_shape_and_explicit_tc105(self):
        # A modified tc105 file: the difference to the experiment must follow it.
        doc = (REPO_TC105.read_text()
               .replace("device_I_mean_deg  = 41.4", "device_I_mean_deg  = 45.0"))
        self.assertIn("device_I_mean_deg  = 45.0", doc)
        tc = self.tmp / "tc105_mod.toml"
        tc.write_text(doc)
        out = self.tmp / "out_shape"
        files = sorted(str(p) for p in self.data.glob("*.h5"))   # explicit file names
        res = self.run_compare("--out", str(out), "--by", "shape", "--tc105", str(tc), *files)
        self.assertEqual(res.returncode, 0, res.stderr)
        rows = self.read_csv(out / "aor_summary.csv")
        exp = self.expected("shape")
        self.assertEqual(set(rows), set(exp))
        for key, (th, _) in exp.items():
            self.assertEqual(int(rows[key]["n"]), len(th))
            self.assertAlmostEqual(float(rows[key]["mean_deg"]), np.mean(th), places=3)
            self.assertAlmostEqual(float(rows[key]["sd_deg"]), np.std(th, ddof=1), places=3)
        th_i = SINGLE[("I", "clump", "")]
        self.assertAlmostEqual(float(rows[("I", "clump")]["diff_to_exp_deg"]),
                               np.mean(th_i) - 45.0, places=3)

    def test_rename_pools_cases(self):
        out = self.tmp / "out_rename"
        res = self.run_compare("--out", str(out), "--by", "shape", "--rename", "potential=convex",
                               "--rename", "clump=convex", str(self.data / "*.h5"))
        self.assertEqual(res.returncode, 0, res.stderr)
        rows = self.read_csv(out / "aor_summary.csv")
        exp = self.expected("shape")
        for dev in ("I", "II"):
            pooled = [th for (d, shape), (ths, _) in exp.items() if d == dev
                      and shape in ("potential", "clump") for th in ths]
            if not pooled:
                continue
            with self.subTest(device=dev):
                self.assertNotIn((dev, "clump"), rows)
                self.assertEqual(int(rows[(dev, "convex")]["n"]), len(pooled))
                self.assertAlmostEqual(float(rows[(dev, "convex")]["mean_deg"]),
                                       np.mean(pooled), places=3)

    def test_rename_needs_old_and_new(self):
        res = self.run_compare("--out", str(self.tmp / "out_bad"), "--rename", "clump",
                               str(self.data / "*.h5"))
        self.assertEqual(res.returncode, 2)
        self.assertIn("OLD=NEW", res.stderr)

    def test_only_one_device(self):
        out = self.tmp / "out_dev_I"
        res = self.run_compare("--out", str(out), str(self.data / "single_I_*.h5"))
        self.assertEqual(res.returncode, 0, res.stderr)
        self.assertTrue((out / "aor_hist_device_I.png").is_file())
        self.assertTrue((out / "aor_box.png").is_file())
        self.assertFalse((out / "aor_hist_device_II.png").exists())
        self.assertEqual({k[0] for k in self.read_csv(out / "aor_summary.csv")}, {"I"})

    def test_median_and_interval_of_the_mean(self):
        rows = self.read_csv(self.out / "aor_summary.csv")
        # Student's t, 97.5 % quantile, from a printed table: df = 4 (n = 5) and df = 3 (n = 4).
        t975 = {4: 2.776445, 3: 3.182446}
        for key, th in ((("I", "clump"), SINGLE[("I", "clump", "")]),
                        (("I", "potential"), SINGLE[("I", "potential", "")])):
            th = np.asarray(th)
            half = t975[th.size - 1] * np.std(th, ddof=1) / np.sqrt(th.size)
            with self.subTest(case=key):
                self.assertAlmostEqual(float(rows[key]["median_deg"]), np.median(th), places=3)
                self.assertAlmostEqual(float(rows[key]["mean_ci95_lo_deg"]), th.mean() - half,
                                       places=3)
                self.assertAlmostEqual(float(rows[key]["mean_ci95_hi_deg"]), th.mean() + half,
                                       places=3)

    def test_baseline_differences_welch(self):
        # Two cases of equal size and equal spread: the Welch degrees of freedom are then
        # exactly 2 (n - 1) = 8, whose t quantile is tabled (2.306004); se = sqrt(2 var / n).
        data = self.tmp / "welch"
        data.mkdir(exist_ok=True)
        base = np.array([40.0, 41.0, 42.0, 43.0, 44.0])
        shifted = np.array([47.0, 43.0, 46.0, 44.0, 45.0])   # the same values + 3, reordered
        for label, vals in (("clump", base), ("potential", shifted)):
            for i, th in enumerate(vals):
                with h5py.File(data / f"{label}_{i}.h5", "w") as fh:
                    write_trial(fh, device="I", shape=label, label=label, seed=i + 1, theta=th,
                                wall=10.0)
        out = self.tmp / "out_welch"
        res = self.run_compare("--out", str(out), "--baseline", "clump", str(data / "*.h5"))
        self.assertEqual(res.returncode, 0, res.stderr)
        with open(out / "aor_differences.csv", newline="") as fh:
            rows = list(csv.DictReader(fh))
        self.assertEqual(len(rows), 1)
        r = rows[0]
        self.assertEqual((r["device"], r["case"], r["baseline"]), ("I", "potential", "clump"))
        se = np.sqrt(2 * 2.5 / 5)   # var of 40..44 is 2.5
        self.assertAlmostEqual(float(r["diff_deg"]), 3.0, places=4)
        self.assertAlmostEqual(float(r["se_deg"]), se, places=4)
        self.assertAlmostEqual(float(r["welch_df"]), 8.0, places=3)
        self.assertAlmostEqual(float(r["ci95_lo_deg"]), 3.0 - 2.306004 * se, places=3)
        self.assertAlmostEqual(float(r["ci95_hi_deg"]), 3.0 + 2.306004 * se, places=3)
        self.assertIn("potential - clump: +3.00", res.stdout)

    # ------------------------------------------------------------------ records (.csv)

    RECORD_HEADER = ["variation", "seed", "status", "device", "particles", "theta_deg",
                     "theta_top_deg", "wall_time_s", "code_version", "source"]

    def write_records(self, path: Path, with_failed: bool = True) -> None:
        """The fixture's trials as a records file (sensitivity.py --records): the variation is
        the label, or the shape where a trial has none, as compare.py groups them."""
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(self.RECORD_HEADER)
            seed = 0
            for src in (SINGLE, SWEEP):
                for (dev, shape, label), thetas in src.items():
                    for i, th in enumerate(thetas):
                        seed += 1
                        w.writerow([label or shape, seed, "completed", dev, 2150 if dev == "I" else 2700,
                                    repr(th), repr(th + TOP_OFFSET), repr(self.walls[(dev, shape, label)][i]),
                                    "test-0.0", f"fixture {seed}"])
            if with_failed:
                w.writerow(["clump", 999, "failed", "I", 2150, "", "", "5.0", "test-0.0", "failed one"])

    def test_records_give_the_result_files_table(self):
        rec = self.tmp / "records.csv"
        self.write_records(rec)
        out = self.tmp / "out_records"
        res = self.run_compare("--out", str(out), str(rec))
        self.assertEqual(res.returncode, 0, res.stderr)
        self.check_csv(out / "aor_summary.csv", "label")
        self.assertIn("status 'failed'", res.stderr)
        self.assertTrue((out / "aor_box.png").is_file())

    def test_records_and_result_files_pool(self):
        # Records of Device II only, with Device I's result files: the union is the whole table.
        rec = self.tmp / "records_II.csv"
        self.write_records(rec, with_failed=False)
        with open(rec, newline="") as fh:
            rows = list(csv.reader(fh))
        with open(rec, "w", newline="") as fh:
            csv.writer(fh).writerows([rows[0]] + [r for r in rows[1:] if r[3] == "II"])
        out = self.tmp / "out_pooled"
        res = self.run_compare("--out", str(out), str(rec), str(self.data / "single_I_*.h5"),
                               str(self.data / FAILED_SINGLE))
        self.assertEqual(res.returncode, 0, res.stderr)
        self.check_csv(out / "aor_summary.csv", "label")

    def test_a_trial_read_twice_is_refused(self):
        rec = self.tmp / "records_dup.csv"
        with open(rec, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(self.RECORD_HEADER)
            # The first Device I clump fixture file: seed 1, 2150 particles, no label.
            w.writerow(["clump", 1, "completed", "I", 2150, "40.2", "41.7", "100.0", "t", "copy"])
        res = self.run_compare("--out", str(self.tmp / "out_dup"), str(rec),
                               str(self.data / "single_I_clump_0.h5"))
        self.assert_bad(res, "read twice", "single_I_clump_0.h5")
        twice = self.run_compare("--out", str(self.tmp / "out_dup2"), str(rec), str(rec))
        self.assertEqual(twice.returncode, 0, twice.stderr)  # the same file named twice is read once
        # Under another name that --rename makes the same case, it is still the same trial.
        ren = self.tmp / "records_renamed.csv"
        with open(ren, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(self.RECORD_HEADER)
            w.writerow(["default", 1, "completed", "I", 2150, "40.2", "41.7", "100.0", "t", "copy"])
        res = self.run_compare("--out", str(self.tmp / "out_dup3"), "--rename", "default=clump",
                               str(ren), str(self.data / "single_I_clump_0.h5"))
        self.assert_bad(res, "read twice")
        ok = self.run_compare("--out", str(self.tmp / "out_dup4"), str(ren),
                              str(self.data / "single_I_clump_0.h5"))
        self.assertEqual(ok.returncode, 0, ok.stderr)  # without the rename: two cases

    def test_records_need_by_label_and_their_columns(self):
        rec = self.tmp / "records_by.csv"
        self.write_records(rec, with_failed=False)
        self.assert_bad(self.run_compare("--by", "shape", "--out", str(self.tmp / "o1"), str(rec)),
                        "--by label")
        bad = self.tmp / "not_records.csv"
        bad.write_text("a,b\n1,2\n")
        self.assert_bad(self.run_compare("--out", str(self.tmp / "o2"), str(bad)),
                        "not a records file", "variation")
        dev = self.tmp / "bad_device.csv"
        with open(dev, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(self.RECORD_HEADER)
            w.writerow(["clump", 1, "completed", "III", 2150, "40.2", "41.7", "100.0", "t", "x"])
        self.assert_bad(self.run_compare("--out", str(self.tmp / "o3"), str(dev)), "line 2", "'III'")
        short = self.tmp / "short_line.csv"
        with open(short, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(self.RECORD_HEADER)
            w.writerow(["clump", 1, "completed", "I"])
        self.assert_bad(self.run_compare("--out", str(self.tmp / "o4"), str(short)), "line 2",
                        "fields expected")

    def test_baseline_must_be_a_case(self):
        res = self.run_compare("--out", str(self.tmp / "out_bad"), "--baseline", "cube",
                               str(self.data / "*.h5"))
        self.assert_bad(res, "--baseline", "cube", "clump")

    # ------------------------------------------------------------------ bad input

    def assert_bad(self, res: subprocess.CompletedProcess, *fragments: str) -> None:
        self.assertEqual(res.returncode, 2, res.stdout + res.stderr)
        self.assertNotIn("Traceback", res.stderr)
        self.assertIn("error", res.stderr)
        for frag in fragments:
            self.assertIn(frag, res.stderr)

    def test_no_match(self):
        res = self.run_compare("--out", str(self.tmp / "out_bad"),
                               str(self.tmp / "nothing_here_*.h5"))
        self.assert_bad(res, "no files matched")

    def test_not_hdf5(self):
        res = self.run_compare("--out", str(self.tmp / "out_bad"), str(self.tmp / "not_hdf5.h5"))
        self.assert_bad(res, "not_hdf5.h5", "not an HDF5 file")

    def test_no_layout(self):
        res = self.run_compare("--out", str(self.tmp / "out_bad"), str(self.tmp / "no_layout.h5"))
        self.assert_bad(res, "no_layout.h5")

    def test_missing_tc105(self):
        res = self.run_compare("--out", str(self.tmp / "out_bad"),
                               "--tc105", str(self.tmp / "missing.toml"),
                               str(self.data / "*.h5"))
        self.assert_bad(res, "tc105", "missing.toml")


if __name__ == "__main__":
    unittest.main(verbosity=2)
