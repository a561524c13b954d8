"""Hostile meshes and input, each case in its own process under a timeout (hostile_cases.py), so that a crash
or a hang fails the case instead of the suite: every answer is VTK's (vtkStaticCellLocator's cell, or another
cell that holds the point by VTK's own test: points on shared faces may take either side) or a clear error.
STABILITY.md has the rows."""
import json
import os
import subprocess
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
TIMEOUT = 120
LOCATE_METHODS = ["bvh", "rt-bvh", "rep-faces", "shared-faces", "shared-bilinear-faces", "host", "reference"]


def run(case, method, *args):
    p = subprocess.run([sys.executable, os.path.join(HERE, "hostile_cases.py"), case, method] + [str(a) for a in args],
                       capture_output=True, text=True, timeout=TIMEOUT, cwd=HERE)
    lines = [l for l in p.stdout.splitlines() if l.startswith("RQV-CASE ")]
    if p.returncode != 0 or not lines:
        raise AssertionError("%s %s %s: exit %d (a crash is negative)\n%s\n%s" % (
            case, method, args, p.returncode, p.stdout[-1500:], p.stderr[-3000:]))
    return json.loads(lines[-1][len("RQV-CASE "):])


class Hostile(unittest.TestCase):
    def assert_vtk_answers(self, result, what):
        """Every answer VTK's cell, or one that holds the point by VTK's test."""
        self.assertTrue(result["ok"], "%s: %s" % (what, result["error"]))
        for i, (got, ref, holds) in enumerate(zip(result["ids"], result["reference"], result["holds"])):
            if got != ref:
                self.assertTrue(holds and ref >= 0, "%s: point %d answered %d, VTK %d" % (what, i, got, ref))

    def test_coincident_points(self):
        for method in LOCATE_METHODS:
            with self.subTest(method=method):
                self.assert_vtk_answers(run("coincident_tet", method), "a tet whose four points coincide")
                r = run("all_points_coincide", method)
                self.assertFalse(r["ok"])
                self.assertIn("no 3D cells of positive volume (2 tetrahedra of zero volume)", r["error"])

    def test_zero_volume_tets_hold_no_point(self):
        for method in LOCATE_METHODS:
            with self.subTest(method=method):
                r = run("zero_volume_tets", method)
                self.assert_vtk_answers(r, "collinear and coplanar tets")
                self.assertNotIn(r["cells"] - 1, r["ids"])
                self.assertNotIn(r["cells"] - 2, r["ids"])

    def test_coordinates_beyond_the_paths_precision_are_an_error(self):
        for method in LOCATE_METHODS:
            if method == "reference":
                continue  # the test reference works in absolute double coordinates, as VTK does
            for x in (1e300, 1e30):
                with self.subTest(method=method, x=x):
                    r = run("far_coordinate", method, x)
                    self.assertFalse(r["ok"])
                    # Where: the point beyond the range, or the cell its rounding swamps.
                    self.assertRegex(r["error"], r"point 0 \(1e\+30|cell [0-9]+ \(1 across")
                    self.assertIn("cannot hold the mesh", r["error"])

    def test_the_mapper_refuses_far_coordinates_without_hanging(self):
        for method in ("bvh", "rt-bvh", "shared-faces"):
            with self.subTest(method=method):
                self.assertIn("cannot hold the mesh", run("render_far", method)["error"])

    def test_a_far_field_needle_takes_no_point_from_its_neighbours(self):
        # A 3x3x3 grid of unit tets and one needle tet reaching to x = X: its tolerance along its length must
        # not reach into the grid. The kernels' float answers near the grid go wrong from about X = 1e6; the
        # locator's double-precision check of every answer corrects them, and says how many it corrected.
        for method in ("bvh", "rt-bvh", "rep-faces", "shared-faces", "host", "auto"):
            for x in (3e4, 1e6, 1e8):
                with self.subTest(method=method, x=x):
                    r = run("needle", method, x)
                    if x == 1e8 and method not in ("host", "auto"):
                        # 5e7 from the mesh's centre a float cannot tell the unit cells' points apart.
                        self.assertIn("cannot hold the mesh", r["error"])
                        continue
                    self.assertTrue(r["ok"], r["error"])
                    self.assertNotIn(r["cells"] - 1, r["ids"], "a point inside the grid answered the needle")
                    self.assert_vtk_answers(r, "the needle at %g" % x)
                    if method in ("host", "auto"):
                        self.assertEqual(r["corrected"], 0, "the host's answers need no correction")

    def test_cells_from_1e_6_to_1e6_in_one_mesh(self):
        # A far-field mesh, small cells at its centre: float holds every cell where it lies, and every
        # method answers as VTK does (the kernels' misses corrected in double).
        for method in ("bvh", "rt-bvh", "rep-faces", "shared-faces", "shared-bilinear-faces", "host", "auto"):
            for tets in (0, 1):
                with self.subTest(method=method, tets=tets):
                    self.assert_vtk_answers(run("graded", method, tets), "the graded mesh")

    def test_the_mapper_renders_the_far_field_mesh(self):
        for method in ("bvh", "rt-bvh", "shared-faces"):
            with self.subTest(method=method):
                r = run("render_graded", method)
                self.assertEqual(r["error"], "")
                self.assertGreater(r["max"], 0.2)

    def test_arrays_of_the_wrong_length_are_an_error(self):
        for method in ("bvh", "host"):
            for cells in (True, False):
                with self.subTest(method=method, cells=cells):
                    r = run("short_array", method, int(cells))
                    self.assertFalse(r["ok"])
                    self.assertRegex(r["error"], "array short has 1 tuples for [0-9]+ (cells|points)")
        r = run("render_short_cell_array", "bvh")
        self.assertIn("array short has 1 tuples", r["error"])

    def test_components_the_mapper_cannot_take_are_named(self):
        # Dependent components are gray and alpha or RGBA (VTK's rule); at most four independent ones.
        self.assertIn("dependent components", run("render_components", "bvh", "3", "1")["error"])
        self.assertIn("at most four independent components", run("render_components", "bvh", "5", "0")["error"])
        for components in ("2", "4"):
            with self.subTest(components=components):
                r = run("render_components", "bvh", components, "1")
                self.assertEqual(r["error"], "")
                self.assertGreater(r["max"], 0.2)

    def test_duplicate_cells_render_by_the_plain_marcher(self):
        # A face of four cells: no walk across faces, so bvh and rt-bvh render by point queries alone (with
        # a warning); the shared-face methods need the faces and say which one.
        for method in ("bvh", "rt-bvh", "rep-faces"):
            with self.subTest(method=method):
                r = run("render_duplicate_cells", method)
                self.assertEqual(r["error"], "")
                self.assertGreater(r["max"], 0.3)
        for method in ("shared-faces", "shared-bilinear-faces"):
            with self.subTest(method=method):
                self.assertIn("a face may bound at most two cells", run("render_duplicate_cells", method)["error"])

    def test_a_failed_probe_leaves_an_empty_output(self):
        # The source has a NaN coordinate: the locator refuses it; no point keeps uninitialised arrays.
        for method in ("auto", "bvh", "host"):
            with self.subTest(method=method):
                r = run("probe_nan_source", method)
                self.assertEqual(r["points"], 0)
                self.assertIsNone(r["ids"])

    def test_a_source_with_points_but_no_cells(self):
        # (vtkProbeFilter itself crashes here in VTK 9.2's locator; ours says why and masks every point.)
        for method in ("auto", "bvh"):
            with self.subTest(method=method):
                r = run("probe_no_cells", method)
                self.assertEqual(r["mask"], [0] * 5)
                self.assertIn("no 3D cells", r["path"])


if __name__ == "__main__":
    unittest.main()
