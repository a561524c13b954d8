"""Helpers for the ParaView tests (pvpython and pvbatch): load the plugin, show one of rqv_scenes' scenes with
the "Ray Query Volume" representation exactly as the image tests render it through plain VTK (same camera,
same transfer functions, same unit distance, black background, same size), and save the picture.

So a ParaView screenshot can be compared with the same baselines as test_images.py: the project's baselines
in Testing/Data/Baseline, made by make_baselines.py with the reference renderer (vtkProbeFilter in double at
1/8 of the mapper's step, no Vulkan, no mapper code), from the camera make_baselines.camera_of computes.

The plugin's path comes from RQV_PARAVIEW_PLUGIN (ctest sets it), else from <build>/paraview-plugin-path.txt.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
BASELINES = os.path.join(HERE, "..", "Data", "Baseline")
VTK_THRESHOLD = 10.0  # vtkImageDifference's thresholded error, VTK's regression threshold
RMSE_TOLERANCE = 0.03  # of full intensity, against the reference renderer (as test_images.py)
REPRESENTATION = "Ray Query Volume"


def plugin_path():
    path = os.environ.get("RQV_PARAVIEW_PLUGIN")
    if not path:
        build = os.environ.get("RQV_BUILD_DIR", os.path.join(HERE, "..", "..", "build"))
        with open(os.path.join(build, "paraview-plugin-path.txt")) as f:
            path = f.read().strip()
    return path


def load_plugin(ns=None):
    """LoadPlugin on this process (pvpython) or on every rank (pvbatch: the builtin session is all of them).
    The plugin's new functions (RayQueryProbe) go into `ns`, by default paraview.simple's namespace."""
    from paraview import simple
    simple.LoadPlugin(plugin_path(), remote=False, ns=vars(simple) if ns is None else ns)


def scene(name):
    """rqv_scenes' scene of that name (its grid loaded by rqv_testing, as the VTK image tests do)."""
    import rqv_scenes
    return {make.__name__: make for make in rqv_scenes.ALL}[name]()


def open_scene_data(sc, tmpdir):
    """A ParaView reader for the scene's data: the real file with ParaView's reader where there is one,
    else the scene's grid written to a legacy .vtk file (binary, exact)."""
    from paraview import simple
    import rqv_testing as t
    import vtk
    files = {"disk_hexes": "disk_out_ref.ex2", "can_cell_data": "can.vtk"}
    if sc.name in files:
        path = t.data_file(files[sc.name])
        if path.endswith(".ex2"):
            reader = simple.ExodusIIReader(FileName=path)
            reader.PointVariables = [sc.array]
            return reader
        return simple.LegacyVTKReader(FileNames=[path])
    path = os.path.join(tmpdir, sc.name + ".vtk")
    writer = vtk.vtkUnstructuredGridWriter()
    writer.SetInputData(sc.grid)
    writer.SetFileTypeToBinary()
    writer.SetFileName(path)
    writer.Write()
    return simple.LegacyVTKReader(FileNames=[path])


def _copy_transfer_functions(sc, display):
    """The scene's vtkVolumeProperty into ParaView's colour map (RGB space, not discretised, never rescaled)
    and opacity map, node for node (midpoints and sharpness included)."""
    from paraview import simple
    ctf = sc.prop.GetRGBTransferFunction(0)
    otf = sc.prop.GetScalarOpacity(0)
    rgb, points = [], []
    for i in range(ctf.GetSize()):
        node = [0.0] * 6
        ctf.GetNodeValue(i, node)
        rgb += node[:4]
    for i in range(otf.GetSize()):
        node = [0.0] * 4
        otf.GetNodeValue(i, node)
        points += node
    lut = simple.GetColorTransferFunction(sc.array)
    lut.AutomaticRescaleRangeMode = "Never"
    lut.ColorSpace = "RGB"
    lut.Discretize = 0
    lut.RGBPoints = rgb
    lut.ScalarRangeInitialized = 1
    pwf = simple.GetOpacityTransferFunction(sc.array)
    pwf.Points = points
    pwf.ScalarRangeInitialized = 1
    display.LookupTable = lut
    display.ScalarOpacityFunction = pwf
    display.ScalarOpacityUnitDistance = sc.prop.GetScalarOpacityUnitDistance()


def show_scene(sc, source, method="auto", representation=REPRESENTATION):
    """Shows `source` with the Ray Query Volume representation (or another) as the scene; returns (view,
    display)."""
    from paraview import simple
    import make_baselines
    view = simple.CreateView("RenderView")
    view.ViewSize = [sc.size, sc.size]
    view.OrientationAxesVisibility = 0
    view.UseColorPaletteForBackground = 0
    view.Background = [0.0, 0.0, 0.0]
    display = simple.Show(source, view)
    display.SetRepresentationType(representation)
    simple.ColorBy(display, ("CELLS" if sc.cell_data else "POINTS", sc.array))
    if representation == REPRESENTATION:
        display.Method = method
    _copy_transfer_functions(sc, display)
    cam = make_baselines.camera_of(sc)
    view.CameraPosition = cam.GetPosition()
    view.CameraFocalPoint = cam.GetFocalPoint()
    view.CameraViewUp = cam.GetViewUp()
    view.CameraViewAngle = cam.GetViewAngle()
    view.CameraParallelProjection = cam.GetParallelProjection()
    view.CameraParallelScale = cam.GetParallelScale()
    return view, display


def save(view, sc, path):
    """Renders and saves the view. Not through simple.Render: the first simple.Render of a session resets the
    camera, which would undo the scene's."""
    from paraview import simple
    view.StillRender()
    simple.SaveScreenshot(path, view, ImageResolution=[sc.size, sc.size], TransparentBackground=0)
    return path


def mapper_of(display):
    """The vtkUnstructuredGridVolumeRayQueryMapper behind a display (this process's; import rayqueryvolume
    before the first call, so that Python gives it its own class)."""
    return display.GetClientSideObject().GetActiveRepresentation().GetActiveVolumeMapper()


def compare(png, baseline):
    """(thresholded error, RMSE) of a screenshot against a baseline PNG."""
    import numpy as np
    import rqv_scenes as s
    image = s.read_png(png)
    error = s.image_error(image, baseline)
    rmse = float(np.sqrt(np.mean((s.rgb_array(image) - s.rgb_array(s.read_png(baseline))) ** 2)))
    return error, rmse


def run_tests():
    """unittest.main for pvpython/pvbatch scripts. On success the script just ends: pvpython then finalizes
    ParaView (vtkInitializationHelper::Finalize) before exiting. sys.exit() would exit from inside the
    interpreter, skip that, and leave the session to static destructors at exit, where ParaView 5.11 tears
    down its render windows after X and GL libraries are gone (an X error or a crash at exit, depending on
    which libraries the process loaded: with rayqueryvolume imported, every time)."""
    import unittest
    result = unittest.main(argv=[sys.argv[0], "-v"] + sys.argv[1:], exit=False).result
    if not result.wasSuccessful():
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(1)


if HERE not in sys.path:
    sys.path.insert(0, HERE)
