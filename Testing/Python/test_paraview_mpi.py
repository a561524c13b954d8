"""Parallel ParaView: `mpirun -np 2` and `-np 4 pvbatch` on a distributed mesh give the picture of the serial run.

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
  error < 10, RMSE < 0.03), in the scene's own view;
- the largest difference stays within SEAM_MAX (4/255) with ParaView's FXAA off, the camera turned three
  ways; with FXAA on, within the seam of ParaView's own Volume representation in the same run.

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


def max_difference(png, other):
    """The largest channel difference between two screenshots, in 1/255."""
    import numpy as np
    import rqv_scenes as s
    return round(float(np.abs(s.rgb_array(s.read_png(png)) - s.rgb_array(s.read_png(other))).max()) * 255)


# In parallel the representation has the view duplicate the cells across its cuts, so that each rank's piece
# covers its region of the view's kd-tree, and the mapper draws exactly that region's stretch of every ray
# (its Region), along the whole mesh's sample lattice at the whole mesh's default step (WholeBounds,
# WholeMeanCellSize, reduced over the ranks): the ranks sample where the serial render does, and their
# images blend in the regions' order into the serial one (test_images Pieces). The pictures are compared:
# - with ParaView's FXAA off (its screen-space anti-aliasing, on by default in 5.11's pvbatch), the
#   mapper's seam alone, within the 4/255 (ParaView's own Volume: 2/255) on 2 and 4 ranks and from
#   three sides (measured: 3 to 4/255);
# - with FXAA on, as a user sees it: FXAA smooths the sub-pixel bright rings of the exact integration
#   differently in parallel than in serial, and ParaView's own Volume too (9/255 on 2 ranks, measured in
#   the same run): ours stays within ParaView's own (8/255).
SEAM_MAX = 4.0


class ParallelMatchesSerial(unittest.TestCase):
    def test_two_and_four_ranks_match_serial(self):
        pvbatch = os.environ.get("RQV_PVBATCH", "/usr/bin/pvbatch")
        mpiexec = os.environ.get("RQV_MPIEXEC", "/usr/bin/mpirun")
        preload = os.environ.get("RQV_PARAVIEW_PRELOAD", "")
        # The mapper's seam (FXAA off) on 2 and 4 ranks, and turned about the view up on 2.
        for options, rank_counts in ((["--no-fxaa"], (2, 4)), (["--no-fxaa", "--azimuth", "90"], (2,)),
                                     (["--no-fxaa", "--azimuth", "180"], (2,))):
            with self.subTest(options=" ".join(options)):
                self.compare_ranks(pvbatch, mpiexec, preload, options, rank_counts, SEAM_MAX)
        # What a user sees (FXAA on): no larger a seam than ParaView's own Volume shows.
        own = self.compare_ranks(pvbatch, mpiexec, preload, ["--paraview-volume"], (2,), None)
        print(f"\nParaView's own Volume, 2 ranks against serial (FXAA on): largest difference {own:.0f}/255", file=sys.stderr)
        with self.subTest(options="FXAA on"):
            self.compare_ranks(pvbatch, mpiexec, preload, [], (2,), max(own, SEAM_MAX))

    def compare_ranks(self, pvbatch, mpiexec, preload, options, rank_counts, seam_max):
        """Renders serially and on each of rank_counts; asserts the seam is within seam_max (None: only
        measured); returns the largest seam."""
        own = "--paraview-volume" in options  # ParaView's own Volume: only its seam is measured
        # Serial and parallel both trace every pixel: a parallel render always does (each rank's image is
        # a piece of the whole), a serial one by default samples adaptively.
        options = options + ([] if own else ["--adaptive-block", "1"])
        seams = []
        script = [os.path.join(HERE, "pv_render_scene.py"), SCENE]
        with tempfile.TemporaryDirectory(prefix="rqv-mpi-") as tmp:
            serial_png = os.path.join(tmp, "serial.png")
            serial_env = ["env", f"LD_PRELOAD={preload}"] if preload else []
            serial = run(serial_env + [pvbatch, "--force-offscreen-rendering"] + script + [serial_png] + options)
            self.assertEqual(serial["ranks"], 1)
            if not own:
                self.assertEqual(serial["error"], "")
                self.assertEqual(serial["rank0_cells"], CELLS)
            # The baseline is the scene's own view (not a turned camera), drawn by this mapper.
            baseline = None if "--azimuth" in options or own else os.path.join(pv.BASELINES, SCENE + ".png")
            if baseline:
                error, rmse = pv.compare(serial_png, baseline)
                self.assertLess(error, pv.VTK_THRESHOLD, f"serial: thresholded error {error}")
                self.assertLess(rmse, pv.RMSE_TOLERANCE, f"serial: RMSE {rmse}")
            forward = []
            for name in ("DISPLAY", "PYTHONPATH", "RQV_DATA_DIR", "RQV_PARAVIEW_PLUGIN", "XDG_RUNTIME_DIR"):
                if name in os.environ:
                    forward += ["-x", name]
            if preload:
                forward += ["-x", f"LD_PRELOAD={preload}"]
            for ranks in rank_counts:
                with self.subTest(ranks=ranks):
                    parallel_png = os.path.join(tmp, f"parallel{ranks}.png")
                    parallel = run([mpiexec, "--oversubscribe", "-np", str(ranks)] + forward +
                                   [pvbatch, "--force-offscreen-rendering"] + script + [parallel_png, "--redistribute"] + options)
                    self.assertEqual(parallel["ranks"], ranks)
                    self.assertEqual(parallel["cells"], CELLS, "cells lost on the way (redistribution)")
                    worst = max_difference(parallel_png, serial_png)
                    seams.append(worst)
                    if own:
                        continue
                    self.assertEqual(parallel["error"], "")
                    self.assertGreater(parallel["rank0_cells"], 0)
                    self.assertLess(parallel["rank0_cells"], CELLS, "rank 0 rendered the whole mesh: not distributed")
                    keep = os.environ.get("RQV_KEEP_IMAGES")  # a folder to keep the pictures in, to look at
                    if keep:
                        import shutil
                        os.makedirs(keep, exist_ok=True)
                        shutil.copy(serial_png, keep)
                        shutil.copy(parallel_png, keep)
                    error, rmse = pv.compare(parallel_png, serial_png)
                    print(f"\n{ranks} ranks against serial ({' '.join(options)}): thresholded error {error:.3f}, RMSE {rmse:.4f}, "
                          f"largest difference {worst:.0f}/255; rank 0 rendered {parallel['rank0_cells']} cells, by type "
                          f"{parallel['rank0_cell_types']}, region {parallel.get('rank0_region')}, step {parallel.get('rank0_step')} "
                          f"(serial {serial.get('rank0_step')}), whole bounds {parallel.get('rank0_whole_bounds')}", file=sys.stderr)
                    self.assertLess(error, pv.VTK_THRESHOLD, f"{ranks} ranks against serial: thresholded error {error}")
                    self.assertLessEqual(worst, seam_max, f"{ranks} ranks: a seam where the pieces meet")
                    if baseline:
                        error, rmse = pv.compare(parallel_png, baseline)
                        self.assertLess(error, pv.VTK_THRESHOLD, f"{ranks} ranks: thresholded error {error}")
                        self.assertLess(rmse, pv.RMSE_TOLERANCE, f"{ranks} ranks: RMSE {rmse}")
        return max(seams)


if __name__ == "__main__":
    unittest.main()
