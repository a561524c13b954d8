#!/usr/bin/env python3
"""Probe-filter benchmark (not a test): vtkRayQueryProbeFilter against vtkProbeFilter + vtkStaticCellLocator
in the same run, on generated meshes of >= 1 M cells, with 1 M random points in the mesh's bounding box.

  ./rqv python Testing/Benchmarks/bench_probe.py [--points N] [--meshes tet-grid:56,hex-grid:102,mixed:54]
                                                 [--methods bvh,rt-bvh,...] [--repeat 3] [--markdown FILE]

For each mesh: the peer in two subprocesses (the SMP backend is chosen when vtk is imported): VTK's default
backend (Sequential in ParaView's VTK here) and VTK_SMP_BACKEND_IN_USE=STDThread; then vtkRayQueryProbeFilter
with every method, in this process. Each filter runs twice on the same points: "cold" (the first Update:
the peer builds its cell locator, ours converts the grid and prepares the method) and "warm" (Modified() and
Update() again: what a pipeline pays for new points on the same source; the fastest of --repeat runs, which
keeps other load on the machine out of the numbers as far as it can). Probes/s are of the warm runs.
Every point array and cell array of the source (here "field" and "cellField") is probed by both.

Prints BENCHMARKS.md's "Probe filter" section body (provenance, the goal, one row per filter), --markdown into a
file as well; every timing of each filter (CPU seconds, the kernel's, the interpolation's) goes to stderr.
"""
import argparse
import datetime
import json
import os
import platform
import resource
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
METHODS = ["host", "bvh", "rt-bvh", "rep-faces", "shared-faces", "shared-bilinear-faces"]


