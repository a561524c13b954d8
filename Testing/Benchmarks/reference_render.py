"""Reference volume renderer: the ground truth for image errors (benchmarks) and image-test baselines.

Every camera ray is sampled at a fine, fixed step with vtkProbeFilter (vtkStaticCellLocator) in double, and
the samples are composited front to back with the same transfer functions a vtkVolumeProperty holds, in the
opacity model of VTK's unstructured-grid mappers (vtkProjectedTetrahedraMapper, the ray integrators of
vtkUnstructuredGridVolumeRayCastMapper): the scalar opacity is an attenuation per
ScalarOpacityUnitDistance, unclamped, so a stretch of length `step` at scalar s has

    alpha_i = 1 - exp(-step * opacity(s_i) / ScalarOpacityUnitDistance)
    C += T * alpha_i * colour(s_i);   T *= 1 - alpha_i

Samples outside the mesh (vtkValidPointMask 0) add nothing. A ray stops once its transmittance is below
`stop_transmittance` (1e-4: what it leaves out is at most 1e-4 of full intensity).

    import reference_render as rr
    rgba = rr.render(grid, "field", rr.Camera.from_vtk(renderer.GetActiveCamera()), (w, h),
                     volume_property=prop, step=0.002)
    rgb = rr.over(rgba, background=(0, 0, 0))   # what VTK shows over its background

The result is float32, shape (height, width, 4), premultiplied colour and alpha, row 0 at the BOTTOM of the
picture (vtkWindowToImageFilter's order; np.flipud for the usual top-down image). Pixel (i, j) is sampled
through its centre, as VTK's ray casters do. Transfer functions are tabulated on `table_size` entries over
their joint range (linear between entries, clamped outside, like VTK's mappers); memory stays bounded by
probing at most `batch_points` points per vtkProbeFilter call.
"""
import math
from dataclasses import dataclass

import numpy as np
import vtk
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy


@dataclass
class Camera:
    position: tuple
    focal_point: tuple
    view_up: tuple
    view_angle: float = 30.0  # degrees, vertical (vtkCamera's ViewAngle)
    parallel: bool = False
    parallel_scale: float = 1.0  # half the picture's height in world units, when parallel

    @staticmethod
    def from_vtk(cam):
        return Camera(tuple(cam.GetPosition()), tuple(cam.GetFocalPoint()), tuple(cam.GetViewUp()),
                      cam.GetViewAngle(), bool(cam.GetParallelProjection()), cam.GetParallelScale())

    def apply(self, cam):
        """Sets a vtkCamera to this camera (so VTK renders the same view)."""
        cam.SetPosition(*self.position)
        cam.SetFocalPoint(*self.focal_point)
        cam.SetViewUp(*self.view_up)
        cam.SetViewAngle(self.view_angle)
        cam.SetParallelProjection(int(self.parallel))
        cam.SetParallelScale(self.parallel_scale)
        return cam

    @staticmethod
    def looking_at(bounds, azimuth=30.0, elevation=20.0, view_angle=30.0, distance_factor=1.0):
        """A camera looking at the centre of bounds (xmin, xmax, ymin, ymax, zmin, zmax) from the given
        angles, far enough back that the bounding sphere fills the view (distance_factor 1)."""
        b = np.asarray(bounds, dtype=float).reshape(3, 2)
        centre = b.mean(axis=1)
        radius = 0.5 * np.linalg.norm(b[:, 1] - b[:, 0])
        az, el = math.radians(azimuth), math.radians(elevation)
        direction = np.array([math.cos(el) * math.sin(az), -math.cos(el) * math.cos(az), math.sin(el)])
        distance = distance_factor * radius / math.sin(math.radians(view_angle) / 2)
        return Camera(tuple(centre + distance * direction), tuple(centre), (0.0, 0.0, 1.0), view_angle)


