#!/usr/bin/python3
"""What a user looks at: frames and their XDMF (and ParaView, when installed), the picture of a
run and of a run of several trials, the wall forces, the round-robin submission.

Usage: test_outputs.py SHAPESTUDY SOURCE_DIR  (unittest; writes only into a temporary folder)
"""
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np

APP = SOURCE = None

SCENE = """
[run]
device = "custom"
shape = "clump"
seed = 3
[particle]
sphere_radius = "tc105:particle.sphere_radius"
sphere_centres = "tc105:particle.sphere_centres"
density = "tc105:particle.density"
[contact]
kt_over_kn = 0.8235
shear_modulus = "tc105:material.resin_stiffness.shear_modulus"
[contact.particle_particle]
kn = 6.0e4
friction_deg = 35.5
restitution = 0.809
[contact.particle_wall]
kn = 6.0e4
friction_deg = 27.2
restitution = 0.79
[rest]
speed = 0.0001  # strict: at 5 mm/s the contacts still ring and the floor load swings by 10 %
[output]
frame_interval = 0.02
[scene]
[scene.generate]
count = 12
region = "box"
min = [0.0, 0.0, 0.003]
max = [0.03, 0.03, 0.3]
[[scene.walls]]
name = "floor"
kind = "panel"
centre = [0.015, 0.015, 0.0]
normal = [0.0, 0.0, 1.0]
u = [1.0, 0.0, 0.0]
half_size = [0.06, 0.06]
[[scene.walls]]
name = "ring"
kind = "cylinder"
origin = [0.015, 0.015, 0.0]
axis = [0.0, 0.0, 1.0]
radius = 0.05
axial_min = 0.0
axial_max = 0.02
[[scene.stages]]
name = "fall and settle"
"""


