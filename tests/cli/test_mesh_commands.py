#!/usr/bin/env python3
"""The tridem tool run as a user would: mesh-gen writes files, mesh-info reads them back.

Usage: test_mesh_commands.py TRIDEM_BINARY WORK_DIR
Each check compares against a closed form or a known message; prints 'N passed, N failed'.
"""
import json
import math
import os
import shutil
import struct
import subprocess
import sys

tridem, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
passed = failed = 0


def run(*args):
    return subprocess.run([tridem, *args], capture_output=True, text=True, timeout=60)


def check(name, ok, detail=""):
    global passed, failed
    if ok:
        passed += 1
    else:
        failed += 1
        print(f"FAIL {name}: {detail}")


def info_json(path, *extra):
    r = run("mesh-info", path, "--json", *extra)
    return r, (json.loads(r.stdout) if r.stdout.strip().startswith("{") else None)


def close(a, b, rel):
    return abs(a - b) <= rel * abs(b)


def p(name):
    return os.path.join(work, name)


# --- box: closed forms (volume abc, inertia m(b^2+c^2)/12) -----------------------------------
r = run("mesh-gen", "box", "--size", "1", "2", "3", "--divisions", "2", "-o", p("box.obj"))
check("box written", r.returncode == 0 and os.path.exists(p("box.obj")), r.stderr)
r, j = info_json(p("box.obj"), "--density", "2")
check("box info exit 0", r.returncode == 0, r.stderr)
if j:
    keys = ["triangles", "vertices", "closed", "volume", "center_of_mass", "inertia",
            "principal_moments"]
    check("json keys", all(k in j for k in keys), list(j))
    check("box triangles", j["triangles"] == 12 * 2 * 2, j["triangles"])
    check("box closed", j["closed"] is True)
    # Exact integration of a box: round-off only (1e-12 relative).
    check("box volume", close(j["volume"], 6.0, 1e-12), j["volume"])
    m = 12.0
    check("box Ixx", close(j["inertia"][0][0], m * (4 + 9) / 12, 1e-12), j["inertia"])
    check("box Izz", close(j["inertia"][2][2], m * (1 + 4) / 12, 1e-12), j["inertia"])
    check("box centre", all(abs(c) < 1e-12 for c in j["center_of_mass"]), j["center_of_mass"])
    pm = sorted(j["principal_moments"])
    check("box principal", close(pm[0], m * 5 / 12, 1e-12) and close(pm[2], m * 13 / 12, 1e-12), pm)

# --- scale: a mm file read as metres scales volume by 1e-9 ------------------------------------
r, j = info_json(p("box.obj"), "--scale", "0.001")
check("scaled volume", j is not None and close(j["volume"], 6e-9, 1e-12), r.stdout + r.stderr)

# --- granulate: requested triangles and volume ------------------------------------------------
vol = 0.5 / 1000 / 700  # SPEC §6: 0.5 kg of wood in 1000 particles
r = run("mesh-gen", "granulate", "--radius", "0.0055", "--triangles", "20", "--volume", repr(vol),
        "--seed", "3", "-o", p("g.stl"))
check("granulate written", r.returncode == 0, r.stderr)
r, j = info_json(p("g.stl"), "--density", "700")
if j:
    check("granulate triangles", j["triangles"] == 20, j["triangles"])
    # Binary STL stores float32 coordinates: a relative rounding of 2^-24 = 6e-8 per coordinate,
    # so the volume (cubic in them) agrees to ~3 * 6e-8; 1e-6 leaves room and still catches a
    # missing rescale (the study's bug: 35 %).
    check("granulate volume", close(j["volume"], vol, 1e-6), j["volume"])
    check("granulate mass", close(j["mass"], 0.5 / 1000, 1e-6), j["mass"])
r2 = run("mesh-gen", "granulate", "--radius", "0.0055", "--triangles", "20", "--volume", repr(vol),
         "--seed", "3", "-o", p("g2.stl"))
check("granulate reproducible", open(p("g.stl"), "rb").read() == open(p("g2.stl"), "rb").read())

# --- text output names what a user needs ------------------------------------------------------
r = run("mesh-info", p("g.stl"), "--density", "700")
for word in ["triangles:", "vertices:", "closed:", "volume", "centre of mass", "inertia",
             "principal moments"]:
    check(f"text has {word}", word in r.stdout, r.stdout)