def camera_rays(camera, size):
    """(origins, directions) of one ray per pixel, (h*w, 3) each, row 0 at the bottom; directions unit."""
    w, h = size
    pos = np.asarray(camera.position, dtype=float)
    focal = np.asarray(camera.focal_point, dtype=float)
    forward = focal - pos
    distance = np.linalg.norm(forward)
    forward /= distance
    up = np.asarray(camera.view_up, dtype=float)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    aspect = w / h
    x = (2 * (np.arange(w) + 0.5) / w - 1) * aspect  # normalised device coordinates, scaled to the height
    y = 2 * (np.arange(h) + 0.5) / h - 1
    xx, yy = np.meshgrid(x, y)  # row 0: y = -1 (bottom)
    xx, yy = xx.ravel(), yy.ravel()
    if camera.parallel:
        s = camera.parallel_scale
        origins = pos[None, :] + s * (xx[:, None] * right[None, :] + yy[:, None] * up[None, :])
        directions = np.repeat(forward[None, :], len(xx), axis=0)
    else:
        t = math.tan(math.radians(camera.view_angle) / 2)
        directions = forward[None, :] + t * (xx[:, None] * right[None, :] + yy[:, None] * up[None, :])
        directions /= np.linalg.norm(directions, axis=1)[:, None]
        origins = np.repeat(pos[None, :], len(xx), axis=0)
    return origins, directions


