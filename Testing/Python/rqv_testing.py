"""Helpers shared by the Python (VTK) tests: the real datasets, query points with known cells, and
vtkProbeFilter as the numerical reference."""
import math
import os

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
        raise FileNotFoundError(path)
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
    if name.endswith(".zip"):  # UNISIM-II-D.zip: one .vtu, read from a scratch copy
        import tempfile
        import zipfile
        with zipfile.ZipFile(path) as archive, tempfile.TemporaryDirectory(prefix="rqv-zip-") as tmp:
            member = next(m for m in archive.namelist() if m.endswith(".vtu"))
            r = vtk.vtkXMLUnstructuredGridReader()
            r.SetFileName(archive.extract(member, tmp))
            r.Update()
            return r.GetOutput()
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


def voxel_grid(dimensions, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0)):
    """An image's voxels as a vtkUnstructuredGrid (vtkAppendFilter: VTK_VOXEL cells, in the image's order)."""
    image = vtk.vtkImageData()
    image.SetDimensions(*dimensions)
    image.SetSpacing(*spacing)
    image.SetOrigin(*origin)
    append = vtk.vtkAppendFilter()
    append.SetInputData(image)
    append.Update()
    grid = vtk.vtkUnstructuredGrid()
    grid.ShallowCopy(append.GetOutput())
    return grid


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
    if original is not None and original.GetNumberOfComponents() > 1 and component < 0:
        # The kernels interpolate each point's magnitude (as VTK's volume mappers colour by it), not the
        # magnitude of the interpolated vector: probe the per-point magnitudes.
        magnitude = numpy_to_vtk(np.linalg.norm(vtk_to_numpy(original).astype(float), axis=1), deep=1)
        magnitude.SetName(array)
        source.GetPointData().RemoveArray(array)
        source.GetPointData().AddArray(magnitude)
    elif original is not None and original.GetDataType() not in (vtk.VTK_FLOAT, vtk.VTK_DOUBLE):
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


APPROXIMATE_METHODS = ("rep-faces", "shared-faces")  # two triangles per non-planar quad (paper §6)
_QUAD_FACES = {
    vtk.VTK_HEXAHEDRON: [[0, 4, 7, 3], [1, 2, 6, 5], [0, 1, 5, 4], [3, 7, 6, 2], [0, 3, 2, 1], [4, 5, 6, 7]],
    vtk.VTK_WEDGE: [[0, 3, 4, 1], [1, 4, 5, 2], [2, 5, 3, 0]],
    vtk.VTK_PYRAMID: [[0, 3, 2, 1]],
}
PLANAR_TOLERANCE = 1e-6  # the kernels' kPlanarTolerance


def non_planar_quads(grid):
    """Corner coordinates (Q x 4 x 3) of the grid's quads that the kernels treat as non-planar."""
    pts = vtk_to_numpy(grid.GetPoints().GetData()).astype(np.float64)
    seen, quads = set(), []
    for c in range(grid.GetNumberOfCells()):
        faces = _QUAD_FACES.get(grid.GetCellType(c))
        if not faces:
            continue
        ids = grid.GetCell(c).GetPointIds()
        for f in faces:
            q = [ids.GetId(k) for k in f]
            key = tuple(sorted(q))
            if key in seen:
                continue
            seen.add(key)
            quads.append(q)
    if not quads:
        return np.zeros((0, 4, 3))
    corners = pts[np.array(quads)]
    d1 = corners[:, 2] - corners[:, 0]
    d2 = corners[:, 3] - corners[:, 1]
    n = np.cross(d1, d2)
    nn = np.linalg.norm(n, axis=1)
    mean = 0.5 * (np.linalg.norm(d1, axis=1) + np.linalg.norm(d2, axis=1))
    with np.errstate(divide="ignore", invalid="ignore"):
        warp = np.abs(np.einsum("ij,ij->i", corners[:, 1] - corners[:, 0], n)) / nn / mean
    return corners[np.nan_to_num(warp) > PLANAR_TOLERANCE]


def in_bounding_tetrahedra(grid, xyz, grow=1e-4):
    """Whether each point lies in the convex hull of a non-planar quad (grown by `grow` of its size): where
    rep-faces and shared-faces may err by design."""
    quads = non_planar_quads(grid)
    inside = np.zeros(len(xyz), dtype=bool)
    for q in quads:
        lo, hi = q.min(axis=0), q.max(axis=0)
        slack = grow * (hi - lo).max()
        near = np.all((xyz >= lo - slack) & (xyz <= hi + slack), axis=1)
        if not near.any():
            continue
        p = xyz[near]

        def orient(a, b, c, x):
            return np.einsum("ij,ij->i", a - x, np.cross(b - x, c - x))

        whole = orient(q[1][None], q[2][None], q[3][None], q[0][None])[0]
        sign = 1.0 if whole >= 0 else -1.0
        parts = [orient(q[1][None], q[2][None], q[3][None], p), -orient(q[0][None], q[2][None], q[3][None], p),
                 orient(q[0][None], q[1][None], q[3][None], p), -orient(q[0][None], q[1][None], q[2][None], p)]
        tolerance = slack * (hi - lo).max() ** 2
        ok = np.all([sign * part >= -tolerance for part in parts], axis=0)
        idx = np.nonzero(near)[0]
        inside[idx[ok]] = True
    return inside


