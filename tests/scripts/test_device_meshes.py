#!/usr/bin/python3
"""scripts/device_meshes.py: the committed mesh cases are the script's output, the meshes have the
devices' published and assumed dimensions, and a reduced mesh case of each device runs to an AOR.

Usage: test_device_meshes.py SHAPESTUDY   (unittest; writes only into a temporary folder)
"""
import math
import os
import struct
import subprocess
import sys
import tempfile
import tomllib
import unittest
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent.parent
SCRIPT = REPO / "scripts" / "device_meshes.py"
SHAPESTUDY = None


def stl_bounds(path):
    data = Path(path).read_bytes()
    (n,) = struct.unpack_from("<I", data, 80)
    assert len(data) == 84 + 50 * n, path
    lo, hi = [math.inf] * 3, [-math.inf] * 3
    for t in range(n):
        v = struct.unpack_from("<12f", data, 84 + 50 * t)
        for k in range(3):
            p = v[3 + 3 * k: 6 + 3 * k]
            lo = [min(a, b) for a, b in zip(lo, p)]
            hi = [max(a, b) for a, b in zip(hi, p)]
    return n, lo, hi


def generate(device, out, *extra):
    subprocess.run([sys.executable, str(SCRIPT), "--device", device, "--out", str(out), *extra],
                   check=True, capture_output=True, text=True)


def strip_command(text):
    return "\n".join(l for l in text.splitlines() if not l.startswith("#   scripts/device_meshes.py"))


class DeviceMeshes(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = Path(self.tmp.name)

    def tearDown(self):
        self.tmp.cleanup()

    def test_committed_cases_are_the_scripts_output(self):
        for dev, num in (("I", "1"), ("II", "2")):
            generate(dev, self.dir)
            mine = (self.dir / f"device{num}_mesh.toml").read_text()
            committed = (REPO / "cases" / f"device{num}_mesh.toml").read_text()
            self.assertEqual(strip_command(mine), strip_command(committed),
                             f"cases/device{num}_mesh.toml is not what the script writes: run "
                             f"scripts/device_meshes.py --device {dev} --out cases")
            for f in (self.dir / "meshes").glob(f"device{num}_*.stl"):
                self.assertEqual(f.read_bytes(), (REPO / "cases" / "meshes" / f.name).read_bytes(), f.name)

    def test_full_size_dimensions(self):
        # Against the numbers as published (data/tc105.toml) and assumed (the device cases),
        # read here, not through the script.
        facts = tomllib.loads((REPO / "data" / "tc105.toml").read_text())
        d2 = tomllib.loads((REPO / "cases" / "device2.toml").read_text())["device"]
        m = REPO / "cases" / "meshes"
        R = 0.5e3 * facts["device_II"]["bottom_plate_diameter"]
        top = 1e3 * facts["device_II"]["wall_top_initial_height"]
        n, lo, hi = stl_bounds(m / "device2_cylinder_wall.stl")
        self.assertEqual(n, 2 * 128)
        self.assertAlmostEqual(hi[0], R, places=3)
        self.assertAlmostEqual(lo[0], -R, places=3)
        self.assertAlmostEqual(hi[2], top, places=3)
        self.assertAlmostEqual(lo[2], -1e3 * d2["wall_below"], places=3)
        n, lo, hi = stl_bounds(m / "device2_bottom_plate.stl")
        self.assertEqual((n, lo[2], hi[2]), (128, 0.0, 0.0))
        self.assertAlmostEqual(hi[0], R, places=3)
        n, lo, hi = stl_bounds(m / "device2_hopper.stl")
        self.assertAlmostEqual(hi[0], 0.5e3 * facts["device_II"]["hopper_diameter"], places=3)
        self.assertAlmostEqual(lo[2], top + 1e3 * d2["hopper_gap"], places=3)
        d1 = tomllib.loads((REPO / "cases" / "device1.toml").read_text())["device"]
        n, lo, hi = stl_bounds(m / "device1_front_panel.stl")
        self.assertEqual(n, 2)
        self.assertAlmostEqual(lo[0], 1e3 * d1["length"], places=3)
        self.assertAlmostEqual(hi[1], 1e3 * d1["depth"], places=3)
        self.assertAlmostEqual(hi[2], 1e3 * d1["lower_height"], places=3)
        n, lo, hi = stl_bounds(m / "device1_floor.stl")
        self.assertAlmostEqual(hi[0], 1e3 * (d1["length"] + d1["floor_extension"]), places=3)
        case = tomllib.loads((REPO / "cases" / "device1_mesh.toml").read_text())
        self.assertEqual(case["run"]["device"], "custom")
        self.assertNotIn("device", case)
        lift = case["scene"]["stages"][2]["motions"][0]
        self.assertEqual((lift["wall"], lift["until_clear"]), ("front panel", True))
        self.assertAlmostEqual(lift["velocity"][2], facts["device_I"]["front_panel_speed"])

    def test_reduced_cases_run(self):
        import h5py
        for dev, num, n in (("II", "2", "80"), ("I", "1", "80")):
            out = self.dir / f"d{num}"
            generate(dev, out, "--particles", n)
            res = out / "r.h5"
            r = subprocess.run([SHAPESTUDY, "--case", str(out / f"device{num}_mesh.toml"), "--threads", "1",
                                "--quiet", "--out", str(res)], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            with h5py.File(res, "r") as h:
                a = h["measure/aor"].attrs
                self.assertTrue(math.isfinite(a["theta_deg"]))
                self.assertIn("sphere-mesh", h["profile/kernels"])
                self.assertNotIn("sphere-panel", h["profile/kernels"])
                print(f"Device {dev}, {n} particles, mesh walls: AOR {a['theta_deg']:.2f} deg")


if __name__ == "__main__":
    SHAPESTUDY = sys.argv.pop(1)
    unittest.main()
