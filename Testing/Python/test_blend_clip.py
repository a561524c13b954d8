"""Beyond VTK's unstructured mappers: the blend modes of vtkVolumeMapper (maximum, minimum and average
intensity, additive), clipping planes and shading, against VTK's image ray caster (vtkGPUVolumeRayCastMapper) on
the same field resampled to a fine image (vtkResampleToImage), in the same run, on a tet mesh and on a
mixed mesh. Each mode's RMSE must stay within BOUND times the plain composite comparison's (what the two
representations differ by anyway: the resampling, VTK's opacity correction against ours), and each setting
must visibly change the image.

The resampled image holds a value outside the mesh too; each mode gets one there that VTK's mapper must
not take for the mesh: the bottom of the scalar range, transparent (and outside AverageIPScalarRange) for
composite, maximum, average and additive; the top, transparent in minimum intensity's transfer function."""
import unittest

import numpy as np
import vtk
from vtkmodules.util.numpy_support import vtk_to_numpy

import rayqueryvolume as rqv
import rqv_scenes as s

SIZE = 160
RESOLUTION = 128
BOUND = 2.5   # times the composite RMSE
FLOOR = 0.01  # an RMSE bound never below this
VISIBLE = 0.02  # a setting changes the image by at least this RMSE


_SCENES, _IMAGES = {}, {}


def scenes():
    if not _SCENES:
        _SCENES.update({"tets": s.iron_protein(), "mixed": s.mixed_mesh()})
    return _SCENES


def property_for(scene, mode):
    """The scene's colours; an opacity that leaves the bottom of the range transparent (the top for
    minimum intensity), scaled down for additive, whose sum would saturate otherwise."""
    values = scene.grid.GetPointData().GetArray(scene.array)
    lo, hi = values.GetRange()
    prop = vtk.vtkVolumeProperty()
    prop.DeepCopy(scene.prop)
    otf = vtk.vtkPiecewiseFunction()
    scale = 0.08 if mode == 4 else 1.0
    if mode == 2:
        otf.AddPoint(lo, 0.8)
        otf.AddPoint(lo + 0.5 * (hi - lo), 0.3)
        otf.AddPoint(hi, 0.0)
    else:
        otf.AddPoint(lo, 0.0)
        otf.AddPoint(lo + 0.3 * (hi - lo), 0.15 * scale)
        otf.AddPoint(hi, 0.6 * scale)
    prop.SetScalarOpacity(otf)
    prop.SetScalarOpacityUnitDistance(diagonal(scene.grid) / 40)
    return prop, lo, hi


def diagonal(grid):
    b = np.array(grid.GetBounds()).reshape(3, 2)
    return float(np.linalg.norm(b[:, 1] - b[:, 0]))


def resampled(scene, fill):
    key = (scene.name, fill)
    if key not in _IMAGES:
        _IMAGES[key] = _resampled(scene, fill)
    return _IMAGES[key]


def _resampled(scene, fill):
    resample = vtk.vtkResampleToImage()
    resample.SetInputDataObject(scene.grid)
    resample.SetSamplingDimensions(RESOLUTION, RESOLUTION, RESOLUTION)
    resample.Update()
    image = vtk.vtkImageData()
    image.DeepCopy(resample.GetOutput())
    pd = image.GetPointData()
    values = vtk_to_numpy(pd.GetArray(scene.array))
    mask = vtk_to_numpy(pd.GetArray("vtkValidPointMask"))
    values[mask == 0] = fill
    pd.GetArray(scene.array).Modified()
    pd.SetActiveScalars(scene.array)
    return image


def crop_box(scene):
    """The middle of the mesh's box: a third of it cut off along x, a fifth along z."""
    b = scene.grid.GetBounds()
    return (b[0] + (b[1] - b[0]) / 3, b[1], b[2], b[3], b[4], b[5] - (b[5] - b[4]) / 5)


def render(scene, mapper, data, prop, mode, clip, crop=False):
    """rqv_scenes.render of the scene with `prop`, `mapper` given `data`, in blend mode `mode`, clipped or
    not, cropped to crop_box or not."""
    import dataclasses
    mapper.SetBlendMode(mode)
    if crop:
        mapper.CroppingOn()
        mapper.SetCroppingRegionPlanes(*crop_box(scene))
    if clip:
        plane = vtk.vtkPlane()
        plane.SetOrigin(*scene.grid.GetCenter())
        plane.SetNormal(1.0, 0.3, 0.2)
        mapper.AddClippingPlane(plane)
    view = dataclasses.replace(scene, prop=prop, actors=[], size=SIZE)
    return s.rgb_array(s.render(view, mapper, connect=lambda m: m.SetInputData(data))[0])


