"""Image tests of vtkUnstructuredGridVolumeRayQueryMapper.

- VTK's own scene of TestProjectedTetrahedra / TestBunykRayCastFunction (with its opaque isosurface) against
  VTK's baselines, for every method.
- Hexes, wedges, hexes with pyramids, cell data and a generated mixed mesh (perspective and parallel)
  against the project's baselines (Testing/Data/Baseline, made by make_baselines.py with the reference
  renderer: vtkProbeFilter in double at 1/8 of the default step).
Images pass at VTK's regression threshold (vtkImageDifference's thresholded error below 10), and their RMSE
against the baseline must stay below RMSE_TOLERANCE (the jittered fixed step leaves noise; the reference
has none).
"""
import os
import subprocess
import sys
import textwrap
import unittest

import numpy as np
import vtk

import rayqueryvolume as rqv
import rqv_scenes as s
import rqv_testing as t

BASELINES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "Data", "Baseline")
VTK_BASELINES = os.path.join(t.DATA, "Baseline")
VTK_THRESHOLD = 10.0
RMSE_TOLERANCE = 0.03  # of full intensity, against the reference renderer
# Methods against each other, and the coherent path against the plain one: the same cells and values at
# the same sample positions, up to points on faces (either side) and float rounding.
SAME_IMAGE_MAX = 3.0 / 255.0
SAME_IMAGE_FRACTION = 0.999
METHODS = t.implemented_methods()


def mapper(method="auto", coherent=True):
    m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
    m.SetMethod(method)
    m.SetCoherent(coherent)
    return m


class VtkScene(unittest.TestCase):
    def test_iron_protein_every_method(self):
        scene = s.iron_protein()
        images = {}
        for method in METHODS:
            with self.subTest(method=method):
                m = mapper(method)
                image, _ = s.render(scene, m)
                self.assertEqual(m.GetLastError(), "")
                self.assertEqual(m.GetResolvedMethod(), method)
                for base in ("VolumeRendering__TestProjectedTetrahedra.png",
                             "VolumeRendering__TestBunykRayCastFunction.png"):
                    error = s.image_error(image, os.path.join(VTK_BASELINES, base))
                    self.assertLess(error, VTK_THRESHOLD, f"{base}: {error}")
                images[method] = s.rgb_array(image)
        reference = images[METHODS[0]]
        for method, image in images.items():
            d = np.abs(image - reference).max(axis=2)
            self.assertGreaterEqual(np.mean(d <= SAME_IMAGE_MAX), SAME_IMAGE_FRACTION, method)


class OwnBaselines(unittest.TestCase):
    def check(self, make_scene, methods=("auto",)):
        scene = make_scene()
        baseline = os.path.join(BASELINES, scene.name + ".png")
        reference = s.rgb_array(s.read_png(baseline))
        for method in methods:
            with self.subTest(scene=scene.name, method=method):
                m = mapper(method)
                image, _ = s.render(scene, m)
                self.assertEqual(m.GetLastError(), "")
                # The mapper's auto is always a ray-query kernel (the locator's may be host).
                self.assertIn(m.GetResolvedMethod(), t.GPU_METHODS)
                error = s.image_error(image, baseline)
                self.assertLess(error, VTK_THRESHOLD)
                rmse = float(np.sqrt(np.mean((s.rgb_array(image) - reference) ** 2)))
                self.assertLess(rmse, RMSE_TOLERANCE)
                self.assertGreater(reference.max(), 0.2, "the baseline shows something")

    def test_disk_hexes(self):
        self.check(s.disk_hexes)

    def test_fs8_wedges(self):
        self.check(s.fs8_wedges)

    def test_angular_sector_hexes_and_pyramids(self):
        self.check(s.angular_sector)

    def test_can_cell_data(self):
        self.check(s.can_cell_data)

    def test_mixed_mesh_every_method(self):
        self.check(s.mixed_mesh, METHODS)

    def test_mixed_mesh_parallel_projection(self):
        self.check(s.mixed_mesh_parallel)


