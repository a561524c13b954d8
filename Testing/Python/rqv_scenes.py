"""The image-test scenes, one function each, shared by the image tests, the baseline generator and the
benchmarks. Each returns a Scene: the grid, the array, the volume property, optional opaque actors, and
the camera set-up, so that any volume mapper (ours, VTK's, the reference renderer) renders the same thing."""
import dataclasses
from typing import Callable, List, Optional

import vtk

import rqv_testing as t


@dataclasses.dataclass
class Scene:
    name: str
    grid: vtk.vtkUnstructuredGrid
    array: str
    cell_data: bool
    prop: vtk.vtkVolumeProperty
    actors: List[vtk.vtkProp] = dataclasses.field(default_factory=list)
    size: int = 300
    camera: Callable[[vtk.vtkCamera], None] = lambda cam: None
    # how the renderer frames the view after ResetCamera
    tetrahedra: bool = False  # whether the grid holds tets only (VTK's tet-only mappers can take it)
    background: tuple = (0.0, 0.0, 0.0)


def _property(points, colours, unit=1.0):
    otf = vtk.vtkPiecewiseFunction()
    for v, a in points:
        otf.AddPoint(v, a)
    ctf = vtk.vtkColorTransferFunction()
    for v, c in colours:
        ctf.AddRGBPoint(v, *c)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(ctf)
    prop.SetScalarOpacity(otf)
    prop.SetScalarOpacityUnitDistance(unit)
    prop.ShadeOff()
    prop.SetInterpolationTypeToLinear()
    return prop


def _rainbow(lo, hi):
    span = hi - lo
    return [(lo, (0.1, 0.1, 0.6)), (lo + 0.35 * span, (0.1, 0.7, 0.9)), (lo + 0.6 * span, (0.2, 0.9, 0.2)),
            (lo + 0.8 * span, (1.0, 0.8, 0.1)), (hi, (0.9, 0.1, 0.1))]


def iron_protein():
    """VTK's TestProjectedTetrahedra / TestBunykRayCastFunction scene: ironProt.vtk above 80 (any point,
    AllScalarsOff as VTK's test), tetrahedralised; the opaque isosurface of neghip.slc at 80."""
    reader = vtk.vtkStructuredPointsReader()
    reader.SetFileName(t.data_file("ironProt.vtk"))
    threshold = vtk.vtkThreshold()
    threshold.SetInputConnection(reader.GetOutputPort())
    threshold.SetUpperThreshold(80)
    threshold.SetThresholdFunction(vtk.vtkThreshold.THRESHOLD_UPPER)
    threshold.AllScalarsOff()
    tets = vtk.vtkDataSetTriangleFilter()
    tets.SetInputConnection(threshold.GetOutputPort())
    tets.Update()
    slc = vtk.vtkSLCReader()
    slc.SetFileName(t.data_file("neghip.slc"))
    contour = vtk.vtkContourFilter()
    contour.SetInputConnection(slc.GetOutputPort())
    contour.SetValue(0, 80)
    surface = vtk.vtkPolyDataMapper()
    surface.SetInputConnection(contour.GetOutputPort())
    surface.ScalarVisibilityOff()
    actor = vtk.vtkActor()
    actor.SetMapper(surface)
    prop = _property([(80, 0.0), (120, 0.2), (255, 0.2)],
                     [(80, (0, 0, 0)), (120, (0, 0, 1)), (160, (1, 0, 0)), (200, (0, 1, 0)), (255, (0, 1, 1))])

    def camera(cam):
        cam.Azimuth(20)
        cam.Elevation(10)
        cam.Zoom(1.5)

    return Scene("iron_protein", tets.GetOutput(), "scalars", False, prop, [actor], 300, camera, True)


def _field_scene(name, grid, array, cell_data=False, azimuth=30, elevation=20, unit=None, density=1.0):
    values = (grid.GetCellData() if cell_data else grid.GetPointData()).GetArray(array)
    lo, hi = values.GetRange(-1)
    b = grid.GetBounds()
    diagonal = ((b[1] - b[0]) ** 2 + (b[3] - b[2]) ** 2 + (b[5] - b[4]) ** 2) ** 0.5
    prop = _property([(lo, 0.0), (lo + 0.3 * (hi - lo), 0.15 * density), (hi, 0.6 * density)], _rainbow(lo, hi),
                     unit or diagonal / 20)

    def camera(cam):
        cam.Azimuth(azimuth)
        cam.Elevation(elevation)
        cam.Zoom(1.2)

    return Scene(name, grid, array, cell_data, prop, [], 256, camera)


