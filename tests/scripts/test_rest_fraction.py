#!/usr/bin/python3
"""scripts/rest_fraction.py: the share of live body-seconds slower than a speed, from frames
written here with known velocities (the fastest point |v| + |w| L with L the TC105 lever arm), the
start frame left out, and bad input refused.

Usage: test_rest_fraction.py   (unittest; writes only into a temporary folder)
"""
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import h5py
import numpy as np

REPO = Path(__file__).resolve().parent.parent.parent
SCRIPT = REPO / "scripts" / "rest_fraction.py"
sys.path.insert(0, str(REPO / "scripts"))
import rest_fraction  # noqa: E402


def write(path, frames, stages="first\nsecond"):
    with h5py.File(path, "w") as f:
        f.create_group("profile").attrs["stages"] = stages
        for k, (t, stage, alive, v, w) in enumerate(frames):
            g = f.create_group(f"frames/{k:05d}")
            g.attrs["time"] = t
            g.attrs["stage"] = stage
            b = g.create_group("bodies")
            b["alive"] = np.array(alive, dtype=np.uint8)
            b["velocity"] = np.array(v, dtype=float)
            b["angular_velocity"] = np.array(w, dtype=float)


class RestFraction(unittest.TestCase):
    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="ss_restfrac_")
        self.tmp = Path(self._tmp.name)

    def tearDown(self):
        self._tmp.cleanup()

    def run_script(self, *args):
        return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True)

    def test_lever_arm_of_the_tetrahedron(self):
        # Four spheres of radius r on a regular tetrahedron of edge r: centroid to a centre is
        # r sqrt(3/8), plus r to the surface.
        self.assertAlmostEqual(rest_fraction.lever_arm(), 3.101e-3 * (np.sqrt(3 / 8) + 1), delta=2e-6)

    def test_shares_of_known_speeds(self):
        L = rest_fraction.lever_arm()
        # Body 0 at rest, 1 at 2 mm/s, 2 turning so that its fastest point moves 0.25 mm/s, 3 at
        # 0.6 mm/s; the start frame (all fast) must not count.
        v = [[0, 0, 0], [2e-3, 0, 0], [0, 0, 0], [0, 6e-4, 0]]
        w = [[0, 0, 0], [0, 0, 0], [0, 0, 2.5e-4 / L], [0, 0, 0]]
        fast = [[1, 0, 0]] * 4
        alive = [1, 1, 1, 1]
        frames = [(0.0, 0, alive, fast, fast)] + [(t, s, alive, v, w) for t, s in ((0.1, 0), (0.2, 0), (0.3, 1))]
        path = self.tmp / "r.h5"
        write(path, frames)
        r = self.run_script(path, "--speeds", "1e-3,5e-4,1e-4")
        self.assertEqual(r.returncode, 0, r.stderr)
        rows = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
                for line in r.stdout.splitlines() if line.startswith("| ") and "---" not in line}
        # Two intervals of 0.1 s, both opened by stage 0 frames: 4 bodies x 0.2 s.
        self.assertEqual(rows["first"], ["0.80", "0.750", "0.500", "0.250"])
        self.assertEqual(rows["all"], ["0.80", "0.750", "0.500", "0.250"])
        self.assertNotIn("second", rows)

    def test_dead_bodies_do_not_count(self):
        v = [[0, 0, 0], [2e-3, 0, 0]]
        w = [[0, 0, 0]] * 2
        frames = [(0.1, 0, [1, 1], v, w), (0.2, 0, [1, 0], v, w)]
        path = self.tmp / "d.h5"
        write(path, frames)
        r = self.run_script(path, "--speeds", "1e-3")
        self.assertEqual(r.returncode, 0, r.stderr)
        # Trapezoid: live 0.1 (2 + 1) / 2 = 0.15 body-seconds, slow 0.1 (1 + 1) / 2 = 0.1.
        self.assertIn("| all | 0.15 | 0.667 |", r.stdout)

    def test_bad_input(self):
        path = self.tmp / "none.h5"
        with h5py.File(path, "w") as f:
            f.create_group("run")
        r = self.run_script(path)
        self.assertEqual(r.returncode, 2)
        self.assertIn("fewer than two frames", r.stderr)
        start_only = self.tmp / "s.h5"
        write(start_only, [(0.0, 0, [1], [[0, 0, 0]], [[0, 0, 0]]), (0.1, 0, [1], [[0, 0, 0]], [[0, 0, 0]])])
        r = self.run_script(start_only)
        self.assertEqual(r.returncode, 2)
        self.assertIn("after the start", r.stderr)
        good = self.tmp / "g.h5"
        write(good, [(0.1, 0, [1], [[0, 0, 0]], [[0, 0, 0]]), (0.2, 0, [1], [[0, 0, 0]], [[0, 0, 0]])])
        for bad in ("fast", "0,1e-3", "-1e-3", "1e-3,-1e-4"):
            r = self.run_script(good, f"--speeds={bad}")
            self.assertEqual(r.returncode, 2, bad)
            self.assertIn("--speeds", r.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
