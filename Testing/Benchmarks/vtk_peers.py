"""The VTK peers the benchmarks measure against: vtkProbeFilter (vtkStaticCellLocator) for point queries, and
VTK 9.2's three unstructured-grid volume mappers for frames (offscreen, needs an X display: ./rqv bench
starts Xvfb)."""
import time

import numpy as np
import vtk
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy

import meshes

# name -> (class, needs tetrahedra)
MAPPERS = {
    "vtk-bunyk-raycast": (vtk.vtkUnstructuredGridVolumeRayCastMapper, True),
    "vtk-projected-tetra": (vtk.vtkProjectedTetrahedraMapper, True),
    "vtk-zsweep": (vtk.vtkUnstructuredGridVolumeZSweepMapper, False),
}


def probe_rate(grid, array, xyz, association="points", repeat=1):
    """vtkProbeFilter + vtkStaticCellLocator on the points: (locator build seconds, best probe seconds with the
    locator already built, valid fraction). Only the one array is probed (as double)."""
    source = vtk.vtkUnstructuredGrid()
    source.CopyStructure(grid)
    data = grid.GetPointData() if association == "points" else grid.GetCellData()
    values = vtk_to_numpy(data.GetArray(array)).astype(np.float64)
    if values.ndim > 1:
        values = np.linalg.norm(values, axis=1)
    arr = numpy_to_vtk(values, deep=1)
    arr.SetName("s")
    (source.GetPointData() if association == "points" else source.GetCellData()).AddArray(arr)
    loc = vtk.vtkStaticCellLocator()
    loc.SetDataSet(source)
    t0 = time.perf_counter()
    loc.BuildLocator()
    build = time.perf_counter() - t0
    strategy = vtk.vtkCellLocatorStrategy()
    strategy.SetCellLocator(loc)
    poly = vtk.vtkPolyData()
    pts = vtk.vtkPoints()
    pts.SetDataTypeToDouble()
    pts.SetData(numpy_to_vtk(np.ascontiguousarray(xyz, dtype=np.float64), deep=1))
    poly.SetPoints(pts)
    best = 1e30
    valid = 0.0
    for _ in range(repeat):
        probe = vtk.vtkProbeFilter()
        probe.SetSourceData(source)
        probe.SetFindCellStrategy(strategy)
        probe.SetInputData(poly)
        t0 = time.perf_counter()
        probe.Update()
        best = min(best, time.perf_counter() - t0)
        valid = float(vtk_to_numpy(probe.GetOutput().GetPointData().GetArray("vtkValidPointMask")).mean())
    return build, best, valid


def volume_property(scalar_range, unit_distance):
    """The benchmarks' transfer functions: a cool-to-warm colour map and an opacity ramp with a bump."""
    lo, hi = scalar_range
    span = hi - lo if hi > lo else 1.0
    color = vtk.vtkColorTransferFunction()
    for f, r, g, b in ((0.0, 0.23, 0.30, 0.75), (0.35, 0.55, 0.69, 0.99), (0.5, 0.87, 0.87, 0.87),
                       (0.65, 0.96, 0.60, 0.48), (1.0, 0.71, 0.02, 0.15)):
        color.AddRGBPoint(lo + f * span, r, g, b)
    opacity = vtk.vtkPiecewiseFunction()
    for f, a in ((0.0, 0.0), (0.2, 0.02), (0.5, 0.15), (0.7, 0.5), (0.85, 0.2), (1.0, 0.8)):
        opacity.AddPoint(lo + f * span, a)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(unit_distance)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()
    return prop


def make_window(size):
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(*size)
    win.SetMultiSamples(0)
    ren = vtk.vtkRenderer()
    ren.SetBackground(0, 0, 0)
    win.AddRenderer(ren)
    return win, ren


def grab(win):
    w2i = vtk.vtkWindowToImageFilter()
    w2i.SetInput(win)
    w2i.SetInputBufferTypeToRGB()
    w2i.ReadFrontBufferOff()
    w2i.Update()
    img = w2i.GetOutput()
    w, h, _ = img.GetDimensions()
    rgb = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, 3)
    return rgb.astype(np.float32) / 255.0  # row 0 at the bottom, as the reference


def render_frames(mapper_name, grid, array, association, camera, size, prop, frames=3, warmup=1,
                  time_limit=None, desired_update_rate=None):
    """Steady-state seconds a frame (the median of `frames` after `warmup`), the first frame's seconds (it
    includes the mapper's preprocessing), and the image (float RGB, row 0 at the bottom). With
    `desired_update_rate`, the window's (frames/s, as ParaView sets it while the mouse moves): the volume's
    allocated render time follows it, and the image is the last such frame."""
    cls, tets_only = MAPPERS[mapper_name]
    data = meshes.tetrahedralise(grid) if tets_only else grid
    win, ren = make_window(size)
    if desired_update_rate:
        win.SetDesiredUpdateRate(desired_update_rate)
    mapper = cls()
    mapper.SetInputData(data)
    if association == "points":
        mapper.SetScalarModeToUsePointFieldData()
    else:
        mapper.SetScalarModeToUseCellFieldData()
    mapper.SelectScalarArray(array)
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    ren.AddVolume(volume)
    camera.apply(ren.GetActiveCamera())
    ren.ResetCameraClippingRange()
    times = []
    t0 = time.perf_counter()
    win.Render()
    first = time.perf_counter() - t0
    for i in range(warmup - 1 + frames):
        if time_limit and sum(times) + first > time_limit and len(times) >= 1:
            break
        # a tiny camera change so no mapper can reuse the last frame
        ren.GetActiveCamera().Azimuth(1e-3 if i % 2 == 0 else -1e-3)
        t0 = time.perf_counter()
        win.Render()
        times.append(time.perf_counter() - t0)
    steady = times[warmup - 1:] if len(times) >= warmup else times
    camera.apply(ren.GetActiveCamera())
    ren.ResetCameraClippingRange()
    win.Render()
    image = grab(win)
    win.Finalize()
    return {"frame_s": float(np.median(steady)) if steady else first, "first_frame_s": first,
            "frames_timed": len(steady), "cells_rendered": data.GetNumberOfCells()}, image