def disk_hexes():
    """disk_out_ref.ex2: 7,472 hexes, 14 % with non-planar faces; point array Temp."""
    return _field_scene("disk_hexes", t.load("disk_out_ref.ex2"), "Temp")


def fs8_wedges():
    """mesh_fs8.exo: 1,344 wedges in three blocks; a generated smooth point field."""
    grid = t.load("mesh_fs8.exo")
    t.add_point_field(grid, "generated")
    return _field_scene("fs8_wedges", grid, "generated")


def angular_sector():
    """AngularSector.vtk: 7,632 hexes and 144 pyramids (points repeated along a seam); point PointId."""
    return _field_scene("angular_sector", t.load("AngularSector.vtk"), "PointId", azimuth=-40, elevation=35)


def can_cell_data():
    """can.vtk (crushed can, every face non-planar) coloured by the cell array EQPS."""
    return _field_scene("can_cell_data", t.load("can.vtk"), "EQPS", cell_data=True)


def mixed_mesh():
    """The project's generated mixed mesh (hexes, wedges, pyramids, tets) with its smooth field: the demo."""
    return _field_scene("mixed_mesh", t.procedural("mixed", Resolution=12), "field", azimuth=35, elevation=25,
                        density=1.5)


def mixed_mesh_parallel():
    """The mixed mesh through a parallel projection."""
    scene = mixed_mesh()
    moves = scene.camera

    def camera(cam):
        cam.ParallelProjectionOn()
        moves(cam)

    scene.name = "mixed_mesh_parallel"
    scene.camera = camera
    return scene



# ---- VTK's own regression scenes (Rendering/Volume/Testing), rebuilt as VTK's tests build them ----
# Each also records VTK's baseline names and the threshold its test passes at (vtkImageDifference's
# thresholded error, VTK 9.2).


def projected_hexahedra():
    """VTK's TestProjectedHexahedra: hexa.vtk as it is, scalar opacity above 1 (an attenuation), 800x800
    in VTK's source, 500x500 in its baseline; ResetCamera alone."""
    reader = vtk.vtkUnstructuredGridReader()
    reader.SetFileName(t.data_file("hexa.vtk"))
    reader.Update()
    otf = vtk.vtkPiecewiseFunction()
    for v, a in ((0.0, 0.0), (8.0, 2.0), (10.0, 1.5), (13.0, 1.0)):
        otf.AddPoint(v, a)
    ctf = vtk.vtkColorTransferFunction()
    for v, c in ((0.0, (0, 0, 0)), (8.0, (1, 0, 0)), (10.0, (0, 0, 1)), (12.0, (0, 1, 0))):
        ctf.AddRGBPoint(v, *c)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(ctf)
    prop.SetScalarOpacity(otf)
    grid = reader.GetOutput()
    return Scene("TestProjectedHexahedra", grid, grid.GetPointData().GetScalars().GetName(), False, prop, [], 500)


def mandelbrot_tets(iterations_array=True):
    """The tetrahedralised 3x3x3 vtkImageMandelbrotSource of VTK's TestPTZSweep and ray-integrator tests."""
    src = vtk.vtkImageMandelbrotSource()
    src.SetWholeExtent(0, 2, 0, 2, 0, 2)
    src.SetSizeCX(2, 2, 2, 2)
    src.SetMaximumNumberOfIterations(10)
    tets = vtk.vtkDataSetTriangleFilter()
    tets.SetInputConnection(src.GetOutputPort())
    tets.Update()
    return tets.GetOutput()


def pt_zsweep():
    """VTK's TestPTZSweep: the Mandelbrot tets, unit distance 0.75, six colours."""
    prop = _property([(0, 0.0), (10, 1.0)], [(0, (1, 0, 1)), (2, (0, 0, 1)), (4, (0, 1, 1)), (6, (0, 1, 0)),
                                           (8, (1, 1, 0)), (10, (1, 0, 0))], 0.75)

    def camera(cam):
        cam.Azimuth(20)
        cam.Elevation(15)
        cam.Zoom(1.5)

    return Scene("TestPTZSweep", mandelbrot_tets(), "Iterations", False, prop, [], 300, camera, True)


