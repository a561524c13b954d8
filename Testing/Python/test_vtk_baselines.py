"""VTK's own unstructured-volume regression scenes through our mapper, every method, against VTK's own
baselines (../shared/data/vtk-data/Baseline) at the threshold VTK's test uses (vtkImageDifference's
thresholded error, VTK 9.2's metric). Each test is named after VTK's. Where VTK keeps alternative
baselines (TestProjectedTetrahedra_1 to _3), the best of them counts, as in VTK's own comparison.

VTK's mappers render the same scenes in the same run (vtkProjectedTetrahedraMapper,
vtkUnstructuredGridVolumeRayCastMapper, vtkUnstructuredGridVolumeZSweepMapper) and must pass too: that the
scene is VTK's is itself checked. Our image must also stay within RMSE_TO_VTK of the image VTK's ray caster
draws in the same run with its exact integrator for the scene's field (vtkUnstructuredGridLinearRayIntegrator
for point data: VTK's integrators differ among themselves by about 0.02 on TestPTZSweep), since the
thresholded error forgives a lot."""
import os
import unittest

import numpy as np
import vtk

import rayqueryvolume as rqv
import rqv_scenes as s
import rqv_testing as t

BASELINES = os.path.join(t.DATA, "Baseline")
METHODS = t.implemented_methods()
RMSE_TO_VTK = 0.015  # of full intensity, against vtkUnstructuredGridVolumeRayCastMapper's image


def error(image, names):
    return min(s.image_error(image, os.path.join(BASELINES, "VolumeRendering__%s.png" % n)) for n in names)


def vtk_mapper(kind, scene):
    if kind == "projected-tetrahedra":
        m = vtk.vtkProjectedTetrahedraMapper()
    elif kind == "ray-cast":
        m = vtk.vtkUnstructuredGridVolumeRayCastMapper()
        m.SetRayIntegrator(vtk.vtkUnstructuredGridHomogeneousRayIntegrator() if scene.cell_data
                           else vtk.vtkUnstructuredGridLinearRayIntegrator())
    else:
        m = vtk.vtkUnstructuredGridVolumeZSweepMapper()
    if not scene.tetrahedra:  # VTK's mappers take tets only: the tetrahedralised grid, as VTK's tests do
        tets = vtk.vtkDataSetTriangleFilter()
        tets.SetInputData(scene.grid)
        tets.Update()
        scene.grid = tets.GetOutput()
    return m


class VtkBaselines(unittest.TestCase):
    def check(self, make_scene, names, threshold, vtk_kinds=("ray-cast",)):
        reference = None
        for kind in vtk_kinds:
            with self.subTest(mapper=kind):
                scene = make_scene()
                image, _ = s.render(scene, vtk_mapper(kind, scene))
                e = error(image, names)
                self.assertLess(e, threshold, "VTK's own %s mapper on its own scene: %.1f" % (kind, e))
                if kind == "ray-cast":
                    reference = s.rgb_array(image)
        for method in METHODS:
            with self.subTest(method=method):
                scene = make_scene()
                m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
                m.SetMethod(method)
                image, _ = s.render(scene, m)
                self.assertEqual(m.GetLastError(), "")
                e = error(image, names)
                rmse = float(np.sqrt(np.mean((s.rgb_array(image) - reference) ** 2)))
                print("%s %s: thresholded error %.2f (VTK's threshold %g), RMSE to VTK's ray caster %.4f"
                      % (names[0], method, e, threshold, rmse), flush=True)
                self.assertLess(e, threshold)
                self.assertLess(rmse, RMSE_TO_VTK)
                self.assertGreater(s.rgb_array(image).max(), 0.1, "the volume shows")

    def test_TestProjectedTetrahedra(self):
        self.check(s.iron_protein, ["TestProjectedTetrahedra"] + ["TestProjectedTetrahedra_%d" % i for i in (1, 2, 3)],
                   75, ("projected-tetrahedra", "ray-cast"))

    def test_TestBunykRayCastFunction(self):
        self.check(s.iron_protein, ["TestBunykRayCastFunction"], 10)

    def test_TestProjectedHexahedra(self):
        self.check(s.projected_hexahedra, ["TestProjectedHexahedra"], 75, ("projected-tetrahedra", "ray-cast"))

    def test_TestPTZSweep(self):
        self.check(s.pt_zsweep, ["TestPTZSweep"], 10, ("zsweep", "ray-cast"))

    def test_ZsweepConcavities(self):
        self.check(s.zsweep_concavities, ["ZsweepConcavities"], 10, ("zsweep", "ray-cast"))


class OpacityModel(unittest.TestCase):
    """VTK's unstructured mappers read the scalar opacity as an attenuation per unit distance: a value of 2
    is twice as dense as 1, not clamped to opaque, and the image-data correction 1 - (1 - a)^(d/u) is not
    theirs. On TestProjectedHexahedra's scene (opacities 1 to 2), halving the unit distance must darken
    what shows through, and our image must follow VTK's ray caster when it changes."""

    def test_unit_distance_follows_vtk(self):
        # VTK's mappers draw the tetrahedralised grid (linear in each tet), ours the hexes (trilinear):
        # a difference that grows with the density, hence the looser bound here.
        ours = {}
        for unit in (0.5, 2.0):
            with self.subTest(unit=unit):
                images = {}
                for kind in ("ours", "ray-cast"):
                    scene = s.projected_hexahedra()
                    scene.prop.SetScalarOpacityUnitDistance(unit)
                    m = rqv.vtkUnstructuredGridVolumeRayQueryMapper() if kind == "ours" else vtk_mapper(kind, scene)
                    images[kind] = s.rgb_array(s.render(scene, m)[0])
                rmse = float(np.sqrt(np.mean((images["ours"] - images["ray-cast"]) ** 2)))
                self.assertLess(rmse, 0.02, "unit distance %g" % unit)
                ours[unit] = images["ours"]
        self.assertGreater(float(np.sqrt(np.mean((ours[0.5] - ours[2.0]) ** 2))), 0.05, "the unit distance matters")


if __name__ == "__main__":
    unittest.main()
