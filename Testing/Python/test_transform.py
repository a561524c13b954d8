"""The volume's matrix (vtkProp3D's Position, Orientation, Scale and UserTransform, what ParaView's display
Translation, Orientation and Scale set) moves the rendered image as it moves the data: a transformed volume
renders as its grid transformed by vtkTransformFilter does untransformed, in the same view, with the same
opacity per world length and with clipping planes in world coordinates."""
import unittest

import numpy as np
import vtk
from vtkmodules.util.numpy_support import vtk_to_numpy

import rayqueryvolume as rqv
import rqv_scenes as s

SIZE = 96
SAME = 0.01   # RMSE (0 to 1) within which two renders are the same image
MOVED = 0.03  # RMSE by which a transform must change the image


def render(grid, prop, matrix=None, plane=None, offset=0.0):
    """The grid rendered by our mapper in a fixed view of the box [-2, 3]^3 (moved by offset on each
    axis); the volume's matrix set."""
    mapper = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
    mapper.SetInputData(grid)
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectScalarArray("field")
    if plane:
        mapper.AddClippingPlane(plane)
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    if matrix:
        volume.SetUserMatrix(matrix)
    ren = vtk.vtkRenderer()
    ren.AddVolume(volume)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(SIZE, SIZE)
    win.AddRenderer(ren)
    cam = ren.GetActiveCamera()
    cam.SetFocalPoint(0.5 + offset, 0.5 + offset, 0.5 + offset)
    cam.SetPosition(6.0 + offset, 4.0 + offset, 7.0 + offset)
    cam.SetViewUp(0, 1, 0)
    ren.ResetCameraClippingRange(*[v + offset for v in (-2, 3, -2, 3, -2, 3)])
    image = s.grab_window(win)
    win.Finalize()
    assert mapper.GetLastError() == "", mapper.GetLastError()
    return vtk_to_numpy(image.GetPointData().GetScalars()).astype(float) / 255.0


def transformed(grid, matrix):
    transform = vtk.vtkTransform()
    transform.SetMatrix(matrix)
    f = vtk.vtkTransformFilter()
    f.SetOutputPointsPrecision(vtk.vtkAlgorithm.DOUBLE_PRECISION)
    f.SetTransform(transform)
    f.SetInputData(grid)
    f.Update()
    out = vtk.vtkUnstructuredGrid()
    out.ShallowCopy(f.GetOutput())
    return out


def rmse(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)))


class VolumeMatrix(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        scene = s.mixed_mesh()
        cls.grid, cls.prop = scene.grid, scene.prop
        cls.plain = render(cls.grid, cls.prop)

    def check(self, transform, plane=None):
        matrix = transform.GetMatrix()
        ours = render(self.grid, self.prop, matrix, plane)
        theirs = render(transformed(self.grid, matrix), self.prop, plane=plane)
        print("%s: RMSE to the transformed grid %.4f, to the untransformed image %.4f"
              % (self._testMethodName, rmse(ours, theirs), rmse(ours, self.plain)), flush=True)
        self.assertGreater(theirs.max(), 0.1, "something shows")
        self.assertLess(rmse(ours, theirs), SAME)
        self.assertGreater(rmse(ours, self.plain), MOVED, "the transform moves the image")

    def test_translation(self):
        t = vtk.vtkTransform()
        t.Translate(0.6, -0.3, 0.2)
        self.check(t)

    def test_rotation_and_uniform_scale(self):
        # (the opacity is per world length: a volume scaled down is more transparent, as its grid scaled down)
        t = vtk.vtkTransform()
        t.Translate(0.5, 0.5, 0.5)
        t.RotateZ(40)
        t.RotateX(-25)
        t.Scale(0.6, 0.6, 0.6)
        t.Translate(-0.5, -0.5, -0.5)
        self.check(t)

    def test_clipping_plane_in_world_coordinates(self):
        t = vtk.vtkTransform()
        t.Translate(0.5, 0.5, 0.5)
        t.RotateY(70)
        t.Translate(-0.5, -0.5, -0.5)
        plane = vtk.vtkPlane()
        plane.SetOrigin(0.5, 0.5, 0.5)
        plane.SetNormal(1, 0.3, 0)
        self.check(t, plane)

    def test_far_from_the_origin(self):
        # A mesh 1e14 from the origin (double points) in the same view moved as far: the same image. The
        # rays' plane and the unprojection are taken near the data, not at the origin.
        t = vtk.vtkTransform()
        t.Translate(1e14, 1e14, 1e14)
        far = render(transformed(self.grid, t.GetMatrix()), self.prop, offset=1e14)
        print("far from the origin: RMSE %.4f" % rmse(far, self.plain), flush=True)
        self.assertLess(rmse(far, self.plain), SAME)


if __name__ == "__main__":
    unittest.main()
