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


def _pre_integration(incremental):
    def make():
        i = vtk.vtkUnstructuredGridPreIntegration()
        i.SetIncrementalPreIntegration(incremental)
        return i
    return make


# VTK's ray-integrator tests: (integrator, cell data, dependent components in the upper-left viewport).
RAY_INTEGRATION = {
    "HomogeneousRayIntegration": (vtk.vtkUnstructuredGridHomogeneousRayIntegrator, True, True),
    "LinearRayIntegration": (vtk.vtkUnstructuredGridLinearRayIntegrator, False, True),
    "PartialPreIntegration": (vtk.vtkUnstructuredGridPartialPreIntegration, False, True),
    "PreIntegrationIncremental": (_pre_integration(1), False, False),
    "PreIntegrationNonIncremental": (_pre_integration(0), False, False),
}


QUADRANTS = {"lower left": (slice(0, 150), slice(0, 150)), "lower right": (slice(0, 150), slice(150, 300)),
             "upper left": (slice(150, 300), slice(0, 150)), "upper right": (slice(150, 300), slice(150, 300))}


class RayIntegration(unittest.TestCase):
    """VTK's ExerciseUnstructuredGridRayCastMapper scene (rqv_scenes.render_integration): an RGB and a gray
    transfer function (lower viewports), dependent RGBA (IndependentComponentsOff; upper left, or a
    placeholder cube) and three independent components each with its own transfer functions (upper
    right), on point or cell data; VTK's threshold 70. VTK's ray caster with each test's integrator must
    pass on the same scene too.

    Beyond the thresholded error, each viewport must stay within RMSE_VIEWPORT of VTK's ray caster with
    the exact integrator for the field (linear for point data, homogeneous for cell data), except where
    that integrator departs from the model it documents: the linear integrator keeps only the first point
    of an opacity function as a control point (its loop stops at the function's lower end), so the upper
    right's steps at 3.0 and 5.0 become ramps; the homogeneous integrator does not divide a dependent
    alpha by the unit distance, where the linear one does (and we do)."""

    RMSE_VIEWPORT = 0.02
    EXCLUDED = {False: ("upper right",), True: ("upper left",)}  # by cell data
    ours = {}  # (method, cell data, dependent) -> image: the same whichever VTK integrator is tested

    def render_ours(self, method, cell_data, dependent):
        key = (method, cell_data, dependent)
        if key not in self.ours:
            mappers = []

            def ours():
                m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
                m.SetMethod(method)
                mappers.append(m)
                return m

            image, _ = s.render_integration(ours, cell_data, dependent)
            for m in mappers:
                self.assertEqual(m.GetLastError(), "")
            self.ours[key] = image
        return self.ours[key]

    def check(self, name):
        integrator, cell_data, dependent = RAY_INTEGRATION[name]

        def vtk_ray_cast(make):
            def mapper():
                m = vtk.vtkUnstructuredGridVolumeRayCastMapper()
                m.SetRayIntegrator(make())
                return m
            return s.render_integration(mapper, cell_data, dependent)[0]

        self.assertLess(error(vtk_ray_cast(integrator), [name]), 70, "VTK's own ray caster on its own scene")
        exact = vtk.vtkUnstructuredGridHomogeneousRayIntegrator if cell_data else vtk.vtkUnstructuredGridLinearRayIntegrator
        reference = s.rgb_array(vtk_ray_cast(exact))
        for method in METHODS:
            with self.subTest(method=method):
                image = self.render_ours(method, cell_data, dependent)
                e = error(image, [name])
                ours = s.rgb_array(image)
                rmse = {q: float(np.sqrt(np.mean((ours[r] - reference[r]) ** 2))) for q, r in QUADRANTS.items()}
                print("%s %s: thresholded error %.2f (VTK's threshold 70), RMSE to VTK's ray caster by viewport %s"
                      % (name, method, e, ", ".join("%s %.4f" % kv for kv in rmse.items())), flush=True)
                self.assertLess(e, 70)
                for q, value in rmse.items():
                    if q not in self.EXCLUDED[cell_data]:
                        self.assertLess(value, self.RMSE_VIEWPORT, q)
                self.assertGreater(ours[QUADRANTS["upper right"]].max(), 0.2, "the components show")

    def test_independent_components_on_point_data(self):
        """The upper right viewport on point data, with colour points added where the opacity functions
        bend, which VTK's linear integrator then keeps as control points: there it follows its model,
        and ours must follow it (the mixing of independent components, on point data)."""
        def scene():
            prop = s._integration_multi()
            for c in range(2):
                otf, ctf = prop.GetScalarOpacity(c), prop.GetRGBTransferFunction(c)
                for i in range(otf.GetSize()):
                    node = [0.0] * 4
                    otf.GetNodeValue(i, node)
                    ctf.AddRGBPoint(node[0], *ctf.GetColor(node[0]))

            def camera(cam):
                cam.Azimuth(20.0)
                cam.Elevation(15.0)
                cam.Zoom(1.5)
            return s.Scene("independent_components", s._integration_grid(False, True), "Result", False, prop, [], 150,
                           camera)

        ray_cast = vtk.vtkUnstructuredGridVolumeRayCastMapper()
        ray_cast.SetRayIntegrator(vtk.vtkUnstructuredGridLinearRayIntegrator())
        reference = s.rgb_array(s.render(scene(), ray_cast)[0])
        for method in METHODS:
            with self.subTest(method=method):
                m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
                m.SetMethod(method)
                ours = s.rgb_array(s.render(scene(), m)[0])
                self.assertEqual(m.GetLastError(), "")
                self.assertLess(float(np.sqrt(np.mean((ours - reference) ** 2))), self.RMSE_VIEWPORT)
                self.assertGreater(ours.max(), 0.2)

    def test_HomogeneousRayIntegration(self):
        self.check("HomogeneousRayIntegration")

    def test_LinearRayIntegration(self):
        self.check("LinearRayIntegration")

    def test_PartialPreIntegration(self):
        self.check("PartialPreIntegration")

    def test_PreIntegrationIncremental(self):
        self.check("PreIntegrationIncremental")

    def test_PreIntegrationNonIncremental(self):
        self.check("PreIntegrationNonIncremental")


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
