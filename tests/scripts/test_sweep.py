#!/usr/bin/python3
"""shapestudy sweep: the merged file and the CSV hold every trial with its variation; the trials
are those `shapestudy run` gives alone; a sweep killed half way and run again keeps its finished
trials and ends with the same results; under mpirun the trials are handed out by rank 0.

Usage: test_sweep.py SHAPESTUDY [MPIRUN]   (unittest; writes only into a temporary folder)
"""
import csv
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path

import h5py

APP = MPIRUN = None
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMP_NUM_THREADS="1")

SWEEP = """
[sweep]
device = "II"
particles = 60
seeds = [1, 2]
set = ["stages.settle_max_time=2.0"]
out = "{out}"
threads = 1
workers = 2

[[variation]]
name = "wall 43 mm/s"
set = []

[[variation]]
name = "wall 20 mm/s"
set = ["device.wall_speed=0.02"]
"""


def results(path):
    with h5py.File(path, "r") as f:
        t = f["trials"]
        return [(k, t[k].attrs["variation"], int(t[k]["run"].attrs["seed"]), str(t[k]["run"].attrs["status"]),
                 t[k]["bodies/final/position"][:].tobytes()) for k in sorted(t)]


class Sweep(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = Path(tempfile.mkdtemp(prefix="ss_sweep_"))
        cls.ref = cls.tmp / "ref.h5"
        cls.file = cls.tmp / "ref.toml"
        cls.file.write_text(SWEEP.format(out=cls.ref))
        r = subprocess.run([APP, "sweep", str(cls.file)], capture_output=True, text=True, env=ENV)
        assert r.returncode == 0, r.stdout + r.stderr
        cls.log = r.stdout
        cls.reference = results(cls.ref)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_merged_file_and_summary(self):
        names = [x[1] for x in self.reference]
        self.assertEqual(names, ["wall 43 mm/s"] * 2 + ["wall 20 mm/s"] * 2)
        self.assertEqual([x[2] for x in self.reference], [1, 2, 1, 2])
        with h5py.File(self.ref, "r") as f:
            self.assertEqual(int(f["trials"].attrs["count"]), 4)
            self.assertIn("wall_speed=0.02", f["sweep"].attrs["sweep_toml"])
            self.assertEqual(f["trials/002/run"].attrs["label"], "wall 20 mm/s")
            self.assertIn("device.wall_speed=0.02", f["trials/003"].attrs["variation_sets"])
            self.assertIn("wall_speed = 0.02", f["trials/003/run"].attrs["case_toml"])
        rows = list(csv.DictReader(open(self.ref.with_suffix(".csv"))))
        self.assertEqual(len(rows), 4)
        for r in rows:
            self.assertEqual(r["status"], "completed")
            self.assertTrue(0 < float(r["theta_deg"]) < 90)
            self.assertTrue(0 < float(r["theta_top_deg"]) < 90)
        self.assertIn("4/4 done", self.log)
        self.assertFalse((self.tmp / "ref.h5.parts").exists())
        # The picture of a sweep: one contact sheet of every trial.
        png = self.tmp / "sheet.png"
        subprocess.run([APP, "plot", str(self.ref), "--out", str(png)], check=True, capture_output=True)
        self.assertEqual(png.read_bytes()[:8], b"\x89PNG\r\n\x1a\n")

    def test_sensitivity_table_and_tornado(self):
        # The knob's effect against the baseline, as scripts/sensitivity.py gives it, equals the
        # one computed here from the sweep's own CSV summary; the same from a folder of parts.
        script = Path(__file__).resolve().parents[2] / "scripts" / "sensitivity.py"
        rows = list(csv.DictReader(open(self.ref.with_suffix(".csv"))))
        th = {v: [float(r["theta_deg"]) for r in rows if r["variation"] == v]
              for v in ("wall 43 mm/s", "wall 20 mm/s")}
        se = {v: statistics.stdev(x) / len(x) ** 0.5 for v, x in th.items()}
        diff = statistics.mean(th["wall 20 mm/s"]) - statistics.mean(th["wall 43 mm/s"])
        diff_se = (se["wall 43 mm/s"] ** 2 + se["wall 20 mm/s"] ** 2) ** 0.5
        png, out = self.tmp / "tornado.png", self.tmp / "sens.csv"
        r = subprocess.run(["/usr/bin/python3", str(script), str(self.ref), "--baseline", "wall 43 mm/s",
                            "--png", str(png), "--csv", str(out)], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("| wall 20 mm/s | 2 (0) |", r.stdout)
        got = {x["variation"]: x for x in csv.DictReader(open(out))}
        self.assertAlmostEqual(float(got["wall 20 mm/s"]["diff_deg"]), diff, places=6)  # the summary CSV holds 10 digits
        self.assertAlmostEqual(float(got["wall 20 mm/s"]["diff_se_deg"]), diff_se, places=6)
        self.assertEqual(float(got["wall 43 mm/s"]["diff_deg"]), 0.0)
        self.assertEqual(png.read_bytes()[:8], b"\x89PNG\r\n\x1a\n")
        # Student's t quantiles of the Welch interval against the printed tables.
        sys.path.insert(0, str(script.parent))
        import sensitivity
        for df, q in ((1, 12.706), (4, 2.776), (10, 2.228), (30, 2.042)):
            self.assertAlmostEqual(sensitivity.t_quantile(0.975, df), q, places=3)
        # A sweep still running: its finished parts, one file per trial.
        parts = self.tmp / "sens.parts"
        parts.mkdir()
        with h5py.File(self.ref, "r") as f:
            for k in sorted(f["trials"])[:3]:
                with h5py.File(parts / f"trial-{k}.h5", "w") as g:
                    for name in ("run", "measure"):
                        f.copy(f["trials"][k][name], g, name)
        r = subprocess.run(["/usr/bin/python3", str(script), str(parts), "--baseline", "wall 43 mm/s"],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("3 finished trials", r.stdout)
        self.assertIn("| wall 20 mm/s | 1 (0) |", r.stdout)
        # A knob swept in a file of its own, read with the baseline's file: the same difference.
        split = {v: self.tmp / f"split-{i}.parts" for i, v in enumerate(("wall 43 mm/s", "wall 20 mm/s"))}
        for d in split.values():
            d.mkdir()
        with h5py.File(self.ref, "r") as f:
            for k in sorted(f["trials"]):
                with h5py.File(split[f["trials"][k].attrs["variation"]] / f"trial-{k}.h5", "w") as g:
                    for name in ("run", "measure"):
                        f.copy(f["trials"][k][name], g, name)
        out2 = self.tmp / "sens2.csv"
        r = subprocess.run(["/usr/bin/python3", str(script), str(split["wall 20 mm/s"]),
                            str(split["wall 43 mm/s"]), "--baseline", "wall 43 mm/s", "--csv", str(out2)],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        got2 = {x["variation"]: x for x in csv.DictReader(open(out2))}
        self.assertAlmostEqual(float(got2["wall 20 mm/s"]["diff_deg"]), diff, places=6)
        self.assertAlmostEqual(float(got2["wall 20 mm/s"]["diff_se_deg"]), diff_se, places=6)
        # The records of a sweep (one line per trial, full precision) read back as a sweep give
        # the table of the result file to the last digit, also pooled with a folder of parts.
        rec = self.tmp / "records.csv"
        r = subprocess.run(["/usr/bin/python3", str(script), str(self.ref), "--baseline", "wall 43 mm/s",
                            "--records", str(rec)], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        lines = list(csv.DictReader(open(rec)))
        self.assertEqual(len(lines), 4)
        self.assertEqual({x["device"] for x in lines}, {"II"})
        self.assertTrue(all(x["code_version"] and x["source"].startswith("ref.h5:/trials/") for x in lines))
        out3 = self.tmp / "sens3.csv"
        r = subprocess.run(["/usr/bin/python3", str(script), str(rec), "--baseline", "wall 43 mm/s",
                            "--csv", str(out3)], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("4 trials recorded in", r.stdout)
        self.assertEqual(open(out3).read(), open(out).read())
        base_rec = self.tmp / "records_base.csv"
        r = subprocess.run(["/usr/bin/python3", str(script), str(split["wall 43 mm/s"]),
                            "--records", str(base_rec)], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        out4 = self.tmp / "sens4.csv"
        r = subprocess.run(["/usr/bin/python3", str(script), str(split["wall 20 mm/s"]), str(base_rec),
                            "--baseline", "wall 43 mm/s", "--csv", str(out4)], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(open(out4).read(), open(out2).read())
        # --only keeps one variation: its records are the lines of the full records for it.
        only_rec = self.tmp / "records_only.csv"
        r = subprocess.run(["/usr/bin/python3", str(script), str(self.ref), "--only", "wall 20 mm/s",
                            "--records", str(only_rec)], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(list(csv.DictReader(open(only_rec))),
                         [x for x in lines if x["variation"] == "wall 20 mm/s"])
        self.assertEqual(len(list(csv.DictReader(open(only_rec)))), 2)
        r = subprocess.run(["/usr/bin/python3", str(script), str(self.ref), "--only", "wall 30 mm/s"],
                           capture_output=True, text=True)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("'wall 30 mm/s'", r.stderr)
        self.assertIn("'wall 20 mm/s'", r.stderr)
        # A trial given twice (its records and its result file) is refused, not counted twice.
        r = subprocess.run(["/usr/bin/python3", str(script), str(rec), str(self.ref)], capture_output=True,
                           text=True)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("seed 1 is read twice", r.stderr)
        # A CSV that is not a records file (the table of --csv) is refused with the missing columns.
        r = subprocess.run(["/usr/bin/python3", str(script), str(out)], capture_output=True, text=True)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("not a records file", r.stderr)

    def test_size_effect_groups_by_particle_count(self):
        # scripts/size_effect.py groups trials by device and the number generated, whatever the
        # variations are called, and gives each group's difference from the largest count. Here
        # the sweep's four trials (60 particles each) as a folder of parts, two of them relabelled
        # as 120 particles: two groups of two, their means and difference those of the trials.
        script = Path(__file__).resolve().parents[2] / "scripts" / "size_effect.py"
        parts = self.tmp / "size.parts"
        parts.mkdir()
        theta = {}
        with h5py.File(self.ref, "r") as f:
            for i, k in enumerate(sorted(f["trials"])):
                with h5py.File(parts / f"trial-{k}.h5", "w") as g:
                    for name in ("run", "measure"):
                        f.copy(f["trials"][k][name], g, name)
                    n = 120 if i % 2 else 60
                    g["run"].attrs["n_generated"] = n
                    theta.setdefault(n, []).append(float(g["measure/aor"].attrs["theta_deg"]))
        out, png = self.tmp / "size.csv", self.tmp / "size.png"
        r = subprocess.run(["/usr/bin/python3", str(script), str(parts), "--csv", str(out), "--png", str(png)],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        got = {int(x["particles"]): x for x in csv.DictReader(open(out))}
        self.assertEqual(sorted(got), [60, 120])
        for n in (60, 120):
            self.assertEqual((got[n]["device"], int(got[n]["completed"])), ("II", 2))
            self.assertAlmostEqual(float(got[n]["mean_deg"]), statistics.mean(theta[n]), places=9)
        self.assertAlmostEqual(float(got[60]["minus_largest_deg"]),
                               statistics.mean(theta[60]) - statistics.mean(theta[120]), places=9)
        self.assertEqual(float(got[120]["minus_largest_deg"]), 0.0)
        self.assertEqual(png.read_bytes()[:8], b"\x89PNG\r\n\x1a\n")

    def test_a_trial_is_what_run_gives_alone(self):
        one = self.tmp / "one.h5"
        subprocess.run([APP, "--device", "II", "--particles", "60", "--seed", "2", "--threads", "1", "--quiet",
                        "--set", "stages.settle_max_time=2.0", "--set", "device.wall_speed=0.02",
                        "--set", 'run.label="wall 20 mm/s"', "--out", str(one)], check=True, env=ENV,
                       capture_output=True)
        with h5py.File(one, "r") as f:
            self.assertEqual(f["bodies/final/position"][:].tobytes(), self.reference[3][4])

    def test_killed_sweep_resumes_and_keeps_finished_trials(self):
        out = self.tmp / "kill.h5"
        sf = self.tmp / "kill.toml"
        sf.write_text(SWEEP.format(out=out))
        parts = Path(str(out) + ".parts")
        p = subprocess.Popen([APP, "sweep", str(sf)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV)
        deadline = time.time() + 300
        while time.time() < deadline and not list(parts.glob("*.spec")):
            time.sleep(0.2)
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
        self.assertTrue(list(parts.glob("*.spec")), "no trial finished before the kill")
        time.sleep(0.5)
        # The workers died with the sweep.
        left = subprocess.run(["pgrep", "-f", str(parts)], capture_output=True, text=True).stdout.split()
        self.assertEqual(left, [])
        r = subprocess.run([APP, "sweep", str(sf)], capture_output=True, text=True, env=ENV)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("done in an earlier run and kept", r.stdout)
        got = results(out)
        self.assertEqual([x[1:4] for x in got], [x[1:4] for x in self.reference])
        for g, ref in zip(got, self.reference):
            self.assertEqual(g[4], ref[4], f"trial {g[0]} differs after the resume")

    def test_under_mpirun_rank_zero_hands_out_the_trials(self):
        if not MPIRUN:
            self.skipTest("no mpirun")
        out = self.tmp / "mpi.h5"
        sf = self.tmp / "mpi.toml"
        sf.write_text(SWEEP.format(out=out))
        r = subprocess.run([MPIRUN, "--oversubscribe", "--bind-to", "none", "-np", "3", APP, "sweep", str(sf)],
                           capture_output=True, text=True, env=ENV)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        got = results(out)
        for g, ref in zip(got, self.reference):
            self.assertEqual(g[1:], ref[1:])

    def test_only_runs_one_variation_and_the_rest_later(self):
        out = self.tmp / "only.h5"
        sf = self.tmp / "only.toml"
        sf.write_text(SWEEP.format(out=out))
        parts = Path(str(out) + ".parts")
        r = subprocess.run([APP, "sweep", str(sf), "--only", "wall 20 mm/s"], capture_output=True,
                           text=True, env=ENV)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("2 not selected by --only or --seeds left for later", r.stdout)
        self.assertFalse(out.exists(), "merged before every trial ran")
        with h5py.File(parts / "trial-002.h5", "r") as f:  # variation 2, seed 1
            self.assertEqual(f["bodies/final/position"][:].tobytes(), self.reference[2][4])
        self.assertEqual(sorted(x.name for x in parts.glob("*.spec")), ["trial-002.spec", "trial-003.spec"])
        # A dry run shows which trials a real run would keep, and runs nothing.
        r = subprocess.run([APP, "sweep", str(sf), "--dry-run"], capture_output=True, text=True, env=ENV)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        kept = [line.split()[1] for line in r.stdout.splitlines() if "(done, kept)" in line]
        self.assertEqual(kept, ["2", "3"], r.stdout)
        self.assertEqual(len(r.stdout.splitlines()), 4, r.stdout)
        self.assertEqual(sorted(x.name for x in parts.glob("*.spec")), ["trial-002.spec", "trial-003.spec"])
        r = subprocess.run([APP, "sweep", str(sf)], capture_output=True, text=True, env=ENV)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("2 done in an earlier run and kept", r.stdout)
        self.assertEqual(results(out), self.reference)

    def test_seeds_run_some_seeds_now_and_the_rest_later(self):
        # --seeds 2 with --only: one trial (variation 2, seed 2); then --seeds 1 the other seed of
        # both variations; then the rest, merged: the same file as one sweep.
        out = self.tmp / "seeds.h5"
        sf = self.tmp / "seeds.toml"
        sf.write_text(SWEEP.format(out=out))
        parts = Path(str(out) + ".parts")
        r = subprocess.run([APP, "sweep", str(sf), "--only", "wall 20 mm/s", "--seeds", "2"],
                           capture_output=True, text=True, env=ENV)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("3 not selected by --only or --seeds left for later", r.stdout)
        self.assertEqual(sorted(x.name for x in parts.glob("*.spec")), ["trial-003.spec"])
        with h5py.File(parts / "trial-003.h5", "r") as f:
            self.assertEqual(f["bodies/final/position"][:].tobytes(), self.reference[3][4])
        r = subprocess.run([APP, "sweep", str(sf), "--seeds", "1-1"], capture_output=True, text=True, env=ENV)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("1 done in an earlier run and kept", r.stdout)
        self.assertEqual(sorted(x.name for x in parts.glob("*.spec")),
                         ["trial-000.spec", "trial-002.spec", "trial-003.spec"])
        self.assertFalse(out.exists(), "merged before every trial ran")
        r = subprocess.run([APP, "sweep", str(sf), "--seeds", "1,2"], capture_output=True, text=True, env=ENV)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("3 done in an earlier run and kept", r.stdout)
        self.assertEqual(results(out), self.reference)

    def test_seeds_must_be_seeds_of_the_sweep(self):
        for bad, frag in (("3", "seeds of this sweep: 1, 2"), ("2-1", "A <= B"), ("x", "A-B"),
                          ("1,,2", "A-B"), ("0-2", "seeds of this sweep: 1, 2"), ("-1", "A-B")):
            r = subprocess.run([APP, "sweep", str(self.file), "--seeds", bad, "--dry-run"], capture_output=True,
                               text=True, env=ENV)
            self.assertEqual(r.returncode, 2, bad + ": " + r.stdout + r.stderr)
            self.assertIn("--seeds", r.stderr, bad)
            self.assertIn(frag, r.stderr, bad)
            self.assertIn(str(self.file), r.stderr, bad)

    def test_only_names_a_variation(self):
        r = subprocess.run([APP, "sweep", str(self.file), "--only", "wall 30 mm/s"], capture_output=True,
                           text=True, env=ENV)
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        for frag in ("--only", "wall 30 mm/s", "'wall 43 mm/s', 'wall 20 mm/s'"):
            self.assertIn(frag, r.stderr)

    def test_bad_variation_is_refused_before_running(self):
        sf = self.tmp / "bad.toml"
        sf.write_text(SWEEP.format(out=self.tmp / "bad.h5").replace("device.wall_speed=0.02", "device.wall_sped=0.02"))
        r = subprocess.run([APP, "sweep", str(sf)], capture_output=True, text=True, env=ENV)
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("wall 20 mm/s", r.stderr)
        self.assertIn("wall_sped", r.stderr)
        self.assertFalse((self.tmp / "bad.h5.parts").exists() and any((self.tmp / "bad.h5.parts").iterdir()))


if __name__ == "__main__":
    APP = sys.argv[1]
    MPIRUN = sys.argv[2] if len(sys.argv) > 2 else None
    unittest.main(argv=[sys.argv[0]], verbosity=2)