def zsweep_concavities():
    """VTK's ZsweepConcavities: vtkRTAnalyticSource below 130 (every point of a cell), tetrahedralised: a
    mesh full of concavities; black at a constant opacity 0.25 over a white background."""
    src = vtk.vtkRTAnalyticSource()
    src.SetWholeExtent(-10, 10, -10, 10, -10, 10)
    src.SetCenter(0.0, 0.0, 0.0)
    src.SetMaximum(255.0)
    src.SetXFreq(60.0)
    src.SetYFreq(30.0)
    src.SetZFreq(40.0)
    src.SetXMag(10.0)
    src.SetYMag(18.0)
    src.SetZMag(5.0)
    src.SetStandardDeviation(0.5)
    src.SetSubsampleRate(1)
    threshold = vtk.vtkThreshold()
    threshold.SetInputConnection(src.GetOutputPort())
    threshold.SetThresholdFunction(vtk.vtkThreshold.THRESHOLD_LOWER)
    threshold.SetLowerThreshold(130.0)
    tets = vtk.vtkDataSetTriangleFilter()
    tets.SetInputConnection(threshold.GetOutputPort())
    tets.Update()
    ctf = vtk.vtkColorTransferFunction()
    ctf.SetColorSpaceToHSV()
    ctf.HSVWrapOn()
    ctf.AddHSVPoint(0.0, 0.0, 0.0, 0.0)
    otf = vtk.vtkPiecewiseFunction()
    otf.AddPoint(0.0, 0.25)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(ctf)
    prop.SetScalarOpacity(otf)

    def camera(cam):
        cam.Azimuth(40)
        cam.Elevation(40)

    scene = Scene("ZsweepConcavities", tets.GetOutput(), "RTData", False, prop, [], 300, camera, True)
    scene.background = (1.0, 1.0, 1.0)
    return scene


def thin_features():
    """Features a pixel or two wide at 256x256 that adaptive sampling's block corners can miss: 40 small
    cubes of six tets (a 300th of the view across) scattered in the unit box, and three rods a 250th thick,
    as opaque as their length needs to show; field 1 everywhere (the transfer function shows any cell)."""
    import random
    rng = random.Random(9)
    append = vtk.vtkAppendFilter()
    boxes = [((rng.uniform(0.05, 0.95), rng.uniform(0.05, 0.95), rng.uniform(0.05, 0.95)), (1 / 300.0,) * 3)
             for _ in range(40)]
    boxes += [((0.1, 0.3 + 0.2 * k, 0.5), (0.8, 1 / 250.0, 1 / 250.0)) for k in range(3)]
    for origin, size in boxes:
        image = vtk.vtkImageData()
        image.SetDimensions(2, 2, 2)
        image.SetOrigin(*origin)
        image.SetSpacing(*size)
        tets = vtk.vtkDataSetTriangleFilter()
        tets.SetInputData(image)
        tets.Update()
        append.AddInputData(tets.GetOutput())
    append.MergePointsOn()
    append.Update()
    grid = vtk.vtkUnstructuredGrid()
    grid.DeepCopy(append.GetOutput())
    f = vtk.vtkDoubleArray()
    f.SetName("f")
    for _ in range(grid.GetNumberOfPoints()):
        f.InsertNextValue(1.0)
    grid.GetPointData().AddArray(f)
    prop = _property([(0.0, 0.0), (1.0, 400.0)], [(0.0, (1, 1, 1)), (1.0, (1, 1, 1))])

    def camera(cam):
        cam.Elevation(5)

    return Scene("thin_features", grid, "f", False, prop, [], 256, camera, True)


ALL = [iron_protein, disk_hexes, fs8_wedges, angular_sector, can_cell_data, mixed_mesh, mixed_mesh_parallel]


def render(scene, mapper, offscreen=True, connect=None):
    """Renders the scene with `mapper` (a vtkUnstructuredGridVolumeMapper); returns (vtkImageData RGB, window).
    connect(mapper), where given, hands the mapper its input instead of the scene's grid."""
    win = window(scene, mapper, offscreen, connect)
    return grab_window(win), win


