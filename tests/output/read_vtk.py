#!/usr/bin/env python3
"""VTK output read back by a real reader: VTK's own vtkXMLPolyDataReader (python3-vtk9).

Usage: read_vtk.py VTK_WRITER_TEST_BINARY WORK_DIR

`VTK_WRITER_TEST_BINARY --write-series DIR` writes a known series (the scene is rebuilt here from
the same numbers), `--write-many DIR N` writes snapshots until killed. Checks: every .vtp parses,
point and cell counts, the arrays and their values; the .pvd collections list every snapshot with
increasing timesteps and only complete files, also after a crash; the trace CSV.
Prints 'N passed, N failed'; exits non-zero on any failure.
"""
import csv
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

try:
    import vtk
except ImportError:
    # CMake may have found another python3 first (pyenv, a venv) that lacks Debian's VTK module:
    # run again under the system interpreter, which python3-vtk9 installs into.
    system = "/usr/bin/python3"
    if os.path.realpath(sys.executable) != os.path.realpath(system) and os.path.exists(system):
        os.execv(system, [system, *sys.argv])
    print("read_vtk.py: the vtk module is missing (apt-get install python3-vtk9)")
    print("0 passed, 1 failed")
    sys.exit(1)

# A VTK reader reports trouble (a short array, a bad header) as messages, not exceptions, and
# often from its parser rather than itself: collect every message and count one as a failure.
messages = vtk.vtkStringOutputWindow()
vtk.vtkOutputWindow.SetInstance(messages)
vtk.vtkLogger.SetStderrVerbosity(vtk.vtkLogger.VERBOSITY_OFF)

binary, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
passed = failed = 0


def check(name, ok, detail=""):
    global passed, failed
    if ok:
        passed += 1
    else:
        failed += 1
        print(f"FAIL {name}: {detail}")
    return ok


def read_vtp(path):
    """The vtkPolyData of `path`, or None with the reason."""
    if not os.path.exists(path):
        return None, "missing"
    before = len(messages.GetOutput())
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    said = messages.GetOutput()[before:]
    if said.strip() or r.GetErrorCode() != 0:
        return None, f"reader: {said.strip()[:300]} (error code {r.GetErrorCode()})"
    return r.GetOutput(), ""


def values(array):
    if array is None:
        return None
    n, c = array.GetNumberOfTuples(), array.GetNumberOfComponents()
    return [tuple(array.GetComponent(i, k) for k in range(c)) if c > 1 else array.GetComponent(i, 0)
            for i in range(n)]


def points(poly):
    return [poly.GetPoint(i) for i in range(poly.GetNumberOfPoints())]


