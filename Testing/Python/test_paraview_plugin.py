"""The ParaView plugin in pvpython: the "Ray Query Volume" representation.

    pvpython --force-offscreen-rendering test_paraview_plugin.py     (ctest: paraview.plugin)

- The plugin loads; unstructured grids get "Ray Query Volume" in their representation list, with the
  properties Method, SampleDistance, AdaptiveBlockSize and AdaptiveTolerance beside the volume
  representation's (colour and opacity maps, unit distance, the colouring array).
- disk_out_ref.ex2 (ParaView's Exodus reader) coloured by the point array Temp, and can.vtk by the cell array
  EQPS, as screenshots against the baselines test_images.py uses for the same scenes (disk_hexes.png,
  can_cell_data.png): made by make_baselines.py with the reference renderer (vtkProbeFilter in double at 1/8
  of the mapper's step; no Vulkan, no mapper code) from the same camera, transfer functions and unit
  distance, which rqv_paraview.show_scene gives the ParaView view. Pass: VTK's regression threshold
  (vtkImageDifference thresholded error < 10) and RMSE < 0.03, as test_images.py.
- The project's mixed mesh (hexahedra, wedges, pyramids, tetrahedra) reaches the mapper with its cells as
  they are (the same number of each type; ParaView's own Volume representation, checked too, hands its
  mapper tetrahedra only), and renders as mixed_mesh.png.
- Datasets the representation cannot take (image data, polydata) are not offered it: asking for it is refused
  and leaves ParaView's representation as it was; the representation proxy forced onto them gets the
  pipeline's usual input-type error and draws nothing; rendering goes on, nothing crashes.
"""
import collections
import os
import shutil
import sys
import tempfile
import unittest

import rayqueryvolume  # noqa: F401  (before any mapper reaches Python: it then gets its own class)
import vtk
from paraview import servermanager as sm
from paraview import simple

import rqv_paraview as pv

TMP = tempfile.mkdtemp(prefix="rqv-paraview-")


def setUpModule():
    pv.load_plugin()


def tearDownModule():
    shutil.rmtree(TMP, ignore_errors=True)


def cell_types(grid):
    return collections.Counter(grid.GetCellType(i) for i in range(grid.GetNumberOfCells()))


class Plugin(unittest.TestCase):
    def test_definitions_and_representation_type(self):
        pdm = sm.ProxyManager().GetProxyDefinitionManager()
        self.assertTrue(pdm.HasDefinition("representations", "RayQueryVolumeRepresentation"))
        self.assertTrue(pdm.HasDefinition("filters", "RayQueryProbe"))
        source = pv.open_scene_data(pv.scene("mixed_mesh"), TMP)
        view = simple.CreateView("RenderView")
        display = simple.Show(source, view)
        self.assertIn(pv.REPRESENTATION, display.Representation.Available)
        display.SetRepresentationType(pv.REPRESENTATION)
        for name in ("Method", "SampleDistance", "AdaptiveBlockSize", "AdaptiveTolerance", "ScalarOpacityFunction", "ScalarOpacityUnitDistance",
                     "LookupTable", "ColorArrayName"):
            self.assertIn(name, display.ListProperties())
        self.assertEqual(display.Method, "auto")
        self.assertIn("shared-bilinear-faces", display.GetProperty("Method").Available)
        simple.Delete(display)
        simple.Delete(view)


