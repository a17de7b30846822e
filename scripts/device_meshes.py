#!/usr/bin/python3
"""Write the TC105 devices as triangle meshes and a custom-scene case that runs them.

Reads a device case (cases/device1.toml or cases/device2.toml), resolves its [device] table
(values "tc105:<key>" from data/tc105.toml), scales every length as the device scene does for a
reduced particle count ((N / N_full)^(1/3)), and writes

  OUT/device1_mesh.toml or OUT/device2_mesh.toml   the same case with device = "custom": the
                                                   particle, shape, contact, time and rest tables
                                                   copied, the [device] table replaced by a
                                                   [scene] of mesh walls, stages and the AOR measure
  OUT/meshes/deviceN_<wall>.stl                    one binary STL per wall, in millimetres

so that the mesh case and the analytic device are the same procedure on the same walls (the
curved walls of Device II as polygons of --segments sides). cases/device1_mesh.toml and
cases/device2_mesh.toml are this script's output at full size:

  scripts/device_meshes.py --device I --out cases
  scripts/device_meshes.py --device II --out cases
  scripts/device_meshes.py --device II --particles 500 --out runs/mesh500   # reduced size
"""
import argparse
import math
import os
import re
import struct
import sys
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def load_facts():
    with open(os.path.join(ROOT, "data", "tc105.toml"), "rb") as f:
        return tomllib.load(f)


def resolve(value, facts, key):
    if isinstance(value, str) and value.startswith("tc105:"):
        node = facts
        for part in value[len("tc105:"):].split("."):
            if not isinstance(node, dict) or part not in node:
                sys.exit(f"{key}: {value!r} is not a key of data/tc105.toml")
            node = node[part]
        return node
    return value


def bound_radius(facts):
    """Bounding radius of the clump about the centroid of its sphere centres (the mass centre of
    the union for the regular tetrahedron)."""
    p = facts["particle"]
    c = p["sphere_centres"]
    m = [sum(x[i] for x in c) / len(c) for i in range(3)]
    return max(math.dist(x, m) for x in c) + p["sphere_radius"]


def lattice_column_top(n, rb, z0, xmin, xmax, ymin, ymax, inside, gap=0.05):
    """Top of the generated column: the same lattice as scene/devices.cpp (lattice_sites)."""
    a = 2.0 * rb * (1.0 + gap)
    layer = 0
    y = ymin + rb
    while y <= ymax - rb + 1e-12:
        x = xmin + rb
        while x <= xmax - rb + 1e-12:
            if inside(x, y):
                layer += 1
            x += a
        y += a
    if layer == 0:
        sys.exit("the generation region holds no particle")
    layers = math.ceil(n / layer)
    z_last = z0 + rb * (1.0 + gap) + (layers - 1) * a
    return z_last + 2 * rb


def write_stl(path, tris, name):
    """Binary STL in millimetres; tris: list of three (x, y, z) points in metres."""
    with open(path, "wb") as f:
        f.write(name.encode()[:80].ljust(80, b" "))
        f.write(struct.pack("<I", len(tris)))
        for a, b, c in tris:
            u = [b[i] - a[i] for i in range(3)]
            v = [c[i] - a[i] for i in range(3)]
            n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
            ln = math.sqrt(sum(x * x for x in n)) or 1.0
            f.write(struct.pack("<3f", *(x / ln for x in n)))
            for p in (a, b, c):
                f.write(struct.pack("<3f", *(1e3 * x for x in p)))
            f.write(b"\0\0")


def rect(o, u, v):
    """Rectangle with corner o and sides u, v: two triangles."""
    p = lambda s, t: tuple(o[i] + s * u[i] + t * v[i] for i in range(3))
    return [(p(0, 0), p(1, 0), p(1, 1)), (p(0, 0), p(1, 1), p(0, 1))]


def disk(centre, radius, seg):
    cx, cy, cz = centre
    ring = [(cx + radius * math.cos(2 * math.pi * k / seg), cy + radius * math.sin(2 * math.pi * k / seg), cz)
            for k in range(seg)]
    return [(centre, ring[k], ring[(k + 1) % seg]) for k in range(seg)]


def tube(radius, z0, z1, seg):
    out = []
    for k in range(seg):
        a0, a1 = 2 * math.pi * k / seg, 2 * math.pi * (k + 1) / seg
        p0 = (radius * math.cos(a0), radius * math.sin(a0))
        p1 = (radius * math.cos(a1), radius * math.sin(a1))
        out.append(((p0[0], p0[1], z0), (p1[0], p1[1], z0), (p1[0], p1[1], z1)))
        out.append(((p0[0], p0[1], z0), (p1[0], p1[1], z1), (p0[0], p0[1], z1)))
    return out