def read_pvd(path):
    """[(timestep, part, file)] of a .pvd, or None if it is not valid XML of the right kind."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as e:
        return None, str(e)
    if root.tag != "VTKFile" or root.get("type") != "Collection":
        return None, f"root {root.tag} type {root.get('type')}"
    coll = root.find("Collection")
    if coll is None:
        return None, "no Collection"
    return [(float(d.get("timestep")), d.get("part"), d.get("file"))
            for d in coll.findall("DataSet")], ""


# --- The scene, as vtk_writer_test.cpp builds it -------------------------------------------------
TIMES = [0.0, 0.5e-3, 1.25e-3, 2.0e-3]
STEPS = [0, 50, 125, 200]


def box(lo, hi):
    return [(hi[0] if k & 1 else lo[0], hi[1] if k & 2 else lo[1], hi[2] if k & 4 else lo[2])
            for k in range(8)]


def expected_particles(k):
    """Vertices, per-vertex velocity, per-triangle body of the mesh particles of snapshot k."""
    z = 0.1 * k
    tet = [(0, 0, 2 + z), (1, 0, 2 + z), (0, 1, 2 + z), (0, 0, 3 + z)]
    cube = box((2, 0, 2 + z), (3, 1, 3 + z))
    c = (2.5, 0.5, 2.5 + z)
    vel = [(0, 0, -1)] * 4
    # v + w x (p - c) with v = (1, 0, 0), w = (0, 0, 2): (1 - 2 dy, 2 dx, 0).
    vel += [(1 - 2 * (p[1] - c[1]), 2 * (p[0] - c[0]), 0.0) for p in cube]
    return tet + cube, vel, [1] * 4 + [2] * 12


def expected_obstacle(k):
    drop = 0.01 if k >= 2 else 0.0
    return box((-1, -1, -0.2 - drop), (4, 2, 0 - drop))


def close3(a, b, tol=1e-12):
    return len(a) == len(b) and all(
        all(abs(x - y) <= tol * max(1.0, abs(y)) for x, y in zip(p, q)) for p, q in zip(a, b))


def field(poly, name):
    a = poly.GetFieldData().GetArray(name)
    return values(a)


def check_snapshot(series, k, files):
    tag = f"{series} snapshot {k}"
    # Mesh particles: 4 + 8 points, 4 + 12 triangles, body_id per cell, velocity per point.
    poly, why = read_vtp(os.path.join(out, files[0]))
    if check(f"{tag} particles read", poly is not None, why):
        pts, vel, body = expected_particles(k)
        check(f"{tag} particles points", poly.GetNumberOfPoints() == 12, poly.GetNumberOfPoints())
        check(f"{tag} particles cells", poly.GetNumberOfCells() == 16 and
              poly.GetNumberOfPolys() == 16, poly.GetNumberOfCells())
        check(f"{tag} particles coordinates", close3(points(poly), pts), points(poly)[:5])
        cell_body = poly.GetCellData().GetArray("body_id")
        check(f"{tag} particles body_id Int32", cell_body is not None and
              cell_body.GetDataType() == vtk.VTK_INT, cell_body)
        check(f"{tag} particles body_id", values(cell_body) == body, values(cell_body))
        v = poly.GetPointData().GetArray("velocity")
        check(f"{tag} particles velocity Float64 x3", v is not None and
              v.GetDataType() == vtk.VTK_DOUBLE and v.GetNumberOfComponents() == 3, v)
        check(f"{tag} particles velocity", v is not None and close3(values(v), vel), values(v))
        ids = vtk.vtkIdList()
        poly.GetCellPoints(4, ids)  # the cube's first triangle, shifted past the tetrahedron
        check(f"{tag} particles connectivity", [ids.GetId(i) for i in range(3)] == [4, 6, 5],
              [ids.GetId(i) for i in range(ids.GetNumberOfIds())])
        check(f"{tag} TimeValue", field(poly, "TimeValue") == [TIMES[k]], field(poly, "TimeValue"))
        check(f"{tag} step", field(poly, "step") == [STEPS[k]], field(poly, "step"))
    # Spheres: points with radius, diameter, velocity, angular_velocity, body_id.
    poly, why = read_vtp(os.path.join(out, files[1]))
    if check(f"{tag} spheres read", poly is not None, why):
        pd = poly.GetPointData()
        check(f"{tag} spheres points", poly.GetNumberOfPoints() == 3, poly.GetNumberOfPoints())
        check(f"{tag} spheres vertex cells", poly.GetNumberOfVerts() == 3, poly.GetNumberOfVerts())
        check(f"{tag} spheres centres",
              close3(points(poly), [(i, -1, 0.5 + k) for i in range(3)]), points(poly))
        radius = [0.1 * (i + 1) for i in range(3)]
        check(f"{tag} radius", values(pd.GetArray("radius")) == radius,
              values(pd.GetArray("radius")))
        check(f"{tag} diameter", values(pd.GetArray("diameter")) == [2 * r for r in radius],
              values(pd.GetArray("diameter")))
        check(f"{tag} spheres velocity",
              values(pd.GetArray("velocity")) == [(i, 0, -k) for i in range(3)],
              values(pd.GetArray("velocity")))
        check(f"{tag} angular_velocity",
              values(pd.GetArray("angular_velocity")) == [(0, i, 0) for i in range(3)],
              values(pd.GetArray("angular_velocity")))
        check(f"{tag} spheres body_id", values(pd.GetArray("body_id")) == [10, 11, 12],
              values(pd.GetArray("body_id")))
    # Obstacles: the floor box, 8 points and 12 triangles of body 0.
    poly, why = read_vtp(os.path.join(out, files[2]))
    if check(f"{tag} obstacles read", poly is not None, why):
        check(f"{tag} obstacles counts",
              (poly.GetNumberOfPoints(), poly.GetNumberOfCells()) == (8, 12),
              (poly.GetNumberOfPoints(), poly.GetNumberOfCells()))
        check(f"{tag} obstacles coordinates", close3(points(poly), expected_obstacle(k)),
              points(poly))
        check(f"{tag} obstacles body_id", values(poly.GetCellData().GetArray("body_id")) ==
              [0] * 12)
        check(f"{tag} obstacles velocity", values(poly.GetPointData().GetArray("velocity")) ==
              [(0, 0, 0)] * 8)


def snapshots_of(entries, tag):
    """Groups (timestep, part, file) in threes; checks parts 0, 1, 2 and increasing timesteps."""
    snaps = []
    ok = len(entries) % 3 == 0
    for i in range(0, len(entries) - len(entries) % 3, 3):
        group = entries[i:i + 3]
        ok &= [g[1] for g in group] == ["0", "1", "2"] and len({g[0] for g in group}) == 1
        snaps.append((group[0][0], [g[2] for g in group]))
    check(f"{tag} parts 0, 1, 2 per snapshot", ok, entries)
    ts = [s[0] for s in snaps]
    check(f"{tag} timesteps increase", all(a < b for a, b in zip(ts, ts[1:])), ts)
    return snaps


# --- The known series -------------------------------------------------------------------------
out = os.path.join(work, "series")
r = subprocess.run([binary, "--write-series", out], capture_output=True, text=True, timeout=120)
check("--write-series exit 0", r.returncode == 0, r.stderr)

for series in ["run", "ascii"]:
    entries, why = read_pvd(os.path.join(out, f"{series}.pvd"))
    if not check(f"{series}.pvd parses", entries is not None, why):
        continue
    snaps = snapshots_of(entries, f"{series}.pvd")
    # "run" was hit by a simulated crash in snapshot 3: a stray temporary .pvd and .vtp and a
    # particles file of the unfinished snapshot. The collection still lists exactly 0..2.
    check(f"{series}.pvd lists the 3 complete snapshots", [s[0] for s in snaps] == TIMES[:3],
          [s[0] for s in snaps])
    for k, (t, files) in enumerate(snaps[:3]):
        check_snapshot(series, k, files)
    if len(snaps) == 3:
        check(f"{series} still obstacles stored once", snaps[1][1][2] == snaps[0][1][2] and
              snaps[2][1][2] != snaps[0][1][2], [s[1][2] for s in snaps])
    for kind, part in [("particles", 0), ("spheres", 1), ("obstacles", 2)]:
        kind_entries, why = read_pvd(os.path.join(out, f"{series}_{kind}.pvd"))
        if check(f"{series}_{kind}.pvd parses", kind_entries is not None, why):
            check(f"{series}_{kind}.pvd matches {series}.pvd",
                  [(t, f) for t, _, f in kind_entries] == [(s[0], s[1][part]) for s in snaps],
                  kind_entries)

check("crash: stray temporary files are there",
      os.path.exists(os.path.join(out, ".run.pvd.tmp-99999-8")) and
      os.path.exists(os.path.join(out, ".run_spheres_000003.vtp.tmp-99999-7")))
entries, _ = read_pvd(os.path.join(out, "run.pvd"))
check("crash: no collection names the unfinished snapshot",
      entries is not None and not any("000003" in e[2] for e in entries), entries)

# Empty sets: valid files with no points.
entries, why = read_pvd(os.path.join(out, "empty.pvd"))
if check("empty.pvd parses", entries is not None, why):
    snaps = snapshots_of(entries, "empty.pvd")
    check("empty.pvd 2 snapshots", len(snaps) == 2, snaps)
    for t, files in snaps:
        for f in files:
            poly, why = read_vtp(os.path.join(out, f))
            check(f"empty {f} reads with 0 points",
                  poly is not None and poly.GetNumberOfPoints() == 0 and
                  poly.GetNumberOfCells() == 0, why)
            if poly is not None and "spheres" in f:
                check(f"empty {f} has the sphere arrays", all(
                    poly.GetPointData().GetArray(a) is not None
                    for a in ["radius", "velocity", "angular_velocity", "body_id"]))

# Resumed after snapshot 1, then one snapshot at 3 ms: 3 snapshots, numbered 0..2.
entries, why = read_pvd(os.path.join(out, "resumed.pvd"))
if check("resumed.pvd parses", entries is not None, why):
    snaps = snapshots_of(entries, "resumed.pvd")
    check("resumed.pvd timesteps", [s[0] for s in snaps] == [TIMES[0], TIMES[1], 3e-3], snaps)
    for t, files in snaps:
        for f in files:
            check(f"resumed {f} reads", read_vtp(os.path.join(out, f))[0] is not None)
    check("resumed: the dropped snapshot's files are gone",
          not os.path.exists(os.path.join(out, "resumed_particles_000003.vtp")))

# write_vtp_mesh: the cube alone.
poly, why = read_vtp(os.path.join(out, "cube.vtp"))
if check("cube.vtp reads", poly is not None, why):
    check("cube.vtp counts", (poly.GetNumberOfPoints(), poly.GetNumberOfPolys()) == (8, 12))
    # Closed and consistently oriented: VTK's own feature-edge filter finds no boundary edge.
    fe = vtk.vtkFeatureEdges()
    fe.SetInputData(poly)
    fe.BoundaryEdgesOn()
    fe.NonManifoldEdgesOn()
    fe.FeatureEdgesOff()
    fe.ManifoldEdgesOff()
    fe.Update()
    check("cube.vtp closed", fe.GetOutput().GetNumberOfCells() == 0,
          fe.GetOutput().GetNumberOfCells())
    mass = vtk.vtkMassProperties()
    tri = vtk.vtkTriangleFilter()
    tri.SetInputData(poly)
    mass.SetInputConnection(tri.GetOutputPort())
    mass.Update()
    check("cube.vtp volume 1", abs(mass.GetVolume() - 1.0) < 1e-12, mass.GetVolume())

# Trace: the header and 2 calls x 2 rows.
with open(os.path.join(out, "trace.csv"), newline="") as f:
    rows = list(csv.reader(f))
check("trace header", rows and ",".join(rows[0]) == "time,body,x,y,z,vx,vy,vz,wx,wy,wz,qw,qx,qy,qz",
      rows[:1])
check("trace rows", len(rows) == 5 and all(len(r) == 15 for r in rows), rows)
if len(rows) == 5:
    check("trace times and bodies", [(float(r[0]), int(r[1])) for r in rows[1:]] ==
          [(0.0, 3), (0.0, 7), (0.5e-3, 3), (0.5e-3, 7)], rows)
    check("trace values", [float(x) for x in rows[3][2:]] ==
          [0.1, 0.2, 0.3 + 1, 1, 2, 3, 4, 5, 6, 1, 0, 0, 0], rows[3])

# --- Killed while writing: every collection stays valid and names only complete files ---------
rng = random.Random(7)
for attempt in range(10):
    d = os.path.join(work, f"killed{attempt}")
    p = subprocess.Popen([binary, "--write-many", d, "100000"])
    time.sleep(0.2 + rng.random() * 0.6)
    p.send_signal(signal.SIGKILL)
    p.wait()
    check(f"kill {attempt}: still running when killed", p.returncode == -signal.SIGKILL,
          p.returncode)
    path = os.path.join(d, "many.pvd")
    if not check(f"kill {attempt}: a collection was written", os.path.exists(path)):
        continue
    entries, why = read_pvd(path)
    if not check(f"kill {attempt}: many.pvd parses", entries is not None, why):
        continue
    snaps = snapshots_of(entries, f"kill {attempt} many.pvd")
    check(f"kill {attempt}: at least one snapshot", len(snaps) >= 1, len(snaps))
    print(f"kill {attempt}: killed after {len(snaps)} complete snapshots")
    bad = []
    for t, files in snaps:
        for f in files:
            poly, why = read_vtp(os.path.join(d, f))
            want = {"particles": 12, "spheres": 2003, "obstacles": 8}[f.split("_")[1]]
            if poly is None or poly.GetNumberOfPoints() != want:
                bad.append((f, why))
    check(f"kill {attempt}: all {3 * len(snaps)} listed files read complete", not bad, bad[:3])
    for kind in ["particles", "spheres", "obstacles"]:
        e, why = read_pvd(os.path.join(d, f"many_{kind}.pvd"))
        check(f"kill {attempt}: many_{kind}.pvd parses and is not behind many.pvd",
              e is not None and len(e) >= len(snaps), why)

# --- ParaView itself, where it is installed (it is not a dependency of the build) -------------
# Its PVD reader makes each time step of <base>.pvd one multiblock data set with a block per
# part, named by the `name` attribute; a Glyph scaled by `diameter` gives spheres of the right
# size.
skipped = 0
PV_SCRIPT = """
import sys
from paraview import servermanager as sm
from paraview.simple import Glyph, PVDReader
d = sys.argv[1]
r = PVDReader(FileName=d + "/run.pvd")
print("TIMES", list(r.TimestepValues))
for t in r.TimestepValues:
    r.UpdatePipeline(t)
    mb = sm.Fetch(r)
    blocks = [(mb.GetMetaData(b).Get(mb.NAME()), mb.GetBlock(b).GetNumberOfPoints(),
               mb.GetBlock(b).GetNumberOfCells()) for b in range(mb.GetNumberOfBlocks())]
    print("BLOCKS", t, blocks)