class Images(unittest.TestCase):
    def check_scene(self, name, method="auto"):
        sc = pv.scene(name)
        view, display = pv.show_scene(sc, pv.open_scene_data(sc, TMP), method)
        png = pv.save(view, sc, os.path.join(TMP, name + ".png"))
        mapper = pv.mapper_of(display)
        self.assertEqual(mapper.GetClassName(), "vtkUnstructuredGridVolumeRayQueryMapper")
        self.assertEqual(mapper.GetLastError(), "")
        if method != "auto":
            self.assertEqual(mapper.GetResolvedMethod(), method)
        error, rmse = pv.compare(png, os.path.join(pv.BASELINES, name + ".png"))
        print(f"{name}: thresholded error {error:.3f}, RMSE {rmse:.4f}", file=sys.stderr)
        self.assertLess(error, pv.VTK_THRESHOLD, f"{name}: thresholded error {error}")
        self.assertLess(rmse, pv.RMSE_TOLERANCE, f"{name}: RMSE {rmse}")
        return view, display, mapper

    def test_disk_out_ref_point_data_temp(self):
        _, _, mapper = self.check_scene("disk_hexes", "rt-bvh")
        self.assertEqual(cell_types(mapper.GetInput()), {vtk.VTK_HEXAHEDRON: 7472})

    def test_can_cell_data(self):
        self.check_scene("can_cell_data")

    def test_mixed_mesh_stays_mixed(self):
        sc = pv.scene("mixed_mesh")
        expected = cell_types(sc.grid)
        for ctype in (vtk.VTK_HEXAHEDRON, vtk.VTK_WEDGE, vtk.VTK_PYRAMID, vtk.VTK_TETRA):
            self.assertGreater(expected[ctype], 0)
        view, display, mapper = self.check_scene("mixed_mesh")
        # What the mapper was given (and rendered): every cell of the source, of its own type.
        self.assertEqual(cell_types(mapper.GetInput()), expected)
        # The contrast: ParaView's own Volume representation of the same display tetrahedralises.
        display.SetRepresentationType("Volume")
        view.StillRender()
        theirs = display.GetClientSideObject().GetActiveRepresentation().GetActiveVolumeMapper()
        self.assertEqual(set(cell_types(theirs.GetDataSetInput())), {vtk.VTK_TETRA})

    def test_method_and_sample_distance_reach_the_mapper(self):
        sc = pv.scene("mixed_mesh")
        view, display = pv.show_scene(sc, pv.open_scene_data(sc, TMP), "bvh")
        display.SampleDistance = 0.05
        simple.Render(view)
        mapper = pv.mapper_of(display)
        self.assertEqual(mapper.GetResolvedMethod(), "bvh")
        self.assertAlmostEqual(mapper.GetEffectiveSampleDistance(), 0.05)
        self.assertEqual(mapper.GetLastError(), "")
        # The representation's defaults are the mapper's: adaptive sampling, 16-pixel blocks, tolerance 0.1.
        self.assertEqual(mapper.GetAdaptiveBlockSize(), 16)
        self.assertAlmostEqual(mapper.GetAdaptiveTolerance(), 0.1)
        self.assertLess(mapper.GetLastTracedFraction(), 0.5)
        display.AdaptiveBlockSize = 1
        simple.Render(view)
        self.assertEqual(mapper.GetLastTracedFraction(), 1.0, "every pixel traced")
        display.AdaptiveBlockSize = 8
        display.AdaptiveTolerance = 1.0
        simple.Render(view)
        self.assertEqual(mapper.GetAdaptiveBlockSize(), 8)
        self.assertAlmostEqual(mapper.GetAdaptiveTolerance(), 1.0)
        self.assertLess(mapper.GetLastTracedFraction(), 0.25, "a ray every 8 pixels, refined only where the mesh's edges cross blocks")

    def test_interactive_renders_meet_the_views_budget_and_the_still_render_is_full(self):
        # ParaView asks for 5 frames a second while the mouse moves (InteractiveRender) and for a still
        # render when it stops: VTK's AutoAdjustSampleDistances turns that into a coarser image for the
        # first and the full one for the second.
        sc = pv.scene("disk_hexes")
        view, display = pv.show_scene(sc, pv.open_scene_data(sc, TMP))
        view.StillRender()
        mapper = pv.mapper_of(display)
        self.assertEqual(mapper.GetImageSampleDistance(), 1.0)
        still_time = mapper.GetLastRenderTime()
        for _ in range(3):
            view.InteractiveRender()
        self.assertGreater(view.GetRenderWindow().GetDesiredUpdateRate(), 1.0, "ParaView's interactive rate")
        self.assertGreater(mapper.GetImageSampleDistance(), 1.0, "interactive renders trace fewer rays")
        self.assertLess(mapper.GetLastRenderTime(), still_time)
        view.StillRender()
        self.assertEqual(mapper.GetImageSampleDistance(), 1.0, "the still render that follows is the full image")
        self.assertEqual(mapper.GetLastError(), "")

    def test_blend_mode_and_shading_reach_the_mapper(self):
        # The representation's BlendMode drives the mapper's, and changes the picture.
        sc = pv.scene("disk_hexes")
        view, display = pv.show_scene(sc, pv.open_scene_data(sc, TMP))
        composite = pv.save(view, sc, os.path.join(TMP, "composite.png"))
        display.BlendMode = "Maximum Intensity"
        mip = pv.save(view, sc, os.path.join(TMP, "mip.png"))
        mapper = pv.mapper_of(display)
        self.assertEqual(mapper.GetBlendMode(), 1)
        self.assertEqual(mapper.GetLastError(), "")
        _, rmse = pv.compare(mip, composite)
        self.assertGreater(rmse, 0.02, "maximum intensity changes the image")
        # The Volume representation's Shade (the volume property's) shades the composite image.
        display.BlendMode = "Composite"
        display.Shade = 1
        shaded = pv.save(view, sc, os.path.join(TMP, "shaded.png"))
        self.assertEqual(mapper.GetLastError(), "")
        _, rmse = pv.compare(shaded, composite)
        self.assertGreater(rmse, 0.01, "shading changes the image")

    def test_cropping_and_gradient_opacity_reach_the_mapper(self):
        # Cropping to the lower half of the mesh's box, and gradient opacity from a piecewise function that
        # drops small gradients: each reaches the mapper and changes the picture; off again, the first.
        sc = pv.scene("disk_hexes")
        source = pv.open_scene_data(sc, TMP)
        view, display = pv.show_scene(sc, source)
        plain = pv.save(view, sc, os.path.join(TMP, "plain.png"))
        mapper = pv.mapper_of(display)
        b = source.GetDataInformation().GetBounds()
        display.CroppingRegionPlanes = [b[0], b[1], b[2], b[3], b[4], 0.5 * (b[4] + b[5])]
        display.Cropping = 1
        cropped = pv.save(view, sc, os.path.join(TMP, "cropped.png"))
        self.assertEqual(mapper.GetCropping(), 1)
        self.assertEqual(mapper.GetLastError(), "")
        _, rmse = pv.compare(cropped, plain)
        self.assertGreater(rmse, 0.01, "cropping changes the image")
        display.Cropping = 0
        # Its argument is the gradient's magnitude times the mean cell size, in Temp's units.
        lo, hi = source.PointData[sc.array].GetRange()
        function = simple.CreatePiecewiseFunction(Points=[0.0, 0.0, 0.5, 0.0, 0.05 * (hi - lo), 0.0, 0.5, 0.0,
                                                          0.15 * (hi - lo), 1.0, 0.5, 0.0, 0.25 * (hi - lo), 1.0, 0.5, 0.0])
        display.GradientOpacityFunction = function
        unused = pv.save(view, sc, os.path.join(TMP, "function_unused.png"))
        self.assertEqual(pv.compare(unused, plain)[0], 0.0, "a function alone, not used, changes nothing")
        display.UseGradientOpacity = 1
        gradient = pv.save(view, sc, os.path.join(TMP, "gradient.png"))
        self.assertEqual(mapper.GetLastError(), "")
        _, rmse = pv.compare(gradient, plain)
        self.assertGreater(rmse, 0.01, "gradient opacity changes the image")
        display.UseGradientOpacity = 0
        again = pv.save(view, sc, os.path.join(TMP, "again.png"))
        self.assertEqual(pv.compare(again, plain)[0], 0.0)


