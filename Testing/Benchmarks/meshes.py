"""The benchmark datasets: VTK's real meshes (../shared/data/vtk-data) and large meshes generated with gmsh at
benchmark time (never committed), as vtkUnstructuredGrid, plus the exchange file rqv-bench-kernels reads.

gmsh comes from PyPI, installed on first use into <build>/bench-deps (`pip install --prefix`, since Debian's pip
is externally managed and `--target` drops the wheel's libgmsh.so). Generated meshes are cached in
<build>/bench-cache by generator, size and version, so a second run does not mesh again.

Node orderings (gmsh 4 reference elements against VTK's):
  tetrahedron (gmsh 4) and hexahedron (5): the same order and orientation as VTK_TETRA / VTK_HEXAHEDRON;
  pyramid (7): base 0-3 counter-clockwise seen from the apex 4 in both;
  prism (6): gmsh winds the triangle 0,1,2 counter-clockwise seen from 3,4,5, VTK_WEDGE clockwise: swap 1<->2
  and 4<->5. check_orientation() measures it (vtkMeshQuality Jacobians) on every generated mesh.
"""
import glob
import math
import os
import struct
import subprocess
import sys
import time

import numpy as np
import vtk
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(SOURCE, "Testing", "Python"))
import rqv_testing  # noqa: E402  (the real datasets' readers)

GENERATOR_VERSION = 3  # bump when a generator changes: the cache key includes it
GMSH_TO_VTK = {4: (vtk.VTK_TETRA, [0, 1, 2, 3]), 5: (vtk.VTK_HEXAHEDRON, list(range(8))),
               6: (vtk.VTK_WEDGE, [0, 2, 1, 3, 5, 4]), 7: (vtk.VTK_PYRAMID, [0, 1, 2, 3, 4])}

# Real datasets: (file, scalar array, association "points"/"cells"/None, note). Meshes the kernels refuse
# (polyhedra, pentagonal prisms) and the inverted corner-point grid (the stability suite's) are left out.
REAL = [
    ("ironProt.vtk", "scalars", "points", "VTK's TestProjectedTetrahedra scene: 68^3 image above 80, tetrahedralised"),
    ("kiefer_quadratic_tets.vtu", None, None, "quadratic tets, used by their corners"),
    ("disk_out_ref.ex2", "Temp", "points", "hexes, 14 % with non-planar faces"),
    ("hexa.vtk", None, "points", "VTK's TestProjectedHexahedra input"),
    ("AngularSector.vtk", "PointId", "points", "hexes + pyramids"),
    ("post.vtk", "Pressure", "points", "tets"),
    ("can.vtk", "DISPL", "points", "crushed can: every hex non-planar, cells overlap"),
    ("mesh_fs8.exo", None, None, "wedges"),
    ("notch_stress_fixed.vtk", "stress", "points", "hexes + 4 wedges"),
]


def build_dir():
    return os.environ.get("RQV_BUILD_DIR", os.path.join(SOURCE, "build"))


def cache_dir():
    d = os.environ.get("RQV_BENCH_CACHE", os.path.join(build_dir(), "bench-cache"))
    os.makedirs(d, exist_ok=True)
    return d


# ---------------------------------------------------------------- conversion