class Paths(unittest.TestCase):
    def test_coherent_path_gives_the_plain_image(self):
        # The same samples; the coherent path also integrates what the plain one (the paper's marcher, a
        # point query a sample) can only sample: stretches thinner than a step where a ray grazes the mesh
        # (it enters by the boundary shell's ray, the entry a sample) and tets from face to face. So the
        # images agree but for the silhouettes: 99 % of the pixels within 3/255, RMSE under 0.005.
        for make_scene in (s.mixed_mesh, s.disk_hexes):
            scene = make_scene()
            for method in ("bvh", "shared-bilinear-faces"):
                with self.subTest(scene=scene.name, method=method):
                    coherent, _ = s.render(scene, mapper(method, True))
                    plain, _ = s.render(scene, mapper(method, False))
                    a, b = s.rgb_array(coherent), s.rgb_array(plain)
                    d = np.abs(a - b).max(axis=2)
                    self.assertGreaterEqual(np.mean(d <= SAME_IMAGE_MAX), 0.99)
                    self.assertLess(float(np.sqrt(np.mean((a - b) ** 2))), 0.005)

    def test_preprocessing_is_kept_between_renders(self):
        scene = s.mixed_mesh()
        m = mapper("shared-faces")
        progress = []
        m.AddObserver("ProgressEvent", lambda caller, event: progress.append(caller.GetProgress()))
        _, win = s.render(scene, m)
        self.assertGreater(len(progress), 0, "preparation reports progress")
        progress.clear()
        win.Render()
        self.assertEqual(progress, [], "a second frame of the same grid and array prepares nothing")
        scene.grid.GetPointData().GetArray("field").Modified()
        win.Render()
        self.assertIn("marcher:", m.GetMemoryReport())


class AdaptiveSampling(unittest.TestCase):
    """AdaptiveBlockSize through the mapper: the tolerance decides how many rays are traced, the image stays
    close to the full frame's, and opaque geometry's edges are traced."""
    BLOCK = 4

    def adaptive(self, scene, tolerance, block=BLOCK):
        m = mapper("bvh")
        m.SetAdaptiveBlockSize(block)
        m.SetAdaptiveTolerance(tolerance)
        image, _ = s.render(scene, m)
        self.assertEqual(m.GetLastError(), "")
        self.last = image
        return s.rgb_array(image), m.GetLastTracedFraction()

    def lattice(self, n, block=BLOCK):
        return sorted(set(range(0, n, block)) | {n - 1})

    def test_close_to_the_full_frame_for_a_fraction_of_the_rays(self):
        # (TestScene's Render test checks the kernel's image pixel by pixel; the window's copy of it is
        # resampled by the display, so here the image as a whole.)
        scene = s.mixed_mesh()
        full = s.rgb_array(s.render(scene, mapper("bvh"))[0])
        image, traced = self.adaptive(scene, 0.05)
        h, w, _ = image.shape
        self.assertGreater(traced, len(self.lattice(w)) * len(self.lattice(h)) / (w * h), "some blocks refined")
        self.assertLess(traced, 0.9, "some blocks interpolated")
        self.assertLess(float(np.sqrt(np.mean((image - full) ** 2))), 0.01)
        self.assertGreater(full.max(), 0.2, "the scene shows something")

    def test_tolerance_one_refines_only_at_the_mesh_and_none_the_full_frame(self):
        # Colours never split a block at tolerance 1: what is traced beyond the lattice is where the mesh's
        # silhouette or its footprint (where it may show between corners) crosses a block.
        scene = s.mixed_mesh()
        image, traced = self.adaptive(scene, 1.0)
        h, w, _ = image.shape
        lattice = len(self.lattice(w)) * len(self.lattice(h)) / (w * h)
        self.assertGreater(traced, lattice)
        _, colours = self.adaptive(scene, 0.05)
        self.assertLess(traced, colours, "a lower tolerance refines more")
        _, off = self.adaptive(scene, 0.05, block=1)
        self.assertEqual(off, 1.0)

    def test_opaque_geometry_edges_are_traced(self):
        # VTK's iron protein scene has an opaque isosurface: blocks across its depth edges are traced even
        # where the volume's colours agree.
        scene = s.iron_protein()
        image, traced = self.adaptive(scene, 1.0)
        h, w, _ = image.shape
        self.assertGreater(traced, len(self.lattice(w)) * len(self.lattice(h)) / (w * h) + 0.01)
        # and the picture still passes VTK's own baseline
        error = s.image_error(self.last, os.path.join(VTK_BASELINES, "VolumeRendering__TestProjectedTetrahedra.png"))
        self.assertLess(error, VTK_THRESHOLD)