def cpu_seconds():
    """User + system CPU seconds of this process, every thread (lavapipe's and VTK's) included."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def timed_update(f):
    """(wall, CPU) seconds of one Update()."""
    c0, t0 = cpu_seconds(), time.perf_counter()
    f.Update()
    return time.perf_counter() - t0, cpu_seconds() - c0


def make_mesh(spec):
    import rayqueryvolume as rqv

    shape, resolution = spec.split(":")
    src = rqv.vtkRayQueryMeshSource()
    src.SetShape(shape)
    src.SetResolution(int(resolution))
    src.Update()
    return src.GetOutput()


def make_points(grid, count, seed=1):
    import numpy as np
    import vtk
    from vtkmodules.util.numpy_support import numpy_to_vtk

    b = np.array(grid.GetBounds()).reshape(3, 2)
    xyz = np.random.default_rng(seed).uniform(b[:, 0], b[:, 1], (count, 3))
    points = vtk.vtkPoints()
    points.SetData(numpy_to_vtk(xyz, deep=1))
    poly = vtk.vtkPolyData()
    poly.SetPoints(points)
    return poly


def valid_count(output):
    from vtkmodules.util.numpy_support import vtk_to_numpy

    return int(vtk_to_numpy(output.GetPointData().GetArray("vtkValidPointMask")).sum())


def run_peer(spec, count, repeat):
    """In a subprocess: vtkProbeFilter + vtkStaticCellLocator, cold and warm; JSON on stdout."""
    import vtk

    grid = make_mesh(spec)
    poly = make_points(grid, count)
    f = vtk.vtkProbeFilter()
    f.SetInputData(poly)
    f.SetSourceData(grid)
    f.SetCellLocatorPrototype(vtk.vtkStaticCellLocator())
    cold, _ = timed_update(f)
    warm = cpu = float("inf")
    for _ in range(repeat):
        f.Modified()
        seconds, used = timed_update(f)
        warm, cpu = min(warm, seconds), min(cpu, used)
    locator = vtk.vtkStaticCellLocator()
    locator.SetDataSet(grid)
    t0 = time.perf_counter()
    locator.BuildLocator()
    build = time.perf_counter() - t0
    json.dump({"backend": vtk.vtkSMPTools.GetBackend(), "threads": vtk.vtkSMPTools.GetEstimatedNumberOfThreads(),
               "cold": cold, "warm": warm, "cpu": cpu, "locator_build": build, "valid": valid_count(f.GetOutput())},
              sys.stdout)


def peer(spec, count, backend, repeat):
    env = dict(os.environ)
    env.pop("VTK_SMP_BACKEND_IN_USE", None)
    if backend:
        env["VTK_SMP_BACKEND_IN_USE"] = backend
    out = subprocess.run([sys.executable, os.path.abspath(__file__), "--peer", spec, "--points", str(count), "--repeat", str(repeat)],
                         env=env, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def ours(grid, poly, method, repeat):
    import rayqueryvolume as rqv

    f = rqv.vtkRayQueryProbeFilter()
    f.SetInputData(poly)
    f.SetSourceData(grid)
    method, *switches = method.split("/")
    f.SetMethod(method)
    f.SetSortPoints("unsorted" not in switches)
    f.SetRefineParametricCoordinates("unrefined" not in switches)
    cold, _ = timed_update(f)
    preparation = f.GetLastPreparationSeconds()
    warm, best, cpu = float("inf"), None, float("inf")
    for _ in range(repeat):
        f.Modified()
        seconds, used = timed_update(f)
        cpu = min(cpu, used)
        if seconds < warm:
            warm = seconds
            best = (f.GetLastKernelSeconds(), f.GetLastLocateSeconds(), f.GetLastInterpolationSeconds(),
                    f.GetLastCorrectionSeconds(), f.GetLastCorrectedCount())
    return {"cold": cold, "warm": warm, "cpu": cpu, "preparation": preparation, "kernel": best[0],
            "locate": best[1], "interpolation": best[2], "check": best[3], "corrected": best[4],
            "resolved": f.GetResolvedMethod(), "valid": valid_count(f.GetOutput()),
            "device": f.GetLocator().GetDeviceDescription()}


def rate(count, seconds):
    return count / seconds if seconds > 0 else float("nan")


def fmt_rate(v):
    return "%.3g M" % (v / 1e6) if v >= 1e5 else "%.3g k" % (v / 1e3)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--meshes", default="tet-grid:56,hex-grid:102,mixed:54",
                    help="vtkRayQueryMeshSource Shape:Resolution, comma separated")
    ap.add_argument("--methods", default=",".join(METHODS),
                    help="methods; METHOD/unsorted and METHOD/unrefined switch SortPoints or "
                         "RefineParametricCoordinates off")
    ap.add_argument("--repeat", type=int, default=3, help="warm runs per filter; the fastest counts")
    ap.add_argument("--markdown", help="also write the table to this file")
    ap.add_argument("--peer", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.peer:
        run_peer(args.peer, args.points, args.repeat)
        return

    # This process (ours) with VTK's threads, as the threaded peer: the filter runs on the process's backend.
    os.environ.setdefault("VTK_SMP_BACKEND_IN_USE", "STDThread")
    import vtk  # noqa: F401  (after the environment is settled: the backend is chosen when vtk is imported)

    load = os.getloadavg()[0]
    methods = [m for m in args.methods.split(",") if m]
    results, device = [], ""
    for spec in args.meshes.split(","):
        grid = make_mesh(spec)
        cells = grid.GetNumberOfCells()
        print(f"# {spec}: {cells} cells, {args.points} points", file=sys.stderr, flush=True)
        sequential = peer(spec, args.points, None, args.repeat)
        threaded = peer(spec, args.points, "STDThread", args.repeat)
        print(f"  peer {sequential['backend']}: {sequential}\n  peer {threaded['backend']}: {threaded}",
              file=sys.stderr, flush=True)
        poly = make_points(grid, args.points)
        ours_here = []
        for method in methods:
            r = ours(grid, poly, method, args.repeat)
            device = r["device"]
            print(f"  {method}: {r}", file=sys.stderr, flush=True)  # every timing, for the log
            ours_here.append((method, r))
        results.append((spec, cells, sequential, threaded, ours_here))
    command = (f"./rqv python Testing/Benchmarks/bench_probe.py --points {args.points} --meshes {args.meshes} "
               f"--repeat {args.repeat}" + (f" --methods {args.methods}" if args.methods != ",".join(METHODS) else ""))
    text = markdown(results, args.points, command, load, device)
    print(text)
    if args.markdown:
        with open(args.markdown, "w", encoding="utf-8") as out:
            out.write(text)


def markdown(results, points, command, load, device, date=None):
    """BENCHMARKS.md's probe-filter section body: provenance, the goal, one row per filter (the peers first).
    results: (mesh spec, cells, Sequential peer, STDThread peer, [(method, ours())]) per mesh."""
    head = ["mesh", "cells", "filter", "warm s", "probes/s", "× vtkProbeFilter Sequential / STDThread", "cold s",
            "preparation s", "check s (corrected)", "warm s without the check (× Sequential)"]
    rows, goal, valid = [], [], set()
    for spec, cells, sequential, threaded, ours_here in results:
        for p in (sequential, threaded):
            rows.append([spec, f"{cells:,}", "vtkProbeFilter (%s, %d thread%s)" % (
                p["backend"], p["threads"], "s" if p["threads"] > 1 else ""), "%.2f" % p["warm"],
                fmt_rate(rate(points, p["warm"])), "1" if p is sequential else "%.2f" % (sequential["warm"] / p["warm"]),
                "%.2f" % p["cold"], "locator %.2f" % p["locator_build"], "–", "–"])
            valid.add(p["valid"])
        for method, r in ours_here:
            rows.append([spec, f"{cells:,}", "vtkRayQueryProbeFilter %s" % method, "%.2f" % r["warm"],
                         fmt_rate(rate(points, r["warm"])),
                         "%.1f / %.1f" % (sequential["warm"] / r["warm"], threaded["warm"] / r["warm"]),
                         "%.2f" % r["cold"], "%.2f" % r["preparation"], "%.2f (%d)" % (r["check"], r["corrected"]),
                         "%.2f (%.1f)" % (r["warm"] - r["check"], sequential["warm"] / (r["warm"] - r["check"]))])
            valid.add(r["valid"])
        if ours_here:
            method, r = min(ours_here, key=lambda mr: mr[1]["warm"])
            goal.append((sequential["warm"] / r["warm"], method, spec))
    lines = [
        f"*Measured* {date or datetime.date.today().isoformat()} on {platform.machine()}, {os.cpu_count()} cores "
        f"(load average {load:.2f} before the run), {device}: `{command}`.", "",
        f"{points:,} random points in the mesh's box; every point and cell array probed; *warm*: Update again on the "
        "same source (what a pipeline pays for new points), the fastest of the repeats; *cold*: the first Update (the "
        "peer builds its locator, ours converts and prepares). Every kernel answer is checked in double by the cell's own test and the "
        "points that fail it located again by `host` (*check*); *without the check*: what the kernels' own answers "
        "cost, the warm run less its check (a pass of its own over the answers; unchecked answers would have their "
        "parametric coordinates refined in double instead, not counted here). " +
        (f"Every filter found the same {valid.pop():,} points." if len(valid) == 1 else
         "The filters found different numbers of points: " + ", ".join(map(str, sorted(valid))) + "."), "",
        "**Goal (issue 30): 100x vtkProbeFilter (Sequential) on each mesh: met on %d of %d** (the fastest filter: %s)."
        % (sum(g[0] >= 100 for g in goal), len(goal), ", ".join("%s %.0fx on %s" % (m, x, s) for x, m, s in goal)), "",
        "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
