"""Bad input gets a clear error or a documented fallback, never a crash or a silently wrong answer."""
import json
import math
import os
import subprocess
import sys
import textwrap
import unittest

import numpy as np
import vtk

import rqv_testing as t


def first_point(grid):
    """A point inside cell 0 of the grid (its parametric centre)."""
    cell = grid.GetCell(0)
    pc = [0.0, 0.0, 0.0]
    cell.GetParametricCenter(pc)
    x = [0.0, 0.0, 0.0]
    w = [0.0] * cell.GetNumberOfPoints()
    cell.EvaluateLocation(vtk.reference(0), pc, x, w)
    return np.array([x])


class BadInput(unittest.TestCase):
    def locate_error(self, grid, method="bvh"):
        loc = t.locator(grid, method)
        loc.GlobalWarningDisplayOff()
        ids = vtk.vtkIdTypeArray()
        ok = loc.FindCells(t.to_vtk_points(np.zeros((1, 3))), ids)
        return ok, loc.GetLastError(), loc

    def test_polyhedra_and_prisms_of_five_and_six_sides_are_decomposed(self):
        # Into tets by VTK's own Triangulate, which answer with the original cell: the same cells as
        # vtkStaticCellLocator's wherever the cells do not overlap (PentaHexa.vtk's do, here and there).
        for name, warning, least in (("polyhedron2pieces.vtu", "vtkPolyhedron", 1.0),
                                     ("PentaHexa.vtk", "vtkHexagonalPrism", 0.8)):
            with self.subTest(name=name):
                grid = t.load(name)
                loc = t.locator(grid, "bvh")
                loc.GlobalWarningDisplayOff()
                b = np.array(grid.GetBounds()).reshape(3, 2)
                xyz = np.random.default_rng(1).uniform(b[:, 0], b[:, 1], (500, 3))
                ours = t.find_cells(loc, xyz)
                self.assertIn(warning + " cells are decomposed into tetrahedra", loc.GetWarnings())
                self.assertEqual(loc.GetLastError(), "")
                vtk_locator = vtk.vtkStaticCellLocator()
                vtk_locator.SetDataSet(grid)
                vtk_locator.BuildLocator()
                cell, pc, w = vtk.vtkGenericCell(), [0.0] * 3, [0.0] * 64
                theirs = np.array([vtk_locator.FindCell(list(p), 0.0, cell, pc, w) for p in xyz])
                self.assertGreater((theirs >= 0).sum(), 100, "points inside")
                self.assertGreaterEqual(np.mean(ours == theirs), least)
                self.assertTrue(((ours >= 0) <= (theirs >= 0)).all() or least < 1, "no point outside VTK's cells")

    def test_quadratic_cells_use_their_corners_with_one_warning(self):
        grid = t.load("kiefer_quadratic_tets.vtu")
        loc = t.locator(grid, "bvh")
        loc.GlobalWarningDisplayOff()
        cells = t.find_cells(loc, first_point(grid))
        self.assertEqual(cells[0], 0)
        warnings = loc.GetWarnings().strip().splitlines()
        self.assertEqual(len(warnings), 1)
        self.assertIn("linear corners", warnings[0])

    def test_lower_dimensional_cells_are_ignored_with_a_warning(self):
        grid = t.load("biplane_rms_pressure_bs.exo")
        loc = t.locator(grid, "bvh")
        loc.GlobalWarningDisplayOff()
        ids = t.find_cells(loc, first_point(grid))
        self.assertIn("ignored", loc.GetWarnings())
        self.assertGreaterEqual(ids[0], 0)

    def test_empty_grid(self):
        ok, error, _ = self.locate_error(vtk.vtkUnstructuredGrid())
        self.assertEqual(ok, 0)
        self.assertIn("empty", error)

    def test_host_methods_refuse_and_sample_as_the_kernels(self):
        for method in ("host", "reference"):
            with self.subTest(method=method):
                ok, error, _ = self.locate_error(vtk.vtkUnstructuredGrid(), method)
                self.assertEqual(ok, 0)
                self.assertIn("empty", error)
                grid = t.procedural("hex-grid", Resolution=2)
                grid.GetPoints().SetPoint(3, math.nan, 0, 0)
                ok, error, _ = self.locate_error(grid, method)
                self.assertEqual(ok, 0)
                self.assertIn("non-finite", error)
                grid = t.procedural("tet-grid", Resolution=3)
                field = grid.GetPointData().GetArray("field")
                for i in range(field.GetNumberOfTuples()):
                    field.SetValue(i, math.nan if i % 2 else 1.0)
                values = t.sample(t.locator(grid, method, "field"),
                                  np.array([[0.5, 0.5, 0.5], [5, 5, 5], [math.nan, 0.5, 0.5]]))
                self.assertTrue(math.isnan(values[0]))
                self.assertEqual(values[1], -math.inf)
                self.assertEqual(values[2], -math.inf)

    def test_auto_queries_run_host_on_a_cpu_device(self):
        loc = t.locator(t.procedural("tet-grid", Resolution=3), "auto", "field")
        on_cpu = "llvmpipe" in loc.GetDeviceDescription()
        values = t.sample(loc, np.array([[0.5, 0.5, 0.5]]))
        self.assertTrue(math.isfinite(values[0]))
        self.assertEqual(loc.GetResolvedMethod() == "host", on_cpu, loc.GetResolvedMethod())

    def test_no_vulkan_device(self):
        """RQV_DEVICE=gpu where there is no GPU (as on CI): the locator's auto falls back to host with a warning,
        the probe filter's auto runs host, an explicit ray-query method falls back to vtkProbeFilter."""
        script = textwrap.dedent("""
            import json, numpy as np, vtk, rayqueryvolume as rqv, rqv_testing as t
            g = t.procedural("tet-grid", Resolution=4)
            loc = t.locator(g, "auto", "field")
            loc.GlobalWarningDisplayOff()
            device = loc.GetDeviceDescription()
            ids = t.find_cells(loc, np.array([[0.5, 0.5, 0.5], [5.0, 5.0, 5.0]]))
            values = t.sample(loc, np.array([[0.5, 0.5, 0.5]]))
            out = {"device": device, "ids": ids.tolist(), "value": float(values[0]), "resolved": loc.GetResolvedMethod(),
                   "warnings": loc.GetWarnings()}
            for method in ("auto", "bvh"):
                f = rqv.vtkRayQueryProbeFilter()
                f.GlobalWarningDisplayOff()
                poly = vtk.vtkPolyData()
                poly.SetPoints(t.to_vtk_points(np.array([[0.5, 0.5, 0.5]])))
                f.SetInputData(poly)
                f.SetSourceData(g)
                f.SetMethod(method)
                f.Update()
                out[method] = [f.GetLastPath(), int(f.GetOutput().GetPointData().GetArray("vtkValidPointMask").GetTuple1(0))]
            print(json.dumps(out))
            """)
        env = dict(os.environ, RQV_DEVICE="gpu")
        p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120)
        self.assertEqual(p.returncode, 0, p.stderr[-2000:])
        out = json.loads(p.stdout.strip().splitlines()[-1])
        if out["device"]:  # a GPU machine: nothing falls back
            self.assertNotEqual(out["resolved"], "host")
            self.assertEqual(out["bvh"], ["ray-query", 1])
            return
        self.assertEqual(out["resolved"], "host")
        self.assertIn("no usable Vulkan device", out["warnings"])
        self.assertGreaterEqual(out["ids"][0], 0)
        self.assertEqual(out["ids"][1], -1)
        self.assertTrue(math.isfinite(out["value"]))
        self.assertEqual(out["auto"], ["host", 1])
        self.assertEqual(out["bvh"], ["vtkProbeFilter (no Vulkan device)", 1])

    def test_only_surface_cells(self):
        grid = vtk.vtkUnstructuredGrid()
        pts = vtk.vtkPoints()
        for p in [(0, 0, 0), (1, 0, 0), (0, 1, 0)]:
            pts.InsertNextPoint(p)
        grid.SetPoints(pts)
        grid.InsertNextCell(vtk.VTK_TRIANGLE, 3, [0, 1, 2])
        ok, error, _ = self.locate_error(grid)
        self.assertEqual(ok, 0)
        self.assertIn("no 3D cells", error)

    def test_unknown_method(self):
        ok, error, _ = self.locate_error(t.procedural("tetra"), method="octree")
        self.assertEqual(ok, 0)
        self.assertIn("unknown method 'octree'", error)

    def test_nan_point_coordinates(self):
        grid = t.procedural("hex-grid", Resolution=2)
        grid.GetPoints().SetPoint(3, math.nan, 0, 0)
        ok, error, _ = self.locate_error(grid)
        self.assertEqual(ok, 0)
        self.assertIn("non-finite", error)

    def test_nan_coordinates_of_a_point_no_cell_uses_are_ignored(self):
        # (some writers leave garbage in unused points; vtkProbeFilter never reads them either)
        grid = t.procedural("hex-grid", Resolution=2)
        unused = grid.GetPoints().InsertNextPoint(math.nan, 0, 0)
        grid.GetPointData().GetArray("field").InsertNextValue(0.0)
        self.assertEqual(unused, grid.GetNumberOfPoints() - 1)
        xyz = first_point(grid)
        for method in ("host", "bvh"):
            loc = t.locator(grid, method)
            self.assertEqual(t.find_cells(loc, xyz).tolist(), [0], method)
            self.assertIn("1 point that no cell uses has non-finite coordinates", loc.GetWarnings())

    def test_nan_scalars_sample_as_nan(self):
        grid = t.procedural("tet-grid", Resolution=3)
        field = grid.GetPointData().GetArray("field")
        for i in range(field.GetNumberOfTuples()):
            field.SetValue(i, math.nan)
        loc = t.locator(grid, "bvh", "field")
        values = t.sample(loc, np.array([[0.5, 0.5, 0.5], [5, 5, 5]]))
        self.assertTrue(math.isnan(values[0]))
        self.assertEqual(values[1], -math.inf)

    def test_missing_array(self):
        loc = t.locator(t.procedural("tetra"), "bvh", "nope")
        loc.GlobalWarningDisplayOff()
        values = vtk.vtkFloatArray()
        self.assertEqual(loc.SampleScalars(t.to_vtk_points(np.zeros((1, 3))), values), 0)
        self.assertIn("no scalar array named nope", loc.GetLastError())

    def test_voxels_are_hexahedra(self):
        grid = t.voxel_grid((3, 3, 3))
        self.assertEqual(grid.GetCellType(0), vtk.VTK_VOXEL)
        xyz = np.random.default_rng(1).uniform(0.01, 1.99, (500, 3))
        expected = (np.floor(xyz[:, 2]) * 4 + np.floor(xyz[:, 1]) * 2 + np.floor(xyz[:, 0])).astype(int)
        for method in t.implemented_methods():
            np.testing.assert_array_equal(t.find_cells(t.locator(grid, method), xyz), expected)