def _margin(cell_type, pc):
    r, s, u = pc
    if cell_type == vtk.VTK_TETRA:
        return min(r, s, u, 1 - r - s - u)
    if cell_type == vtk.VTK_WEDGE:
        return min(r, s, 1 - r - s, u, 1 - u)
    return min(r, 1 - r, s, 1 - s, u, 1 - u)


def cell_contains(grid, cells, xyz, tolerance=1e-4):
    """Whether each point lies in the given cell (VTK's EvaluatePosition, parametric margin >= -tolerance):
    in meshes whose cells overlap (a crushed can), any cell that holds the point is a right answer."""
    result = np.zeros(len(cells), dtype=bool)
    for i, c in enumerate(cells):
        if c < 0:
            continue
        cell = grid.GetCell(int(c))
        pc = [0.0, 0.0, 0.0]
        closest = [0.0, 0.0, 0.0]
        w = [0.0] * cell.GetNumberOfPoints()
        status = cell.EvaluatePosition(xyz[i], closest, vtk.reference(0), pc, vtk.reference(0.0), w)
        ctype = vtk.VTK_HEXAHEDRON if cell.GetCellType() == vtk.VTK_VOXEL else cell.GetCellType()
        result[i] = status >= 0 and _margin(ctype, pc) >= -tolerance
    return result


_HEX_CORNER_EDGES = [(1, 3, 4), (2, 0, 5), (3, 1, 6), (0, 2, 7), (7, 5, 0), (4, 6, 1), (5, 7, 2), (6, 4, 3)]


def _hex_folds(grid, cells):
    """Whether each hex's corner Jacobians change sign or vanish: a hex ordered inside out (all negative, as
    every cell of a corner-point grid written left-handed) is a valid cell, only inverted."""
    pts = vtk_to_numpy(grid.GetPoints().GetData()).astype(float)
    folds = np.zeros(len(cells), dtype=bool)
    for i, c in enumerate(cells):
        ids = grid.GetCell(int(c)).GetPointIds()
        p = pts[[ids.GetId(k) for k in range(8)]]
        dets = [np.dot(p[a] - p[k], np.cross(p[b] - p[k], p[d] - p[k])) for k, (a, b, d) in enumerate(_HEX_CORNER_EDGES)]
        folds[i] = not (min(dets) > 0 or max(dets) < 0)
    return folds


def tangled_neighbourhood(grid, threshold=0.0):
    """Cells whose Jacobian (vtkMeshQuality) is at most `threshold` somewhere (tangled or inverted corners;
    for hexes, corners whose Jacobians differ in sign or vanish), and every cell sharing a point with one, as a
    boolean per cell; plus the bounding boxes of them. Faces of tangled cells fold through each other: the
    face methods cannot be exact there (STABILITY.md)."""
    q = vtk.vtkMeshQuality()
    q.SetInputData(grid)
    q.SetHexQualityMeasureToJacobian()
    q.SetTetQualityMeasureToJacobian()
    q.SetPyramidQualityMeasureToJacobian()
    q.SetWedgeQualityMeasureToJacobian()
    q.Update()
    jac = vtk_to_numpy(q.GetOutput().GetCellData().GetArray("Quality"))
    suspects = np.nonzero(jac <= threshold)[0]
    hexes = np.array([grid.GetCellType(int(c)) == vtk.VTK_HEXAHEDRON for c in suspects], dtype=bool)
    if threshold <= 0.0 and hexes.any():
        keep = np.ones(len(suspects), dtype=bool)
        keep[hexes] = _hex_folds(grid, suspects[hexes])
        suspects = suspects[keep]
    bad_points = set()
    for c in suspects:
        ids = grid.GetCell(int(c)).GetPointIds()
        bad_points.update(ids.GetId(k) for k in range(ids.GetNumberOfIds()))
    near = np.zeros(grid.GetNumberOfCells(), dtype=bool)
    boxes = []
    for c in range(grid.GetNumberOfCells()):
        ids = grid.GetCell(c).GetPointIds()
        if any(ids.GetId(k) in bad_points for k in range(ids.GetNumberOfIds())):
            near[c] = True
            boxes.append(np.array(grid.GetCell(c).GetBounds()).reshape(3, 2))
    return near, boxes


def in_boxes(xyz, boxes):
    inside = np.zeros(len(xyz), dtype=bool)
    for b in boxes:
        inside |= np.all((xyz >= b[:, 0]) & (xyz <= b[:, 1]), axis=1)
    return inside