def field(xyz):
    """The benchmarks' smooth field on the grid's normalised bounds (the demo's three blobs and ripple)."""
    lo, hi = xyz.min(axis=0), xyz.max(axis=0)
    u = (xyz - lo) / np.where(hi > lo, hi - lo, 1)
    x, y, z = u[:, 0], u[:, 1], u[:, 2]

    def blob(cx, cy, cz, s):
        return np.exp(-((x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2) / (2 * s * s))

    return (0.35 * blob(0.3, 0.35, 0.4, 0.18) + 0.3 * blob(0.7, 0.65, 0.6, 0.15) + 0.2 * blob(0.5, 0.5, 0.85, 0.1)
            + 0.15 * (0.5 + 0.5 * np.sin(2 * np.pi * (x + 0.5 * y + 0.25 * z))))


def make_grid(points, cell_types, offsets, connectivity, name="field"):
    """A vtkUnstructuredGrid from numpy arrays (offsets has cells + 1 entries), with the smooth point field."""
    grid = vtk.vtkUnstructuredGrid()
    pts = vtk.vtkPoints()
    pts.SetDataTypeToDouble()
    pts.SetData(numpy_to_vtk(np.ascontiguousarray(points, dtype=np.float64), deep=1))
    grid.SetPoints(pts)
    cells = vtk.vtkCellArray()
    cells.SetData(numpy_to_vtk(np.ascontiguousarray(offsets, dtype=np.int64), deep=1, array_type=vtk.VTK_ID_TYPE),
                  numpy_to_vtk(np.ascontiguousarray(connectivity, dtype=np.int64), deep=1,
                               array_type=vtk.VTK_ID_TYPE))
    types = numpy_to_vtk(np.ascontiguousarray(cell_types, dtype=np.uint8), deep=1,
                         array_type=vtk.VTK_UNSIGNED_CHAR)
    grid.SetCells(types, cells)
    arr = numpy_to_vtk(field(points).astype(np.float64), deep=1)
    arr.SetName(name)
    grid.GetPointData().AddArray(arr)
    grid.GetPointData().SetActiveScalars(name)
    return grid


_LINEAR = {vtk.VTK_TETRA: 4, vtk.VTK_PYRAMID: 5, vtk.VTK_WEDGE: 6, vtk.VTK_HEXAHEDRON: 8, vtk.VTK_VOXEL: 8,
           vtk.VTK_QUADRATIC_TETRA: 4, vtk.VTK_QUADRATIC_PYRAMID: 5, vtk.VTK_QUADRATIC_WEDGE: 6,
           vtk.VTK_QUADRATIC_HEXAHEDRON: 8, vtk.VTK_TRIQUADRATIC_HEXAHEDRON: 8,
           vtk.VTK_BIQUADRATIC_QUADRATIC_HEXAHEDRON: 8, vtk.VTK_QUADRATIC_LINEAR_WEDGE: 6,
           vtk.VTK_BIQUADRATIC_QUADRATIC_WEDGE: 6}


def linear_cells(grid):
    """(types, offsets, connectivity) of the grid's 3D cells as the kernels take them: linear corners in VTK
    order, voxels reordered into hexahedra, other cells dropped."""
    types = vtk_to_numpy(grid.GetCellTypesArray()).astype(np.int64)
    off = vtk_to_numpy(grid.GetCells().GetOffsetsArray()).astype(np.int64)
    conn = vtk_to_numpy(grid.GetCells().GetConnectivityArray()).astype(np.int64)
    present = np.unique(types)
    mask = np.isin(types, [t for t in present if int(t) in _LINEAR])
    counts = np.array([_LINEAR.get(int(t), 0) for t in types])[mask]
    starts = off[:-1][mask]
    idx = np.repeat(starts, counts) + (np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts))
    new_conn = conn[idx]
    new_off = np.concatenate([[0], np.cumsum(counts)])
    out_types = types[mask].copy()
    vox = np.nonzero(out_types == vtk.VTK_VOXEL)[0]
    if len(vox):
        base = new_off[vox][:, None] + np.array([0, 1, 3, 2, 4, 5, 7, 6])[None, :]
        new_conn[new_off[vox][:, None] + np.arange(8)[None, :]] = new_conn[base].copy()
        out_types[vox] = vtk.VTK_HEXAHEDRON
    linear = {4: vtk.VTK_TETRA, 5: vtk.VTK_PYRAMID, 6: vtk.VTK_WEDGE, 8: vtk.VTK_HEXAHEDRON}
    out_types = np.array([linear[c] for c in counts], dtype=np.uint8) if len(counts) else out_types
    return out_types, new_off, new_conn


def scalars_of(grid, array, association):
    """(float32 values, association code 1 points / 2 cells) of the named array (magnitude of a vector)."""
    data = grid.GetPointData() if association == "points" else grid.GetCellData()
    arr = data.GetArray(array) if array else data.GetScalars()
    if arr is None:
        return None, 0
    v = vtk_to_numpy(arr).astype(np.float64)
    if v.ndim > 1:
        v = np.linalg.norm(v, axis=1)
    return v.astype(np.float32), 1 if association == "points" else 2


def write_rqvmesh(path, grid, array=None, association="points"):
    """The RQVMESH1 file rqv-bench-kernels --mesh-file reads (format in rqv-bench-kernels.cpp)."""
    _, off, conn = linear_cells(grid)
    pts = vtk_to_numpy(grid.GetPoints().GetData()).astype(np.float64)
    values, code = scalars_of(grid, array, association) if association else (None, 0)
    if values is not None and code == 2 and len(values) != len(off) - 1:
        values, code = None, 0  # cell data of dropped 2D cells: let the tool make a field
    with open(path + ".tmp", "wb") as f:
        f.write(b"RQVMESH1")
        f.write(struct.pack("<4Q", len(pts), len(off) - 1, len(conn), code))
        f.write(np.ascontiguousarray(pts).tobytes())
        f.write(off.astype("<i8").tobytes())
        f.write(conn.astype("<i8").tobytes())
        if values is not None:
            f.write(values.astype("<f4").tobytes())
    os.replace(path + ".tmp", path)
    return path


