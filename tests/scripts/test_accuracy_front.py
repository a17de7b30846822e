#!/usr/bin/python3
"""scripts/accuracy_front.py: the clump is exact against its own spheres (so the script's analytic
reference and the program's forces agree to rounding), the hull is exact against a plate and
bounded against a particle, the AOR error is the Welch difference of the sweep's own summary, the
Pareto front and the refusal bound are what they say, and bad input is refused.

Usage: test_accuracy_front.py SHAPESTUDY   (unittest; writes only into a temporary folder)
"""
import csv
import math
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
SCRIPT = REPO / "scripts" / "accuracy_front.py"
sys.path.insert(0, str(REPO / "scripts"))
import accuracy_front  # noqa: E402

APP = None
ENV = dict(os.environ, OMP_NUM_THREADS="1", MPLBACKEND="Agg")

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
name = "clump"
set = []

[[variation]]
name = "clump, dt 0.4 dt_cr"
set = ["time.dt_fraction=0.4"]

[[variation]]
name = "hull"
set = ['run.shape="hull"']

[[variation]]
name = "sphere"
set = ['run.shape="sphere"', 'contact.rolling="epsd"', "contact.particle_particle.rolling_friction=0.1", "contact.particle_wall.rolling_friction=0.1"]
"""


class AccuracyFront(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls._tmp = tempfile.TemporaryDirectory(prefix="ss_accfront_")
        cls.tmp = Path(cls._tmp.name)
        cls.sweep = cls.tmp / "acc.toml"
        cls.result = cls.tmp / "acc.h5"
        # The device trials of the hull are not needed here (its errors are contact tests): the
        # sweep runs the two clump variations only, and the script reads the parts folder.
        cls.sweep.write_text(SWEEP.format(out=cls.result))
        r = subprocess.run([APP, "sweep", str(cls.sweep), "--only", "clump", "--only", "clump, dt 0.4 dt_cr"],
                           capture_output=True, text=True, env=ENV)
        assert r.returncode == 0, r.stdout + r.stderr
        cls.out = cls.tmp / "out"
        cls.res = subprocess.run([sys.executable, str(SCRIPT), str(cls.sweep), "--poses", "8",
                                  "--out", str(cls.out), "--app", APP],
                                 capture_output=True, text=True, env=ENV)
        assert cls.res.returncode == 0, cls.res.stdout + cls.res.stderr
        with open(cls.out / "accuracy_front.csv", newline="") as f:
            cls.rows = {r["variation"]: r for r in csv.DictReader(f)}

    @classmethod
    def tearDownClass(cls):
        cls._tmp.cleanup()

    def test_clump_is_exact_against_its_own_spheres(self):
        for name in ("clump", "clump, dt 0.4 dt_cr"):
            for key in ("pair_error", "plate_error", "pair_error_rest", "plate_error_rest"):
                with self.subTest(variation=name, error=key):
                    v = float(self.rows[name][key])
                    self.assertGreaterEqual(v, 0.0)
                    self.assertLess(v, 1e-9)

    def test_hull_is_exact_on_a_plate_and_not_against_a_particle(self):
        r = self.rows["hull"]
        # The hull of spheres meets a plane where its lowest sphere does: the same force.
        self.assertLess(abs(float(r["plate_error"])), 1e-9)
        # Against a particle a convex hull overlaps deeper than the spheres in a concave pose: a
        # large error, measured or bounded (negative) when the program refuses the start.
        self.assertGreater(abs(float(r["pair_error"])), 0.1)
        self.assertEqual(int(r["trials"]), 0)
        self.assertEqual(r["wall_per_trial_s"], "nan")

    def test_sphere_is_measured_against_the_union_it_stands_for(self):
        # One sphere of the particle's volume (group 14's model) carries the four reference spheres
        # of the particle it stands for in its body frame, and is measured against their union:
        # it touches a plate at its own radius, not at the lowest of the four, so its force
        # differs from theirs at every pose.
        r = self.rows["sphere"]
        for key in ("pair_error", "plate_error", "pair_error_rest", "plate_error_rest"):
            with self.subTest(error=key):
                self.assertNotEqual(r[key], "")
                self.assertGreater(abs(float(r[key])), 0.05)
        self.assertGreater(float(r["contact_error"]), float(r["restitution_error"]))

    def test_time_step_moves_the_restitution_only(self):
        base, coarse = self.rows["clump"], self.rows["clump, dt 0.4 dt_cr"]
        self.assertEqual(base["pair_error"], coarse["pair_error"])
        self.assertNotEqual(base["restitution_error"], coarse["restitution_error"])
        self.assertEqual(float(coarse["contact_error"]), float(coarse["restitution_error"]))

    def test_aor_error_is_the_welch_difference_of_the_sweep(self):
        parts = Path(str(self.result) + ".parts")
        theta = {}
        for f in sorted(parts.glob("trial-*.h5")):
            with h5py.File(f, "r") as h:
                theta.setdefault(h["run"].attrs["label"], []).append(float(h["measure/aor"].attrs["theta_deg"]))
        a, b = np.array(theta["clump"]), np.array(theta["clump, dt 0.4 dt_cr"])
        r = self.rows["clump, dt 0.4 dt_cr"]
        self.assertAlmostEqual(float(r["aor_error_deg"]), abs(b.mean() - a.mean()), places=9)
        self.assertAlmostEqual(float(r["aor_error_se_deg"]),
                               math.sqrt(a.var(ddof=1) / a.size + b.var(ddof=1) / b.size), places=9)
        self.assertEqual(float(self.rows["clump"]["aor_error_deg"]), 0.0)

    def test_overlaps_from_the_benchmark(self):
        bench = tomllib.loads((REPO / "data" / "tc105.toml").read_text())
        kn = bench["material"]["resin_stiffness"]["normal_spring"]
        rest = bench["material"]["resin_stiffness"]["representative_force"] / kn
        self.assertIn(f"at rest {rest * 1e6:.3f} um", self.res.stdout)

    def test_figure_written(self):
        png = self.out / "accuracy_front.png"
        self.assertEqual(png.read_bytes()[:8], b"\x89PNG\r\n\x1a\n")

    def test_pareto_front(self):
        pts = [(1.0, 5.0), (2.0, 3.0), (3.0, 4.0), (4.0, 1.0), (2.5, 3.0)]
        self.assertEqual(accuracy_front.pareto(pts), [0, 1, 3])

    def test_refusal_bound(self):
        msg = "body 5 overlaps body 13 by 0.1 mm at the start, 7.9 % of the contact radius"
        self.assertAlmostEqual(accuracy_front.bound_from(msg, 1e-5), 9.0, places=12)

    def test_baseline_must_be_a_variation(self):
        r = subprocess.run([sys.executable, str(SCRIPT), str(self.sweep), "--baseline", "cube",
                            "--out", str(self.tmp / "bad"), "--app", APP],
                           capture_output=True, text=True, env=ENV)
        self.assertEqual(r.returncode, 2)
        self.assertIn("'cube' is not a variation", r.stderr)
        self.assertIn("clump, dt 0.4 dt_cr", r.stderr)


if __name__ == "__main__":
    APP = sys.argv[1]
    unittest.main(argv=[sys.argv[0]], verbosity=2)