def run(*args, check=True):
    r = subprocess.run([APP, *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"{' '.join(map(str, args))} exited {r.returncode}:\n{r.stdout}\n{r.stderr}")
    return r


class Outputs(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = Path(tempfile.mkdtemp(prefix="ss_outputs_"))
        cls.case = cls.tmp / "scene.toml"
        cls.case.write_text(SCENE)
        cls.res = cls.tmp / "scene.h5"
        run("--case", cls.case, "--threads", "1", "--quiet", "--out", cls.res)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_frames_are_stored_and_consistent(self):
        with h5py.File(self.res, "r") as f:
            fr = f["frames"]
            n = int(fr.attrs["count"])
            self.assertEqual(n, len(fr))
            t_end = float(f["run"].attrs["sim_time_s"])
            # A frame at the start, one every 0.02 s, and the end state.
            self.assertEqual(n, int(np.floor(t_end / 0.02 + 1e-9)) + 1 + (abs(t_end / 0.02 - round(t_end / 0.02)) > 1e-6))
            times = [float(fr[k].attrs["time"]) for k in sorted(fr)]
            self.assertEqual(times[0], 0.0)
            self.assertTrue(all(b > a for a, b in zip(times, times[1:])))
            self.assertAlmostEqual(times[-1], t_end, places=9)
            last = fr[sorted(fr)[-1]]
            # The last frame is the final state of the result, bit for bit.
            np.testing.assert_array_equal(last["bodies/position"][:], f["bodies/final/position"][:])
            np.testing.assert_array_equal(last["bodies/quaternion"][:], f["bodies/final/quaternion"][:])
            # Elements: four spheres per live clump, at the radius of the particle.
            alive = int(last["bodies/alive"][:].sum())
            self.assertEqual(last["elements/radius"].shape[0], 4 * alive)
            np.testing.assert_allclose(last["elements/radius"][:], 3.101e-3)
            # Contacts: the resting bodies touch the floor; forces point away from it on average.
            fn = last["contacts/normal_force"][:]
            bb = last["contacts/body_b"][:]
            self.assertGreater(len(fn), 0)
            self.assertGreater(fn[bb == -1][:, 2].sum(), 0.0)  # wall 0 = the floor
            self.assertEqual(last["contacts/line"].shape, (2 * len(fn), 3))
            # Walls as triangles: a panel (2) and a 32-segment cylinder (64).
            self.assertEqual(last["walls/triangles"].shape, (66, 3))
            self.assertEqual(int(last["walls/triangles"][:].max()) + 1, last["walls/vertices"].shape[0])

    def test_xdmf_matches_the_file(self):
        x = self.res.with_suffix(".xdmf")
        self.assertTrue(x.exists())
        root = ET.parse(x).getroot()
        self.assertEqual(root.tag, "Xdmf")
        self.assertEqual(root.attrib["Version"], "3.0")
        temporal = root.find("Domain/Grid")
        self.assertEqual(temporal.attrib["CollectionType"], "Temporal")
        frames = temporal.findall("Grid")
        with h5py.File(self.res, "r") as f:
            self.assertEqual(len(frames), len(f["frames"]))
            times = []
            for g in frames:
                self.assertEqual(g.attrib["CollectionType"], "Spatial")
                times.append(float(g.find("Time").attrib["Value"]))
                for grid in g.findall("Grid"):
                    topo = grid.find("Topology")
                    n_el = int(topo.attrib["NumberOfElements"])
                    for item in grid.iter("DataItem"):
                        name, path = item.text.split(":", 1)
                        self.assertEqual(name, self.res.name)
                        self.assertIn(path, f, path)
                        dims = tuple(int(d) for d in item.attrib["Dimensions"].split())
                        shape = f[path].shape
                        self.assertEqual(dims, shape if len(shape) > 1 else (shape[0],), path)
                    geom = grid.find("Geometry/DataItem")
                    n_pts = int(geom.attrib["Dimensions"].split()[0])
                    kind = topo.attrib["TopologyType"]
                    if kind == "Polyvertex":
                        self.assertEqual(n_el, n_pts)
                    elif kind == "Polyline":
                        self.assertEqual(2 * n_el, n_pts)
                    else:
                        self.assertEqual(kind, "Triangle")
            self.assertTrue(all(b > a for a, b in zip(times, times[1:])))

    def test_paraview_opens_the_frames(self):
        pv = shutil.which("pvpython") or shutil.which("pvbatch")
        if not pv:
            self.skipTest("ParaView (Debian's paraview and python3-paraview) is not installed: the "
                          "XDMF is checked against its structure only (test_xdmf_matches_the_file)")
        png = self.tmp / "pv.png"
        script = self.tmp / "pv.py"
        script.write_text(f"""
from paraview.simple import *
r = XDMFReader(FileNames=[r'{self.res.with_suffix('.xdmf')}'])
r.UpdatePipelineInformation()
times = r.TimestepValues
print('frames', len(times))
r.UpdatePipeline(times[-1])
info = r.GetDataInformation()
print('points', info.GetNumberOfPoints())
rng = info.GetPointDataInformation().GetArrayInformation('radius').GetComponentRange(0)
print('radius %.6e %.6e' % (rng[0], rng[1]))
import sys
if sys.argv[-1] == 'render':
    view = CreateView('RenderView')
    Show(r, view)
    ResetCamera(view)
    SaveScreenshot(r'{png}', view, ImageResolution=[640, 480])
    print('rendered')
""")
        # Debian's ParaView renders through X: offscreen under a virtual display (xvfb-run).
        xvfb = shutil.which("xvfb-run")
        # A 24-bit screen (the default is 8-bit), the X cookie and the server's log in this test's
        # own folder. Under load the virtual display has been seen to refuse the connection (VTK:
        # "bad X server connection") while ParaView itself was fine: a failure to open the
        # display (not to read or draw the data) is tried twice more, and if the display never
        # opens, the frames are still read by ParaView without it and the rendering is reported
        # as not checked, with the reason.
        xlog = self.tmp / "xvfb.log"
        cmd = ([xvfb, "-a", "-s", "-screen 0 1280x1024x24", "-f", str(self.tmp / "Xauthority"),
                "-e", str(xlog)] if xvfb else [])
        cmd += [pv, "--force-offscreen-rendering", str(script)]
        cmd += ["render"] if xvfb else ["read"]
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        x_trouble = ("CreateAWindow", "bad X server connection", "Could not open display",
                     "Xvfb failed to start")
        rendered = True
        for attempt in range(2):
            if not (xvfb and out.returncode != 0 and any(m in out.stdout + out.stderr for m in x_trouble)):
                break
            print(f"(the virtual display could not be opened: trying again, attempt {attempt + 2})")
            time.sleep(2)
            out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        else:
            if xvfb and out.returncode != 0 and any(m in out.stdout + out.stderr for m in x_trouble):
                reason = xlog.read_text()[-500:] if xlog.exists() else "(no server log)"
                print("(the virtual display never opened, so the rendering is NOT checked; the frames "
                      "are read by ParaView without it. Xvfb said: " + reason.strip() + ")")
                out = subprocess.run([pv, "--force-offscreen-rendering", str(script), "read"],
                                     capture_output=True, text=True, timeout=300)
                rendered = False
        self.assertEqual(out.returncode, 0, out.stdout + out.stderr)
        with h5py.File(self.res, "r") as f:
            self.assertIn(f"frames {len(f['frames'])}", out.stdout)
            last = f["frames"][sorted(f["frames"])[-1]]
            points = (last["elements/radius"].shape[0] + last["contacts/line"].shape[0]
                      + last["walls/vertices"].shape[0])
            self.assertIn(f"points {points}", out.stdout)
        self.assertIn("radius 3.101000e-03 3.101000e-03", out.stdout)
        if not xvfb:
            print("(xvfb-run is not installed: the frames were read by ParaView but not rendered)")
            return
        if not rendered:
            return
        self.assertIn("rendered", out.stdout)
        self.assertTrue(png.exists() and png.stat().st_size > 1000)

    def test_plate_load_at_rest_is_the_weight(self):
        with h5py.File(self.res, "r") as f:
            s = f["series"]
            names = s["wall_force"].attrs["walls"]
            names = (names.decode() if isinstance(names, bytes) else names).split("\n")
            self.assertEqual(names, ["floor", "ring"])
            fz = s["wall_force"][-1, 0, 2]
            weight = float(s["bodies"][-1]) * float(f["run"].attrs["particle_mass"]) * 9.81
            self.assertLess(abs(-fz - weight) / weight, 0.01, (fz, weight))

    def test_frames_survive_a_checkpoint_and_resume(self):
        d = self.tmp / "resume"
        d.mkdir()
        out, ck = d / "r.h5", d / "r.ckpt"
        r = run("--case", self.case, "--threads", "1", "--quiet", "--out", out, "--checkpoint", ck,
                "--stop-after", 3000, check=False)
        self.assertEqual(r.returncode, 4, r.stdout + r.stderr)
        self.assertTrue(any((d / "r.h5.frames").iterdir()))
        run("--case", self.case, "--threads", "1", "--quiet", "--out", out, "--checkpoint", ck)
        with h5py.File(out, "r") as a, h5py.File(self.res, "r") as b:
            self.assertEqual(sorted(a["frames"]), sorted(b["frames"]))
            for k in a["frames"]:
                np.testing.assert_array_equal(a["frames"][k]["bodies/position"][:], b["frames"][k]["bodies/position"][:])
        self.assertFalse((d / "r.h5.frames").exists())

    def _png(self, path):
        self.assertTrue(path.exists(), path)
        self.assertEqual(path.read_bytes()[:8], b"\x89PNG\r\n\x1a\n")
        self.assertGreater(path.stat().st_size, 10000)

    def test_plot_of_both_devices_and_of_several_trials(self):
        for dev in ("I", "II"):
            res = self.tmp / f"d{dev}.h5"
            run("--device", dev, "--particles", "120", "--seed", "2", "--threads", "1", "--quiet", "--out", res)
            r = run("plot", res)
            self._png(res.with_suffix(".png"))
            self.assertIn(str(res.with_suffix(".png")), r.stdout)
        many = self.tmp / "many.h5"
        run("--device", "II", "--particles", "60", "--trials", "3", "--threads", "1", "--quiet", "--out", many)
        run("plot", many, "--out", self.tmp / "sheet.png")
        self._png(self.tmp / "sheet.png")
        run("plot", many, "--trial", "1", "--out", self.tmp / "t1.png")
        self._png(self.tmp / "t1.png")
        self.assertNotEqual(run("plot", self.tmp / "missing.h5", check=False).returncode, 0)

    def test_submission_holds_the_stored_parameters_and_every_sphere(self):
        many = self.tmp / "sub.h5"
        run("--device", "II", "--particles", "60", "--trials", "2", "--seed", "5", "--threads", "1",
            "--quiet", "--out", many, "--set", "contact.particle_particle.kn=5.5e4")
        d = self.tmp / "submission"
        run("report", many, "--submission", d)
        rows = (d / "spheres.csv").read_text().splitlines()
        data = [r.split(",") for r in rows if r and r[0].isdigit()]
        with h5py.File(many, "r") as f:
            for k, key in enumerate(sorted(f["trials"])):
                n = f["trials"][key]["spheres/final"].shape[0]
                self.assertEqual(sum(1 for r in data if r[0] == str(k)), n)
                self.assertEqual(n, 4 * int(f["trials"][key]["run"].attrs["n_left"]))
        ans = (d / "answers.md").read_text()
        for needle in ("shapestudy", "kn = 55000", "friction_deg", "43 mm/s", "2 trial(s)",
                       "Representation: clump", "OpenMP", "| 0 | 5 |", "| 1 | 6 |"):
            self.assertIn(needle, ans)


if __name__ == "__main__":
    APP, SOURCE = sys.argv[1], sys.argv[2]
    unittest.main(argv=[sys.argv[0]], verbosity=2)