def tetrahedralise(grid):
    """VTK's own tetrahedralisation (vtkDataSetTriangleFilter), for the peer mappers that take tets only."""
    if set(np.unique(vtk_to_numpy(grid.GetCellTypesArray()))) <= {vtk.VTK_TETRA}:
        return grid
    f = vtk.vtkDataSetTriangleFilter()
    f.SetInputData(grid)
    f.TetrahedraOnlyOn()
    f.Update()
    out = vtk.vtkUnstructuredGrid()
    out.ShallowCopy(f.GetOutput())
    return out


def check_orientation(grid):
    """Cells whose corner 0 is inverted for VTK's ordering: 0 for a correctly ordered mesh. (vtkMeshQuality's
    verdict Jacobians use the opposite wedge winding, so the sign is taken here: tetra det(p1-p0, p2-p0,
    p3-p0) > 0; wedge < 0, its 0,1,2 clockwise seen from 3,4,5; pyramid and hexahedron det(p1-p0, p3-p0,
    p4-p0) > 0.)"""
    types, off, conn = linear_cells(grid)
    pts = vtk_to_numpy(grid.GetPoints().GetData()).astype(np.float64)
    bad = 0
    for t, (a, b, c), sign in ((vtk.VTK_TETRA, (1, 2, 3), 1), (vtk.VTK_WEDGE, (1, 2, 3), -1),
                               (vtk.VTK_PYRAMID, (1, 3, 4), 1), (vtk.VTK_HEXAHEDRON, (1, 3, 4), 1)):
        sel = off[:-1][types == t]
        if not len(sel):
            continue
        p0 = pts[conn[sel]]
        det = np.einsum("ij,ij->i", pts[conn[sel + a]] - p0,
                        np.cross(pts[conn[sel + b]] - p0, pts[conn[sel + c]] - p0))
        bad += int(np.count_nonzero(sign * det <= 0))
    return bad


def cell_type_counts(grid):
    t = vtk_to_numpy(grid.GetCellTypesArray())
    names = {vtk.VTK_TETRA: "tet", vtk.VTK_PYRAMID: "pyr", vtk.VTK_WEDGE: "wedge", vtk.VTK_HEXAHEDRON: "hex",
             vtk.VTK_VOXEL: "hex", vtk.VTK_QUADRATIC_TETRA: "quadratic tet", vtk.VTK_QUADRATIC_HEXAHEDRON: "quadratic hex",
             vtk.VTK_QUADRATIC_WEDGE: "quadratic wedge", vtk.VTK_QUADRATIC_PYRAMID: "quadratic pyr"}
    out = {}
    for k, n in zip(*np.unique(t, return_counts=True)):
        out[names.get(int(k), "other")] = out.get(names.get(int(k), "other"), 0) + int(n)
    return out


# ---------------------------------------------------------------- real datasets

def load_real(name):
    grid = rqv_testing.load(name)
    entry = next(e for e in REAL if e[0] == name)
    array, assoc = entry[1], entry[2]
    if assoc is None or (array and grid.GetPointData().GetArray(array) is None and assoc == "points"):
        array = rqv_testing.add_point_field(grid, "field")
        assoc = "points"
    elif array is None:
        if grid.GetPointData().GetScalars() is None:
            array = rqv_testing.add_point_field(grid, "field")
        else:
            array = grid.GetPointData().GetScalars().GetName() or "scalars"
            grid.GetPointData().GetScalars().SetName(array)
    return grid, array, assoc


# ---------------------------------------------------------------- gmsh

def import_gmsh():
    """gmsh from PyPI in <build>/bench-deps, installed on first use."""
    prefix = os.path.join(build_dir(), "bench-deps")

    def search():
        for p in glob.glob(os.path.join(prefix, "**", "gmsh.py"), recursive=True):
            if os.path.dirname(p) not in sys.path:
                sys.path.insert(0, os.path.dirname(p))
            return True
        return False

    if not search():
        print("bench: installing gmsh from PyPI into", prefix, file=sys.stderr)
        subprocess.check_call([sys.executable, "-m", "pip", "install", "-q", "--disable-pip-version-check",
                               "--prefix", prefix, "gmsh"])
        search()
    import gmsh
    return gmsh


