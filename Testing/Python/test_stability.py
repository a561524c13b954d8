"""The numerical-stability suite (STABILITY.md) through vtkRayQueryProbeFilter: the same cases as the C++
suite (Testing/Kernels/StiffMeshes, written by rqv-stiff-cases: mesh as legacy VTK, every query with its
class and right cells judged by the double-precision reference), probed with "auto" and each of the five
methods, and judged with the same tolerances. The filter locates by the kernels and interpolates on the host
in double; the cell comes from its vtkCellId array (-1 outside), the value from the probed "field" (where VTK
clamps a float array's interpolated values to +-1e38, read here as +-inf).

RQV_STIFF_CASES names the tool (CMake sets it); RQV_STABILITY_TABLE=<file> appends the rows to that file."""
import math
import os
import subprocess
import tempfile
import unittest

import numpy as np
import vtk
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy

import rayqueryvolume as rqv

TOOL = os.environ.get("RQV_STIFF_CASES", "")
METHODS = ["auto", "host", "bvh", "rt-bvh", "rep-faces", "shared-faces", "shared-bilinear-faces"]
APPROXIMATE = ("rep-faces", "shared-faces")  # two triangles per non-planar quad (the paper's methods)
INSIDE, BAND, OUTSIDE = 0, 1, 2
# Where a method cannot be exact (TestStability.cpp lists the same, STABILITY.md says why): the misclassified
# fraction stays below the bound. Everything else must be exact.
LIMITS = {
    ("grazing_mixed_z", "shared-faces"): 0.05, ("grazing_mixed_z", "shared-bilinear-faces"): 0.05,
    ("grazing_tets_diagonal", "shared-faces"): 0.05, ("grazing_tets_diagonal", "shared-bilinear-faces"): 0.05,
    ("sliver_1e-9", "rep-faces"): 0.05, ("sliver_1e-9", "shared-faces"): 0.1,
    ("sliver_1e-9", "shared-bilinear-faces"): 0.1,
    ("flat_pyramids_1e-7", "rep-faces"): 0.02, ("flat_pyramids_1e-7", "shared-faces"): 0.02,
    ("flat_pyramids_1e-7", "shared-bilinear-faces"): 0.02,
    ("pancakes_1e-9", "rep-faces"): 0.005,
    ("over_shared_face", "rep-faces"): 0.02, ("pinched_hexes", "rep-faces"): 0.005,
}


class Case:
    """One case as rqv-stiff-cases wrote it."""

    def __init__(self, directory, name):
        self.name = name
        reader = vtk.vtkUnstructuredGridReader()
        reader.SetFileName(os.path.join(directory, name + ".vtk"))
        reader.ReadAllScalarsOn()
        reader.Update()
        self.grid = vtk.vtkUnstructuredGrid()
        self.grid.ShallowCopy(reader.GetOutput())
        self.settings, self.points, self.kind, self.near, self.cells = {}, [], [], [], []
        with open(os.path.join(directory, name + ".txt")) as f:
            for _ in range(6):
                key, _, value = f.readline().rstrip("\n").partition(" ")
                self.settings[key] = value
            for line in f:
                fields = line.split()
                self.points.append([float(v) for v in fields[:3]])
                self.kind.append(int(fields[3]))
                self.near.append(bool(int(fields[4])))
                count = int(fields[5])
                right = {}
                for k in range(count):
                    cell, value, tolerance, spread = fields[6 + 4 * k:10 + 4 * k]
                    right[int(cell)] = (float(value), float(tolerance), float(spread))
                self.cells.append(right)
        self.points = np.array(self.points, dtype=np.float64).reshape(-1, 3)

    def setting(self, key):
        value = self.settings.get(key, "-")
        return "" if value == "-" else value


def probe(case, method):
    """(cell ids, values, filter, error text): vtkRayQueryProbeFilter with `method` over the case's points."""
    pts = vtk.vtkPoints()
    pts.SetDataTypeToDouble()
    pts.SetData(numpy_to_vtk(np.ascontiguousarray(case.points), deep=1))
    poly = vtk.vtkPolyData()
    poly.SetPoints(pts)
    f = rqv.vtkRayQueryProbeFilter()
    f.SetInputData(poly)
    f.SetSourceData(case.grid)
    f.SetMethod(method)
    f.ComputeCellIdsOn()
    # Errors and warnings are collected, not printed: a refused mesh is an expected answer here.
    messages = vtk.vtkStringOutputWindow()
    previous = vtk.vtkOutputWindow.GetInstance()
    vtk.vtkOutputWindow.SetInstance(messages)
    try:
        f.Update()
    finally:
        vtk.vtkOutputWindow.SetInstance(previous)
    out = f.GetOutput().GetPointData()
    ids_array, field = out.GetArray("vtkCellId"), out.GetArray("field")
    if ids_array is None or "point location failed" in messages.GetOutput():
        return None, None, f, messages.GetOutput()
    ids = vtk_to_numpy(ids_array).astype(np.int64)
    mask = vtk_to_numpy(out.GetArray("vtkValidPointMask")).astype(bool)
    ids = np.where(mask, ids, -1)
    values = vtk_to_numpy(field).astype(np.float64) if field is not None else None
    if values is not None:
        # VTK's InterpolateTuple clamps a float array's values to +-VTK_FLOAT_MAX (1e38): +-inf comes back so.
        values = np.where(np.abs(values) >= np.float32(1e38), np.copysign(np.inf, values), values)
    return ids, values, f, messages.GetOutput()