class ThinFeatures(unittest.TestCase):
    """Adaptive sampling loses nothing a pixel wide: on a scene of small cubes and thin rods (smaller than
    a block, most between four corners that miss them), every pixel the full frame shows is shown."""

    def test_nothing_a_pixel_wide_disappears(self):
        scene = s.thin_features()
        full = s.rgb_array(s.render(scene, mapper("bvh"))[0]).max(axis=-1)
        self.assertGreater(int((full > 0.3).sum()), 150, "the features show in the full frame")
        for block, tolerance in ((16, 0.3), (8, 0.5)):
            with self.subTest(block=block, tolerance=tolerance):
                scene = s.thin_features()
                m = mapper("bvh")
                m.SetAdaptiveBlockSize(block)
                m.SetAdaptiveTolerance(tolerance)
                image = s.rgb_array(s.render(scene, m)[0]).max(axis=-1)
                self.assertLess(m.GetLastTracedFraction(), 0.5, "most blocks interpolated")
                lost = (full > 0.3) & (image < 0.5 * full)
                self.assertEqual(int(lost.sum()), 0, "pixels of the features lost")


class RenderBudget(unittest.TestCase):
    """VTK's render-time budget (AutoAdjustSampleDistances, as vtkUnstructuredGridVolumeRayCastMapper):
    with the window asking for many frames a second, the renders that follow trace a coarser image (fewer
    rays, not a timed bound) and sample at twice the step along them (VTK's GPU ray caster); back at the
    window's still rate, the next render is the full-quality image."""

    def test_interactive_renders_are_coarser_and_a_still_render_is_full(self):
        scene = s.disk_hexes()
        m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
        full, win = s.render(scene, m)
        self.assertEqual(m.GetImageSampleDistance(), 1.0, "a still render (the window's default rate)")
        still_step = m.GetEffectiveSampleDistance()
        # VTK's time accounting: vtkAbstractMapper's TimeToDraw, which the volume adds to its estimate.
        self.assertGreater(m.GetTimeToDraw(), 0.0)
        self.assertEqual(m.GetTimeToDraw(), m.GetLastRenderTime())
        volume = win.GetRenderers().GetFirstRenderer().GetVolumes().GetLastProp()
        self.assertGreater(volume.GetEstimatedRenderTime(), 0.0)
        win.SetDesiredUpdateRate(5000.0)  # 0.2 ms: far less than a frame takes here
        for _ in range(3):
            win.Render()
        coarse = m.GetImageSampleDistance()
        self.assertGreater(coarse, 2.0, "interactive renders trace fewer rays")
        self.assertLessEqual(coarse, m.GetMaximumImageSampleDistance())
        self.assertAlmostEqual(m.GetEffectiveSampleDistance(), 2 * still_step, msg="and sample half as often")
        win.SetDesiredUpdateRate(0.0001)
        win.Render()
        self.assertEqual(m.GetImageSampleDistance(), 1.0)
        self.assertEqual(m.GetEffectiveSampleDistance(), still_step)
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(win)
        grab.ReadFrontBufferOff()
        grab.Update()
        still = s.rgb_array(grab.GetOutput())
        self.assertEqual(float(np.abs(still - s.rgb_array(full)).max()), 0.0, "the still render is the first one")
        # Off, the distance the user set stays.
        m.AutoAdjustSampleDistancesOff()
        m.SetImageSampleDistance(1.0)
        win.SetDesiredUpdateRate(5000.0)
        win.Render()
        win.Render()
        self.assertEqual(m.GetImageSampleDistance(), 1.0)
        self.assertEqual(m.GetEffectiveSampleDistance(), still_step)

    def test_a_first_render_that_compiles_does_not_make_the_next_one_coarser(self):
        # The first render compiles the marcher's kernel (lavapipe: in its first launch; on a fresh machine,
        # minutes on each of pvbatch's ranks), which the budget must not take for a frame's cost. Mesa's
        # shader cache off: the compile is paid here whatever ran before.
        script = textwrap.dedent("""
            import rayqueryvolume as rqv, rqv_scenes as s
            scene = s.disk_hexes()
            m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
            win = s.window(scene, m)
            win.SetSize(32, 32)
            win.Render()
            first = m.GetTimeToDraw()
            win.SetDesiredUpdateRate(10.0 / first)  # a tenth of the first render: far more than a frame needs
            win.Render()
            print("times:", first, m.GetTimeToDraw())
            print("image sample distance:", m.GetImageSampleDistance())
            """)
        p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300,
                           env=dict(os.environ, MESA_SHADER_CACHE_DISABLE="true"))
        self.assertEqual(p.returncode, 0, p.stderr[-2000:])
        first, second = (float(v) for v in p.stdout.split("times:")[1].split()[:2])
        self.assertGreater(first, 10 * second, "the test needs a first render mostly compile")
        self.assertIn("image sample distance: 1.0\n", p.stdout, "the budget took the compile for a frame's cost")