def _gmsh_volume_grid(gmsh):
    """The current gmsh model's 3D elements as numpy (points, types, offsets, connectivity) in VTK order."""
    tags, coords, _ = gmsh.model.mesh.getNodes()
    order = np.argsort(tags)
    tags = tags[order]
    xyz = coords.reshape(-1, 3)[order]
    lookup = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    lookup[tags.astype(np.int64)] = np.arange(len(tags))
    types, conns = [], []
    etypes, _, enodes = gmsh.model.mesh.getElements(3)
    for et, nodes in zip(etypes, enodes):
        if et not in GMSH_TO_VTK:
            raise RuntimeError("gmsh element type %d is not a linear 3D cell" % et)
        vt, perm = GMSH_TO_VTK[et]
        c = lookup[nodes.astype(np.int64)].reshape(-1, len(perm))[:, perm]
        types.append(np.full(len(c), vt, dtype=np.uint8))
        conns.append(c)
    return xyz, types, conns


def _assemble(xyz, types, conns):
    """Drop unused nodes; cells ordered as given (gmsh's order: no spatial sort here, the kernels sort)."""
    sizes = np.concatenate([np.full(len(c), c.shape[1]) for c in conns])
    conn = np.concatenate([c.ravel() for c in conns])
    used = np.zeros(len(xyz), dtype=bool)
    used[conn] = True
    remap = np.cumsum(used) - 1
    off = np.concatenate([[0], np.cumsum(sizes)])
    return make_grid(xyz[used], np.concatenate(types), off, remap[conn])


def _gmsh_session(gmsh, threads=2):
    gmsh.initialize(["gmsh", "-v", "1"])  # -v 1: errors only, while initialising too
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("General.NumThreads", threads)
    gmsh.option.setNumber("Mesh.MaxNumThreads3D", threads)


def gen_tet_part(target):
    """A CAD part (a bracket: plate with holes, a boss, a rib) meshed with tetrahedra (HXT), dense like Jets."""
    gmsh = import_gmsh()

    def mesh_at(h):
        _gmsh_session(gmsh)
        occ = gmsh.model.occ
        plate = occ.addBox(0, 0, 0, 4, 2, 0.5)
        boss = occ.addCylinder(1, 1, 0.5, 0, 0, 1.0, 0.6)
        rib = occ.addBox(2, 0.8, 0.5, 1.6, 0.4, 0.7)
        body = occ.fuse([(3, plate)], [(3, boss), (3, rib)])[0]
        holes = [occ.addCylinder(1, 1, -0.1, 0, 0, 2, 0.3)] + [
            occ.addCylinder(x, y, -0.1, 0, 0, 1, 0.15) for x, y in ((3.5, 0.4), (3.5, 1.6), (0.4, 0.4), (0.4, 1.6))]
        occ.cut(body, [(3, t) for t in holes])
        occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMin", h)
        gmsh.option.setNumber("Mesh.MeshSizeMax", h)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.option.setNumber("Mesh.Algorithm3D", 10)  # HXT: parallel Delaunay
        gmsh.option.setNumber("Mesh.Optimize", 0)
        gmsh.model.mesh.generate(3)
        out = _gmsh_volume_grid(gmsh)
        gmsh.finalize()
        return out

    h0 = 0.08
    n0 = sum(len(c) for c in mesh_at(h0)[2])
    h = h0 * (n0 / target) ** (1 / 3)
    return _assemble(*mesh_at(h))


