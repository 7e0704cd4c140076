#!/usr/bin/env python3
"""Discharged count (particle centres below z = 0, the peers' criterion) at every snapshot of a
tridem run of peer_hopper.toml. Usage: discharged.py OUT_DIR. Reads the VTK series with
python3-vtk (Debian: python3-vtk9)."""
import os
import sys
import xml.etree.ElementTree as ET

import vtk
from vtk.util.numpy_support import vtk_to_numpy

out = sys.argv[1]
rows = []
for ds in ET.parse(os.path.join(out, "snapshot.pvd")).getroot().iter("DataSet"):
    if ds.get("name") != "spheres":
        continue
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(os.path.join(out, ds.get("file")))
    r.Update()
    z = vtk_to_numpy(r.GetOutput().GetPoints().GetData())[:, 2]
    rows.append((float(ds.get("timestep")), int((z < 0).sum()), len(z)))
for t, n, total in rows:
    print(f"{t:.2f}\t{n}\t{total}")