def mean_cell_size(grid):
    """The mapper's mean cell size (its gradient opacity's length): the mean of the cells' longest box sides."""
    n = grid.GetNumberOfCells()
    sides = [max(b[1] - b[0], b[3] - b[2], b[5] - b[4])
             for b in (grid.GetCell(c).GetBounds() for c in range(0, n, max(1, n // 100000)))]
    return float(np.mean(sides))


def step_gradient_opacity(prop, span, scale):
    """A gradient opacity that drops small gradients: 0 up to 0.02 of the scalar range `span`, 1 from 0.05.
    The argument is |grad f| times a length in scalar units, at most a quarter of the range (VTK's image
    mapper: the voxels' mean spacing; ours: the mean cell size): `scale` is the ratio of the two lengths, so
    that both drop the same gradients."""
    go = vtk.vtkPiecewiseFunction()
    go.AddPoint(0.0, 0.0)
    go.AddPoint(0.02 * span * scale, 0.0)
    go.AddPoint(0.05 * span * scale, 1.0)
    go.AddPoint(0.25 * span, 1.0)
    prop.SetGradientOpacity(go)


def pair(name, mode, clip=False, shade=False, crop=False, gradient=False):
    """(VTK's image, ours, the error ours reported) for one scene, mode, clipping, shading and gradient
    opacity."""
    scene = scenes()[name]
    prop, lo, hi = property_for(scene, mode)
    if shade:
        prop.ShadeOn()
        prop.SetAmbient(0.2)
        prop.SetDiffuse(0.7)
        prop.SetSpecular(0.3)
        prop.SetSpecularPower(20.0)
    step = diagonal(scene.grid) / 300
    gpu = vtk.vtkGPUVolumeRayCastMapper()
    gpu.AutoAdjustSampleDistancesOff()
    gpu.SetSampleDistance(step)
    gpu.SetAverageIPScalarRange(lo + 1e-6 * (hi - lo), hi)
    image = resampled(scene, hi if mode == 2 else lo)
    ours_prop = prop
    if gradient:
        ours_prop = vtk.vtkVolumeProperty()
        ours_prop.DeepCopy(prop)
        step_gradient_opacity(ours_prop, hi - lo, 1.0)
        step_gradient_opacity(prop, hi - lo, float(np.mean(image.GetSpacing())) / mean_cell_size(scene.grid))
    theirs = render(scene, gpu, image, prop, mode, clip, crop)
    mapper = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
    mapper.SetSampleDistance(step)
    mapper.SetAverageIPScalarRange(lo + 1e-6 * (hi - lo), hi)
    ours = render(scenes()[name], mapper, scene.grid, ours_prop, mode, clip, crop)
    return theirs, ours, mapper.GetLastError()


def rmse(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)))


class BlendModesAndClipping(unittest.TestCase):
    composite = {}

    def bound(self, name):
        if name not in self.composite:
            theirs, ours, error = pair(name, 0)
            self.assertEqual(error, "")
            self.composite[name] = (rmse(theirs, ours), ours)
        return max(FLOOR, BOUND * self.composite[name][0])

    def check(self, mode, clip=False, shade=False, crop=False, gradient=False):
        for name in ("tets", "mixed"):
            with self.subTest(scene=name):
                bound = self.bound(name)
                theirs, ours, error = pair(name, mode, clip, shade, crop, gradient)
                self.assertEqual(error, "")
                e = rmse(theirs, ours)
                change = rmse(ours, self.composite[name][1])
                print("%s mode %d clip %s shade %s: RMSE to VTK's image mapper %.4f (bound %.4f), against composite %.4f"
                      % (name, mode, clip, shade, e, bound, change), flush=True)
                self.assertLess(e, bound)
                self.assertGreater(change, VISIBLE, "the setting changes the image")
                if mode != vtk.vtkVolumeMapper.MINIMUM_INTENSITY_BLEND:  # (the minimum's colour is black on ironProt)
                    self.assertGreater(ours.max(), 0.1, "something shows")

    def test_maximum_intensity(self):
        self.check(vtk.vtkVolumeMapper.MAXIMUM_INTENSITY_BLEND)

    def test_minimum_intensity(self):
        self.check(vtk.vtkVolumeMapper.MINIMUM_INTENSITY_BLEND)

    def test_average_intensity(self):
        self.check(vtk.vtkVolumeMapper.AVERAGE_INTENSITY_BLEND)

    def test_additive(self):
        self.check(vtk.vtkVolumeMapper.ADDITIVE_BLEND)

    def test_clipping_plane(self):
        self.check(vtk.vtkVolumeMapper.COMPOSITE_BLEND, clip=True)

    def test_clipping_with_maximum_intensity(self):
        self.check(vtk.vtkVolumeMapper.MAXIMUM_INTENSITY_BLEND, clip=True)

    def test_cropping(self):
        self.check(vtk.vtkVolumeMapper.COMPOSITE_BLEND, crop=True)
        # The subvolume is six half-spaces: the same image as the equivalent clipping planes.
        scene = scenes()["mixed"]
        prop, _, _ = property_for(scene, 0)
        cropped = render(scene, rqv.vtkUnstructuredGridVolumeRayQueryMapper(), scene.grid, prop, 0, False, True)
        planes = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
        box = crop_box(scene)
        for axis in range(3):
            for side, sign in ((0, 1.0), (1, -1.0)):
                plane = vtk.vtkPlane()
                origin, normal = [0.0] * 3, [0.0] * 3
                origin[axis], normal[axis] = box[2 * axis + side], sign
                plane.SetOrigin(*origin)
                plane.SetNormal(*normal)
                planes.AddClippingPlane(plane)
        clipped = render(scene, planes, scene.grid, prop, 0, False)
        self.assertEqual(float(np.abs(cropped - clipped).max()), 0.0)
        other = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
        other.GlobalWarningDisplayOff()
        other.SetCroppingRegionFlags(0x0000002)
        render(scene, other, scene.grid, prop, 0, False, True)
        self.assertIn("cropping region flags", other.GetLastError())

    def test_shading(self):
        # The gradient of the interpolated field in the cell (constant in a tet, from the shape functions'
        # derivatives elsewhere) against VTK's central differences on the image.
        self.check(vtk.vtkVolumeMapper.COMPOSITE_BLEND, shade=True)

    def test_gradient_opacity_against_vtk(self):
        # A step that drops small gradients, given to each mapper in its own argument.
        self.check(vtk.vtkVolumeMapper.COMPOSITE_BLEND, gradient=True)

    def test_gradient_opacity(self):
        # The attenuation times a function of the gradient's magnitude times the mean cell size (VTK's
        # image mappers' argument, with a voxel's spacing; test_gradient_opacity_against_vtk compares the
        # two). A constant function of 0.5 is the scalar opacity's unit distance doubled, exactly; a step
        # that drops small gradients changes the image.
        for name in ("tets", "mixed"):
            with self.subTest(scene=name):
                scene = scenes()[name]

                _, lo, hi = property_for(scene, 0)

                def image(configure):
                    prop, _, _ = property_for(scene, 0)
                    configure(prop)
                    mapper = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
                    picture = render(scene, mapper, scene.grid, prop, 0, False)
                    self.assertEqual(mapper.GetLastError(), "")
                    return picture

                def constant(prop, value=0.5):
                    go = vtk.vtkPiecewiseFunction()
                    go.AddPoint(0.0, value)
                    go.AddPoint(1.0, value)
                    prop.SetGradientOpacity(go)

                def step(prop):
                    step_gradient_opacity(prop, hi - lo, 1.0)

                plain = image(lambda prop: None)
                halved = image(constant)
                doubled = image(lambda prop: prop.SetScalarOpacityUnitDistance(2 * prop.GetScalarOpacityUnitDistance()))
                self.assertLess(float(np.abs(halved - doubled).max()), 2.5 / 255, "0.5 everywhere is twice the unit distance")
                self.assertGreater(rmse(halved, plain), VISIBLE)
                self.assertGreater(rmse(image(step), plain), VISIBLE, "dropping small gradients shows")

    def test_unknown_blend_mode_is_an_error(self):
        scene = scenes()["mixed"]
        mapper = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
        mapper.GlobalWarningDisplayOff()
        prop, _, _ = property_for(scene, 0)
        render(scene, mapper, scene.grid, prop, 6, False)  # vtkVolumeMapper's SLICE_BLEND
        self.assertIn("blend mode 6", mapper.GetLastError())


if __name__ == "__main__":
    unittest.main()