s = PVDReader(FileName=d + "/run_spheres.pvd")
g = Glyph(Input=s, GlyphType="Sphere")
g.ScaleArray = ["POINTS", "diameter"]
g.ScaleFactor = 1.0
g.GlyphMode = "All Points"
g.UpdatePipeline(s.TimestepValues[-1])
print("GLYPH", list(sm.Fetch(g).GetBounds()))
"""
pvbatch = shutil.which("pvbatch")
if pvbatch is None:
    skipped += 1
    print("skip ParaView check: pvbatch not installed")
else:
    script = os.path.join(work, "paraview_check.py")
    with open(script, "w") as f:
        f.write(PV_SCRIPT)
    r = subprocess.run([pvbatch, script, out], capture_output=True, text=True, timeout=300)
if pvbatch is not None and "No module named 'paraview'" in r.stdout + r.stderr:
    # pvbatch found but its embedded Python cannot import paraview (another Python's environment
    # variables leak into it): the optional ParaView check cannot run here.
    skipped += 1
    print("skip ParaView check: pvbatch cannot import paraview in this environment")
elif pvbatch is not None:
    lines = {ln.split(" ", 1)[0]: ln.split(" ", 1)[1] for ln in r.stdout.splitlines()
             if ln.split(" ", 1)[0] in ("TIMES", "GLYPH")}
    blocks = [ln for ln in r.stdout.splitlines() if ln.startswith("BLOCKS")]
    check("paraview: run.pvd time steps", lines.get("TIMES") == str(TIMES[:3]),
          r.stdout[-500:] + r.stderr[-500:])
    want = "[('particles', 12, 16), ('spheres', 3, 3), ('obstacles', 8, 12)]"
    check("paraview: three named blocks per time step",
          len(blocks) == 3 and all(b.endswith(want) for b in blocks), blocks)
    # Snapshot 2: spheres at x = 0, 1, 2, z = 2.5, radii 0.1, 0.2, 0.3 (the glyph sphere is a
    # polygon, so its bounds fall a little inside the true sphere).
    try:
        b = [float(x) for x in lines["GLYPH"].strip("[]").split(",")]
        ok = abs(b[0] + 0.1) < 0.01 and abs(b[1] - 2.3) < 0.02 and abs(b[4] - 2.2) < 0.01 and \
            abs(b[5] - 2.8) < 0.01
    except (KeyError, ValueError):
        b, ok = lines.get("GLYPH"), False
    check("paraview: Glyph by diameter gives the sphere sizes", ok, b)

print(f"{passed} passed, {failed} failed" + (f", {skipped} skipped" if skipped else ""))
sys.exit(1 if failed else 0)
