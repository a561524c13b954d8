"""vtkRayQueryProbeFilter against vtkProbeFilter (with vtkStaticCellLocator) for every method: the same
arrays (names, types, components) with the same values within 1e-5 relative where both picked the same
cell, the same valid-point masks away from the boundary, points on interior faces in a cell that holds
them, image-data input (a resampling grid), composite sources, vtkProbeFilter's settings, fallbacks.

How the peer's cell is known: the source gets a cell array "peerCell" (its cell ids), which vtkProbeFilter
copies from the cell it picked. vtkProbeFilter accepts a cell up to about 1e-3 outside it in parametric
terms, so next to a face it may pick the neighbour: values are compared where both picked the same cell
(most points), and where they did not, the peer's cell must hold the point within its tolerance."""
import unittest

import numpy as np
import vtk
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy

import rayqueryvolume as rqv
import rqv_testing as t

METHODS = ["reference", "host"] + t.implemented_methods()
HOST_METHODS = ("reference", "host")  # exact, on the host, no Vulkan (GetLastPath() "host")
DATASETS = ["disk_out_ref.ex2", "ironProt.vtk", "AngularSector.vtk", "mesh_fs8.exo", "notch_stress_fixed.vtk",
            "can.vtk", "hexa.vtk", "a_grid.vtk", "CylinderLinear.vtk", "post.vtk", "biplane_rms_pressure_bs.exo",
            "UNISIM-II-D.zip", "mixed"]
INTEGER_TYPES = (vtk.VTK_CHAR, vtk.VTK_SIGNED_CHAR, vtk.VTK_UNSIGNED_CHAR, vtk.VTK_SHORT, vtk.VTK_UNSIGNED_SHORT,
                 vtk.VTK_INT, vtk.VTK_UNSIGNED_INT, vtk.VTK_LONG, vtk.VTK_UNSIGNED_LONG, vtk.VTK_LONG_LONG,
                 vtk.VTK_UNSIGNED_LONG_LONG, vtk.VTK_ID_TYPE)
PEER_TOLERANCE = 2e-3  # vtkProbeFilter's cells take points up to 1e-3 (parametric) outside them


def load(name):
    if name == "mixed":
        return t.procedural("mixed", Resolution=8)
    grid = t.load(name)
    if name == "biplane_rms_pressure_bs.exo":
        grid = linear_cells(grid)  # its quadratic cells: test_higher_order_cells_fall_back
    if grid.GetPointData().GetNumberOfArrays() == 0 or name == "UNISIM-II-D.zip":
        t.add_point_field(grid)  # meshes without point arrays, and UNISIM-II-D (cell arrays only)
    return grid


def linear_cells(grid):
    """The grid's linear 3D cells alone."""
    extract = vtk.vtkExtractCellsByType()
    extract.SetInputData(grid)
    for cell_type in (vtk.VTK_TETRA, vtk.VTK_PYRAMID, vtk.VTK_WEDGE, vtk.VTK_HEXAHEDRON, vtk.VTK_VOXEL):
        extract.AddCellType(cell_type)
    extract.Update()
    return extract.GetOutput()


def with_peer_cells(grid):
    """A shallow copy with the cell array "peerCell" (cell ids) and a double copy "<name>@double" of every
    integer point array (to tell a rounding tie from an error)."""
    source = vtk.vtkUnstructuredGrid()
    source.ShallowCopy(grid)
    ids = numpy_to_vtk(np.arange(grid.GetNumberOfCells(), dtype=np.int64), deep=1, array_type=vtk.VTK_ID_TYPE)
    ids.SetName("peerCell")
    source.GetCellData().AddArray(ids)
    pd = source.GetPointData()
    for i in range(pd.GetNumberOfArrays()):
        a = pd.GetArray(i)
        if a is not None and a.GetDataType() in INTEGER_TYPES:
            copy = vtk.vtkDoubleArray()
            copy.DeepCopy(a)
            copy.SetName(a.GetName() + "@double")
            pd.AddArray(copy)
    return source


def poly_points(xyz):
    poly = vtk.vtkPolyData()
    poly.SetPoints(t.to_vtk_points(xyz))
    return poly


def our_probe(source, xyz, method):
    """A vtkRayQueryProbeFilter of the points xyz in `source` by `method`, not yet updated."""
    f = rqv.vtkRayQueryProbeFilter()
    f.SetInputData(poly_points(xyz))
    f.SetSourceData(source)
    f.SetMethod(method)
    return f


def peer_probe(source, data):
    f = vtk.vtkProbeFilter()
    f.SetInputData(data)
    f.SetSourceData(source)
    f.SetCellLocatorPrototype(vtk.vtkStaticCellLocator())
    f.Update()
    return f.GetOutput()


def arrays(output):
    pd = output.GetPointData()
    return {pd.GetArrayName(i): pd.GetArray(i) for i in range(pd.GetNumberOfArrays())}


def margins(grid, cells, xyz):
    """The parametric margin of each point in the given cell (negative outside; -inf without a cell)."""
    out = np.full(len(cells), -np.inf)
    for i, c in enumerate(cells):
        if c < 0:
            continue
        cell = grid.GetCell(int(c))
        pc, closest = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        w = [0.0] * cell.GetNumberOfPoints()
        if cell.EvaluatePosition(xyz[i], closest, vtk.reference(0), pc, vtk.reference(0.0), w) < 0:
            continue
        ctype = vtk.VTK_HEXAHEDRON if cell.GetCellType() == vtk.VTK_VOXEL else cell.GetCellType()
        out[i] = t._margin(ctype, pc)
    return out


