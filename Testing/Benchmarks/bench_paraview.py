#!/usr/bin/env python3
"""ParaView interaction benchmark (not a test): a 1 M-cell mesh rotated in a ParaView render view, as a user's
mouse drag does, with the "Ray Query Volume" representation and, in the same run, ParaView's own "Volume"
representation (projected tetrahedra) of the same data.

  ./rqv pvpython Testing/Benchmarks/bench_paraview.py [--mesh tet-grid:55] [--size 1024] [--turns 20]
                                                      [--markdown FILE]

Each representation: a first still render (the preparation included), then --turns interactive renders
(`InteractiveRender`, what ParaView calls while the mouse moves: the render window's DesiredUpdateRate is the
view's interactive rate, and VTK's AutoAdjustSampleDistances spends its budget), the camera turned 3 degrees
before each, then the still render that follows when the mouse stops. Times are the wall time of each call
(the whole view's render, the window's own cost included). Prints BENCHMARKS.md's "ParaView interaction"
section body; --markdown writes it into a file too.
"""
import argparse
import datetime
import os
import platform
import statistics
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "Python"))

import rayqueryvolume as rqv  # noqa: E402  (before any mapper reaches Python)
from paraview import simple  # noqa: E402

import rqv_paraview as pv  # noqa: E402


def make_grid(spec):
    shape, resolution = spec.split(":")
    src = rqv.vtkRayQueryMeshSource()
    src.SetShape(shape)
    src.SetResolution(int(resolution))
    src.SetJitter(0.2)
    src.Update()
    return src.GetOutput()


def timed(call):
    t0 = time.perf_counter()
    call()
    return time.perf_counter() - t0


def measure(producer, array, representation, size, turns):
    view = simple.CreateView("RenderView")
    view.ViewSize = [size, size]
    view.OrientationAxesVisibility = 0
    display = simple.Show(producer, view)
    display.SetRepresentationType(representation)
    simple.ColorBy(display, ("POINTS", array))
    display.RescaleTransferFunctionToDataRange(True, False)
    lo, hi = producer.PointData[array].GetRange()
    pwf = simple.GetOpacityTransferFunction(array)
    pwf.Points = [lo, 0.0, 0.5, 0.0, hi, 0.6, 0.5, 0.0]
    view.ResetCamera()
    camera = view.GetActiveCamera()
    camera.Elevation(25)
    camera.Azimuth(30)
    first = timed(view.StillRender)
    still = min(timed(view.StillRender) for _ in range(2))
    interactive = []
    distances = []
    mapper = pv.mapper_of(display) if representation == pv.REPRESENTATION else None
    for _ in range(turns):
        camera.Azimuth(3)
        interactive.append(timed(view.InteractiveRender))
        if mapper is not None:
            distances.append(mapper.GetImageSampleDistance())
    rate = view.GetRenderWindow().GetDesiredUpdateRate()
    after = timed(view.StillRender)
    row = {
        "representation": representation,
        "first": first,
        "still": still,
        "interactive_median": statistics.median(interactive),
        "interactive_max": max(interactive[2:]) if len(interactive) > 2 else max(interactive),
        "rate": rate,
        "after": after,
    }
    if mapper is not None:
        row["distance"] = statistics.median(distances)
        row["still_distance"] = mapper.GetImageSampleDistance()
        row["method"] = mapper.GetResolvedMethod()
        row["error"] = mapper.GetLastError()
    simple.Delete(display)
    simple.Delete(view)
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mesh", default="tet-grid:55", help="vtkRayQueryMeshSource shape:resolution (jitter 0.2)")
    ap.add_argument("--size", type=int, default=1024, help="the view's width and height")
    ap.add_argument("--turns", type=int, default=20, help="interactive renders, 3 degrees apart")
    ap.add_argument("--markdown", help="also write the section to this file")
    args = ap.parse_args()
    pv.load_plugin()
    grid = make_grid(args.mesh)
    producer = simple.TrivialProducer()
    producer.GetClientSideObject().SetOutput(grid)
    producer.UpdatePipeline()
    rows = [measure(producer, "field", r, args.size, args.turns) for r in (pv.REPRESENTATION, "Volume")]
    for r in rows:
        print("  %s" % r, file=sys.stderr, flush=True)

    ours, theirs = rows
    budget = 1.0 / ours["rate"]
    out = []
    command = "./rqv pvpython Testing/Benchmarks/bench_paraview.py " + " ".join(sys.argv[1:])
    out.append("*Measured* %s on %s, %d cores, pvpython (ParaView's builtin session, offscreen): `%s`." % (
        datetime.date.today().isoformat(), platform.machine(), os.cpu_count(), command.strip()))
    out.append("")
    out.append("%s cells (`vtkRayQueryMeshSource` %s, jitter 0.2) in a %d² render view, coloured and made "
               "transparent by the point array `field`. *first*: the first still render, the preparation "
               "included; *interactive*: %d `InteractiveRender` calls, the camera turned 3° before each (median; "
               "max after the first two); ParaView's interactive rate gives the render window a desired update "
               "rate of %.3g frames/s, a budget of %.3g s; *still after*: the still render when the mouse stops. "
               "Wall time of the view's whole render, the window's own cost included."
               % ("{:,}".format(grid.GetNumberOfCells()), args.mesh, args.size, args.turns, ours["rate"], budget))
    out.append("")
    typical = ours["interactive_median"] <= budget
    every = ours["interactive_max"] <= budget
    full = ours["still_distance"] == 1.0
    out.append("**Goal (issue 31): interactive renders within the view's budget, the still render that follows "
               "full: %s** (interactive median %.3g s, max %.3g s, against %.3g s: %s; the still render after "
               "them at image sample distance %g)." % (
                   "met" if every and full else "not met", ours["interactive_median"], ours["interactive_max"],
                   budget, "every one within" if every else ("the median within, the slowest not" if typical
                                                             else "not within"), ours["still_distance"]))
    out.append("")
    out.append("| representation | first s | still s | interactive s, median / max | image sample distance while "
               "interacting | still after s |")
    out.append("|---|---|---|---|---|---|")
    out.append("| Ray Query Volume (`%s`) | %.2f | %.3f | %.3f / %.3f | %.1f | %.3f |" % (
        ours["method"], ours["first"], ours["still"], ours["interactive_median"], ours["interactive_max"],
        ours["distance"], ours["after"]))
    out.append("| ParaView's Volume (projected tetrahedra) | %.2f | %.3f | %.3f / %.3f | – | %.3f |" % (
        theirs["first"], theirs["still"], theirs["interactive_median"], theirs["interactive_max"], theirs["after"]))
    text = "\n".join(out) + "\n"
    sys.stdout.write(text)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(text)
    if ours["error"]:
        sys.exit("the mapper reported: " + ours["error"])


if __name__ == "__main__":
    main()