class ErrorMessages(unittest.TestCase):
    """An unknown method's error lists every method the class takes; a missing array's names the array; a
    failed probe leaves an empty output."""

    def test_unknown_methods_and_missing_arrays(self):
        import rayqueryvolume as rqv
        import rqv_scenes as s
        grid = t.procedural("mixed", Resolution=4)
        loc = rqv.vtkRayQueryLocator()
        loc.GlobalWarningDisplayOff()
        loc.SetDataSet(grid)
        loc.SetMethod("bogus")
        self.assertEqual(loc.TryBuildLocator(), 0)
        self.assertIn("unknown method 'bogus'; methods are auto, bvh, rt-bvh, rep-faces, shared-faces, "
                      "shared-bilinear-faces, host, reference", loc.GetLastError())
        scene = s.mixed_mesh()
        scene.grid = grid
        m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
        m.GlobalWarningDisplayOff()
        m.SetMethod("bogus")
        s.render(scene, m)
        self.assertIn("the mapper's methods are auto, bvh, rt-bvh, rep-faces, shared-faces, shared-bilinear-faces",
                      m.GetLastError())
        m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
        m.GlobalWarningDisplayOff()
        scene.array = "nope"
        s.render(scene, m)
        self.assertEqual(m.GetLastError(), "no point array named nope to render")
        p = rqv.vtkRayQueryProbeFilter()
        p.GlobalWarningDisplayOff()
        p.SetMethod("bogus")
        img = vtk.vtkImageData()
        img.SetDimensions(4, 4, 4)
        img.SetSpacing(1 / 3, 1 / 3, 1 / 3)
        p.SetInputData(img)
        p.SetSourceData(grid)
        p.Update()
        self.assertEqual(p.GetOutput().GetNumberOfPoints(), 0)

    def test_non_finite_settings_fail_and_too_fine_steps_are_raised(self):
        """A NaN or infinite render setting is an error that draws nothing (VTK's clamping setters let NaN
        through); a SampleDistance finer than 1/10000 of the mesh's diagonal renders at that, with a warning,
        instead of holding the render for hours."""
        import rayqueryvolume as rqv
        import rqv_scenes as s
        scene = s.mixed_mesh()
        scene.size = 32
        for name in ("SampleDistance", "ImageSampleDistance", "MinimumImageSampleDistance", "AdaptiveTolerance"):
            m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
            m.GlobalWarningDisplayOff()
            getattr(m, "Set" + name)(math.nan)
            image, _ = s.render(scene, m)
            self.assertEqual(m.GetLastError(), "%s is nan: it must be a finite number" % name)
            self.assertEqual(image.GetPointData().GetScalars().GetRange(-1)[1], 0.0)  # nothing drawn
        m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
        m.SetSampleDistance(1e-12)
        warnings = []
        vtk.vtkObject.GlobalWarningDisplayOn()  # (an observer sees warnings only then)
        m.AddObserver("WarningEvent", lambda caller, event: warnings.append(event))
        image, _ = s.render(scene, m)
        self.assertEqual(m.GetLastError(), "")
        diagonal = vtk.vtkBoundingBox(scene.grid.GetBounds()).GetDiagonalLength()
        self.assertAlmostEqual(m.GetEffectiveSampleDistance(), diagonal / 10000, delta=1e-9 * diagonal)
        self.assertEqual(len(warnings), 1)
        self.assertGreater(image.GetPointData().GetScalars().GetRange(-1)[1], 0.0)

    def test_a_mesh_whose_points_coincide_says_so(self):
        # 1e30 plus a unit grid: the differences round away in double, every cell has no size.
        import rayqueryvolume as rqv
        import rqv_scenes as s
        scene = s.mixed_mesh()
        scene.size = 32
        grid = t.voxel_grid((3, 3, 3), origin=(1e30, 1e30, 1e30))
        t.add_point_field(grid, "field")
        scene.grid = grid
        m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
        m.GlobalWarningDisplayOff()
        s.render(scene, m)
        self.assertIn("the mesh's cells have no size", m.GetLastError())


if __name__ == "__main__":
    unittest.main()
