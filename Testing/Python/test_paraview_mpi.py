"""Parallel ParaView: `mpirun -np 2 pvbatch` on a distributed mesh gives the picture of the serial run.

    python3 -m unittest test_paraview_mpi     (ctest: paraview.mpi)

disk_out_ref.ex2 coloured by Temp (the scene of test_images.py's disk_hexes), rendered by pv_render_scene.py
with "Ray Query Volume" twice: by pvbatch alone, and by `mpirun -np 2 pvbatch` with the mesh distributed over
the two ranks (RedistributeDataSet). In parallel the representation does what ParaView 5.11's
unstructured-grid volume representation does (its superclass): it asks the render view for ordered
compositing, lets the view redistribute its data into sortable pieces (and uses it to balance them), and
renders the piece the view hands it; IceT blends the two ranks' images in visibility order. Checks:
- both runs render without a mapper error; the parallel run really has 2 ranks, keeps every cell (7,472 in
  all) and rank 0 renders only part of them;
- the two pictures agree: vtkImageDifference's thresholded error < 10 (VTK's regression threshold);
- both agree with the reference-renderer baseline disk_hexes.png as test_images.py requires (thresholded
  error < 10, RMSE < 0.03).

Environment (ctest sets it): RQV_PVBATCH, RQV_MPIEXEC, RQV_PARAVIEW_PLUGIN, and RQV_PARAVIEW_PRELOAD, the
library of Plugin/rqv_expat_reparse_fix.c where the build made one: with Debian 12's patched expat, VTK 9.2
cannot read back the XML it serialises datasets in, and ParaView's redistribution then silently drops every
rank's data but one's (see that file).
"""
import json
import os
import subprocess
import sys
import tempfile
import unittest

import rqv_paraview as pv

HERE = os.path.dirname(os.path.abspath(__file__))
SCENE = "disk_hexes"
CELLS = 7472
TIMEOUT = 400


def pvbatch_env():
    env = dict(os.environ)
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")  # Open MPI refuses root without both
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    return env


def run(command):
    done = subprocess.run(command, cwd=HERE, env=pvbatch_env(), capture_output=True, text=True, timeout=TIMEOUT)
    lines = [line for line in done.stdout.splitlines() if line.startswith("RQV-RESULT ")]
    if done.returncode != 0 or not lines:
        raise AssertionError(f"{' '.join(command)} failed ({done.returncode}):\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}")
    return json.loads(lines[-1][len("RQV-RESULT "):])


class ParallelMatchesSerial(unittest.TestCase):
    def test_two_ranks_match_serial(self):
        pvbatch = os.environ.get("RQV_PVBATCH", "/usr/bin/pvbatch")
        mpiexec = os.environ.get("RQV_MPIEXEC", "/usr/bin/mpirun")
        preload = os.environ.get("RQV_PARAVIEW_PRELOAD", "")
        script = [os.path.join(HERE, "pv_render_scene.py"), SCENE]
        with tempfile.TemporaryDirectory(prefix="rqv-mpi-") as tmp:
            serial_png, parallel_png = os.path.join(tmp, "serial.png"), os.path.join(tmp, "parallel.png")
            serial_env = ["env", f"LD_PRELOAD={preload}"] if preload else []
            serial = run(serial_env + [pvbatch, "--force-offscreen-rendering"] + script + [serial_png])
            forward = []
            for name in ("DISPLAY", "PYTHONPATH", "RQV_DATA_DIR", "RQV_PARAVIEW_PLUGIN", "XDG_RUNTIME_DIR"):
                if name in os.environ:
                    forward += ["-x", name]
            if preload:
                forward += ["-x", f"LD_PRELOAD={preload}"]
            parallel = run([mpiexec, "--oversubscribe", "-np", "2"] + forward +
                           [pvbatch, "--force-offscreen-rendering"] + script + [parallel_png, "--redistribute"])

            self.assertEqual(serial["ranks"], 1)
            self.assertEqual(serial["error"], "")
            self.assertEqual(serial["rank0_cells"], CELLS)
            self.assertEqual(parallel["ranks"], 2)
            self.assertEqual(parallel["error"], "")
            self.assertEqual(parallel["cells"], CELLS, "cells lost on the way (redistribution)")
            self.assertGreater(parallel["rank0_cells"], 0)
            self.assertLess(parallel["rank0_cells"], CELLS, "rank 0 rendered the whole mesh: not distributed")

            error, rmse = pv.compare(parallel_png, serial_png)
            print(f"\nserial {serial}\nparallel {parallel}\nparallel against serial: thresholded error {error:.3f}, "
                  f"RMSE {rmse:.4f}", file=sys.stderr)
            self.assertLess(error, pv.VTK_THRESHOLD, f"parallel against serial: thresholded error {error}")
            baseline = os.path.join(pv.BASELINES, SCENE + ".png")
            for png in (serial_png, parallel_png):
                error, rmse = pv.compare(png, baseline)
                print(f"{os.path.basename(png)} against the baseline: thresholded error {error:.3f}, RMSE {rmse:.4f}",
                      file=sys.stderr)
                self.assertLess(error, pv.VTK_THRESHOLD, f"{png}: thresholded error {error}")
                self.assertLess(rmse, pv.RMSE_TOLERANCE, f"{png}: RMSE {rmse}")


if __name__ == "__main__":
    unittest.main()