# --- hopper and plate: closed solids; hopper volume from the two-frustum closed form ----------
r = run("mesh-gen", "hopper", "-o", p("hopper.stl"), "--ascii")
check("hopper written", r.returncode == 0, r.stderr)
r, j = info_json(p("hopper.stl"))
if j:
    h, wt, wo, t = 0.1333, 0.20, 0.05, 0.005
    s = (wt - wo) / 2 / h
    off = t * math.sqrt(1 + s * s)  # horizontal offset of a wall of normal thickness t

    def frustum(a, b):
        return h / 3 * (a * a + b * b + a * b)

    v = frustum(wo + 2 * off, wt + 2 * off) - frustum(wo, wt)
    check("hopper closed", j["closed"] is True)
    # ASCII STL carries %.17g: exact doubles, so round-off only.
    check("hopper volume", close(j["volume"], v, 1e-12), (j["volume"], v))
    check("hopper symmetric", all(abs(c) < 1e-12 for c in j["center_of_mass"][:2]), j)
r = run("mesh-gen", "plate", "--width", "0.32", "--depth", "0.3", "--thickness", "0.01", "-o",
        p("plate.stl"))
r, j = info_json(p("plate.stl"))
check("plate volume", j is not None and close(j["volume"], 0.32 * 0.3 * 0.01, 1e-6), r.stdout)
check("plate top at z=0", j is not None and abs(j["bounds"]["max"][2]) < 1e-9, r.stdout)
r = run("mesh-gen", "icosphere", "--radius", "1", "--subdivisions", "3", "-o", p("ico.obj"))
r, j = info_json(p("ico.obj"))
check("icosphere triangles", j is not None and j["triangles"] == 20 * 64, r.stdout)
# 3 subdivisions inscribe the sphere to about 1 % of its volume.
check("icosphere volume", j is not None and close(j["volume"], 4 / 3 * math.pi, 0.02), r.stdout)

# --- bad input: non-zero exit, a message naming the file or the field --------------------------
r = run("mesh-info", p("missing.stl"))
check("missing file", r.returncode != 0 and "missing.stl" in r.stderr, r.stderr)
with open(p("broken.stl"), "wb") as f:
    f.write(b"\0" * 80 + struct.pack("<I", 1000) + b"\0" * 100)
r = run("mesh-info", p("broken.stl"))
check("truncated stl", r.returncode == 1 and "broken.stl" in r.stderr, r.stderr)
with open(p("open.obj"), "w") as f:
    f.write("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\n")
r, j = info_json(p("open.obj"))
check("open mesh exit 3", r.returncode == 3 and "open" in r.stderr, (r.returncode, r.stderr))
check("open mesh reported", j is not None and j["closed"] is False and j["volume"] is None, j)
with open(p("nan.obj"), "w") as f:
    f.write("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n")
r = run("mesh-info", p("nan.obj"))
check("nan coordinate", r.returncode == 1 and "nan.obj:3" in r.stderr, r.stderr)
r = run("mesh-info", p("box.obj"), "--density", "-1")
check("negative density", r.returncode != 0 and "--density" in r.stderr, r.stderr)
r = run("mesh-info", p("box.obj"), "--scale", "0")
check("zero scale", r.returncode != 0 and "scale" in r.stderr, r.stderr)
r = run("mesh-gen", "granulate", "--triangles", "21", "-o", p("odd.stl"))
check("odd triangles", r.returncode != 0 and "triangles" in r.stderr
      and not os.path.exists(p("odd.stl")), r.stderr)
r = run("mesh-gen", "icosphere", "--radius", "-1", "-o", p("neg.stl"))
check("negative radius", r.returncode != 0 and "radius" in r.stderr, r.stderr)
r = run("mesh-gen", "box", "--size", "1", "nan", "1", "-o", p("nanbox.stl"))
check("nan size", r.returncode != 0 and "size" in r.stderr, r.stderr)
r = run("mesh-gen", "box", "-o", p("nodir/x/box.stl"))
check("unwritable output", r.returncode != 0 and "nodir" in r.stderr, r.stderr)
r = run("mesh-info")
check("missing argument", r.returncode != 0 and "file" in (r.stderr + r.stdout).lower(), r.stderr)
r = run("frobnicate")
check("unknown command", r.returncode != 0, r.stderr)
r = run("--version")
check("version", r.returncode == 0 and r.stdout.startswith("tridem "), r.stdout)

print(f"{passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