def fmt(x):
    return repr(float(x))


def vec(v):
    return "[" + ", ".join(fmt(x) for x in v) + "]"


def strip_device(text):
    """The device case without its [device] table and without the keys a custom scene refuses."""
    out, skip = [], False
    for line in text.splitlines():
        header = re.match(r"^\s*\[([^\]]+)\]", line)
        if header:
            skip = header.group(1).strip() == "device"
        if skip:
            continue
        if re.match(r"^\s*(particles|scale_geometry)\s*=", line):
            continue
        line = re.sub(r'^(\s*device\s*=\s*)"(I|II)"', r'\1"custom"', line)
        out.append(line)
    while out and not out[-1].strip():
        out.pop()
    # the header comment of the device case describes the analytic device: dropped
    while out and out[0].startswith("#"):
        out.pop(0)
    return "\n".join(out).strip("\n") + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--device", choices=["I", "II"], required=True)
    ap.add_argument("--case", help="device case to convert (default cases/device1.toml or device2.toml)")
    ap.add_argument("--particles", type=int, default=0, help="reduced particle count (0: full size)")
    ap.add_argument("--segments", type=int, default=128, help="sides of the Device II polygons")
    ap.add_argument("--out", required=True, help="folder for the case; meshes go to OUT/meshes")
    a = ap.parse_args()
    if a.segments < 16:
        sys.exit("--segments: at least 16")

    num = "1" if a.device == "I" else "2"
    case = a.case or os.path.join(ROOT, "cases", f"device{num}.toml")
    with open(case, "rb") as f:
        cfg = tomllib.load(f)
    with open(case) as f:
        text = f.read()
    facts = load_facts()
    dev = {k: resolve(v, facts, "device." + k) for k, v in cfg["device"].items()}
    n_full = resolve(cfg["run"].get("particles", f"tc105:device_{a.device}.particles"), facts, "run.particles")
    n = a.particles or n_full
    s = math.cbrt(n / n_full) if n < n_full else 1.0
    rb = bound_radius(facts)
    mesh_dir = os.path.join(a.out, "meshes")
    os.makedirs(mesh_dir, exist_ok=True)
    walls, stages = [], []

    def mesh(name, file_stem, tris):
        path = os.path.join(mesh_dir, f"device{num}_{file_stem}.stl")
        write_stl(path, tris, f"shapestudy TC105 Device {a.device} {name}")
        walls.append((name, os.path.relpath(path, a.out)))

    if a.device == "I":
        L, D = s * dev["length"], s * dev["depth"]
        H1, H2, ext = s * dev["lower_height"], s * dev["upper_height"], s * dev["floor_extension"]
        top = max(H1 + H2, lattice_column_top(n, rb, H1, 0.0, L, 0.0, D, lambda x, y: True))
        mesh("floor", "floor", rect((0, 0, 0), (L + ext, 0, 0), (0, D, 0)))
        mesh("back wall", "back_wall", rect((0, 0, 0), (0, D, 0), (0, 0, top)))
        mesh("side wall y=0", "side_wall_y0", rect((0, 0, 0), (L, 0, 0), (0, 0, top)))
        mesh("side wall y=D", "side_wall_yD", rect((0, D, 0), (L, 0, 0), (0, 0, top)))
        mesh("front panel", "front_panel", rect((L, 0, 0), (0, D, 0), (0, 0, H1)))
        mesh("upper front wall", "upper_front_wall", rect((L, 0, H1), (0, D, 0), (0, 0, top - H1)))
        mesh("plate", "plate", rect((0, 0, H1), (L, 0, 0), (0, D, 0)))
        generate = {"region": '"box"', "min": vec((0, 0, H1)), "max": vec((L, D, top))}
        stages = [
            ("settle in the upper box", []),
            ("remove the plate", [("plate", (0, dev["plate_speed"], 0), f"distance = {fmt(D + 2 * rb)}")]),
            ("lift the front panel", [("front panel", (0, 0, dev["panel_speed"]),
                                       f"until_clear = true\nclear_region = {vec((0, L, 0, D))}\n"
                                       f"clearance = {fmt(dev.get('panel_clearance', 0.005))}")]),
        ]
        measure = ("I", {"x_back": 0.0, "x_front": L, "y_min": 0.0, "y_max": D})
        sink = -2.0 * rb
        empty_above = H1 + rb
        what = (f"box {L * 1e3:.2f} x {D * 1e3:.2f} mm, lower height {H1 * 1e3:.2f} mm, walls to "
                f"{top * 1e3:.2f} mm, floor extension {ext * 1e3:.2f} mm")
    else:
        Rp, top, below = 0.5 * s * dev["plate_diameter"], s * dev["wall_top"], s * dev.get("wall_below", 0.03)
        Rh, gap = 0.5 * s * dev["hopper_diameter"], s * dev.get("hopper_gap", 0.01)
        clearance = dev.get("wall_clearance", 0.015)
        zh = top + gap
        r_in = Rh - rb * 1.001
        col = lattice_column_top(n, rb, zh, -Rh, Rh, -Rh, Rh, lambda x, y: x * x + y * y <= r_in * r_in)
        mesh("bottom plate", "bottom_plate", disk((0, 0, 0), Rp, a.segments))
        mesh("cylinder wall", "cylinder_wall", tube(Rp, -below, top, a.segments))
        mesh("hopper", "hopper", tube(Rh, zh, col, a.segments))
        mesh("hopper plate", "hopper_plate", rect((-1.2 * Rh, -1.2 * Rh, zh), (2.4 * Rh, 0, 0), (0, 2.4 * Rh, 0)))
        # the custom lattice spans centre +- radius and keeps centres within radius - rb: the
        # device's own lattice (centres within Rh - 1.001 rb)
        generate = {"region": '"cylinder"', "centre": vec((0, 0, zh)), "radius": fmt(r_in + rb)}
        stages = [
            ("settle in the hopper", []),
            ("open the hopper", [("hopper plate", (dev["hopper_plate_speed"], 0, 0), f"distance = {fmt(2.4 * Rh + 2 * rb)}")]),
            ("lower the cylinder wall", [("cylinder wall", (0, 0, -dev["wall_speed"]), f"distance = {fmt(top + clearance)}")]),
        ]
        measure = ("II", {"axis_x": 0.0, "axis_y": 0.0, "radius": Rp, "plate_z": 0.0})
        sink = -(clearance + 2.0 * rb) - below
        empty_above = zh + rb
        what = (f"plate diameter {2e3 * Rp:.2f} mm, wall top {top * 1e3:.2f} mm ({below * 1e3:.2f} mm below "
                f"the plate), hopper diameter {2e3 * Rh:.2f} mm from {zh * 1e3:.2f} to {col * 1e3:.2f} mm, "
                f"{a.segments}-sided polygons (chord sag {Rp * (1 - math.cos(math.pi / a.segments)) * 1e3:.4f} mm)")

    cmd = f"scripts/device_meshes.py --device {a.device}" + (f" --particles {n}" if a.particles else "") + \
        (f" --segments {a.segments}" if a.segments != 128 else "") + f" --out {a.out}"
    lines = [
        f"# TC105 Device {a.device} built from triangle-mesh walls (FCL), the same procedure as",
        f"# cases/device{num}.toml on the same geometry: written by",
        f"#   {cmd}",
        "# from that case (do not edit; edit the device case and run the script again).",
        f"# {n} particles{'' if s == 1 else f', every length x {s:.6f} (reduced size)'}: {what}.",
        "# Differences from the analytic device, by construction: bodies are removed only below",
        f"# scene.sink_below (the device also removes them past the end of the floor); the fill-height",
        "# warning of Device I is not given.",
        "",
        strip_device(text),
        "[scene]",
        f"sink_below = {fmt(sink)}",
        f"empty_above = {fmt(empty_above)}   # a body still above this at the end: the fill jammed",
        f'measure = "{measure[0]}"',
        "",
        "[scene.aor]",
        *[f"{k} = {fmt(v)}" for k, v in measure[1].items()],
        "",
        "[scene.generate]",
        f"count = {n}",
        *[f"{k} = {v}" for k, v in generate.items()],
    ]
    for name, path in walls:
        lines += ["", "[[scene.walls]]", f'name = "{name}"', 'kind = "mesh"', f'file = "{path}"',
                  "scale = 0.001                 # the STL is in millimetres"]
    for name, motions in stages:
        lines += ["", "[[scene.stages]]", f'name = "{name}"']
        for wall, vel, rest in motions:
            lines += ["[[scene.stages.motions]]", f'wall = "{wall}"', f"velocity = {vec(vel)}", *rest.split("\n")]
    out = os.path.join(a.out, f"device{num}_mesh.toml")
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print(out)


if __name__ == "__main__":
    main()