def image_over(grid, n=16):
    """A resampling grid over the source's bounds (n^3 points)."""
    b = np.array(grid.GetBounds()).reshape(3, 2)
    image = vtk.vtkImageData()
    image.SetDimensions(n, n, n)
    image.SetOrigin(*b[:, 0])
    image.SetSpacing(*((b[:, 1] - b[:, 0]) / (n - 1)))
    return image


def image_points(image):
    nx, ny, nz = image.GetDimensions()
    o, s = np.array(image.GetOrigin()), np.array(image.GetSpacing())
    k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    return o + s * np.stack([i.ravel(), j.ravel(), k.ravel()], axis=1)


_FACES_OF = {vtk.VTK_TETRA: 4, vtk.VTK_PYRAMID: 5, vtk.VTK_WEDGE: 5, vtk.VTK_HEXAHEDRON: 6, vtk.VTK_VOXEL: 6}


def interior_face_points(grid, count, seed):
    """Points on faces shared by two 3D cells: (points, the two cells). Quads get points of their bilinear
    surface (the face both VTK cells share)."""
    rng = np.random.default_rng(seed)
    pts = vtk_to_numpy(grid.GetPoints().GetData()).astype(float)
    points, pairs = [], []
    neighbours = vtk.vtkIdList()
    tries = 0
    while len(points) < count and tries < 50 * count:
        tries += 1
        c = int(rng.integers(grid.GetNumberOfCells()))
        ctype = grid.GetCellType(c)
        if ctype not in _FACES_OF:
            continue
        face = grid.GetCell(c).GetFace(int(rng.integers(_FACES_OF[ctype])))
        ids = face.GetPointIds()
        grid.GetCellNeighbors(c, ids, neighbours)
        if neighbours.GetNumberOfIds() != 1 or grid.GetCell(neighbours.GetId(0)).GetCellDimension() != 3:
            continue
        corners = pts[[ids.GetId(k) for k in range(ids.GetNumberOfIds())]]
        if len(corners) == 3:
            a, b = rng.uniform(0.05, 0.9, 2)
            if a + b > 0.95:
                continue
            x = corners[0] + a * (corners[1] - corners[0]) + b * (corners[2] - corners[0])
        else:  # the quad of a pixel-ordered voxel face has its points in lattice order
            q = corners if face.GetCellType() == vtk.VTK_QUAD else corners[[0, 1, 3, 2]]
            u, v = rng.uniform(0.05, 0.95, 2)
            x = (1 - u) * (1 - v) * q[0] + u * (1 - v) * q[1] + u * v * q[2] + (1 - u) * v * q[3]
        points.append(x)
        pairs.append((c, neighbours.GetId(0)))
    return np.array(points), np.array(pairs)


def interior_vertex_and_edge_points(grid, count, seed):
    """`count` mesh vertices of 3D cells off the mesh's boundary, and `count` points on edges between two
    such vertices (a random cell's edge, 10 % to 90 % along it): (points, how many are vertices)."""
    rng = np.random.default_rng(seed)
    surface = vtk.vtkDataSetSurfaceFilter()
    surface.SetInputData(grid)
    surface.PassThroughPointIdsOn()
    surface.Update()
    interior = np.zeros(grid.GetNumberOfPoints(), bool)
    for c in range(grid.GetNumberOfCells()):
        if grid.GetCell(c).GetCellDimension() == 3:
            ids = grid.GetCell(c).GetPointIds()
            interior[[ids.GetId(k) for k in range(ids.GetNumberOfIds())]] = True
    interior[vtk_to_numpy(surface.GetOutput().GetPointData().GetArray("vtkOriginalPointIds"))] = False
    pts = vtk_to_numpy(grid.GetPoints().GetData()).astype(float)
    candidates = np.nonzero(interior)[0]
    vertices = pts[rng.choice(candidates, min(count, len(candidates)), replace=False)]
    edges = []
    tries = 0
    while len(edges) < count and tries < 50 * count:
        tries += 1
        cell = grid.GetCell(int(rng.integers(grid.GetNumberOfCells())))
        if cell.GetCellDimension() != 3 or cell.GetNumberOfEdges() == 0:
            continue
        ids = cell.GetEdge(int(rng.integers(cell.GetNumberOfEdges()))).GetPointIds()
        a, b = ids.GetId(0), ids.GetId(1)
        if interior[a] and interior[b] and np.any(pts[a] != pts[b]):
            edges.append(pts[a] + rng.uniform(0.1, 0.9) * (pts[b] - pts[a]))
    return np.concatenate([vertices, np.array(edges).reshape(-1, 3)]), len(vertices)