def _slab(origins, directions, bounds):
    """Entry and exit distances of each ray through the axis-aligned box (entry > exit: a miss)."""
    b = np.asarray(bounds, dtype=float).reshape(3, 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / directions
        t1 = (b[:, 0][None, :] - origins) * inv
        t2 = (b[:, 1][None, :] - origins) * inv
    lo = np.where(np.isnan(t1), -np.inf, np.minimum(t1, t2))
    hi = np.where(np.isnan(t2), np.inf, np.maximum(t1, t2))
    return np.maximum(lo.max(axis=1), 0.0), hi.min(axis=1)


class TransferFunction:
    """Colour and scalar opacity (a vtkColorTransferFunction and a vtkPiecewiseFunction) tabulated finely."""

    def __init__(self, color, opacity, unit_distance=1.0, table_size=65536):
        lo = min(color.GetRange()[0], opacity.GetRange()[0])
        hi = max(color.GetRange()[1], opacity.GetRange()[1])
        if hi <= lo:
            hi = lo + 1.0
        self.lo, self.hi, self.n = lo, hi, table_size
        rgb = np.zeros(3 * table_size)
        color.GetTable(lo, hi, table_size, rgb)
        self.rgb = rgb.reshape(table_size, 3)
        a = np.zeros(table_size)
        opacity.GetTable(lo, hi, table_size, a)
        self.alpha = a
        self.unit_distance = unit_distance

    @staticmethod
    def from_property(prop, table_size=65536):
        return TransferFunction(prop.GetRGBTransferFunction(0), prop.GetScalarOpacity(0),
                                prop.GetScalarOpacityUnitDistance(0), table_size)

    def lookup(self, s):
        """(rgb (n, 3), opacity (n,)) at scalars s, linear between table entries, clamped."""
        x = np.clip((s - self.lo) / (self.hi - self.lo) * (self.n - 1), 0, self.n - 1)
        i = np.minimum(x.astype(np.int64), self.n - 2)
        f = (x - i)[:, None]
        rgb = self.rgb[i] * (1 - f) + self.rgb[i + 1] * f
        a = self.alpha[i] * (1 - f[:, 0]) + self.alpha[i + 1] * f[:, 0]
        return rgb, a


class Prober:
    """vtkProbeFilter over one grid and one array (as double), its vtkStaticCellLocator built once."""

    def __init__(self, grid, array, association="points"):
        source = vtk.vtkUnstructuredGrid()
        source.CopyStructure(grid)
        data = grid.GetPointData() if association == "points" else grid.GetCellData()
        original = data.GetArray(array)
        if original is None:
            raise ValueError("no %s array %r" % (association, array))
        values = vtk_to_numpy(original).astype(np.float64)
        if values.ndim > 1:
            values = np.linalg.norm(values, axis=1)  # the magnitude at each point, as the mappers colour
        arr = numpy_to_vtk(values, deep=1)
        arr.SetName("s")
        (source.GetPointData() if association == "points" else source.GetCellData()).AddArray(arr)
        self.association = association
        self.source = source
        self.locator = vtk.vtkStaticCellLocator()
        self.locator.SetDataSet(source)
        self.locator.BuildLocator()
        self.strategy = vtk.vtkCellLocatorStrategy()
        self.strategy.SetCellLocator(self.locator)
        self.probe = vtk.vtkProbeFilter()
        self.probe.SetSourceData(source)
        self.probe.SetFindCellStrategy(self.strategy)
        self.probe.PassPointArraysOff()
        self.points = 0

    def __call__(self, xyz):
        """(values, valid) at the points (n, 3) in double."""
        poly = vtk.vtkPolyData()
        pts = vtk.vtkPoints()
        pts.SetDataTypeToDouble()
        pts.SetData(numpy_to_vtk(np.ascontiguousarray(xyz, dtype=np.float64), deep=1))
        poly.SetPoints(pts)
        self.probe.SetInputData(poly)
        self.probe.Update()
        out = self.probe.GetOutput().GetPointData()
        valid = vtk_to_numpy(out.GetArray("vtkValidPointMask")).astype(bool)
        values = vtk_to_numpy(out.GetArray("s")).astype(np.float64)
        self.points += len(xyz)
        return values, valid


def render(grid, array, camera, size, step, association="points", volume_property=None, color=None,
           opacity=None, unit_distance=1.0, stop_transmittance=1e-4, batch_points=2_000_000,
           table_size=65536, progress=None):
    """The reference image (see the module's doc): float32 (h, w, 4) premultiplied RGBA, row 0 at the bottom.
    Give either volume_property, or color (vtkColorTransferFunction), opacity (vtkPiecewiseFunction) and
    unit_distance. step is in world units."""
    if volume_property is not None:
        tf = TransferFunction.from_property(volume_property, table_size)
    else:
        tf = TransferFunction(color, opacity, unit_distance, table_size)
    if isinstance(camera, vtk.vtkCamera):
        camera = Camera.from_vtk(camera)
    w, h = size
    origins, directions = camera_rays(camera, size)
    bounds = np.array(grid.GetBounds(), dtype=float)
    pad = 1e-9 * max(1.0, np.abs(bounds).max())
    bounds[0::2] -= pad
    bounds[1::2] += pad
    t_in, t_out = _slab(origins, directions, bounds)
    colour = np.zeros((w * h, 3))
    transmit = np.ones(w * h)
    active = np.nonzero(t_in < t_out)[0]
    k = np.zeros(w * h, dtype=np.int64)  # next sample index of each ray
    prober = Prober(grid, array, association)
    attenuation_length = step / tf.unit_distance
    while len(active):
        # as many steps for every active ray as the batch allows
        steps = max(1, batch_points // len(active))
        ks = k[active][:, None] + np.arange(steps)[None, :]
        t = t_in[active][:, None] + (ks + 0.5) * step
        inside = t < t_out[active][:, None]
        xyz = origins[active][:, None, :] + t[:, :, None] * directions[active][:, None, :]
        flat = inside.ravel()
        values = np.zeros(flat.shape)
        valid = np.zeros(flat.shape, dtype=bool)
        if flat.any():
            v, ok = prober(xyz.reshape(-1, 3)[flat])
            values[flat] = v
            valid[flat] = ok
        values = values.reshape(len(active), steps)
        valid = valid.reshape(len(active), steps)
        rgb, a = tf.lookup(values.ravel())
        alpha = np.where(valid.ravel(), -np.expm1(-np.maximum(a, 0.0) * attenuation_length), 0.0)
        alpha = alpha.reshape(len(active), steps)
        rgb = rgb.reshape(len(active), steps, 3)
        # front to back within the batch: transmittance before each sample
        before = np.cumprod(np.concatenate([np.ones((len(active), 1)), 1.0 - alpha[:, :-1]], axis=1), axis=1)
        before *= transmit[active][:, None]
        colour[active] += np.einsum("rs,rsc->rc", before * alpha, rgb)
        transmit[active] = before[:, -1] * (1.0 - alpha[:, -1])
        k[active] += steps
        done = (transmit[active] < stop_transmittance) | ~inside[:, -1]
        active = active[~done]
        if progress:
            progress(len(active), prober.points)
    rgba = np.concatenate([colour, (1.0 - transmit)[:, None]], axis=1).reshape(h, w, 4)
    return rgba.astype(np.float32)


def over(rgba, background=(0.0, 0.0, 0.0)):
    """Premultiplied RGBA over an opaque background: the RGB VTK shows."""
    bg = np.asarray(background, dtype=np.float32)[None, None, :]
    return rgba[..., :3] + (1.0 - rgba[..., 3:4]) * bg


def image_error(rgb, reference_rgb, mask=None):
    """(RMSE, max) of |rgb - reference| over all channels, both in [0, 1] (optionally only where mask)."""
    d = np.abs(np.asarray(rgb, dtype=np.float64) - np.asarray(reference_rgb, dtype=np.float64))
    if mask is not None:
        d = d[mask]
    return float(np.sqrt(np.mean(d ** 2))), float(d.max())
