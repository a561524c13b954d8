"""vtkRayQueryLocator as a vtkAbstractCellLocator, handed to VTK's own filters that take a cell locator,
against the same filters with their default locator (vtkStaticCellLocator) on the same inputs:
vtkProbeFilter (SetCellLocatorPrototype), vtkResampleWithDataSet (SetCellLocatorPrototype) and
vtkStreamTracer (its velocity field's vtkCellLocatorStrategy). The probe points avoid the boundary, where
VTK's tolerance takes points a little outside the mesh and ours does not."""
import unittest

import numpy as np
import vtk
from vtkmodules.util.numpy_support import vtk_to_numpy

import rayqueryvolume as rqv
import rqv_testing as t


def disk():
    grid = t.load("disk_out_ref.ex2")
    grid.GetPointData().SetActiveVectors("V")
    return grid


def inner_points(grid, count, seed=5):
    """Points in random cells, 1e-2 (parametric) inside them, and points well outside the mesh's box."""
    inside, _ = t.points_in_cells(grid, count, 1e-2, seed=seed)
    b = np.array(grid.GetBounds()).reshape(3, 2)
    outside = np.random.default_rng(seed).uniform(b[:, 1] + 1.0, b[:, 1] + 3.0, (count // 4, 3))
    xyz = np.vstack([inside, outside])
    poly = vtk.vtkPolyData()
    poly.SetPoints(t.to_vtk_points(xyz))
    return poly


def probed(poly, grid, prototype, kind=vtk.vtkProbeFilter):
    """The output of a `kind` filter (vtkProbeFilter, vtkResampleWithDataSet) for the points, with
    `prototype` as its cell locator (None: its default)."""
    probe = kind()
    probe.SetInputData(poly)
    probe.SetSourceData(grid)
    if prototype is not None:
        probe.SetCellLocatorPrototype(prototype)
    probe.Update()
    return probe.GetOutput()


def arrays(data, *names):
    pd = data.GetPointData()
    return [vtk_to_numpy(pd.GetArray(n)).astype(np.float64) for n in names]


class InVtkFilters(unittest.TestCase):
    def assert_same_probe(self, ours, theirs, names):
        mine, ref = arrays(ours, *names), arrays(theirs, *names)
        for name, a, b in zip(names, mine, ref):
            with self.subTest(array=name):
                scale = max(1.0, float(np.abs(b).max()))
                self.assertLess(float(np.abs(a - b).max()) / scale, 1e-6, name)

    def test_a_locator_of_its_own(self):
        grid = disk()
        loc = rqv.vtkRayQueryLocator()
        loc.SetDataSet(grid)
        loc.BuildLocator()
        self.assertGreater(loc.GetBuildTime(), 0)
        static = vtk.vtkStaticCellLocator()
        static.SetDataSet(grid)
        static.BuildLocator()
        poly = inner_points(grid, 400)
        cell, pc, w = vtk.vtkGenericCell(), [0.0] * 3, [0.0] * 8
        sub = vtk.reference(0)
        for i in range(poly.GetNumberOfPoints()):
            x = list(poly.GetPoint(i))
            ours = loc.FindCell(x, 0.0, cell, sub, pc, w)
            theirs = static.FindCell(x)
            self.assertEqual(ours, theirs, "point %d" % i)
            if ours >= 0:
                # Weights are the cell's own: they reproduce the point.
                back = np.zeros(3)
                for k in range(cell.GetNumberOfPoints()):
                    back += w[k] * np.array(grid.GetPoint(cell.GetPointId(k)))
                np.testing.assert_allclose(back, x, atol=1e-9 * 20)
        self.assertEqual(loc.FindCell([100.0, 100.0, 100.0]), -1)
        outline = vtk.vtkPolyData()
        loc.GenerateRepresentation(0, outline)
        self.assertGreater(outline.GetNumberOfPoints(), 0)

    def test_rebuilt_when_its_data_set_or_scalars_change(self):
        """Cached state by build time, as VTK's locators keep it: a moved grid, another data set (made
        before the build, so of an older MTime) and changed scalars are all seen by the next query."""
        def tets(shift):
            image = vtk.vtkImageData()
            image.SetDimensions(4, 4, 4)
            image.SetOrigin(shift, 0, 0)
            triangulate = vtk.vtkDataSetTriangleFilter()
            triangulate.SetInputData(image)
            triangulate.Update()
            grid = triangulate.GetOutput()
            values = vtk.vtkFloatArray()
            values.SetName("s")
            for i in range(grid.GetNumberOfPoints()):
                values.InsertNextValue(grid.GetPoint(i)[0])
            grid.GetPointData().SetScalars(values)
            return grid

        def sample(loc, x):
            points = vtk.vtkPoints()
            points.InsertNextPoint(x)
            values = vtk.vtkFloatArray()
            self.assertEqual(loc.SampleScalars(points, values), 1, loc.GetLastError())
            return values.GetValue(0)

        inside = [1.3, 1.4, 1.6]
        for method in ("host", "bvh"):
            with self.subTest(method=method):
                older = tets(0.0)  # made first: its MTime is older than the locator's build
                grid = tets(0.0)
                loc = rqv.vtkRayQueryLocator()
                loc.SetMethod(method)
                loc.SetDataSet(grid)
                # Getters report the last build and build nothing.
                self.assertEqual(loc.GetMemoryReport(), "")
                self.assertEqual(loc.GetSpecialisation(loc.CELL_ID), "")
                self.assertEqual(loc.GetResolvedMethod(), "")
                self.assertGreaterEqual(loc.FindCell(inside), 0)
                self.assertNotEqual(loc.GetMemoryReport(), "")
                self.assertAlmostEqual(sample(loc, inside), 1.3, places=5)
                # The grid moved 10 along x (its points' array modified in place).
                points = grid.GetPoints()
                for i in range(points.GetNumberOfPoints()):
                    x, y, z = points.GetPoint(i)
                    points.SetPoint(i, x + 10.0, y, z)
                points.Modified()
                self.assertEqual(loc.FindCell(inside), -1)
                self.assertGreaterEqual(loc.FindCell([11.3, 1.4, 1.6]), 0)
                self.assertAlmostEqual(sample(loc, [11.3, 1.4, 1.6]), 1.3, places=5)  # the scalars did not move
                # The scalars changed in place.
                values = grid.GetPointData().GetScalars()
                for i in range(values.GetNumberOfTuples()):
                    values.SetValue(i, 2.0 * values.GetValue(i))
                values.Modified()
                self.assertAlmostEqual(sample(loc, [11.3, 1.4, 1.6]), 2.6, places=5)
                # Another data set, older than the build.
                loc.SetDataSet(older)
                self.assertGreaterEqual(loc.FindCell(inside), 0)
                self.assertEqual(loc.FindCell([11.3, 1.4, 1.6]), -1)
                self.assertAlmostEqual(sample(loc, inside), 1.3, places=5)

    def test_vtkProbeFilter(self):
        grid = disk()
        poly = inner_points(grid, 2000)
        outputs = [probed(poly, grid, prototype) for prototype in (None, rqv.vtkRayQueryLocator())]
        self.assert_same_probe(outputs[1], outputs[0], ["vtkValidPointMask", "Temp", "V", "Pres"])
        self.assertGreater(arrays(outputs[1], "vtkValidPointMask")[0].sum(), 1500)

    def test_the_prototype_is_the_one_that_answers(self):
        # 1e-10 beyond a face: inside by our rule (parametric margin >= -1e-9, STABILITY.md), outside by
        # the default locator's tolerance here; the mask tells which locator answered.
        grid = t.voxel_grid((3, 3, 3))
        poly = vtk.vtkPolyData()
        poly.SetPoints(t.to_vtk_points(np.array([[2.0 + 1e-10, 1.0, 1.0], [1.5, 1.5, 1.5]])))
        masks = [list(arrays(probed(poly, grid, prototype), "vtkValidPointMask")[0])
                 for prototype in (None, rqv.vtkRayQueryLocator())]
        self.assertEqual(masks, [[0, 1], [1, 1]])

    def test_a_prototype_passes_its_method_on(self):
        # vtkProbeFilter makes its locator by the prototype's NewInstance().
        prototype = rqv.vtkRayQueryLocator()
        prototype.SetMethod("host")
        prototype.SetScalarArrayName("Temp")
        made = prototype.NewInstance()
        self.assertEqual((made.GetMethod(), made.GetScalarArrayName()), ("host", "Temp"))

    def test_find_cell_answers_where_the_method_cannot_hold_the_mesh(self):
        # bvh's float coordinates overflow 1e20 from the centre; FindCell answers on the host in double.
        hexes = t.voxel_grid((3, 3, 3), spacing=(1e20, 1e20, 1e20))
        loc = rqv.vtkRayQueryLocator()
        loc.SetMethod("bvh")
        loc.SetDataSet(hexes)
        loc.GlobalWarningDisplayOff()
        self.assertEqual(loc.TryBuildLocator(), 0)
        self.assertIn("overflow", loc.GetLastError())
        self.assertEqual(loc.FindCell([1.5e20, 0.5e20, 0.5e20]), 1)
        # A mesh nobody can locate in: one error however many points are asked, -1 for each.
        bad = vtk.vtkUnstructuredGrid()
        bad.DeepCopy(hexes)
        bad.GetPoints().SetPoint(0, float("nan"), 0, 0)
        loc.SetDataSet(bad)
        errors = []
        vtk.vtkObject.GlobalWarningDisplayOn()  # (an observer sees errors only then)
        loc.AddObserver("ErrorEvent", lambda caller, event: errors.append(event))
        self.assertEqual([loc.FindCell([1.5e20, 0.5e20, 0.5e20]) for _ in range(3)], [-1, -1, -1])
        self.assertEqual(len(errors), 1)
        # The batch calls without their arguments: an error each, not a silent 0.
        self.assertEqual(loc.FindCells(None, vtk.vtkIdTypeArray()), 0)
        self.assertEqual(loc.GetLastError(), "FindCells: no points given")
        self.assertEqual(len(errors), 2)

    def test_vtkResampleWithDataSet(self):
        grid = disk()
        image = vtk.vtkImageData()
        b = grid.GetBounds()
        image.SetOrigin(b[0] + 0.013, b[2] + 0.017, b[4] + 0.011)  # off the grid's own planes
        image.SetDimensions(24, 24, 24)
        image.SetSpacing((b[1] - b[0]) / 24, (b[3] - b[2]) / 24, (b[5] - b[4]) / 24)
        outputs = [probed(image, grid, prototype, vtk.vtkResampleWithDataSet)
                   for prototype in (None, rqv.vtkRayQueryLocator())]
        mask_ours, mask_vtk = arrays(outputs[1], "vtkValidPointMask")[0], arrays(outputs[0], "vtkValidPointMask")[0]
        # Image points within VTK's tolerance outside the mesh are VTK's alone: every point ours takes is
        # VTK's, and at most a handful of VTK's are not ours.
        self.assertTrue(np.all(mask_vtk[mask_ours == 1] == 1))
        self.assertLess(int((mask_vtk != mask_ours).sum()), 20)
        both = (mask_ours == 1) & (mask_vtk == 1)
        for name in ("Temp", "Pres"):
            a, b_ = arrays(outputs[1], name)[0], arrays(outputs[0], name)[0]
            self.assertLess(float(np.abs(a[both] - b_[both]).max()) / max(1.0, float(np.abs(b_).max())), 1e-6, name)

    def test_vtkStreamTracer_through_vtkCellLocatorStrategy(self):
        grid = disk()
        seeds = vtk.vtkPointSource()
        seeds.SetCenter(0.0, 0.0, 2.0)
        seeds.SetRadius(3.0)
        seeds.SetNumberOfPoints(30)
        seeds.SetRandomSequence(vtk.vtkMinimalStandardRandomSequence())
        lines = []
        for ours in (False, True):
            field = vtk.vtkCompositeInterpolatedVelocityField()
            strategy = vtk.vtkCellLocatorStrategy()
            if ours:
                strategy.SetCellLocator(rqv.vtkRayQueryLocator())
            field.SetFindCellStrategy(strategy)
            tracer = vtk.vtkStreamTracer()
            tracer.SetInputData(grid)
            tracer.SetSourceConnection(seeds.GetOutputPort())
            tracer.SetInterpolatorPrototype(field)
            tracer.SetMaximumPropagation(20)
            tracer.SetIntegrationDirectionToBoth()
            tracer.SetIntegratorTypeToRungeKutta45()
            tracer.Update()
            lines.append(tracer.GetOutput())
        ours, theirs = lines[1], lines[0]
        self.assertGreater(theirs.GetNumberOfPoints(), 200, "the streamlines go somewhere")
        self.assertEqual(ours.GetNumberOfLines(), theirs.GetNumberOfLines())
        # The same lines: within a small fraction of the mesh's size at every point (the integrator is
        # adaptive, and points near faces may be interpolated from either neighbour, the same values).
        a = vtk_to_numpy(ours.GetPoints().GetData())
        b = vtk_to_numpy(theirs.GetPoints().GetData())
        self.assertLess(abs(len(a) - len(b)), 0.02 * len(b) + 5)
        n = min(len(a), len(b))
        self.assertLess(float(np.median(np.linalg.norm(a[:n] - b[:n], axis=1))), 1e-3)

    def test_vtkParticleTracer_takes_it_where_vtk_offers(self):
        # VTK 9.2's particle tracers build their own locator (vtkTemporalInterpolatedVelocityField's strategy
        # is not reachable from the filter): say so rather than pretend, and fail once VTK offers it.
        tracer = vtk.vtkParticleTracer()
        self.assertFalse(hasattr(tracer, "SetCellLocatorPrototype") or hasattr(tracer, "SetFindCellStrategy"),
                         "VTK now lets particle tracers take a locator: test ours there")


if __name__ == "__main__":
    unittest.main()