def gen_wedge_ocean(target, layers=20):
    """An ocean model like Agulhas: a coastline-shaped domain triangulated by gmsh, extruded into `layers`
    terrain-following wedge layers of uneven depth; the columns lean along the bathymetry's slope, so the
    side quads are non-planar."""
    gmsh = import_gmsh()
    tris_wanted = max(8, target // layers)

    def tri_at(h):
        _gmsh_session(gmsh)
        occ = gmsh.model.occ
        k = np.arange(48)
        a = 2 * np.pi * k / len(k)
        r = 1 + 0.18 * np.sin(3 * a) + 0.08 * np.cos(7 * a + 1)
        pts = [occ.addPoint(2 * r[i] * np.cos(a[i]), r[i] * np.sin(a[i]), 0) for i in range(len(k))]
        curve = occ.addBSpline(pts + [pts[0]])
        loop = occ.addCurveLoop([curve])
        surf = occ.addPlaneSurface([loop])
        island = occ.addDisk(0.7, 0.1, 0, 0.25, 0.15)
        occ.cut([(2, surf)], [(2, island)])
        occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMin", h)
        gmsh.option.setNumber("Mesh.MeshSizeMax", h)
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        et, _, en = gmsh.model.mesh.getElements(2)
        tri = np.concatenate([n for t, n in zip(et, en) if t == 2]).astype(np.int64).reshape(-1, 3)
        gmsh.finalize()
        lookup = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
        lookup[tags.astype(np.int64)] = np.arange(len(tags))
        return coords.reshape(-1, 3)[:, :2], lookup[tri]

    h0 = 0.05
    xy, tri = tri_at(h0)
    xy, tri = tri_at(h0 * math.sqrt(len(tri) / tris_wanted))
    used = np.unique(tri)
    remap = np.full(len(xy), -1)
    remap[used] = np.arange(len(used))
    xy, tri = xy[used], remap[tri]
    # counter-clockwise seen from +z
    d = np.cross(xy[tri[:, 1]] - xy[tri[:, 0]], xy[tri[:, 2]] - xy[tri[:, 0]])
    tri[d < 0] = tri[d < 0][:, [0, 2, 1]]
    x, y = xy[:, 0], xy[:, 1]
    depth = 0.3 + 0.2 * np.sin(2.1 * x) * np.cos(3.3 * y) + 0.1 * np.exp(-((x + 0.8) ** 2 + y ** 2) * 4)
    gx = 0.42 * np.cos(2.1 * x) * np.cos(3.3 * y) - 0.8 * (x + 0.8) * np.exp(-((x + 0.8) ** 2 + y ** 2) * 4)
    gy = -0.66 * np.sin(2.1 * x) * np.sin(3.3 * y) - 0.8 * y * np.exp(-((x + 0.8) ** 2 + y ** 2) * 4)
    rng = np.random.default_rng(3)
    sigma = np.linspace(0, 1, layers + 1) ** 1.6  # finer near the surface
    npnt = len(xy)
    levels = []
    for k, s in enumerate(sigma):
        jitter = 0 if k in (0, layers) else 0.3 * (sigma[k + 1] - sigma[k]) * rng.uniform(-1, 1, npnt)
        zk = -depth * (s + jitter)
        lean = 0.6 * zk  # columns lean along the slope with depth
        levels.append(np.stack([x + lean * gx, y + lean * gy, zk], axis=1))
    xyz = np.concatenate(levels)
    cells = []
    for k in range(layers):
        top, bot = tri + k * npnt, tri + (k + 1) * npnt
        # VTK_WEDGE: 0,1,2 clockwise seen from 3,4,5; bottom (deeper) triangle first
        cells.append(np.concatenate([bot[:, [0, 2, 1]], top[:, [0, 2, 1]]], axis=1))
    conn = np.concatenate(cells)
    off = np.arange(len(conn) + 1) * 6
    return make_grid(xyz, np.full(len(conn), vtk.VTK_WEDGE, dtype=np.uint8), off, conn.ravel())


def gen_warped_hex(target):
    """A structured hex block (gmsh transfinite + recombine) warped like a layered crust model (Japan): a
    subducting slab's bend, topography and a twist, so the quad faces are non-planar."""
    gmsh = import_gmsh()
    n = max(2, round((target / 2.0) ** (1 / 3)))
    nx, ny, nz = 2 * n, n, n
    _gmsh_session(gmsh)
    occ = gmsh.model.occ
    occ.addBox(0, 0, 0, 2, 1, 1)
    occ.synchronize()
    for dim, tag in gmsh.model.getEntities(1):
        lo = gmsh.model.getBoundingBox(dim, tag)
        dx, dy, dz = lo[3] - lo[0], lo[4] - lo[1], lo[5] - lo[2]
        cnt = nx if dx > max(dy, dz) else ny if dy > dz else nz
        gmsh.model.mesh.setTransfiniteCurve(tag, cnt + 1)
    for dim, tag in gmsh.model.getEntities(2):
        gmsh.model.mesh.setTransfiniteSurface(tag)
        gmsh.model.mesh.setRecombine(dim, tag)
    for dim, tag in gmsh.model.getEntities(3):
        gmsh.model.mesh.setTransfiniteVolume(tag)
        gmsh.model.mesh.setRecombine(dim, tag)
    gmsh.model.mesh.generate(3)
    xyz, types, conns = _gmsh_volume_grid(gmsh)
    gmsh.finalize()
    x, y, z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    bend = 0.25 * np.tanh(3 * (x - 1.0)) * (1 - z)  # slab: the lower layers dip across x = 1
    topo = 0.05 * np.sin(4 * x) * np.cos(5 * y) * z
    twist = 0.35 * (y - 0.5) * (x / 2)
    warped = np.stack([x + 0.04 * np.sin(3 * y + 2 * z), y + 0.05 * np.sin(2.5 * x) * z,
                       z + bend + topo + twist * (z - 0.5)], axis=1)
    return _assemble(warped, types, conns)


def gen_mixed(target):
    """A mixed mesh with pyramids: a structured hex block, a tet block beside it (gmsh puts pyramids on the
    quads they share) and a wedge layer extruded from the tet block's top."""
    gmsh = import_gmsh()

    def mesh_at(n):
        _gmsh_session(gmsh)
        occ = gmsh.model.occ
        a = occ.addBox(0, 0, 0, 1, 1, 1)
        b = occ.addBox(1, 0, 0, 1, 1, 1)
        occ.fragment([(3, a)], [(3, b)])
        occ.synchronize()
        top_b = [t for d, t in gmsh.model.getEntities(2)
                 if abs(gmsh.model.getBoundingBox(2, t)[2] - 1) < 1e-5 and abs(gmsh.model.getBoundingBox(2, t)[5] - 1) < 1e-5
                 and gmsh.model.getBoundingBox(2, t)[0] > 0.5]
        ext = occ.extrude([(2, top_b[0])], 0, 0, 0.3, numElements=[max(1, n // 3)], recombine=True)
        occ.synchronize()
        vols = gmsh.model.getEntities(3)
        box_a = [t for d, t in vols if gmsh.model.getBoundingBox(3, t)[3] < 1 + 1e-5][0]
        for d, t in gmsh.model.getBoundary([(3, box_a)], oriented=False, combined=False):
            gmsh.model.mesh.setTransfiniteSurface(t)
            gmsh.model.mesh.setRecombine(2, t)
        for d, t in gmsh.model.getBoundary([(3, box_a)], oriented=False, combined=False, recursive=True):
            if d == 1:
                gmsh.model.mesh.setTransfiniteCurve(t, n + 1)
        gmsh.model.mesh.setTransfiniteVolume(box_a)
        gmsh.model.mesh.setRecombine(3, box_a)
        gmsh.option.setNumber("Mesh.MeshSizeMin", 1.0 / n)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 1.0 / n)
        gmsh.option.setNumber("Mesh.Algorithm3D", 1)  # Delaunay: the one that puts pyramids on quads
        gmsh.model.mesh.generate(3)
        out = _gmsh_volume_grid(gmsh)
        gmsh.finalize()
        return out

    n0 = 12
    c0 = sum(len(c) for c in mesh_at(n0)[2])
    n = max(4, round(n0 * (target / c0) ** (1 / 3)))
    return _assemble(*mesh_at(n))


GENERATED = {
    "gmsh-tet-part": (gen_tet_part, "tetrahedral CAD part (HXT), dense like Jets"),
    "gmsh-wedge-ocean": (gen_wedge_ocean, "extruded triangulated layer, uneven leaning layers (non-planar side quads), like Agulhas"),
    "gmsh-warped-hex": (gen_warped_hex, "warped structured hex block, non-planar faces, like Japan"),
    "gmsh-mixed": (gen_mixed, "hexes / tets + pyramids at the interface / extruded wedges"),
}


def save_npz(path, grid):
    types, off, conn = linear_cells(grid)
    np.savez(path, points=vtk_to_numpy(grid.GetPoints().GetData()), types=types, offsets=off, connectivity=conn)


def load_npz(path):
    d = np.load(path)
    return make_grid(d["points"], d["types"], d["offsets"], d["connectivity"])


def generated(name, target):
    """A generated mesh (cached as .npz in the bench cache) and its generation seconds (0 when cached)."""
    path = os.path.join(cache_dir(), "%s-%d-v%d.npz" % (name, target, GENERATOR_VERSION))
    if os.path.exists(path):
        return load_npz(path), 0.0
    t0 = time.perf_counter()
    grid = GENERATED[name][0](target)
    seconds = time.perf_counter() - t0
    save_npz(path + ".tmp.npz", grid)
    os.replace(path + ".tmp.npz", path)
    return grid, seconds
