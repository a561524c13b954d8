"""The hostile inputs of test_hostile.py, one a function: each builds its input, runs it through one path
(a method of vtkRayQueryLocator, the probe filter, or the mapper) and prints one JSON line with what came
back. test_hostile.py runs each in its own process under a timeout, so a crash or a hang is seen as one.

    python3 hostile_cases.py CASE METHOD
"""
import json
import sys

import numpy as np
import vtk

import rayqueryvolume as rqv
import rqv_scenes
import rqv_testing as t


def tet_grid(n=3, h=1.0):
    """n^3 unit cubes, six tets each, with a point field x + 2y + 3z."""
    img = vtk.vtkImageData()
    img.SetDimensions(n + 1, n + 1, n + 1)
    img.SetSpacing(h, h, h)
    tets = vtk.vtkDataSetTriangleFilter()
    tets.SetInputData(img)
    tets.Update()
    grid = vtk.vtkUnstructuredGrid()
    grid.DeepCopy(tets.GetOutput())
    add_field(grid)
    return grid


def add_field(grid):
    f = vtk.vtkDoubleArray()
    f.SetName("f")
    for i in range(grid.GetNumberOfPoints()):
        x, y, z = grid.GetPoint(i)
        f.InsertNextValue(x + 2 * y + 3 * z)
    grid.GetPointData().AddArray(f)


def add_tet(grid, corners):
    ids = [grid.GetPoints().InsertNextPoint(*c) for c in corners]
    grid.InsertNextCell(vtk.VTK_TETRA, 4, ids)
    f = grid.GetPointData().GetArray("f")
    for c in corners:
        f.InsertNextValue(c[0] + 2 * c[1] + 3 * c[2])


def inside_points(count, lo=0.05, hi=2.95, seed=3):
    return np.random.default_rng(seed).uniform(lo, hi, (count, 3))


LAST_CORRECTED = [0]


def locate(grid, method, xyz):
    """(ok, cell ids, error) of vtkRayQueryLocator; its GetLastCorrectedCount() into LAST_CORRECTED."""
    loc = rqv.vtkRayQueryLocator()
    loc.GlobalWarningDisplayOff()
    loc.SetDataSet(grid)
    loc.SetMethod(method)
    ids = vtk.vtkIdTypeArray()
    ok = loc.FindCells(t.to_vtk_points(xyz), ids)
    out = [ids.GetValue(i) for i in range(ids.GetNumberOfTuples())] if ok else []
    LAST_CORRECTED[0] = loc.GetLastCorrectedCount()
    return bool(ok), out, loc.GetLastError()


def reference_cells(grid, xyz):
    """vtkStaticCellLocator's cells (VTK's answer) for each point."""
    loc = vtk.vtkStaticCellLocator()
    loc.SetDataSet(grid)
    loc.BuildLocator()
    cell = vtk.vtkGenericCell()
    pc, w = [0.0] * 3, [0.0] * 8
    return [loc.FindCell(list(p), 0.0, cell, pc, w) for p in xyz]


def probe(grid, method, xyz):
    """The probe filter's (valid mask, values of f, error, output points)."""
    poly = vtk.vtkPolyData()
    poly.SetPoints(t.to_vtk_points(xyz))
    p = rqv.vtkRayQueryProbeFilter()
    p.GlobalWarningDisplayOff()
    p.SetInputData(poly)
    p.SetSourceData(grid)
    p.SetMethod(method)
    p.ComputeCellIdsOn()
    p.Update()
    out = p.GetOutput()
    pd = out.GetPointData()
    mask = pd.GetArray("vtkValidPointMask")
    f = pd.GetArray("f")
    ids = pd.GetArray("vtkCellId")
    return {
        "points": out.GetNumberOfPoints(),
        "mask": [int(mask.GetTuple1(i)) for i in range(mask.GetNumberOfTuples())] if mask else None,
        "f": [f.GetValue(i) for i in range(f.GetNumberOfTuples())] if f else None,
        "ids": [int(ids.GetValue(i)) for i in range(ids.GetNumberOfTuples())] if ids else None,
        "path": p.GetLastPath(),
    }


def render(grid, method, array="f", cells=False):
    """The mapper's error and the frame's largest channel, for a small frame of the grid."""
    m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
    m.GlobalWarningDisplayOff()
    m.SetMethod(method)
    otf = vtk.vtkPiecewiseFunction()
    otf.AddPoint(0, 0.1)
    otf.AddPoint(20, 0.5)
    ctf = vtk.vtkColorTransferFunction()
    ctf.AddRGBPoint(0, 0.2, 0.4, 1.0)
    ctf.AddRGBPoint(20, 1.0, 0.5, 0.1)
    prop = vtk.vtkVolumeProperty()
    prop.SetScalarOpacity(otf)
    prop.SetColor(ctf)
    image, _ = rqv_scenes.render(rqv_scenes.Scene("hostile", grid, array, cells, prop, [], 48), m)
    return {"error": m.GetLastError(), "max": float(rqv_scenes.rgb_array(image).max())}