class StillDefault(unittest.TestCase):
    """The still render's default samples adaptively (16-pixel blocks, tolerance 0.1: the fastest setting
    measured at no more image error than projected tetrahedra): it traces fewer rays than pixels and gives
    the full-quality image (every pixel traced) to an RMSE below 0.01."""

    def test_default_traces_fewer_rays_and_gives_the_full_image(self):
        for make_scene in (s.disk_hexes, s.mixed_mesh, s.iron_protein):
            with self.subTest(scene=make_scene.__name__):
                m = mapper()
                default = s.rgb_array(s.render(make_scene(), m)[0])
                self.assertEqual((m.GetAdaptiveBlockSize(), m.GetAdaptiveTolerance()), (16, 0.1))
                self.assertLess(m.GetLastTracedFraction(), 0.6, "adaptive: fewer rays than pixels")
                full_mapper = mapper()
                full_mapper.SetAdaptiveBlockSize(1)
                full = s.rgb_array(s.render(make_scene(), full_mapper)[0])
                self.assertEqual(full_mapper.GetLastTracedFraction(), 1.0)
                rmse = float(np.sqrt(np.mean((default - full) ** 2)))
                print("%s: the default against every pixel traced: RMSE %.4f, traced %.2f" %
                      (make_scene.__name__, rmse, m.GetLastTracedFraction()), file=sys.stderr)
                self.assertLess(rmse, 0.01)


class Display(unittest.TestCase):
    """The image on screen: only the rectangle around the volume's pixels is drawn (vtkRayQueryImageDisplay),
    over whatever the renderer holds, and a smaller image (ImageSampleDistance) is magnified in place."""

    def grab(self, win):
        g = vtk.vtkWindowToImageFilter()
        g.SetInput(win)
        g.ReadFrontBufferOff()
        g.Update()
        return s.rgb_array(g.GetOutput())

    def test_background_shows_outside_and_under_the_volume(self):
        scene = s.mixed_mesh()
        black, win = s.render(scene, mapper("bvh"))
        black = s.rgb_array(black)
        background = np.array([0.2, 0.4, 0.6])
        win.GetRenderers().GetFirstRenderer().SetBackground(*background)
        win.Render()
        over = self.grab(win)
        empty = black.max(axis=2) == 0
        self.assertGreater(empty.mean(), 0.05, "some pixels show no volume")
        self.assertLess(empty.mean(), 0.95, "and some do")
        self.assertLessEqual(np.abs(over[empty] - background).max(), 1.5 / 255)
        # Premultiplied colour over the background: never darker than the volume alone, and brighter
        # where the volume is not opaque.
        self.assertGreaterEqual((over - black).min(), -1.5 / 255)
        self.assertGreater(float(np.mean(over[~empty] - black[~empty])), 0.01)

    def test_image_sample_distance_two_magnifies_a_quarter_image_in_place(self):
        scene = s.mixed_mesh()
        full = s.rgb_array(s.render(scene, mapper("bvh"))[0])
        m = mapper("bvh")
        m.SetImageSampleDistance(2.0)
        half = s.rgb_array(s.render(scene, m)[0])
        self.assertEqual(m.GetLastError(), "")
        rmse = float(np.sqrt(np.mean((half - full) ** 2)))
        # shifted by a pixel, the same image is further off than in place
        shifted = float(np.sqrt(np.mean((half[:, 1:] - full[:, :-1]) ** 2)))
        print("ImageSampleDistance 2 against 1: RMSE %.4f (shifted a pixel: %.4f)" % (rmse, shifted))
        self.assertLess(rmse, 0.03)
        self.assertLess(rmse, shifted)


