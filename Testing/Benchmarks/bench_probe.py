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
keeps other load on the machine out of the numbers as far as it can). Probes/s are of the warm runs. The CPU
seconds (user + system, all threads of the process, lavapipe's included) are the work done, which other load on
the machine changes far less than the wall time.
Every point array and cell array of the source (here "field" and "cellField") is probed by both.

Prints a Markdown table, with the Vulkan device and the machine; --markdown writes it to a file as well.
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

    import vtk  # noqa: F401  (after the peers' environment is settled: this process keeps VTK's default)

    load = os.getloadavg()[0]
    methods = [m for m in args.methods.split(",") if m]
    rows, device = [], ""
    for spec in args.meshes.split(","):
        grid = make_mesh(spec)
        cells = grid.GetNumberOfCells()
        print(f"# {spec}: {cells} cells, {args.points} points", file=sys.stderr, flush=True)
        sequential = peer(spec, args.points, None, args.repeat)
        threaded = peer(spec, args.points, "STDThread", args.repeat)
        print(f"  peer {sequential['backend']}: {sequential}\n  peer {threaded['backend']}: {threaded}",
              file=sys.stderr, flush=True)
        for p in (sequential, threaded):
            rows.append([spec, cells, "vtkProbeFilter (%s, %d thread%s)" % (p["backend"], p["threads"],
                                                                        "s" if p["threads"] > 1 else ""),
                         "%.2f" % p["cold"], "%.2f" % p["warm"], "%.2f" % p["cpu"],
                         fmt_rate(rate(args.points, p["warm"])),
                         "1" if p is sequential else "%.2f" % (sequential["warm"] / p["warm"]),
                         "1" if p is sequential else "%.2f" % (sequential["cpu"] / p["cpu"]),
                         "–", "–", "–", "–", "–", "–", "locator %.2f" % p["locator_build"], str(p["valid"])])
        poly = make_points(grid, args.points)
        for method in methods:
            r = ours(grid, poly, method, args.repeat)
            device = r["device"]
            print(f"  {method}: {r}", file=sys.stderr, flush=True)
            ratios = "%.1f / %.1f" % (sequential["warm"] / r["warm"], threaded["warm"] / r["warm"])
            # The kernels' own answers, unchecked: the same run less the check's time.
            unchecked = "%.1f" % (sequential["warm"] / max(1e-9, r["warm"] - r["check"]))
            cpu_ratios = "%.1f / %.1f" % (sequential["cpu"] / r["cpu"], threaded["cpu"] / r["cpu"])
            rows.append([spec, cells, "vtkRayQueryProbeFilter %s" % method, "%.2f" % r["cold"], "%.2f" % r["warm"],
                         "%.2f" % r["cpu"], fmt_rate(rate(args.points, r["warm"])), ratios, cpu_ratios,
                         "%.2f" % r["kernel"], "%.2f" % r["locate"], "%.2f" % r["check"], str(r["corrected"]),
                         unchecked, "%.2f" % r["interpolation"], "%.2f" % r["preparation"], str(r["valid"])])
    head = ["mesh", "cells", "filter", "cold s", "warm s", "warm CPU s", "probes/s (warm)",
            "× peer Sequential / STDThread (warm)", "× (CPU time)",
            "kernel s", "locate s", "check s", "corrected", "× Sequential without the check",
            "interpolation s", "preparation s", "valid points"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    info = [
        f"Command: `./rqv python Testing/Benchmarks/bench_probe.py --points {args.points} --meshes {args.meshes} "
        f"--repeat {args.repeat}`",
        f"Date: {datetime.date.today().isoformat()}; machine: {platform.machine()}, {os.cpu_count()} cores, "
        f"load average before the run {load:.2f}; Vulkan device: {device}",
    ]
    text = "\n".join(info + [""] + lines) + "\n"
    print(text)
    if args.markdown:
        with open(args.markdown, "w", encoding="utf-8") as out:
            out.write(text)


if __name__ == "__main__":
    main()
