"""The plugin's "Ray Query Probe" filter (vtkRayQueryProbeFilter) from pvpython, against ParaView's own
"Resample With Dataset" on the same inputs.

    pvpython --force-offscreen-rendering test_paraview_probe.py     (ctest: paraview.probe_filter)

Input (the points) is a Wavelet image over disk_out_ref's box and beyond, Source the disk (ParaView's Exodus
reader: a multiblock dataset, as the GUI gives it). Every point array of the source is equal within 1e-5
relative (of max(1, |value|)) at the points both call valid; the valid-point masks agree but for points on or
within vtkProbeFilter's tolerance of the boundary (ours locates exactly: README, "Probe filter"). The arrays
taken from the source's cells (element ids) are equal too, except at points on a face shared by two cells
(the grid's integer points hit many): there either cell is right, and the test checks that both cells the two
filters chose hold the point.
"""
import unittest

import numpy as np
from paraview import servermanager as sm
from paraview import simple
from vtkmodules.util.numpy_support import vtk_to_numpy

import rqv_paraview as pv
import rqv_testing as t

RELATIVE = 1e-5
MASK = "vtkValidPointMask"


def setUpModule():
    pv.load_plugin()


def point_arrays(proxy):
    """(arrays by name, points) of the proxy's output, fetched to this process."""
    data = sm.Fetch(proxy)
    pd = data.GetPointData()
    arrays = {pd.GetArrayName(i): vtk_to_numpy(pd.GetArray(i)).astype(np.float64)
              for i in range(pd.GetNumberOfArrays()) if pd.GetArray(i) is not None}
    xyz = np.array([data.GetPoint(i) for i in range(data.GetNumberOfPoints())])
    return arrays, xyz


class RayQueryProbe(unittest.TestCase):
    def setUp(self):
        self.disk = simple.ExodusIIReader(FileName=t.data_file("disk_out_ref.ex2"))
        self.disk.PointVariables = ["Temp", "V", "Pres", "AsH3", "GaMe3", "CH4", "H2"]
        # disk_out_ref: x, y in [-5.75, 5.75], z in [-10, 10.2]: points inside, outside and on the boundary.
        self.points = simple.Wavelet(WholeExtent=[-7, 7, -7, 7, -11, 11])

    def probe(self, method):
        probe = simple.RayQueryProbe(Input=self.points, Source=self.disk)
        probe.Method = method
        return probe

    def test_matches_resample_with_dataset(self):
        reference, xyz = point_arrays(simple.ResampleWithDataset(SourceDataArrays=self.disk, DestinationMesh=self.points))
        source = sm.Fetch(simple.MergeBlocks(Input=self.disk))
        cell_arrays = {source.GetCellData().GetArrayName(i) for i in range(source.GetCellData().GetNumberOfArrays())}
        element_ids = vtk_to_numpy(source.GetCellData().GetArray("GlobalElementId"))
        cell_of_element = {int(e): c for c, e in enumerate(element_ids)}
        for method in ("rt-bvh", "bvh", "shared-bilinear-faces"):
            with self.subTest(method=method):
                ours, _ = point_arrays(self.probe(method))
                valid = (ours[MASK] == 1) & (reference[MASK] == 1)
                self.assertGreater(valid.sum(), 1000)
                disagree = np.count_nonzero((ours[MASK] == 1) != (reference[MASK] == 1))
                self.assertLessEqual(disagree, 0.02 * len(valid), "masks differ beyond the boundary band")
                shared = sorted(set(ours) & set(reference) - {MASK})
                self.assertIn("Temp", shared)
                self.assertIn("V", shared)
                for name in shared:
                    a, b = ours[name][valid], reference[name][valid]
                    error = np.abs(a - b) / np.maximum(1.0, np.abs(b))
                    if error.ndim > 1:
                        error = error.max(axis=1)
                    if name in cell_arrays:
                        # Another cell's value: right where the point is on the face both cells share.
                        other = np.nonzero(error > RELATIVE)[0]
                        points = xyz[valid][other]
                        ours_cells = [cell_of_element[int(e)] for e in ours["GlobalElementId"][valid][other]]
                        their_cells = [cell_of_element[int(e)] for e in reference["GlobalElementId"][valid][other]]
                        self.assertTrue(t.cell_contains(source, ours_cells, points).all(), name)
                        self.assertTrue(t.cell_contains(source, their_cells, points).all(), name)
                        continue
                    self.assertLessEqual(float(error.max()), RELATIVE, f"{name}: {error.max():.3g}")

    def test_method_property(self):
        probe = self.probe("rt-bvh")
        self.assertIn("shared-faces", probe.GetProperty("Method").Available)
        probe.UpdatePipeline()
        self.assertEqual(probe.GetClientSideObject().GetLastPath(), "ray-query")
        self.assertEqual(probe.GetClientSideObject().GetResolvedMethod(), "rt-bvh")

    def test_a_bogus_method_leaves_an_empty_output_and_one_error(self):
        probe = self.probe("bogus")
        errors = []
        probe.GetClientSideObject().AddObserver(
            "ErrorEvent", lambda obj, event, text=None: errors.append(text), 1.0)
        probe.UpdatePipeline()
        self.assertEqual(len(errors), 1, "one error for one update")
        data = sm.Fetch(probe)
        self.assertEqual(data.GetNumberOfPoints(), 0, "a failed probe keeps no points")
        self.assertEqual(data.GetPointData().GetNumberOfArrays(), 0, "nor arrays")
        self.assertEqual(probe.GetClientSideObject().GetLastPath(), "")
        message = probe.GetClientSideObject().GetLocator().GetLastError()
        for name in ("auto", "host", "reference", "bvh", "shared-bilinear-faces"):
            self.assertIn(name, message)


if __name__ == "__main__":
    pv.run_tests()