def score(case, ids, values, skip_near):
    """As StiffMeshes' score(): (queries, wrong, worst scalar error, scalar failures, first failure)."""
    queries = wrong = failures = 0
    worst, first = 0.0, ""
    for q in range(len(ids)):
        if skip_near and case.near[q]:
            continue
        queries += 1
        got, kind, right = int(ids[q]), case.kind[q], case.cells[q]
        why = ""
        if got < 0 and kind == INSIDE:
            why = "-1 inside the mesh"
        elif got >= 0 and kind == OUTSIDE:
            why = "a cell outside the mesh"
        elif got >= 0 and got not in right:
            why = "a cell that does not hold the point"
        if why:
            wrong += 1
            first = first or f"query {q} {case.points[q].tolist()}: {why} (got {got}, right: {sorted(right)})"
            continue
        if values is None or got < 0:
            continue
        expected, tolerance, spread = right[got]
        v = float(values[q])
        error, ok = 0.0, True
        if math.isinf(tolerance):
            ok = True  # the reference could not invert this cell at the point: nothing to compare with
        elif tolerance < 0 and not math.isfinite(v):
            ok = True
        elif math.isnan(expected) or math.isnan(v):
            ok = math.isnan(expected) and math.isnan(v)
        elif math.isinf(expected) or math.isinf(v):
            ok = v == expected
        else:
            error = abs(v - expected)
            ok = error <= abs(tolerance)
            error = error / spread if spread > 0 else error / max(1.0, abs(expected))
        if not ok:
            failures += 1
            error = error if error > 0 and math.isfinite(error) else math.inf
            first = first or f"query {q} {case.points[q].tolist()} in cell {got}: value {v}, reference {expected} +- {tolerance}"
        worst = max(worst, error)
    return queries, wrong, worst, failures, first


def record(row):
    print(row)
    path = os.environ.get("RQV_STABILITY_TABLE")
    if path:
        with open(path, "a") as f:
            f.write(row + "\n")


class Stability(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not TOOL or not os.path.exists(TOOL):
            raise RuntimeError("RQV_STIFF_CASES must name the rqv-stiff-cases tool (set by CMake): " + TOOL)
        cls.directory = tempfile.mkdtemp(prefix="rqv-stiff-")
        subprocess.run([TOOL, cls.directory], check=True)
        with open(os.path.join(cls.directory, "cases.txt")) as f:
            cls.names = [line.strip() for line in f if line.strip()]

    def test_every_case_through_the_probe_filter(self):
        self.assertGreaterEqual(len(self.names), 40)
        for name in self.names:
            case = Case(self.directory, name)
            row = f"| {name} | {len(case.points)} |"
            if case.setting("meshError"):
                with self.subTest(case=name):
                    self.check_refused(case)
                record(row + " invalid mask |" + " InvalidMesh |" * (len(METHODS) - 1))
                continue
            problems = []
            for method in METHODS:
                text, problem = self.judge(case, method)
                row += " " + text + " |"
                if problem:
                    problems.append(problem)
            record(row)
            with self.subTest(case=name):
                self.assertEqual(problems, [])

    def judge(self, case, method):
        """(the table's text, what is wrong or None) for one method over one case."""
        ids, values, f, messages = probe(case, method)
        shares_faces = method in ("shared-faces", "shared-bilinear-faces")
        if case.setting("faceSharingError") and shares_faces:
            if ids is not None or case.setting("faceSharingError") not in messages:
                return "answered", f"{method}: the filter must refuse the mesh ({case.setting('faceSharingError')})"
            return "InvalidMesh", None
        if ids is None:
            return "error", f"{method}: {messages}"
        if f.GetLastPath() not in ("ray-query", "host"):
            return "fallback", f"{method}: {f.GetLastPath()}"
        queries, wrong, worst, failures, first = score(case, ids, values, False)
        text = f"{wrong / queries:.4f} / {worst:.1e}"
        judged = score(case, ids, values, True) if method in APPROXIMATE else (queries, wrong, worst, failures, first)
        if judged[1] != wrong:
            text += f" ({judged[1] / max(1, judged[0]):.4f})"
        # Fixed ray directions are a measuring option of the C++ API only: the filter casts the default rays.
        limit = LIMITS.get((case.name, method)) if case.setting("rays") == "default" else None
        if limit is not None:
            if judged[1] / judged[0] > limit:
                return text, f"{method}: {judged[1]} of {judged[0]} beyond the limit {limit}; first: {judged[4]}"
        elif judged[1]:
            return text, f"{method}: {judged[1]} misclassified of {judged[0]}; first: {judged[4]}"
        if judged[3]:  # a limit excuses the location only: where the cell is right, so must the value be
            return text, f"{method}: {judged[3]} values of {judged[0]}; first: {judged[4]}"
        if method == "auto" and (case.name, f.GetResolvedMethod()) in LIMITS:
            return text, f"auto chose {f.GetResolvedMethod()}, inexact here"
        return text, None

    def check_refused(self, case):
        """An empty mesh: the locator refuses it by name; the filter (vtkProbeFilter's path: no 3D cells)
        marks every point invalid."""
        loc = rqv.vtkRayQueryLocator()
        loc.SetDataSet(case.grid)
        loc.GlobalWarningDisplayOff()
        pts = vtk.vtkPoints()
        pts.InsertNextPoint(0, 0, 0)
        self.assertEqual(loc.FindCells(pts, vtk.vtkIdTypeArray()), 0)
        self.assertIn(case.setting("meshError"), loc.GetLastError())
        ids, values, f, messages = probe(case, "auto")
        mask = vtk_to_numpy(f.GetOutput().GetPointData().GetArray("vtkValidPointMask"))
        self.assertFalse(mask.any(), f"{case.name}: a point probed valid in an empty mesh")


if __name__ == "__main__":
    unittest.main()
