"""pvbatch script: renders one of rqv_scenes' scenes with the "Ray Query Volume" representation, serial or on
several ranks, and prints what each part of the run saw as one JSON line. Used by test_paraview_mpi.py.

    [mpirun -np N] pvbatch --force-offscreen-rendering pv_render_scene.py SCENE OUT.png [--redistribute]
        [--no-fxaa] [--azimuth DEGREES] [--sample-distance D] [--adaptive-block N] [--paraview-volume]

--paraview-volume shows the scene with ParaView's own "Volume" representation instead (its unstructured-grid
mapper), to measure how far its parallel image is from its serial one.

With --redistribute the data is distributed over the ranks first (RedistributeDataSet: each rank then holds
a spatial part of the mesh), so what reaches the representation is a distributed mesh; the render view then
redistributes it again for ordered compositing and composites the ranks' images in visibility order.
The script runs on rank 0 (pvbatch's default); the other ranks serve its proxies.
"""
import json
import sys
import tempfile

import rayqueryvolume  # noqa: F401  (the mapper then reaches Python with its own class)
from paraview import servermanager as sm
from paraview import simple

import rqv_paraview as pv


def cell_types(grid):
    """How many cells of each VTK type rank 0's piece holds (ParaView's ordered compositing may cut cells
    where the pieces meet)."""
    import collections
    if not grid:
        return {}
    return dict(collections.Counter(grid.GetCellType(i) for i in range(grid.GetNumberOfCells())))


def main():
    name, out = sys.argv[1], sys.argv[2]
    redistribute = "--redistribute" in sys.argv[3:]
    pv.load_plugin()
    pm = sm.vtkProcessModule.GetProcessModule()
    ranks = pm.GetNumberOfLocalPartitions()
    sc = pv.scene(name)
    with tempfile.TemporaryDirectory(prefix="rqv-pvbatch-") as tmp:
        source = pv.open_scene_data(sc, tmp)
        if redistribute:
            source = simple.RedistributeDataSet(Input=source)
        own = "--paraview-volume" in sys.argv
        view, display = pv.show_scene(sc, source, representation="Volume" if own else pv.REPRESENTATION)
        if "--no-fxaa" in sys.argv:
            view.UseFXAA = 0  # ParaView's screen-space anti-aliasing (on by default in 5.11's pvbatch)
        if "--azimuth" in sys.argv:  # the scene's camera turned about the view up
            view.GetActiveCamera().Azimuth(float(sys.argv[sys.argv.index("--azimuth") + 1]))
        if "--adaptive-block" in sys.argv:  # 1: every pixel traced (as a parallel render is)
            display.AdaptiveBlockSize = int(sys.argv[sys.argv.index("--adaptive-block") + 1])
        if "--sample-distance" in sys.argv:
            display.SampleDistance = float(sys.argv[sys.argv.index("--sample-distance") + 1])
        pv.save(view, sc, out)
        if own:
            print("RQV-RESULT " + json.dumps({"ranks": ranks, "cells": source.GetDataInformation().GetNumberOfCells()}), flush=True)
            return
        mapper = pv.mapper_of(display)
        local = mapper.GetInput()
        info = {
            "ranks": ranks,
            "cells": source.GetDataInformation().GetNumberOfCells(),  # over all ranks
            "rank0_cells": local.GetNumberOfCells() if local else 0,  # what rank 0's mapper rendered
            "error": mapper.GetLastError(),
            "rank0_cell_types": cell_types(local),
            # rank 0's region of the view's ordered compositing, where the mapper limits its rays
            "rank0_region": list(mapper.GetRegion()) if mapper.GetUseRegion() else None,
            # the step and lattice rank 0 sampled along: the whole mesh's (WholeBounds) in parallel
            "rank0_step": mapper.GetEffectiveSampleDistance(),
            "rank0_whole_bounds": list(mapper.GetWholeBounds()) if mapper.GetUseWholeBounds() else None,
        }
        print("RQV-RESULT " + json.dumps(info), flush=True)


main()  # pvbatch: let the script end (no sys.exit), so that ParaView finalizes before the process exits
