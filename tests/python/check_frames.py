#!/usr/bin/env python3
"""Check an mps output folder with the readers users open it with.

    check_frames.py OUTDIR [--expected EXPECTED.json]

1. pyvista reads OUTDIR/particles.pvd: at every time value the data set has every point array
   with the right component count and type, and as many points as its cells;
2. VTK's own vtkXMLUnstructuredGridReader opens every listed .vtu (vtkXMLPUnstructuredGridReader
   every .pvtu of an MPI run, with its pieces) without an error, and agrees with pyvista on the
   point count, the pressures and the TimeValue field data.

With --expected, a JSON sidecar written by the producer, the script also checks:
  {"times": [t0, t1, ...], "files": ["particles_00000.vtu", ...],
   "n_points": [n0, n1, ...], "pressure": [[p, ...], ...]}
that the time values equal "times" to the .pvd's precision, the point counts equal "n_points",
and the pressures equal "pressure" exactly (JSON keeps every bit of a double).

Exits 0 and prints a line starting with "check_frames: OK" when everything holds, else prints
each failure and exits 1.
"""

import argparse
import json
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pyvista as pv
import vtk
from vtk.util.numpy_support import vtk_to_numpy

# name -> (components, numpy dtype kind + size)
ARRAYS = {
    "pressure": (1, "f8"),
    "velocity": (3, "f8"),
    "number_density": (1, "f8"),
    "particle_type": (1, "i4"),
    "free_surface": (1, "i4"),
    "id": (1, "i8"),
}

failures = []


def fail(msg):
    failures.append(msg)
    print("FAIL:", msg, file=sys.stderr)


def pvd_entries(pvd_path):
    """(timestep text, file) of every DataSet in the collection, as written."""
    root = ET.parse(pvd_path).getroot()
    return [(d.get("timestep"), d.get("file")) for d in root.iter("DataSet")]


def components(arr):
    return 1 if arr.ndim == 1 else arr.shape[1]


def check_arrays(where, mesh):
    for name, (comps, dtype) in ARRAYS.items():
        if name not in mesh.point_data:
            fail(f"{where}: point array '{name}' missing (has {list(mesh.point_data.keys())})")
            continue
        arr = np.asarray(mesh.point_data[name])
        if components(arr) != comps:
            fail(f"{where}: '{name}' has {components(arr)} components, expected {comps}")
        if arr.dtype != np.dtype(dtype):
            fail(f"{where}: '{name}' is {arr.dtype}, expected {np.dtype(dtype)}")
        if arr.shape[0] != mesh.n_points:
            fail(f"{where}: '{name}' has {arr.shape[0]} tuples for {mesh.n_points} points")
    if mesh.points.dtype != np.float64:
        fail(f"{where}: points are {mesh.points.dtype}, expected float64")
    if mesh.n_cells != mesh.n_points:
        fail(f"{where}: {mesh.n_cells} cells for {mesh.n_points} points (one vertex each expected)")