def coincident_tet(method):
    grid = tet_grid()
    add_tet(grid, [(1.5, 1.5, 1.5)] * 4)
    xyz = inside_points(200)
    return run_locate(grid, method, xyz)


def all_points_coincide(method):
    grid = vtk.vtkUnstructuredGrid()
    pts = vtk.vtkPoints()
    for _ in range(8):
        pts.InsertNextPoint(1, 1, 1)
    grid.SetPoints(pts)
    grid.InsertNextCell(vtk.VTK_TETRA, 4, [0, 1, 2, 3])
    grid.InsertNextCell(vtk.VTK_TETRA, 4, [4, 5, 6, 7])
    add_field(grid)
    return run_locate(grid, method, np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]]))


def zero_volume_tets(method):
    grid = tet_grid()
    add_tet(grid, [(0.2, 0.2, 0.2), (2.8, 2.8, 2.8), (1.0, 1.0, 1.0), (2.0, 2.0, 2.0)])  # collinear
    add_tet(grid, [(0.2, 0.3, 1.4), (2.8, 0.1, 1.4), (1.0, 2.9, 1.4), (2.0, 2.0, 1.4)])  # coplanar
    return run_locate(grid, method, inside_points(500))


def run_locate(grid, method, xyz):
    ok, ids, error = locate(grid, method, xyz)
    ref = reference_cells(grid, xyz)
    n = grid.GetNumberOfCells()
    # A point where VTK finds cell c may legitimately get another cell that holds it (on a shared face).
    holds = [c >= 0 and holds_point(grid, c, p) for c, p in zip(ids, xyz)] if ok else []
    return {"ok": ok, "error": error, "ids": ids, "reference": ref, "holds": holds, "cells": n,
            "corrected": LAST_CORRECTED[0]}


def holds_point(grid, c, p, tolerance=1e-6):
    cell = grid.GetCell(c)
    pc, w = [0.0] * 3, [0.0] * cell.GetNumberOfPoints()
    sub, dist2 = vtk.reference(0), vtk.reference(0.0)
    closest = [0.0] * 3
    inside = cell.EvaluatePosition(list(p), closest, sub, pc, dist2, w)
    return inside == 1 and dist2 <= tolerance


def double_points(grid):
    pts = vtk.vtkPoints()
    pts.SetDataTypeToDouble()
    pts.DeepCopy(grid.GetPoints())
    grid.SetPoints(pts)
    return grid


def far_coordinate(method, x=1e300):
    grid = double_points(tet_grid())
    grid.GetPoints().SetPoint(0, x, 0.0, 0.0)
    return run_locate(grid, method, inside_points(20, 1.2, 2.8))


def needle(method, x=1e6):
    grid = tet_grid()
    add_tet(grid, [(3.0, 0.0, 0.0), (3.0, 3.0, 0.0), (3.0, 0.0, 3.0), (x, 0.0, 0.0)])
    return run_locate(grid, method, inside_points(1000))


def graded_grid(tets):
    nodes = [0.0] + [s * 10.0 ** k for k in range(-6, 7) for s in (1, -1)]
    coords = vtk.vtkDoubleArray()
    for v in sorted(nodes):
        coords.InsertNextValue(v)
    rect = vtk.vtkRectilinearGrid()
    rect.SetDimensions(len(nodes), len(nodes), len(nodes))
    rect.SetXCoordinates(coords)
    rect.SetYCoordinates(coords)
    rect.SetZCoordinates(coords)
    convert = vtk.vtkDataSetTriangleFilter() if tets else vtk.vtkAppendFilter()
    convert.SetInputData(rect)
    convert.Update()
    grid = vtk.vtkUnstructuredGrid()
    grid.DeepCopy(convert.GetOutput())
    return grid


def render_graded(method, tets=0.0):
    """The far-field mesh of graded() through the mapper, a field growing outwards (log of the radius)."""
    grid = graded_grid(tets)
    f = vtk.vtkDoubleArray()
    f.SetName("f")
    for i in range(grid.GetNumberOfPoints()):
        x, y, z = grid.GetPoint(i)
        f.InsertNextValue(float(np.log10(1e-7 + (x * x + y * y + z * z) ** 0.5)) + 7.0)
    grid.GetPointData().AddArray(f)
    return render(grid, method)


