"""Every method on VTK's real meshes through vtkRayQueryLocator: the same cells as the double-precision CPU
reference (or another cell that holds the point, on shared faces and in overlapping cells), -1 outside,
and the values of vtkProbeFilter (with vtkStaticCellLocator) within 1e-5 relative. The face methods
approximate non-planar quads and float rounds: the locator's check in double corrects them, so every
method must be exact here, with no point excused."""
import unittest

import numpy as np
import vtk

import rqv_testing as t

# (file, point array or None for a generated field, component)
DATASETS = [
    ("disk_out_ref.ex2", "Temp", -1),
    ("ironProt.vtk", "scalars", -1),
    ("AngularSector.vtk", "PointId", -1),
    ("mesh_fs8.exo", None, -1),
    ("notch_stress_fixed.vtk", "Nodal Stress", 0),
    ("can.vtk", "DISPL", -1),
    ("hexa.vtk", "scalars", -1),
    ("a_grid.vtk", None, -1),
    ("CylinderLinear.vtk", "vel_norm", -1),
    ("post.vtk", "Pressure", -1),
    ("biplane_rms_pressure_bs.exo", None, -1),
    ("UNISIM-II-D.zip", None, -1),
]
METHODS = t.implemented_methods() + ["host"]


class RealMeshes(unittest.TestCase):
    grids = {}

    @classmethod
    def grid(cls, name):
        if name not in cls.grids:
            cls.grids[name] = t.load(name)
        return cls.grids[name]

    def check(self, name, array, component):
        grid = self.grid(name)
        if array is None:
            array = t.add_point_field(grid)
        elif not grid.GetPointData().GetArray(array):
            self.fail(f"{name} has no point array {array}")
        # 1e-2 inside their cells: VTK's cells accept points up to 1e-3 outside them (parametric), and
        # vtkProbeFilter would then answer a neighbour, extrapolated.
        inside, expected = t.points_in_cells(grid, 2000, 1e-2, seed=3)
        bounds = np.array(grid.GetBounds()).reshape(3, 2)
        rng = np.random.default_rng(4)
        extent = bounds[:, 1] - bounds[:, 0]
        box = rng.uniform(bounds[:, 0] - 0.1 * extent, bounds[:, 1] + 0.1 * extent, (2000, 3))

        reference = t.locator(grid, "reference", array, component=component)
        ref_inside = t.find_cells(reference, inside)
        ref_box = t.find_cells(reference, box)
        # The reference must find the cell the point was made in (or an overlapping one in bad data).
        self.assertTrue(np.all((ref_inside == expected) | t.cell_contains(grid, ref_inside, inside)), name)

        probe_values, probe_mask = t.probe(grid, inside, array, component)
        # Near tangled cells (negative Jacobians: the crushed can has 51) several cells may hold a point,
        # and vtkProbeFilter's value may be another one's: values are compared away from them.
        tangled, tangled_boxes = t.tangled_neighbourhood(grid)
        unambiguous = ~(tangled[expected] | t.in_boxes(inside, tangled_boxes))
        for method in METHODS:
            with self.subTest(dataset=name, method=method):
                held_inside = np.ones(len(inside), bool)
                held_box = np.ones(len(box), bool)
                loc = t.locator(grid, method, array, component=component)
                cells = t.find_cells(loc, inside)
                agree = cells == ref_inside
                # Where cells overlap (bad data), another cell that holds the point is right too.
                agree[~agree] = t.cell_contains(grid, cells[~agree], inside[~agree])
                wrong = ~agree & held_inside
                self.assertFalse(wrong.any(), f"{wrong.sum()} of {len(cells)} inside points in another cell")
                box_cells = t.find_cells(loc, box)
                outside = (ref_box < 0) & held_box
                self.assertTrue((box_cells[outside] == -1).all(), "a point outside every cell got a cell")
                # Box points inside: the reference's cell (points within 1e-5 of a face may pick either side).
                within = (ref_box >= 0) & held_box
                same_box = box_cells == ref_box
                same_box[~same_box] = t.cell_contains(grid, box_cells[~same_box], box[~same_box])
                self.assertTrue(same_box[within].all(), f"{(~same_box[within]).sum()} box points in another cell")

                values = t.sample(loc, inside)
                # vtkProbeFilter is the reference where it picked the reference's cell: its value there is
                # the reference cell's own interpolation (in overlapping cells of bad data it may not be).
                same_cell = probe_mask & (cells == ref_inside) & held_inside & unambiguous
                self.assertGreater(same_cell.sum(), 200, "too few points to compare values")
                err = t.relative_error(values[same_cell], probe_values[same_cell])
                self.assertLess(err.max(), 1e-5, f"worst relative error {err.max():.3g} against vtkProbeFilter")
                outside_values = t.sample(loc, box[outside])
                self.assertTrue(np.all(outside_values == -np.inf))

    def test_one_locator_switching_methods_samples_the_same(self):
        grid = self.grid("ironProt.vtk")
        inside, _ = t.points_in_cells(grid, 1000, 1e-3, seed=5)
        loc = t.locator(grid, "bvh", grid.GetPointData().GetArray(0).GetName())
        first = t.sample(loc, inside)
        self.assertTrue(np.isfinite(first).all())
        for method in ["host", "reference", "rt-bvh" if "rt-bvh" in METHODS else "bvh", "host", "bvh"]:
            with self.subTest(method=method):
                loc.SetMethod(method)
                np.testing.assert_allclose(t.sample(loc, inside), first, rtol=1e-5, atol=1e-6 * np.abs(first).max())

    def test_disk_out_ref_hexes(self):
        self.check(*DATASETS[0])

    def test_ironprot_tets(self):
        self.check(*DATASETS[1])

    def test_angular_sector_hexes_and_pyramids(self):
        self.check(*DATASETS[2])

    def test_mesh_fs8_wedges(self):
        self.check(*DATASETS[3])

    def test_notch_hexes_and_wedges(self):
        self.check(*DATASETS[4])

    def test_hexa(self):
        self.check("hexa.vtk", "scalars", -1)

    def test_a_grid_tets(self):
        self.check("a_grid.vtk", None, -1)

    def test_cylinder_tets(self):
        self.check("CylinderLinear.vtk", "vel_norm", -1)

    def test_post_tets(self):
        self.check("post.vtk", "Pressure", -1)

    def test_biplane_mixed(self):
        self.check("biplane_rms_pressure_bs.exo", None, -1)

    def test_unisim_corner_point_hexes(self):
        # Every hex inside out (corner-point ordering), 85 % with non-planar faces, faults, pinched cells.
        self.check("UNISIM-II-D.zip", None, -1)

    def test_can_crushed_non_planar_hexes(self):
        self.check(*DATASETS[5])


if __name__ == "__main__":
    unittest.main()