class NoiseFree(unittest.TestCase):
    """The image does not depend on where the samples fall: renders with the samples jittered by two seeds
    and at the fixed phase (seed 0, the default) differ by at most 2/255 at every pixel where every pixel is
    traced (the stretches between samples are integrated, entries and exits run from the boundary), and by
    at most 4/255 with the default adaptive sampling (a corner a rounding step off may tip a block between
    interpolated and refined). And the default image is closer to the reference than projected
    tetrahedra's on the same scene."""

    def test_seeds_change_no_pixel_by_more_than_two(self):
        for make_scene in (s.mixed_mesh, s.fs8_wedges, s.angular_sector):
            for block, bound in ((1, 2.0), (16, 4.0)):
                scene = make_scene()
                images = []
                for seed in (0, 1, 2):
                    m = mapper("bvh")
                    m.SetAdaptiveBlockSize(block)
                    m.SetJitterSeed(seed)
                    images.append(s.rgb_array(s.render(scene, m)[0]))
                for seed, image in zip((1, 2), images[1:]):
                    with self.subTest(scene=scene.name, seed=seed, block=block):
                        self.assertLessEqual(round(float(np.abs(image - images[0]).max()) * 255), bound)

    def test_default_image_is_closer_to_the_reference_than_projected_tetrahedra(self):
        for make_scene in (s.mixed_mesh, s.disk_hexes):
            scene = make_scene()
            reference = s.rgb_array(s.read_png(os.path.join(BASELINES, scene.name + ".png")))
            ours = s.rgb_array(s.render(scene, mapper("bvh"))[0])
            tets = vtk.vtkDataSetTriangleFilter()
            tets.SetInputData(scene.grid)
            tets.Update()
            scene.grid = tets.GetOutput()
            pt = s.rgb_array(s.render(scene, vtk.vtkProjectedTetrahedraMapper())[0])
            rmse = {k: float(np.sqrt(np.mean((v - reference) ** 2))) for k, v in (("ours", ours), ("pt", pt))}
            print("%s: RMSE to the reference, ours %.4f, projected tetrahedra %.4f" % (scene.name, rmse["ours"], rmse["pt"]))
            with self.subTest(scene=scene.name):
                self.assertLess(rmse["ours"], rmse["pt"])


class CompositeInput(unittest.TestCase):
    """A multiblock (VTK's Exodus reader's output for disk_out_ref.ex2) and a partitioned dataset collection
    render as their merged grid does, through SetInputConnection and SetInputDataObject."""

    def render_input(self, connect):
        m = mapper("bvh")
        image, _ = s.render(s.disk_hexes(), m, connect=connect)
        self.assertEqual(m.GetLastError(), "")
        return s.rgb_array(image)

    def test_blocks_render_as_their_merged_grid(self):
        reader = vtk.vtkExodusIIReader()
        reader.SetFileName(t.data_file("disk_out_ref.ex2"))
        reader.UpdateInformation()
        reader.SetPointResultArrayStatus("Temp", 1)
        reader.Update()
        self.assertIsInstance(reader.GetOutput(), vtk.vtkMultiBlockDataSet)
        merged = s.rgb_array(s.render(s.disk_hexes(), mapper("bvh"))[0])
        self.assertGreater(merged.max(), 0.2)
        blocks = self.render_input(lambda m: m.SetInputConnection(reader.GetOutputPort()))
        self.assertLess(float(np.abs(blocks - merged).max()), 2.0 / 255)
        collection = vtk.vtkPartitionedDataSetCollection()
        collection.SetNumberOfPartitionedDataSets(1)
        part = vtk.vtkPartitionedDataSet()
        part.SetPartition(0, t.load("disk_out_ref.ex2"))
        collection.SetPartitionedDataSet(0, part)
        parts = self.render_input(lambda m: m.SetInputDataObject(collection))
        self.assertLess(float(np.abs(parts - merged).max()), 2.0 / 255)

    def test_a_surface_block_keeps_no_array_from_the_solid_ones(self):
        # The merge keeps the arrays every block has: a surface block (the mapper renders only 3D cells)
        # is left out of it, so the solid block's array still renders.
        blocks = vtk.vtkMultiBlockDataSet()
        blocks.SetBlock(0, s.mixed_mesh().grid)
        surface = vtk.vtkPolyData()
        surface.SetPoints(t.to_vtk_points(np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])))
        surface.Allocate(1)
        surface.InsertNextCell(vtk.VTK_TRIANGLE, 3, [0, 1, 2])
        blocks.SetBlock(1, surface)
        m = mapper("bvh")
        image = s.rgb_array(s.render(s.mixed_mesh(), m, connect=lambda mm: mm.SetInputDataObject(blocks))[0])
        self.assertEqual(m.GetLastError(), "")
        merged = s.rgb_array(s.render(s.mixed_mesh(), mapper("bvh"))[0])
        self.assertGreater(merged.max(), 0.2)
        self.assertLess(float(np.abs(image - merged).max()), 2.0 / 255)

    def test_blocks_without_cells_are_an_error(self):
        empty = vtk.vtkMultiBlockDataSet()
        empty.SetBlock(0, vtk.vtkUnstructuredGrid())
        m = mapper("bvh")
        m.GlobalWarningDisplayOff()
        _, win = s.render(s.mixed_mesh(), m, connect=lambda mm: mm.SetInputDataObject(empty))
        # (Uninitialised bounds: VTK culls the volume before the mapper renders; a direct render says why.)
        ren = win.GetRenderers().GetFirstRenderer()
        m.Render(ren, ren.GetVolumes().GetItemAsObject(0))
        self.assertIn("no block with 3D cells", m.GetLastError())


