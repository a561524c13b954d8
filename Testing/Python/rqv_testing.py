"""Helpers shared by the Python (VTK) tests: the real datasets, query points with known cells, and
vtkProbeFilter as the numerical reference."""
import math
import os
import unittest

import numpy as np
import vtk
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy

import rayqueryvolume as rqv

DATA = os.environ.get("RQV_DATA_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "data", "vtk-data"))
GPU_METHODS = ["bvh", "rt-bvh", "rep-faces", "shared-faces", "shared-bilinear-faces"]


def implemented_methods():
    """The methods this build runs (all five once the face methods exist)."""
    grid = procedural("tetra")
    names = []
    for m in GPU_METHODS:
        loc = rqv.vtkRayQueryLocator()
        loc.SetDataSet(grid)
        loc.SetMethod(m)
        ids = vtk.vtkIdTypeArray()
        pts = vtk.vtkPoints()
        pts.InsertNextPoint(0.3, 0.3, 0.3)
        loc.GlobalWarningDisplayOff()
        if loc.FindCells(pts, ids):
            names.append(m)
        elif "not built yet" not in loc.GetLastError():
            raise RuntimeError(loc.GetLastError())
    return names


def data_file(name):
    path = os.path.join(DATA, name)
    if not os.path.exists(path):
        raise unittest.SkipTest if False else FileNotFoundError(path)
    return path


def merge_blocks(output):
    """A multiblock dataset's leaves appended into one grid, coincident points merged (Exodus blocks
    repeat their shared points)."""
    append = vtk.vtkAppendFilter()
    append.MergePointsOn()
    it = output.NewIterator()
    it.InitTraversal()
    while not it.IsDoneWithTraversal():
        append.AddInputData(it.GetCurrentDataObject())
        it.GoToNextItem()
    append.Update()
    grid = vtk.vtkUnstructuredGrid()
    grid.ShallowCopy(append.GetOutput())
    return grid


def load(name):
    """The named dataset as a vtkUnstructuredGrid (ironProt.vtk as VTK's test scene: above 80, tetrahedralised)."""
    path = data_file(name)
    if name.endswith((".ex2", ".exo")):
        r = vtk.vtkExodusIIReader()
        r.SetFileName(path)
        r.UpdateInformation()
        r.SetAllArrayStatus(vtk.vtkExodusIIReader.NODAL, 1)
        r.Update()
        return merge_blocks(r.GetOutput())
    if name == "ironProt.vtk":
        r = vtk.vtkStructuredPointsReader()
        r.SetFileName(path)
        threshold = vtk.vtkThreshold()
        threshold.SetInputConnection(r.GetOutputPort())
        threshold.SetUpperThreshold(80)
        threshold.SetThresholdFunction(vtk.vtkThreshold.THRESHOLD_UPPER)
        tets = vtk.vtkDataSetTriangleFilter()
        tets.SetInputConnection(threshold.GetOutputPort())
        tets.Update()
        return tets.GetOutput()
    if name.endswith(".vtu"):
        r = vtk.vtkXMLUnstructuredGridReader()
    else:
        r = vtk.vtkUnstructuredGridReader()
        r.ReadAllScalarsOn()
        r.ReadAllVectorsOn()
        r.ReadAllTensorsOn()
        r.ReadAllFieldsOn()
    r.SetFileName(path)
    r.Update()
    return r.GetOutput()


def procedural(shape, **kw):
    src = rqv.vtkRayQueryMeshSource()
    src.SetShape(shape)
    for key, value in kw.items():
        getattr(src, "Set" + key)(value)
    src.Update()
    return src.GetOutput()


def add_point_field(grid, name="generated"):
    """A smooth field over the grid's bounds, for meshes that carry none."""
    pts = vtk_to_numpy(grid.GetPoints().GetData()).astype(float)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    u = (pts - lo) / np.where(hi > lo, hi - lo, 1)
    values = np.sin(3 * u[:, 0]) + np.cos(2 * u[:, 1]) * u[:, 2] + 0.5 * u[:, 0] * u[:, 1]
    arr = numpy_to_vtk(values.astype(np.float64), deep=1)
    arr.SetName(name)
    grid.GetPointData().AddArray(arr)
    return name


def _random_pcoords(cell_type, rng, margin):
    """Parametric coordinates strictly inside VTK's domain of the type, `margin` from its boundary."""
    while True:
        r, s, t = rng.uniform(margin, 1 - margin, 3)
        if cell_type == vtk.VTK_TETRA and r + s + t > 1 - margin:
            continue
        if cell_type == vtk.VTK_WEDGE and r + s > 1 - margin:
            continue
        return (r, s, t)


def points_in_cells(grid, count, margin, seed):
    """(points Nx3, cells N): random cells, random parametric points inside them (VTK's EvaluateLocation).
    Cells that are degenerate (no positive volume) are not used."""
    rng = np.random.default_rng(seed)
    n = grid.GetNumberOfCells()
    points, cells = [], []
    while len(points) < count:
        c = int(rng.integers(n))
        cell = grid.GetCell(c)
        if cell.GetCellDimension() != 3:
            continue
        ctype = cell.GetCellType()
        if ctype not in (vtk.VTK_TETRA, vtk.VTK_PYRAMID, vtk.VTK_WEDGE, vtk.VTK_HEXAHEDRON, vtk.VTK_VOXEL):
            continue
        if ctype == vtk.VTK_VOXEL:
            ctype = vtk.VTK_HEXAHEDRON
        pc = _random_pcoords(ctype, rng, margin)
        x = [0.0, 0.0, 0.0]
        w = [0.0] * cell.GetNumberOfPoints()
        sub = vtk.reference(0)
        cell.EvaluateLocation(sub, pc, x, w)
        points.append(x)
        cells.append(c)
    return np.array(points), np.array(cells)


def to_vtk_points(xyz):
    pts = vtk.vtkPoints()
    pts.SetDataTypeToDouble()
    pts.SetData(numpy_to_vtk(np.ascontiguousarray(xyz, dtype=np.float64), deep=1))
    return pts


def locator(grid, method, array=None, association=vtk.vtkDataObject.FIELD_ASSOCIATION_POINTS, component=-1):
    loc = rqv.vtkRayQueryLocator()
    loc.SetDataSet(grid)
    loc.SetMethod(method)
    if array:
        loc.SetScalarArrayName(array)
    loc.SetScalarAssociation(association)
    loc.SetScalarComponent(component)
    return loc


def find_cells(loc, xyz):
    ids = vtk.vtkIdTypeArray()
    if not loc.FindCells(to_vtk_points(xyz), ids):
        raise RuntimeError(loc.GetLastError())
    return vtk_to_numpy(ids).copy()


def sample(loc, xyz):
    values = vtk.vtkFloatArray()
    if not loc.SampleScalars(to_vtk_points(xyz), values):
        raise RuntimeError(loc.GetLastError())
    return vtk_to_numpy(values).copy()


def probe(grid, xyz, array, component=-1, association="points"):
    """vtkProbeFilter with vtkStaticCellLocator: (values, valid mask) at the points."""
    poly = vtk.vtkPolyData()
    poly.SetPoints(to_vtk_points(xyz))
    # vtkProbeFilter rounds interpolated integer arrays to integers; compare against a double copy.
    source = vtk.vtkUnstructuredGrid()
    source.ShallowCopy(grid)
    original = grid.GetPointData().GetArray(array)
    if original is not None and original.GetDataType() not in (vtk.VTK_FLOAT, vtk.VTK_DOUBLE):
        copy = vtk.vtkDoubleArray()
        copy.DeepCopy(original)
        copy.SetName(array)
        source.GetPointData().RemoveArray(array)
        source.GetPointData().AddArray(copy)
    f = vtk.vtkProbeFilter()
    f.SetInputData(poly)
    f.SetSourceData(source)
    f.SetCellLocatorPrototype(vtk.vtkStaticCellLocator())
    f.Update()
    out = f.GetOutput().GetPointData()
    mask = vtk_to_numpy(out.GetArray("vtkValidPointMask")).astype(bool)
    values = vtk_to_numpy(out.GetArray(array)).astype(float)
    if values.ndim > 1:
        values = values[:, component] if component >= 0 else np.linalg.norm(values, axis=1)
    return values, mask


def relative_error(a, b):
    return np.abs(a - b) / np.maximum(1.0, np.abs(b))