def window(scene, mapper, offscreen=True, connect=None):
    """The scene's window with `mapper` (as render), its camera set, not yet rendered."""
    if connect:
        connect(mapper)
    else:
        mapper.SetInputData(scene.grid)
    if scene.cell_data:
        mapper.SetScalarModeToUseCellFieldData()
    else:
        mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectScalarArray(scene.array)
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(scene.prop)
    ren = vtk.vtkRenderer()
    for actor in scene.actors:
        ren.AddActor(actor)
    ren.AddVolume(volume)
    ren.SetBackground(*scene.background)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1 if offscreen else 0)
    win.SetSize(scene.size, scene.size)
    win.AddRenderer(ren)
    ren.ResetCamera()
    scene.camera(ren.GetActiveCamera())
    ren.ResetCameraClippingRange()
    return win


def grab_window(win):
    """Renders the window and returns a copy of its image (vtkImageData RGB)."""
    win.Render()
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.ReadFrontBufferOff()
    grab.Update()
    image = vtk.vtkImageData()
    image.DeepCopy(grab.GetOutput())
    return image


def image_error(image, baseline_png):
    """vtkImageDifference's thresholded error (VTK's regression metric; tests pass below 10)."""
    reader = vtk.vtkPNGReader()
    reader.SetFileName(baseline_png)
    reader.Update()
    diff = vtk.vtkImageDifference()
    diff.SetInputData(image)
    diff.SetImageConnection(reader.GetOutputPort())
    diff.Update()
    return diff.GetThresholdedError()


def write_png(image, path):
    w = vtk.vtkPNGWriter()
    w.SetInputData(image)
    w.SetFileName(path)
    w.Write()


def rgb_array(image):
    """The image's RGB as a float array in [0, 1], shape (height, width, 3), row 0 at the bottom."""
    import numpy as np
    from vtkmodules.util.numpy_support import vtk_to_numpy
    w, h, _ = image.GetDimensions()
    a = vtk_to_numpy(image.GetPointData().GetScalars()).reshape(h, w, -1)[..., :3]
    return a.astype(np.float64) / 255.0


def read_png(path):
    reader = vtk.vtkPNGReader()
    reader.SetFileName(path)
    reader.Update()
    image = vtk.vtkImageData()
    image.DeepCopy(reader.GetOutput())
    return image


# VTK's ray-integrator tests (HomogeneousRayIntegration, LinearRayIntegration, PartialPreIntegration,
# PreIntegrationIncremental, PreIntegrationNonIncremental) share one scene, VTK's
# ExerciseUnstructuredGridRayCastMapper: four viewports of a tetrahedralised 3x3x3 Mandelbrot image,
# an RGB and a gray transfer function, dependent RGBA (or a placeholder cube) and two independent
# components with their own transfer functions.
def _integration_property(colour=None):
    """VTK's test's property: opacity 0 to 1 over the iterations 0 to 10, unit distance 0.75, no shading;
    `colour`, a vtkColorTransferFunction, else the gray ramp 0 to 1."""
    otf = vtk.vtkPiecewiseFunction()
    otf.AddPoint(0.0, 0.0)
    otf.AddPoint(10.0, 1.0)
    if colour is None:
        colour = vtk.vtkPiecewiseFunction()
        colour.AddPoint(0.0, 0.0)
        colour.AddPoint(10.0, 1.0)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(colour)
    prop.SetScalarOpacity(otf)
    prop.ShadeOff()
    prop.SetInterpolationTypeToLinear()
    prop.SetScalarOpacityUnitDistance(0.75)
    return prop


def _integration_rgb():
    ctf = vtk.vtkColorTransferFunction()
    ctf.SetColorSpaceToHSV()
    ctf.HSVWrapOn()
    for v, h in ((0.0, 4.0 / 6.0), (4.0, 2.0 / 6.0), (6.0, 1.0 / 6.0), (10.0, 5.0 / 6.0)):
        ctf.AddHSVPoint(v, h, 1.0, 1.0)
    return _integration_property(ctf)


def _integration_gray():
    return _integration_property()