def read_with_vtk(path):
    """Reads a .vtu (or .pvtu) with VTK's own reader; returns (output, [error messages])."""
    errors = []
    if path.endswith(".pvtu"):
        reader = vtk.vtkXMLPUnstructuredGridReader()
    else:
        reader = vtk.vtkXMLUnstructuredGridReader()
    reader.AddObserver("ErrorEvent", lambda obj, ev: errors.append(f"{ev} from {obj.GetClassName()}"))
    if not reader.CanReadFile(path):
        return None, [f"{reader.GetClassName()} cannot read {path}"]
    reader.SetFileName(path)
    reader.Update()
    return reader.GetOutput(), errors


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("outdir")
    ap.add_argument("--expected", help="JSON sidecar with times, files, n_points, pressure")
    args = ap.parse_args()

    pvd_path = os.path.join(args.outdir, "particles.pvd")
    entries = pvd_entries(pvd_path)
    if not entries:
        fail(f"{pvd_path} lists no data sets")
    decimals = max((len(t.split(".")[1]) if "." in t else 0) for t, _ in entries) if entries else 6
    tol = 0.5 * 10.0 ** (-decimals) * (1 + 1e-9)
    expected = None
    if args.expected:
        with open(args.expected) as f:
            expected = json.load(f)
        files = [fl for _, fl in entries]
        if files != expected["files"]:
            fail(f"pvd lists {files}, expected {expected['files']}")

    # 1. pyvista, through the .pvd (what `pv.read("particles.pvd")` and ParaView use).
    reader = pv.get_reader(pvd_path)
    times = np.asarray(reader.time_values, dtype=float)
    if len(times) != len(entries):
        fail(f"pyvista sees {len(times)} time values, the pvd lists {len(entries)}")
    if np.any(np.diff(times) <= 0):
        fail(f"time values are not increasing: {times.tolist()}")
    if expected is not None:
        exp_t = np.asarray(expected["times"], dtype=float)
        if exp_t.shape != times.shape or np.any(np.abs(times - exp_t) > tol):
            fail(f"time values {times.tolist()} differ from the run's {exp_t.tolist()} beyond {tol:g}")

    py_points = []
    for k, t in enumerate(times):
        reader.set_active_time_value(t)
        blocks = reader.read()
        mesh = blocks[0] if isinstance(blocks, pv.MultiBlock) else blocks
        where = f"pyvista t={t:g} ({entries[k][1] if k < len(entries) else '?'})"
        check_arrays(where, mesh)
        py_points.append(mesh.n_points)
        if expected is not None and k < len(expected["n_points"]):
            if mesh.n_points != expected["n_points"][k]:
                fail(f"{where}: {mesh.n_points} points, the run wrote {expected['n_points'][k]}")
            p = np.asarray(mesh.point_data.get("pressure", np.array([])))
            exp_p = np.asarray(expected["pressure"][k], dtype=np.float64)
            if p.shape != exp_p.shape or not np.array_equal(p, exp_p):
                bad = int(np.sum(p != exp_p)) if p.shape == exp_p.shape else "shape"
                fail(f"{where}: pressures differ from those the run wrote ({bad})")

    # 2. VTK's own XML reader, on every listed file.
    for k, (ts, fname) in enumerate(entries):
        path = os.path.join(args.outdir, fname)
        out, errors = read_with_vtk(path)
        if errors or out is None:
            fail(f"VTK reader on {fname}: {errors}")
            continue
        n = out.GetNumberOfPoints()
        if k < len(py_points) and n != py_points[k]:
            fail(f"VTK reader sees {n} points in {fname}, pyvista {py_points[k]}")
        pd = out.GetPointData()
        for name, (comps, _) in ARRAYS.items():
            a = pd.GetArray(name)
            if a is None:
                fail(f"VTK reader: {fname} has no array '{name}'")
            elif a.GetNumberOfComponents() != comps:
                fail(f"VTK reader: {fname} '{name}' has {a.GetNumberOfComponents()} components")
        tv = out.GetFieldData().GetArray("TimeValue")
        if tv is None:
            fail(f"VTK reader: {fname} has no TimeValue field data")
        elif abs(tv.GetValue(0) - float(ts)) > tol:
            fail(f"VTK reader: {fname} TimeValue {tv.GetValue(0)} but the pvd says {ts}")
        if expected is not None and k < len(expected["pressure"]) and pd.GetArray("pressure") is not None and n > 0:
            p = vtk_to_numpy(pd.GetArray("pressure"))
            if not np.array_equal(p, np.asarray(expected["pressure"][k], dtype=np.float64)):
                fail(f"VTK reader: {fname} pressures differ from those the run wrote")

    if failures:
        print(f"check_frames: {len(failures)} failure(s)", file=sys.stderr)
        return 1
    print(
        f"check_frames: OK: {len(entries)} frames, times {times.tolist()}, points {py_points}, "
        f"pyvista {pv.__version__}, VTK {vtk.vtkVersion.GetVTKVersion()}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