def graded(method, tets=0.0):
    """A far-field mesh: nodes at 0, +-1e-6, +-1e-5, ..., +-1e6 on each axis (hexes, or their tets), cells
    from 1e-6 to 9e5 across in one mesh; 1000 points, each in a random cell."""
    grid = graded_grid(tets)
    xyz, _ = t.points_in_cells(grid, 1000, 1e-2, seed=7)
    return run_locate(grid, method, xyz)


def short_array(method, cells=1, tuples=1):
    cells = bool(cells)
    grid = tet_grid()
    a = vtk.vtkDoubleArray()
    a.SetName("short")
    a.SetNumberOfTuples(tuples)
    a.Fill(1.0)
    (grid.GetCellData() if cells else grid.GetPointData()).AddArray(a)
    loc = rqv.vtkRayQueryLocator()
    loc.GlobalWarningDisplayOff()
    loc.SetDataSet(grid)
    loc.SetMethod(method)
    assoc = vtk.vtkDataObject.FIELD_ASSOCIATION_CELLS if cells else vtk.vtkDataObject.FIELD_ASSOCIATION_POINTS
    loc.SetScalarArrayName("short")
    loc.SetScalarAssociation(assoc)
    ok = loc.TryBuildLocator() and loc.UpdateScalars(a, assoc)
    values = []
    if ok:
        out = vtk.vtkFloatArray()
        ok = loc.SampleScalars(t.to_vtk_points(inside_points(20)), out)
        values = [out.GetValue(i) for i in range(out.GetNumberOfTuples())]
    return {"ok": bool(ok), "error": loc.GetLastError(), "values": values}


def probe_no_cells(method):
    grid = vtk.vtkUnstructuredGrid()
    pts = vtk.vtkPoints()
    pts.InsertNextPoint(0, 0, 0)
    pts.InsertNextPoint(1, 1, 1)
    grid.SetPoints(pts)
    add_field(grid)
    return probe(grid, method, inside_points(5))


def probe_nan_source(method):
    grid = tet_grid()
    grid.GetPoints().SetPoint(0, float("nan"), 0.0, 0.0)
    return probe(grid, method, inside_points(5))


def render_far(method, x=1e30):
    grid = double_points(tet_grid())
    grid.GetPoints().SetPoint(0, x, 0.0, 0.0)
    return render(grid, method)


def render_short_cell_array(method):
    grid = tet_grid()
    a = vtk.vtkDoubleArray()
    a.SetName("short")
    a.SetNumberOfTuples(1)
    a.Fill(1.0)
    grid.GetCellData().AddArray(a)
    return render(grid, method, "short", cells=True)


def render_duplicate_cells(method):
    """Every cell twice: faces of four cells."""
    grid = tet_grid()
    for c in range(grid.GetNumberOfCells()):
        ids = vtk.vtkIdList()
        grid.GetCellPoints(c, ids)
        grid.InsertNextCell(grid.GetCellType(c), ids)
    return render(grid, method)


def render_components(method, components=3.0, dependent=1.0):
    """An array of `components` components, rendered as VTK's mappers take it: dependent (the colours
    themselves; IndependentComponentsOff) or each component through its own transfer functions."""
    grid = tet_grid()
    a = vtk.vtkDoubleArray()
    a.SetName("c")
    a.SetNumberOfComponents(int(components))
    for i in range(grid.GetNumberOfPoints()):
        a.InsertNextTuple([0.5] * int(components))
    grid.GetPointData().AddArray(a)
    m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
    m.GlobalWarningDisplayOff()
    m.SetMethod(method)
    prop = vtk.vtkVolumeProperty()
    prop.SetIndependentComponents(0 if dependent else 1)
    image, _ = rqv_scenes.render(rqv_scenes.Scene("hostile", grid, "c", False, prop, [], 48), m)
    return {"error": m.GetLastError(), "max": float(rqv_scenes.rgb_array(image).max())}


CASES = {name: f for name, f in globals().items() if callable(f) and f.__module__ == __name__ and name not in (
    "graded_grid", "tet_grid", "add_field", "add_tet", "inside_points", "locate", "reference_cells", "probe", "render",
    "run_locate", "holds_point", "double_points")}

if __name__ == "__main__":
    case, method = sys.argv[1], sys.argv[2]
    args = [float(a) for a in sys.argv[3:]]
    print("RQV-CASE " + json.dumps(CASES[case](method, *args)), flush=True)
