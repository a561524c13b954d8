"""Makes the image-test baselines in Testing/Data/Baseline/ with the reference renderer
(Testing/Benchmarks/reference_render.py): every camera ray of the scene sampled with vtkProbeFilter
(vtkStaticCellLocator) in double at a step of 1/8 of the mapper's default (half the mean cell size),
composited front to back with the scene's transfer functions in the opacity model of VTK's unstructured
mappers (the scalar opacity an attenuation per unit distance: alpha = 1 - exp(-step opacity / unit)), over
a black background. Independent of the
kernels: no Vulkan, no rayqueryvolume mapper code is used for the pixels.

    ./rqv python Testing/Python/make_baselines.py [scene ...]
"""
import os
import sys
import time

import numpy as np
import vtk
from vtkmodules.util.numpy_support import numpy_to_vtk

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "Benchmarks"))
import reference_render as rr  # noqa: E402
import rqv_scenes  # noqa: E402

BASELINES = os.path.join(HERE, "..", "Data", "Baseline")
STEP_FRACTION = 1.0 / 16.0  # of the mean cell size: 1/8 of the mapper's default step


def mean_cell_size(grid):
    n = grid.GetNumberOfCells()
    stride = max(1, n // 100000)
    sizes = []
    for c in range(0, n, stride):
        b = [0.0] * 6
        grid.GetCellBounds(c, b)
        sizes.append(max(b[1] - b[0], b[3] - b[2], b[5] - b[4]))
    return float(np.mean(sizes))


def camera_of(scene):
    """The camera rqv_scenes.render sets up: ResetCamera on the grid's bounds, then the scene's moves."""
    ren = vtk.vtkRenderer()
    outline = vtk.vtkOutlineFilter()
    outline.SetInputData(scene.grid)
    m = vtk.vtkPolyDataMapper()
    m.SetInputConnection(outline.GetOutputPort())
    a = vtk.vtkActor()
    a.SetMapper(m)
    ren.AddActor(a)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(scene.size, scene.size)
    win.AddRenderer(ren)
    ren.ResetCamera()
    scene.camera(ren.GetActiveCamera())
    ren.ResetCameraClippingRange()
    return ren.GetActiveCamera()  # parallel scale and projection included


def make(scene):
    step = STEP_FRACTION * mean_cell_size(scene.grid)
    start = time.time()
    rgba = rr.render(scene.grid, scene.array, camera_of(scene), (scene.size, scene.size), step,
                     association="cells" if scene.cell_data else "points", volume_property=scene.prop)
    rgb = np.clip(rr.over(rgba) * 255.0 + 0.5, 0, 255).astype(np.uint8)
    image = vtk.vtkImageData()
    image.SetDimensions(scene.size, scene.size, 1)
    data = numpy_to_vtk(rgb.reshape(-1, 3), deep=1)
    image.GetPointData().SetScalars(data)
    path = os.path.join(BASELINES, scene.name + ".png")
    rqv_scenes.write_png(image, path)
    print(f"{scene.name}: step {step:.4g}, {time.time() - start:.0f} s -> {path}", flush=True)


if __name__ == "__main__":
    wanted = set(sys.argv[1:])
    for make_scene in rqv_scenes.ALL:
        scene = make_scene()
        if scene.actors or (wanted and scene.name not in wanted):
            continue  # scenes with opaque geometry use VTK's own baselines
        make(scene)