def _integration_multi():
    prop = vtk.vtkVolumeProperty()
    prop.ShadeOff()
    prop.SetInterpolationTypeToLinear()
    prop.SetScalarOpacityUnitDistance(0.75)
    for c, (rgb, opacity) in enumerate((((1, 0, 0), ((2.9, 0.0), (3.0, 1.0))),
                                        ((0, 1, 1), ((4.9, 0.0), (5.0, 0.5))),
                                        ((0, 0, 0), ((0.0, 0.0),)))):
        ctf = vtk.vtkColorTransferFunction()
        ctf.AddRGBPoint(0.0, *rgb)
        prop.SetColor(c, ctf)
        otf = vtk.vtkPiecewiseFunction()
        for v, a in opacity:
            otf.AddPoint(v, a)
        prop.SetScalarOpacity(c, otf)
    return prop


def _integration_grid(cell_data, multiple, classify=None):
    """The tetrahedralised Mandelbrot grid of VTK's test; `multiple`: the three-component array
    (Iterations, 10 - Iterations, 0); `classify`: a volume property whose transfer functions turn the
    field into dependent RGBA (VTK's test's vtkClassifyVolume)."""
    import numpy as np
    from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
    grid = vtk.vtkUnstructuredGrid()
    grid.DeepCopy(mandelbrot_tets())
    if multiple:
        it = vtk_to_numpy(grid.GetPointData().GetArray("Iterations")).astype(np.float64)
        values = numpy_to_vtk(np.stack([it, 10.0 - it, np.zeros_like(it)], axis=1), deep=1)
        values.SetName("Result")
        grid.GetPointData().AddArray(values)
        grid.GetPointData().SetActiveScalars("Result")
    if cell_data:
        to_cells = vtk.vtkPointDataToCellData()
        to_cells.SetInputData(grid)
        to_cells.PassPointDataOff()
        to_cells.Update()
        grid = vtk.vtkUnstructuredGrid()
        grid.DeepCopy(to_cells.GetOutput())
    if classify is not None:
        data = grid.GetCellData() if cell_data else grid.GetPointData()
        scalars = data.GetScalars()
        rgb, alpha = classify.GetRGBTransferFunction(), classify.GetScalarOpacity()
        colours = vtk.vtkDoubleArray()
        colours.SetName(scalars.GetName())
        colours.SetNumberOfComponents(4)
        for i in range(scalars.GetNumberOfTuples()):
            x = scalars.GetComponent(i, 0)
            colours.InsertNextTuple(rgb.GetColor(x) + (alpha.GetValue(x),))
        data.SetScalars(colours)
    return grid


def render_integration(make_mapper, cell_data, dependent, offscreen=True):
    """VTK's ExerciseUnstructuredGridRayCastMapper scene, each viewport's volume drawn by make_mapper();
    returns (vtkImageData RGB, window)."""
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1 if offscreen else 0)
    win.SetSize(300, 300)
    views = [((0.0, 0.0, 0.5, 0.5), _integration_rgb(), False, None),
             ((0.5, 0.0, 1.0, 0.5), _integration_gray(), False, None),
             ((0.0, 0.5, 0.5, 1.0), None, False, _integration_rgb() if dependent else None),
             ((0.5, 0.5, 1.0, 1.0), _integration_multi(), True, None)]
    for viewport, prop, multiple, classify in views:
        ren = vtk.vtkRenderer()
        ren.SetViewport(*viewport)
        if prop is None and classify is None:  # VTK's placeholder viewport
            actor = vtk.vtkActor()
            cube = vtk.vtkPolyDataMapper()
            source = vtk.vtkCubeSource()
            cube.SetInputConnection(source.GetOutputPort())
            actor.SetMapper(cube)
            ren.AddActor(actor)
            ren.ResetCamera()
        else:
            grid = _integration_grid(cell_data, multiple, classify)
            mapper = make_mapper()
            mapper.SetInputData(grid)
            volume = vtk.vtkVolume()
            volume.SetMapper(mapper)
            if classify is not None:
                prop = vtk.vtkVolumeProperty()
                prop.ShadeOff()
                prop.SetInterpolationTypeToLinear()
                prop.SetScalarOpacityUnitDistance(classify.GetScalarOpacityUnitDistance())
                prop.IndependentComponentsOff()
            volume.SetProperty(prop)
            ren.AddVolume(volume)
            ren.ResetCamera()
            cam = ren.GetActiveCamera()
            cam.Azimuth(20.0)
            cam.Elevation(15.0)
            cam.Zoom(1.5)
        win.AddRenderer(ren)
    return grab_window(win), win
