"""`cmake --install build --prefix P` gives a plugin that stock pvpython loads from P (PV_PLUGIN_PATH) and a
Python package that /usr/bin/python3 imports from P, with no build folder on any path: the libraries find
each other by their RPATH ($ORIGIN).

    python3 -m unittest test_install     (ctest: install.plugin; RQV_BUILD_DIR, RQV_PVPYTHON, RQV_CMAKE)
"""
import glob
import os
import shutil
import subprocess
import sys
import unittest

BUILD = os.environ.get("RQV_BUILD_DIR", "")
PVPYTHON = os.environ.get("RQV_PVPYTHON", "pvpython")
CMAKE = os.environ.get("RQV_CMAKE", "cmake")

# A tetrahedralized wavelet probed at a smaller wavelet's 343 points (all inside) and shown with the plugin's
# representation.
PLUGIN_SCRIPT = """
from paraview import servermanager as sm
from paraview import simple
grid = simple.Tetrahedralize(Input=simple.Wavelet(WholeExtent=[-4, 4, -4, 4, -4, 4]))
probe = simple.RayQueryProbe(Input=simple.Wavelet(WholeExtent=[-3, 3, -3, 3, -3, 3]), Source=grid)
probe.UpdatePipeline()
out = sm.Fetch(probe)
mask = out.GetPointData().GetArray("vtkValidPointMask")
valid = sum(int(mask.GetTuple1(i)) for i in range(mask.GetNumberOfTuples()))
display = simple.Show(grid)
display.SetRepresentationType("Ray Query Volume")
simple.Render()
print("probed %d of %d; representation %s" % (valid, out.GetNumberOfPoints(), display.Representation))
"""


class Installed(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not BUILD:
            raise unittest.SkipTest("RQV_BUILD_DIR names no build folder")
        cls.prefix = os.path.join(BUILD, "install-test")
        shutil.rmtree(cls.prefix, ignore_errors=True)
        subprocess.run([CMAKE, "--install", BUILD, "--prefix", cls.prefix], check=True, capture_output=True)
        cls.plugin_dir = os.path.join(cls.prefix, "lib", "paraview-5.11", "plugins", "RayQueryVolumePlugin")

    def environment(self, **extra):
        """This process's environment without any path to the build, plus `extra`."""
        env = {k: v for k, v in os.environ.items()
               if k not in ("LD_LIBRARY_PATH", "PYTHONPATH", "PV_PLUGIN_PATH", "LD_PRELOAD", "RQV_PARAVIEW_PLUGIN")}
        env.update(extra)
        return env

    def test_runpaths_are_relative(self):
        libraries = glob.glob(os.path.join(self.prefix, "**", "*.so"), recursive=True)
        self.assertGreaterEqual(len(libraries), 4, libraries)
        for library in libraries:
            dynamic = subprocess.run(["readelf", "-d", library], check=True, capture_output=True, text=True).stdout
            self.assertNotIn(os.path.realpath(BUILD), dynamic, library)

    def test_stock_pvpython_loads_the_plugin(self):
        preload = os.path.join(self.prefix, "lib", "librqv_expat_reparse_fix.so")
        env = self.environment(PV_PLUGIN_PATH=self.plugin_dir)
        if os.path.exists(preload):  # this system's expat (Plugin/rqv_expat_reparse_fix.c)
            env["LD_PRELOAD"] = preload
        run = subprocess.run([PVPYTHON, "--force-offscreen-rendering", "-c", PLUGIN_SCRIPT], env=env,
                             capture_output=True, text=True, timeout=300)
        self.assertEqual(run.returncode, 0, run.stderr[-3000:])
        self.assertIn("probed 343 of 343; representation 'Ray Query Volume'", run.stdout, run.stderr[-3000:])

    def test_python_package_imports_from_the_prefix(self):
        script = ("import rayqueryvolume as r; r.vtkRayQueryLocator(); r.vtkRayQueryProbeFilter(); "
                  "r.vtkUnstructuredGridVolumeRayQueryMapper(); print(r.vtkRayQueryVolume.__file__)")
        run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                             env=self.environment(PYTHONPATH=os.path.join(self.prefix, "python")))
        self.assertEqual(run.returncode, 0, run.stderr[-3000:])
        self.assertTrue(run.stdout.strip().startswith(self.prefix), run.stdout)


if __name__ == "__main__":
    unittest.main()