class Pieces(unittest.TestCase):
    """What parallel rendering relies on: a mesh cut in two along a plane of faces, each piece rendered
    alone (RGBA, premultiplied) and the two blended in visibility order, gives the whole mesh's image.
    Rays leave the front piece at its boundary and enter the back one at its own, so nothing is lost or
    counted twice where the pieces meet; what is left is each image's 8-bit rounding."""

    SIZE = 200

    def render(self, grid, method, region=None, step=0.025, whole=None):
        """`whole`: the whole mesh's bounds and mean cell size, where `grid` is a piece of it."""
        from vtkmodules.util.numpy_support import vtk_to_numpy
        m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
        m.SetMethod(method)
        m.SetInputData(grid)
        m.SetScalarModeToUsePointFieldData()
        m.SelectScalarArray("f")
        m.SetSampleDistance(step)
        if region:
            m.SetRegion(*region)
            m.UseRegionOn()
        else:
            m.SetAdaptiveBlockSize(1)  # the whole, every pixel traced, as a region render is by itself
        if whole:
            m.SetWholeBounds(*whole[0])
            m.UseWholeBoundsOn()
            m.SetWholeMeanCellSize(whole[1])
        otf = vtk.vtkPiecewiseFunction()
        otf.AddPoint(-1, 0.0)
        otf.AddPoint(2, 3.0)
        ctf = vtk.vtkColorTransferFunction()
        for v, c in ((-1, (0, 0, 1)), (0.5, (0, 1, 0)), (2, (1, 0, 0))):
            ctf.AddRGBPoint(v, *c)
        prop = vtk.vtkVolumeProperty()
        prop.SetScalarOpacity(otf)
        prop.SetColor(ctf)
        volume = vtk.vtkVolume()
        volume.SetMapper(m)
        volume.SetProperty(prop)
        ren = vtk.vtkRenderer()
        ren.AddVolume(volume)
        ren.SetBackgroundAlpha(0)
        win = vtk.vtkRenderWindow()
        win.SetOffScreenRendering(1)
        win.SetAlphaBitPlanes(1)
        win.SetSize(self.SIZE, self.SIZE)
        win.AddRenderer(ren)
        cam = ren.GetActiveCamera()
        cam.SetPosition(-2.0, 0.7, 1.5)  # the piece at x < 0.5 is in front
        cam.SetFocalPoint(0.5, 0.5, 0.5)
        cam.SetViewUp(0, 0, 1)
        ren.ResetCameraClippingRange()
        win.Render()
        self.assertEqual(m.GetLastError(), "")
        self.assertEqual(m.GetLastTracedFraction(), 1.0, "every pixel traced")
        self.last_step = m.GetEffectiveSampleDistance()
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(win)
        grab.SetInputBufferTypeToRGBA()
        grab.ReadFrontBufferOff()
        grab.Update()
        rgba = vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars())
        return rgba.reshape(self.SIZE, self.SIZE, 4).astype(np.float64) / 255.0

    def blend_error(self, front, back, whole):
        """The front image blended over the back one against the whole, in 1/255 (both must show)."""
        self.assertGreater(front[..., 3].max(), 0.3)
        self.assertGreater(back[..., 3].max(), 0.3)
        blended = front + (1 - front[..., 3:4]) * back
        return float(np.abs(blended - whole)[..., :3].max()) * 255

    def grid(self):
        grid = t.voxel_grid((21, 21, 21), spacing=(0.05, 0.05, 0.05))
        f = vtk.vtkDoubleArray()
        f.SetName("f")
        for i in range(grid.GetNumberOfPoints()):
            x, y, z = grid.GetPoint(i)
            f.InsertNextValue(np.sin(6 * x) * np.cos(5 * y) + z)
        grid.GetPointData().AddArray(f)
        return grid

    def test_pieces_blended_in_order_give_the_whole(self):
        grid = self.grid()
        pieces = []
        for front in (True, False):
            ids = vtk.vtkIdList()
            for c in range(grid.GetNumberOfCells()):
                b = grid.GetCell(c).GetBounds()
                if (b[0] + b[1] < 1.0) == front:
                    ids.InsertNextId(c)
            extract = vtk.vtkExtractCells()
            extract.SetInputData(grid)
            extract.SetCellList(ids)
            extract.Update()
            pieces.append(extract.GetOutput())
        for method in ("bvh", "rt-bvh", "shared-faces"):
            with self.subTest(method=method):
                whole = self.render(grid, method)
                a, b = (self.render(p, method) for p in pieces)
                self.assertGreater(whole[..., 3].max(), 0.5, "the volume shows")
                worst = self.blend_error(a, b, whole)
                self.assertLessEqual(worst, 3.0, "the pieces' blend against the whole, in 1/255")

    def piece(self, grid, keep):
        ids = vtk.vtkIdList()
        for c in range(grid.GetNumberOfCells()):
            if keep(grid.GetCell(c).GetBounds()):
                ids.InsertNextId(c)
        extract = vtk.vtkExtractCells()
        extract.SetInputData(grid)
        extract.SetCellList(ids)
        extract.Update()
        return extract.GetOutput()

    def test_pieces_of_the_whole_in_their_regions_give_the_whole(self):
        """What each rank renders in parallel ParaView: its piece (every cell meeting its region, boundary
        cells on both sides) clipped to its region, at the whole mesh's default step and along the whole
        mesh's sample lattice (the mapper's WholeBounds and WholeMeanCellSize, which the representation
        reduces over the ranks from their disjoint pieces). Blended in order: the whole mesh's image. The
        cells grow along x, so that each piece's own mean cell size is not the whole mesh's."""
        grid = self.grid()
        points = grid.GetPoints()
        for i in range(grid.GetNumberOfPoints()):
            x, y, z = points.GetPoint(i)
            points.SetPoint(i, x * (0.4 + 1.2 * x), y, z)
        grid.Modified()
        cut = 0.53  # through cells
        sizes = []
        for front in (True, False):  # the disjoint pieces the ranks held before the view's redistribution
            part = self.piece(grid, lambda b: ((b[0] + b[1]) / 2 < cut) == front)
            counted = vtk.reference(0)
            sizes.append((rqv.vtkUnstructuredGridVolumeRayQueryMapper.MeasureCellSizes(part, counted), int(counted)))
        whole = (grid.GetBounds(), sum(a for a, _ in sizes) / sum(n for _, n in sizes))
        front = self.piece(grid, lambda b: b[0] <= cut)
        back = self.piece(grid, lambda b: b[1] >= cut)
        self.assertLess(front.GetNumberOfCells() + back.GetNumberOfCells(), 2 * grid.GetNumberOfCells())
        for method in ("bvh", "rt-bvh"):
            with self.subTest(method=method):
                full = self.render(grid, method, step=0)
                whole_step = self.last_step
                self.render(front, method, (-1.0, cut, -1.0, 2.0, -1.0, 2.0), 0)
                self.assertLess(self.last_step, 0.9 * whole_step, "the front piece's own default step is finer")
                a = self.render(front, method, (-1.0, cut, -1.0, 2.0, -1.0, 2.0), 0, whole)
                self.assertAlmostEqual(self.last_step, whole_step, places=6)
                b = self.render(back, method, (cut, 2.0, -1.0, 2.0, -1.0, 2.0), 0, whole)
                self.assertAlmostEqual(self.last_step, whole_step, places=6)
                worst = self.blend_error(a, b, full)
                print(f"\npieces in their regions, {method}: {worst:.0f}/255", file=sys.stderr)
                # Each image is rounded to 8 bits twice (the marcher's, the window's).
                self.assertLessEqual(worst, 3.0, "the pieces' blend against the whole, in 1/255")

    def test_regions_blended_in_order_give_the_whole(self):
        """What the ParaView representation does in parallel (the mapper's Region): the whole mesh rendered
        once for each side of a plane, each render clipped to its side, blended in order, is the whole image.
        At a coarse step (0.2: four cells a step) stretches thinner than a step lie past the plane: each
        side's render starts at the plane itself, and values the split stretch as the unclipped ray has it."""
        grid = self.grid()
        for cut in (0.5, 0.53):  # on a plane of faces, and through cells
            for method in ("bvh", "rt-bvh"):
                with self.subTest(cut=cut, method=method):
                    whole = self.render(grid, method, step=0.2)
                    a = self.render(grid, method, (-1.0, cut, -1.0, 2.0, -1.0, 2.0), 0.2)
                    b = self.render(grid, method, (cut, 2.0, -1.0, 2.0, -1.0, 2.0), 0.2)
                    worst = self.blend_error(a, b, whole)
                    print(f"\nregions at x = {cut}, {method}: {worst:.0f}/255", file=sys.stderr)
                    self.assertLessEqual(worst, 4.0, "the regions' blend against the whole, in 1/255")