class BadInput(unittest.TestCase):
    def check_not_offered(self, source):
        view = simple.CreateView("RenderView")
        display = simple.Show(source, view)
        before = display.Representation
        self.assertNotIn(pv.REPRESENTATION, display.Representation.Available)
        # ParaView's usual answer to a representation type the data does not have: refused, nothing changed.
        self.assertFalse(display.SetRepresentationType(pv.REPRESENTATION))
        self.assertEqual(display.Representation, before)
        simple.Render(view)
        simple.Delete(display)
        simple.Delete(view)

    def check_forced(self, source):
        """The representation proxy itself given the dataset: the pipeline's usual input-type error, no
        render of ours, no crash; the view renders on."""
        view = simple.CreateView("RenderView")
        rep = sm.rendering.RayQueryVolumeRepresentation(Input=source)
        view.Representations.append(rep)
        simple.Render(view)
        mapper = rep.GetClientSideObject().GetActiveVolumeMapper()
        self.assertEqual(mapper.GetLastError(), "")  # never asked to draw
        view.Representations.remove(rep)
        simple.Delete(rep)
        simple.Delete(view)

    def test_image_data(self):
        self.check_not_offered(simple.Wavelet())
        self.check_forced(simple.Wavelet())

    def test_polydata(self):
        self.check_not_offered(simple.Sphere())
        self.check_forced(simple.Sphere())


if __name__ == "__main__":
    pv.run_tests()