class ProbeFilter(unittest.TestCase):
    cache = {}

    @classmethod
    def prepared(cls, name):
        if name not in cls.cache:
            grid = load(name)
            source = with_peer_cells(grid)
            inside, expected = t.points_in_cells(grid, 1500, 1e-3, seed=11)
            b = np.array(grid.GetBounds()).reshape(3, 2)
            extent = b[:, 1] - b[:, 0]
            box = np.random.default_rng(12).uniform(b[:, 0] - 0.1 * extent, b[:, 1] + 0.1 * extent, (1500, 3))
            faces, pairs = interior_face_points(grid, 300, seed=13)
            shared, vertex_count = interior_vertex_and_edge_points(grid, 150, seed=14)
            tangled, tangled_boxes = t.tangled_neighbourhood(grid)
            ghosts = grid.GetCellData().GetArray("vtkGhostType")
            hidden = np.zeros(grid.GetNumberOfCells(), bool) if ghosts is None else \
                (vtk_to_numpy(ghosts) & (vtk.vtkDataSetAttributes.HIDDENCELL | vtk.vtkDataSetAttributes.DUPLICATECELL)) != 0
            cls.cache[name] = dict(grid=grid, source=source, inside=inside, expected=expected, box=box,
                                   faces=faces, pairs=pairs, shared=shared, vertex_count=vertex_count, tangled=tangled, hidden=hidden,
                                   tangled_boxes=tangled_boxes)
        return cls.cache[name]

    @staticmethod
    def common_points(grid, a, b):
        """How many points cells a and b share (all of a's when they are one cell; 0 without both)."""
        if a < 0 or b < 0:
            return 0
        ids = [set(grid.GetCell(int(c)).GetPointIds().GetId(k) for k in range(grid.GetCell(int(c)).GetNumberOfPoints()))
               for c in (a, b)]
        return len(ids[0] & ids[1])

    def compare(self, d, ours, peer, xyz, method, label, random_points=True):
        """Every array of the peer's output against ours; masks; returns how many points were compared."""
        grid = d["grid"]
        mine, theirs = arrays(ours), arrays(peer)
        self.assertEqual(sorted(set(mine) - {"vtkCellId"}), sorted(theirs), label)
        for name, a in theirs.items():
            self.assertEqual(mine[name].GetDataType(), a.GetDataType(), f"{label}: type of {name}")
            self.assertEqual(mine[name].GetNumberOfComponents(), a.GetNumberOfComponents(), name)
            self.assertEqual(mine[name].GetNumberOfTuples(), len(xyz), name)
        our_mask = vtk_to_numpy(mine["vtkValidPointMask"]).astype(bool)
        peer_mask = vtk_to_numpy(theirs["vtkValidPointMask"]).astype(bool)
        our_cell = vtk_to_numpy(mine["vtkCellId"]).copy()
        peer_cell = np.where(peer_mask, vtk_to_numpy(theirs["peerCell"]), -1)
        self.assertTrue(np.array_equal(our_cell >= 0, our_mask), label)
        # Cell arrays come from the cell that was found: ours carry our cell id.
        self.assertTrue(np.array_equal(vtk_to_numpy(mine["peerCell"])[our_mask], our_cell[our_mask]), label)
        self.assertTrue(np.all(vtk_to_numpy(mine["peerCell"])[~our_mask] == 0), "zeros outside")
        # Masks: equal, but within vtkProbeFilter's tolerance of the boundary.
        differ = our_mask != peer_mask
        if differ.any():
            near = np.maximum(margins(grid, our_cell[differ], xyz[differ]),
                              margins(grid, peer_cell[differ], xyz[differ]))
            far = near >= 1e-4
            missed = far & ~our_mask[differ]
            self.assertFalse(missed.any(), f"{label}: {missed.sum()} points missed")
            self.assertFalse((far & ~missed).any(), f"{label}: masks differ away from the boundary: "
                                                    f"{np.sum(far & ~missed)} points")
        if random_points:
            self.assertLess(differ.mean(), 0.01, label)
        # Where the peer picked another cell, its cell holds the point only loosely (or the cells overlap).
        other = our_mask & peer_mask & (our_cell != peer_cell)
        if other.any():
            self.assertTrue(np.all(margins(grid, peer_cell[other], xyz[other]) > -PEER_TOLERANCE), label)
            self.assertTrue(np.all(margins(grid, our_cell[other], xyz[other]) > -1e-4), label)
        same = our_mask & peer_mask & (our_cell == peer_cell)
        same &= ~t.in_boxes(xyz, d["tangled_boxes"])  # tangled cells: Newton's answer is not unique
        for name, a in theirs.items():
            if name.endswith("@double") or name == "vtkValidPointMask":
                continue
            ours_v = vtk_to_numpy(mine[name]).astype(float)
            peer_v = vtk_to_numpy(a).astype(float)
            self.assertTrue(np.all(ours_v[~our_mask] == 0), f"{label}: {name} not zero outside")
            ours_v, peer_v = ours_v[same], peer_v[same]
            if a.GetDataType() in INTEGER_TYPES and (name + "@double") in theirs:
                exact = vtk_to_numpy(theirs[name + "@double"]).astype(float)[same]
                tie = np.abs(np.abs(exact - np.floor(exact)) - 0.5) < 1e-5 * np.maximum(1, np.abs(exact))
                wrong = (ours_v != peer_v) & ~(tie & (np.abs(ours_v - peer_v) == 1))
                self.assertFalse(wrong.any(), f"{label}: integer array {name} differs at {wrong.sum()} points")
            else:
                err = t.relative_error(ours_v, peer_v)
                worst = err.max() if err.size else 0.0
                self.assertLess(worst, 1e-5, f"{label}: {name} worst relative error {worst:.3g}")
        return int(same.sum())

    def check(self, name):
        d = self.prepared(name)
        xyz = np.concatenate([d["inside"], d["box"]])
        n_inside = len(d["inside"])
        data = poly_points(xyz)
        peer = peer_probe(d["source"], data)
        image = image_over(d["grid"])
        image_xyz = image_points(image)
        peer_image = peer_probe(d["source"], image)
        ours = rqv.vtkRayQueryProbeFilter()
        ours.SetInputData(data)
        ours.SetSourceData(d["source"])
        ours.ComputeCellIdsOn()
        ours_image = rqv.vtkRayQueryProbeFilter()
        ours_image.SetInputData(image)
        ours_image.SetSourceData(d["source"])
        ours_image.ComputeCellIdsOn()
        faces = rqv.vtkRayQueryProbeFilter()
        faces.SetInputData(poly_points(d["faces"]))
        faces.SetSourceData(d["source"])
        faces.ComputeCellIdsOn()
        shared_data = poly_points(d["shared"])
        peer_shared = peer_probe(d["source"], shared_data)
        shared_entities = rqv.vtkRayQueryProbeFilter()
        shared_entities.SetInputData(shared_data)
        shared_entities.SetSourceData(d["source"])
        shared_entities.ComputeCellIdsOn()
        pd = d["grid"].GetPointData()
        point_arrays = [pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())
                        if pd.GetArray(i) is not None and pd.GetArray(i).GetDataType() in (vtk.VTK_FLOAT, vtk.VTK_DOUBLE)]
        for method in METHODS:
            with self.subTest(dataset=name, method=method):
                ours.SetMethod(method)
                ours.Update()
                self.assertEqual(ours.GetLastPath(), "host" if method in HOST_METHODS else "ray-query")
                out = ours.GetOutput()
                self.assertEqual(out.GetNumberOfPoints(), len(xyz))
                # Inside points: valid, in the cell they were made in (or one that holds them too).
                cells = vtk_to_numpy(out.GetPointData().GetArray("vtkCellId"))[:n_inside]
                # (A point made in a tangled cell may lie outside it: its parametric map is not invertible.)
                right = (cells == d["expected"]) | (margins(d["grid"], cells, d["inside"]) > -1e-4)
                # (vtkProbeFilter does not probe hidden cells: compare() holds those points to its mask.)
                wrong = ~right & ~d["tangled"][d["expected"]] & ~d["hidden"][d["expected"]]
                self.assertFalse((wrong & (cells >= 0)).any(), f"{np.sum(wrong & (cells >= 0))} inside points in a wrong cell")
                self.assertFalse(wrong.any(), f"{np.sum(wrong)} inside points missed")
                compared = self.compare(d, out, peer, xyz, method, f"{name} {method}")
                self.assertGreater(compared, 0.5 * n_inside, "too few points compared")

                # The image-data input: an image out, vtkProbeFilter's arrays and values.
                ours_image.SetMethod(method)
                ours_image.Update()
                out_image = ours_image.GetOutput()
                self.assertTrue(out_image.IsA("vtkImageData"))
                self.assertEqual(out_image.GetDimensions(), image.GetDimensions())
                self.compare(d, out_image, peer_image, image_xyz, method, f"{name} {method} image", random_points=False)

                # Points on interior faces: valid, in one of the face's two cells (or a cell holding them).
                faces.SetMethod(method)
                faces.Update()
                face_cells = vtk_to_numpy(faces.GetOutput().GetPointData().GetArray("vtkCellId"))
                mask = vtk_to_numpy(faces.GetOutput().GetPointData().GetArray("vtkValidPointMask"))
                one_of = (face_cells == d["pairs"][:, 0]) | (face_cells == d["pairs"][:, 1])
                one_of |= margins(d["grid"], face_cells, d["faces"]) > -1e-4
                bad = (mask == 1) & ~one_of
                self.assertFalse(bad.any(), f"{bad.sum()} of {len(mask)} face points in a wrong cell")
                missed = (mask != 1) & ~(d["hidden"][d["pairs"][:, 0]] & d["hidden"][d["pairs"][:, 1]])
                self.assertFalse(missed.any(), f"{missed.sum()} face points without a cell")

                # Mesh vertices and points on edges, off the boundary: any cell holding the point may answer
                # (its cell arrays are then that cell's: compare() checks), the point arrays are continuous
                # there and so vtkProbeFilter's whichever cell either picked, and the masks are its masks.
                shared_entities.SetMethod(method)
                shared_entities.Update()
                out_shared = shared_entities.GetOutput()
                self.compare(d, out_shared, peer_shared, d["shared"], method, f"{name} {method} shared", random_points=False)
                mine, theirs = arrays(out_shared), arrays(peer_shared)
                our_mask = vtk_to_numpy(mine["vtkValidPointMask"]).astype(bool)
                peer_mask = vtk_to_numpy(theirs["vtkValidPointMask"]).astype(bool)
                shared_cells = vtk_to_numpy(mine["vtkCellId"])
                if d["hidden"].any():
                    # On the boundary of a hidden cell, vtkProbeFilter's search may meet the hidden cell first
                    # and give up; ours answers the visible cell that holds the point too.
                    ours_only = our_mask & ~peer_mask
                    self.assertTrue(np.all(margins(d["grid"], shared_cells[ours_only], d["shared"][ours_only]) > -1e-4))
                    peer_mask = peer_mask | ours_only
                self.assertTrue(np.array_equal(our_mask, peer_mask),
                                f"{name} {method}: masks at vertices and edges differ at {np.nonzero(our_mask != peer_mask)[0][:5]} "
                                f"({d['shared'][our_mask != peer_mask][:2]}; ours {our_mask[our_mask != peer_mask][:5]})")
                self.assertGreater(our_mask.mean(), 0.5)
                self.assertTrue(np.all(margins(d["grid"], shared_cells[our_mask], d["shared"][our_mask]) > -1e-4))
                # Continuous where the two cells share the point's vertex or edge (not across a fault).
                peer_cells = vtk_to_numpy(theirs["peerCell"])
                common = np.array([self.common_points(d["grid"], a, b) for a, b in zip(shared_cells, peer_cells)])
                entity = np.where(np.arange(len(common)) < d["vertex_count"], 1, 2)
                smooth = our_mask & peer_mask & (common >= entity) & ~t.in_boxes(d["shared"], d["tangled_boxes"])
                self.assertGreater(smooth.mean(), 0.3)
                for array_name in point_arrays:
                    err = t.relative_error(vtk_to_numpy(mine[array_name]).astype(float)[smooth],
                                           vtk_to_numpy(theirs[array_name]).astype(float)[smooth])
                    self.assertLess(err.max() if err.size else 0.0, 1e-5, f"{name} {method}: {array_name} at vertices and edges")

    def test_disk_out_ref(self):
        self.check("disk_out_ref.ex2")

    def test_ironprot_tets(self):
        self.check("ironProt.vtk")

    def test_angular_sector(self):
        self.check("AngularSector.vtk")

    def test_mesh_fs8_wedges(self):
        self.check("mesh_fs8.exo")

    def test_notch_stress(self):
        self.check("notch_stress_fixed.vtk")

    def test_can(self):
        self.check("can.vtk")

    def test_hexa(self):
        self.check("hexa.vtk")

    def test_a_grid_tets(self):
        self.check("a_grid.vtk")

    def test_cylinder_tets(self):
        self.check("CylinderLinear.vtk")

    def test_post_tets(self):
        self.check("post.vtk")

    def test_biplane_mixed(self):
        self.check("biplane_rms_pressure_bs.exo")

    def test_higher_order_cells_fall_back(self):
        """Quadratic cells (biplane's are curved; kiefer's tets): the kernels would take them by their corners,
        where vtkProbeFilter interpolates with the whole cell, so the filter warns and gives vtkProbeFilter's
        output."""
        for name in ("biplane_rms_pressure_bs.exo", "kiefer_quadratic_tets.vtu"):
            with self.subTest(dataset=name):
                self.higher_order_falls_back(t.load(name))

    def higher_order_falls_back(self, grid):
        array = t.add_point_field(grid)
        b = np.array(grid.GetBounds()).reshape(3, 2)
        xyz = np.random.default_rng(21).uniform(b[:, 0], b[:, 1], (1000, 3))
        peer = vtk.vtkProbeFilter()  # with the same (default) settings as the filter's fallback
        peer.SetInputData(poly_points(xyz))
        peer.SetSourceData(grid)
        peer.Update()
        peer = peer.GetOutput()
        for method in METHODS:
            with self.subTest(method=method):
                f = our_probe(grid, xyz, method)
                warnings = []

                @vtk.calldata_type(vtk.VTK_STRING)
                def on_warning(_caller, _event, text):
                    warnings.append(text)
                f.AddObserver(vtk.vtkCommand.WarningEvent, on_warning)
                display = vtk.vtkObject.GetGlobalWarningDisplay()
                vtk.vtkObject.GlobalWarningDisplayOn()  # (the macro invokes no event while it is off)
                try:
                    f.Update()
                finally:
                    vtk.vtkObject.SetGlobalWarningDisplay(display)
                self.assertEqual(f.GetLastPath(), "vtkProbeFilter (higher-order cells)")
                self.assertEqual(len(warnings), 1)
                self.assertIn("higher-order cells", warnings[0])
                for name in ("vtkValidPointMask", array):
                    np.testing.assert_array_equal(vtk_to_numpy(f.GetOutput().GetPointData().GetArray(name)),
                                                  vtk_to_numpy(peer.GetPointData().GetArray(name)))

    def test_unisim_corner_point_hexes(self):
        # Inside-out hexes with faults and pinch-outs; its hidden cells (vtkGhostType) are not probed.
        self.check("UNISIM-II-D.zip")

    def test_generated_mixed(self):
        self.check("mixed")

    def test_cell_arrays_alone(self):
        """A source with cell arrays alone (the host then locates without parametric coordinates, so a
        wedge or hex mostly without Newton): vtkProbeFilter's arrays and masks, on real wedges and hexes."""
        for name in ("mesh_fs8.exo", "AngularSector.vtk"):
            d = self.prepared(name)
            source = vtk.vtkUnstructuredGrid()
            source.ShallowCopy(d["source"])
            source.GetPointData().Initialize()
            self.assertGreater(source.GetCellData().GetNumberOfArrays(), 0)
            xyz = np.concatenate([d["inside"], d["box"]])
            data = poly_points(xyz)
            peer = peer_probe(source, data)
            for method in HOST_METHODS:
                with self.subTest(dataset=name, method=method):
                    ours = rqv.vtkRayQueryProbeFilter()
                    ours.SetInputData(data)
                    ours.SetSourceData(source)
                    ours.ComputeCellIdsOn()
                    ours.SetMethod(method)
                    ours.Update()
                    compared = self.compare(d, ours.GetOutput(), peer, xyz, method, f"{name} {method}, cell arrays")
                    self.assertGreater(compared, 0.5 * len(d["inside"]))

    def test_voxels_and_quadratic_cells(self):
        """Voxels (reordered into hexahedra by the kernels) are interpolated with their own point order."""
        wavelet = vtk.vtkRTAnalyticSource()
        wavelet.SetWholeExtent(0, 9, 0, 7, 0, 5)
        spacing = vtk.vtkImageChangeInformation()  # voxels that are not cubes
        spacing.SetInputConnection(wavelet.GetOutputPort())
        spacing.SetOutputSpacing(1.0, 0.7, 1.3)
        to_grid = vtk.vtkAppendFilter()
        to_grid.SetInputConnection(spacing.GetOutputPort())
        to_grid.Update()
        voxels = to_grid.GetOutput()
        self.assertEqual(voxels.GetCellType(0), vtk.VTK_VOXEL)
        voxels.GetPointData().SetActiveScalars(None)
        xyz, _ = t.points_in_cells(voxels, 1000, 1e-3, seed=8)
        peer = peer_probe(voxels, poly_points(xyz))
        for method in METHODS:
            with self.subTest(method=method):
                f = our_probe(voxels, xyz, method)
                f.Update()
                got = vtk_to_numpy(f.GetOutput().GetPointData().GetArray("RTData"))
                want = vtk_to_numpy(peer.GetPointData().GetArray("RTData"))
                self.assertTrue(vtk_to_numpy(f.GetOutput().GetPointData().GetArray("vtkValidPointMask")).all())
                self.assertLess(t.relative_error(got, want).max(), 1e-5)

        # Quadratic cells are vtkProbeFilter's (test_higher_order_cells_fall_back).

    def test_settings_are_vtkprobefilter_settings(self):
        """PassPointArrays, PassCellArrays, PassFieldArrays, ValidPointMaskArrayName, CategoricalData and
        an unstructured-grid input give the arrays (and attributes) vtkProbeFilter gives."""
        source = t.procedural("mixed", Resolution=4)
        labels = numpy_to_vtk((np.arange(source.GetNumberOfPoints()) % 5).astype(np.int32), deep=1)
        labels.SetName("label")
        source.GetPointData().AddArray(labels)
        xyz, _ = t.points_in_cells(source, 300, 1e-2, seed=5)
        data = poly_points(xyz)
        mine = numpy_to_vtk(np.ones(len(xyz)), deep=1)
        mine.SetName("inputArray")
        data.GetPointData().SetScalars(mine)
        verts = vtk.vtkCellArray()
        for i in range(len(xyz)):
            verts.InsertNextCell(1, [i])
        data.SetVerts(verts)
        cell_array = numpy_to_vtk(np.arange(len(xyz), dtype=float), deep=1)
        cell_array.SetName("inputCells")
        data.GetCellData().AddArray(cell_array)
        field = vtk.vtkIntArray()
        field.SetName("fieldArray")
        field.InsertNextValue(7)
        data.GetFieldData().AddArray(field)
        grid_input = vtk.vtkUnstructuredGrid()
        grid_input.SetPoints(data.GetPoints())

        def run(f, input_data, **settings):
            f.SetInputData(input_data)
            f.SetSourceData(source)
            for key, value in settings.items():
                getattr(f, "Set" + key)(value)
            if isinstance(f, vtk.vtkProbeFilter) and not isinstance(f, rqv.vtkRayQueryProbeFilter):
                f.SetCellLocatorPrototype(vtk.vtkStaticCellLocator())
            f.Update()
            return f.GetOutput()

        cases = [dict(), dict(PassPointArrays=1), dict(PassCellArrays=1), dict(PassFieldArrays=0),
                 dict(ValidPointMaskArrayName="inside"), dict(PassPointArrays=1, PassCellArrays=1)]
        for settings in cases:
            for input_data in (data, grid_input):
                with self.subTest(settings=settings, input=input_data.GetClassName()):
                    ours = run(rqv.vtkRayQueryProbeFilter(), input_data, **settings)
                    peer = run(vtk.vtkProbeFilter(), input_data, **settings)
                    self.assertEqual(ours.GetClassName(), peer.GetClassName())
                    for attr in ("GetPointData", "GetCellData", "GetFieldData"):
                        a, b = getattr(ours, attr)(), getattr(peer, attr)()
                        self.assertEqual([a.GetArrayName(i) for i in range(a.GetNumberOfArrays())],
                                         [b.GetArrayName(i) for i in range(b.GetNumberOfArrays())], attr)
                    for attr in ("GetScalars", "GetVectors"):
                        a, b = getattr(ours.GetPointData(), attr)(), getattr(peer.GetPointData(), attr)()
                        self.assertEqual(a.GetName() if a else None, b.GetName() if b else None, attr)
                    for name in ("field", "cellField", "label"):
                        np.testing.assert_allclose(vtk_to_numpy(ours.GetPointData().GetArray(name)),
                                                   vtk_to_numpy(peer.GetPointData().GetArray(name)), rtol=1e-5,
                                                   atol=1e-6)
        # CategoricalData: the (one-component, active) scalars taken from a corner, not interpolated.
        source.GetPointData().SetActiveScalars("label")
        ours = run(rqv.vtkRayQueryProbeFilter(), data, CategoricalData=1)
        peer = run(vtk.vtkProbeFilter(), data, CategoricalData=1)
        got = vtk_to_numpy(ours.GetPointData().GetArray("label"))
        np.testing.assert_array_equal(got, vtk_to_numpy(peer.GetPointData().GetArray("label")))
        self.assertTrue(set(np.unique(got)) <= set(range(5)))

    def test_composite_source_is_merged(self):
        """A multiblock source (the Exodus reader's output as is) gives what its merged grid gives."""
        reader = vtk.vtkExodusIIReader()
        reader.SetFileName(t.data_file("disk_out_ref.ex2"))
        reader.UpdateInformation()
        reader.SetAllArrayStatus(vtk.vtkExodusIIReader.NODAL, 1)
        grid = t.load("disk_out_ref.ex2")
        xyz, _ = t.points_in_cells(grid, 500, 1e-3, seed=6)
        data = poly_points(xyz)
        f = rqv.vtkRayQueryProbeFilter()
        f.SetInputData(data)
        f.SetSourceConnection(reader.GetOutputPort())
        f.SetMethod("bvh")
        f.Update()
        self.assertEqual(f.GetLastPath(), "ray-query")
        g = rqv.vtkRayQueryProbeFilter()
        g.SetInputData(data)
        g.SetSourceData(grid)
        g.SetMethod("bvh")
        g.Update()
        a, b = arrays(f.GetOutput()), arrays(g.GetOutput())
        self.assertEqual(sorted(a), sorted(b))
        self.assertTrue(vtk_to_numpy(a["vtkValidPointMask"]).all())
        for name in b:
            np.testing.assert_allclose(vtk_to_numpy(a[name]), vtk_to_numpy(b[name]), rtol=1e-6, atol=1e-9)

    def test_polyhedra_and_prisms_are_probed_as_vtk_interpolates_them(self):
        # Located in their tets (the conversion's decomposition), interpolated with VTK's own functions of
        # the whole cell. Which points are inside: vtkStaticCellLocator's FindCell (VTK 9.2's vtkProbeFilter
        # misses some points of its polyhedra that the locator finds); the values: vtkProbeFilter's.
        for name, method in (("polyhedron2pieces.vtu", "bvh"), ("polyhedron2pieces.vtu", "host"), ("PentaHexa.vtk", "bvh")):
            with self.subTest(name=name, method=method):
                grid = t.load(name)
                if grid.GetPointData().GetNumberOfArrays() == 0:
                    t.add_point_field(grid, "generated")
                b = np.array(grid.GetBounds()).reshape(3, 2)
                xyz = np.random.default_rng(10).uniform(b[:, 0], b[:, 1], (300, 3))
                f = rqv.vtkRayQueryProbeFilter()
                f.SetInputData(poly_points(xyz))
                f.SetSourceData(grid)
                f.SetMethod(method)
                f.GlobalWarningDisplayOff()
                f.Update()
                self.assertEqual(f.GetLastPath(), "host" if method == "host" else "ray-query")
                peer = vtk.vtkProbeFilter()
                peer.SetInputData(poly_points(xyz))
                peer.SetSourceData(grid)
                locator = vtk.vtkStaticCellLocator()
                strategy = vtk.vtkCellLocatorStrategy()
                strategy.SetCellLocator(locator)
                peer.SetFindCellStrategy(strategy)
                peer.Update()
                a, p = f.GetOutput().GetPointData(), peer.GetOutput().GetPointData()
                ma, mp = vtk_to_numpy(a.GetArray("vtkValidPointMask")), vtk_to_numpy(p.GetArray("vtkValidPointMask"))
                locator.BuildLocator()
                cell, pc, w = vtk.vtkGenericCell(), [0.0] * 3, [0.0] * 64
                inside = np.array([locator.FindCell(list(x), 0.0, cell, pc, w) >= 0 for x in xyz])
                self.assertGreater(inside.sum(), 50)
                # PentaHexa's prisms have non-planar faces (their tets and VTK's test differ near them): 95 %.
                self.assertGreaterEqual(((ma == 1) == inside).mean(), 1.0 if name.startswith("polyhedron") else 0.95)
                both = (ma == 1) & (mp == 1)
                name0 = grid.GetPointData().GetArrayName(0)
                np.testing.assert_allclose(vtk_to_numpy(a.GetArray(name0))[both], vtk_to_numpy(p.GetArray(name0))[both],
                                           rtol=1e-6, atol=0.06 if name.startswith("Penta") else 1e-9)

    def test_image_source_falls_back_to_vtkprobefilter(self):
        source = vtk.vtkRTAnalyticSource()
        source.SetWholeExtent(-8, 8, -8, 8, -8, 8)
        xyz = np.random.default_rng(7).uniform(-9, 9, (400, 3))
        f = rqv.vtkRayQueryProbeFilter()
        f.SetInputData(poly_points(xyz))
        f.SetSourceConnection(source.GetOutputPort())
        f.Update()
        self.assertTrue(f.GetLastPath().startswith("vtkProbeFilter"), f.GetLastPath())
        p = vtk.vtkProbeFilter()
        p.SetInputData(poly_points(xyz))
        p.SetSourceConnection(source.GetOutputPort())
        p.Update()
        for name in ("RTData", "vtkValidPointMask"):
            np.testing.assert_array_equal(vtk_to_numpy(f.GetOutput().GetPointData().GetArray(name)),
                                          vtk_to_numpy(p.GetOutput().GetPointData().GetArray(name)))

    def test_pipeline_progress_timings_and_outside_points(self):
        mesh = rqv.vtkRayQueryMeshSource()
        mesh.SetShape("hex-grid")
        mesh.SetResolution(6)
        points = vtk.vtkPointSource()
        points.SetNumberOfPoints(3000)
        points.SetRadius(1.0)
        points.SetCenter(0.5, 0.5, 0.5)
        f = rqv.vtkRayQueryProbeFilter()
        f.SetInputConnection(points.GetOutputPort())
        f.SetSourceConnection(mesh.GetOutputPort())
        f.ComputeCellIdsOn()
        f.SetCellIdArrayName("cell")
        f.SetBatchSize(1024)
        progress = []
        f.AddObserver(vtk.vtkCommand.ProgressEvent, lambda o, e: progress.append(o.GetProgress()))
        f.Update()
        # "auto": the host locator where the only Vulkan device is a CPU (lavapipe here), a kernel on a GPU.
        on_cpu = "llvmpipe" in f.GetLocator().GetDeviceDescription()
        self.assertEqual(f.GetResolvedMethod() == "host", on_cpu, f.GetResolvedMethod())
        self.assertEqual(f.GetLastPath(), "host" if on_cpu else "ray-query")
        self.assertGreater(len(progress), 3)
        self.assertEqual(progress[-1], 1.0)
        self.assertGreater(f.GetLastKernelSeconds(), 0.0)  # the host's location is its "kernel"
        self.assertGreaterEqual(f.GetLastLocateSeconds(), f.GetLastKernelSeconds())
        pd = f.GetOutput().GetPointData()
        cell = vtk_to_numpy(pd.GetArray("cell"))
        mask = vtk_to_numpy(pd.GetArray("vtkValidPointMask"))
        field = vtk_to_numpy(pd.GetArray("field"))
        self.assertTrue(0 < mask.sum() < len(mask))
        self.assertTrue(np.all(cell[mask == 0] == -1) and np.all(field[mask == 0] == 0))
        self.assertIn("Method: auto", str(f))
        # A new method re-executes the pipeline and finds the same cells away from faces.
        f.SetMethod("bvh")
        f.Update()
        self.assertEqual(f.GetResolvedMethod(), "bvh")
        np.testing.assert_array_equal(vtk_to_numpy(f.GetOutput().GetPointData().GetArray("vtkValidPointMask")), mask)
        # Abort: the run stops, the output is all zeros where it was not probed (not the last run's answers,
        # which the filter's kept scratch still holds).
        full = int(mask.sum())
        f.SetMethod("rt-bvh")
        f.AddObserver(vtk.vtkCommand.ProgressEvent, lambda o, e: o.SetAbortExecute(1) if o.GetProgress() > 0.3 else None)
        f.Update()
        pd = f.GetOutput().GetPointData()
        mask = vtk_to_numpy(pd.GetArray("vtkValidPointMask"))
        self.assertLess(mask.sum(), 0.8 * full)
        self.assertTrue(np.all(vtk_to_numpy(pd.GetArray("cell"))[mask == 0] == -1))

    def test_points_off_the_source_after_points_on_it(self):
        # The same filter, its scratch kept: first points in the source, then as many far from it (their box
        # misses the source's: nothing is located). Every point of the second run is outside.
        mesh = rqv.vtkRayQueryMeshSource()
        mesh.SetShape("tet-grid")
        mesh.SetResolution(6)
        mesh.Update()
        rng = np.random.default_rng(3)
        inside = rng.uniform(0.1, 0.9, (20000, 3))
        for method in ("host", "bvh"):
            f = rqv.vtkRayQueryProbeFilter()
            f.SetSourceData(mesh.GetOutput())
            f.SetMethod(method)
            f.ComputeCellIdsOn()
            f.SetInputData(poly_points(inside))
            f.Update()
            self.assertEqual(int(vtk_to_numpy(f.GetOutput().GetPointData().GetArray("vtkValidPointMask")).sum()), len(inside))
            f.SetInputData(poly_points(inside + 10.0))
            f.Update()
            pd = f.GetOutput().GetPointData()
            self.assertEqual(int(vtk_to_numpy(pd.GetArray("vtkValidPointMask")).sum()), 0, method)
            self.assertTrue(np.all(vtk_to_numpy(pd.GetArray("vtkCellId")) == -1), method)
            self.assertTrue(np.all(vtk_to_numpy(pd.GetArray("field")) == 0), method)

    def test_unknown_method_is_an_error(self):
        f = rqv.vtkRayQueryProbeFilter()
        f.SetInputData(poly_points(np.zeros((2, 3))))
        f.SetSourceData(t.procedural("tetra"))
        f.SetMethod("octree")
        errors = []
        f.AddObserver(vtk.vtkCommand.ErrorEvent, lambda o, e: errors.append(e))
        f.GetExecutive().AddObserver(vtk.vtkCommand.ErrorEvent, lambda o, e: errors.append(e))
        display = vtk.vtkObject.GetGlobalWarningDisplay()  # rqv_testing.implemented_methods() turns it off
        vtk.vtkObject.GlobalWarningDisplayOn()
        try:
            f.Update()
        finally:
            vtk.vtkObject.SetGlobalWarningDisplay(display)
        self.assertTrue(errors)

if __name__ == "__main__":
    unittest.main()