class BadInput(unittest.TestCase):
    def render_error(self, grid, array="field", cell=False, method="bvh"):
        scene = s.mixed_mesh()
        scene.grid = grid
        scene.array = array
        scene.cell_data = cell
        m = mapper(method)
        m.GlobalWarningDisplayOff()
        s.render(scene, m)
        return m.GetLastError()

    def test_no_vulkan_device_is_an_error_not_a_crash(self):
        # RQV_DEVICE=gpu where there is no GPU (CI): the locator's auto would fall back to host, which cannot
        # render; the mapper must say so. (On a GPU machine it renders.)
        script = textwrap.dedent("""
            import rayqueryvolume as rqv, rqv_scenes as s
            m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
            m.GlobalWarningDisplayOff()
            s.render(s.mixed_mesh(), m)
            print("device:", m.GetDeviceDescription())
            print("error:", m.GetLastError())
            """)
        p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                           env=dict(os.environ, RQV_DEVICE="gpu"))
        self.assertEqual(p.returncode, 0, p.stderr[-2000:])
        if "device: \n" in p.stdout:  # no device
            self.assertIn("no usable Vulkan device", p.stdout)
        else:
            self.assertIn("error: \n", p.stdout)

    def test_host_methods_do_not_render(self):
        for method in ("host", "reference"):
            with self.subTest(method=method):
                self.assertIn("cannot render", self.render_error(s.mixed_mesh().grid, method=method))

    def test_polyhedra_and_prisms_render_as_vtk_draws_them(self):
        # Decomposed into tets (VTK's Triangulate); against VTK's ray caster on the tetrahedralised grid.
        for name, array, cells, tolerance in (("polyhedron2pieces.vtu", None, False, 0.015),
                                              ("PentaHexa.vtk", "scalar1", True, 0.03)):
            with self.subTest(name=name):
                grid = t.load(name)
                if array is None:
                    t.add_point_field(grid, "generated")
                    array = "generated"
                scene = s._field_scene(name, grid, array, cell_data=cells)
                m = mapper("bvh")
                m.GlobalWarningDisplayOff()
                ours = s.rgb_array(s.render(scene, m)[0])
                self.assertEqual(m.GetLastError(), "")
                self.assertIn("decomposed into tetrahedra", m.GetWarnings())
                tets = vtk.vtkDataSetTriangleFilter()
                tets.SetInputData(grid)
                tets.Update()
                scene.grid = tets.GetOutput()
                vtk_mapper = vtk.vtkUnstructuredGridVolumeRayCastMapper()
                vtk_mapper.SetRayIntegrator(vtk.vtkUnstructuredGridHomogeneousRayIntegrator() if cells
                                            else vtk.vtkUnstructuredGridLinearRayIntegrator())
                vtk_mapper.GlobalWarningDisplayOff()
                theirs = s.rgb_array(s.render(scene, vtk_mapper)[0])
                self.assertGreater(ours.max(), 0.3)
                self.assertLess(float(np.sqrt(np.mean((ours - theirs) ** 2))), tolerance)

    def test_missing_array(self):
        self.assertEqual("no point array named nope to render",
                         self.render_error(t.procedural("mixed", Resolution=4), array="nope"))

    def test_empty_grid(self):
        self.assertIn("empty", self.render_error(vtk.vtkUnstructuredGrid()))

    def test_quadratic_cells_render_by_their_corners(self):
        grid = t.load("kiefer_quadratic_tets.vtu")
        array = grid.GetCellData().GetArrayName(0)
        scene = s.Scene("quadratic", grid, array, True, s.can_cell_data().prop)
        m = mapper("bvh")
        m.GlobalWarningDisplayOff()
        image, _ = s.render(scene, m)
        self.assertEqual(m.GetLastError(), "")
        self.assertIn("linear corners", m.GetWarnings())
        self.assertGreater(s.rgb_array(image).max(), 0.0, "something was drawn")

    def test_image_data_input_is_refused_without_a_crash(self):
        image = vtk.vtkImageData()
        image.SetDimensions(4, 4, 4)
        m = mapper("bvh")
        m.GlobalWarningDisplayOff()
        out = vtk.vtkOutputWindow.GetInstance()
        out.SetDisplayModeToNever() if hasattr(out, "SetDisplayModeToNever") else None
        m.SetInputData(image)  # the pipeline refuses the type: VTK's usual error, no render
        volume = vtk.vtkVolume()
        volume.SetMapper(m)
        ren = vtk.vtkRenderer()
        ren.AddVolume(volume)
        win = vtk.vtkRenderWindow()
        win.SetOffScreenRendering(1)
        win.SetSize(64, 64)
        win.AddRenderer(ren)
        win.Render()
        self.assertIsNone(m.GetInput())


if __name__ == "__main__":
    unittest.main()
