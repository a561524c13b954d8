#!/usr/bin/env python3
"""What each rendering feature beyond VTK's unstructured mappers costs a frame (not a test): the plain
composite frame against the same frame with each blend mode, a clipping plane, shading, gradient opacity
and three independent components, on a tet mesh and a mixed mesh, 512x512 on this machine's Vulkan device.

  ./rqv python Testing/Benchmarks/bench_features.py [--size 512] [--frames 3] [--markdown FILE]

Each row: the median of --frames renders after one warm-up (the kernel for that feature compiled there),
the mapper's own render time (GetLastRenderTime), and that over the plain frame's; and the warm-up's wall
time with Mesa's shader cache off, what the feature's first render costs on a fresh machine (lavapipe
compiling its kernel is most of it)."""
import argparse
import datetime
import os
import platform
import statistics
import sys
import time

# Every warm-up compiles its kernel, as on a fresh machine (read when the Vulkan device is made).
os.environ["MESA_SHADER_CACHE_DISABLE"] = "true"

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "Python"))

import numpy as np  # noqa: E402
import vtk  # noqa: E402
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy  # noqa: E402

import rayqueryvolume as rqv  # noqa: E402
import rqv_scenes as s  # noqa: E402


def with_components(scene):
    """The scene's array as three components (it, its reverse, zero): three independent components."""
    values = vtk_to_numpy(scene.grid.GetPointData().GetArray(scene.array)).astype(np.float64)
    lo, hi = values.min(), values.max()
    three = numpy_to_vtk(np.stack([values, lo + hi - values, np.zeros_like(values)], axis=1), deep=1)
    three.SetName("three")
    scene.grid.GetPointData().AddArray(three)
    for c in (1, 2):
        scene.prop.SetScalarOpacity(c, scene.prop.GetScalarOpacity(0))
        scene.prop.SetColor(c, scene.prop.GetRGBTransferFunction(0))
    scene.array = "three"
    return scene


FEATURES = [
    ("composite (plain)", lambda m, sc: None),
    ("maximum intensity", lambda m, sc: m.SetBlendModeToMaximumIntensity()),
    ("minimum intensity", lambda m, sc: m.SetBlendModeToMinimumIntensity()),
    ("average intensity", lambda m, sc: m.SetBlendModeToAverageIntensity()),
    ("additive", lambda m, sc: m.SetBlendModeToAdditive()),
    ("a clipping plane", lambda m, sc: m.AddClippingPlane(plane(sc))),
    ("shading", lambda m, sc: sc.prop.ShadeOn()),
    ("gradient opacity", lambda m, sc: sc.prop.SetGradientOpacity(ramp())),
    ("three independent components", lambda m, sc: with_components(sc)),
]


def ramp():
    go = vtk.vtkPiecewiseFunction()
    go.AddPoint(0.0, 0.2)
    go.AddPoint(1.0, 1.0)
    return go


def plane(scene):
    p = vtk.vtkPlane()
    p.SetOrigin(*scene.grid.GetCenter())
    p.SetNormal(1.0, 0.3, 0.2)
    return p


def measure(make_scene, feature, size, frames):
    scene = make_scene()
    scene.size = size
    m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
    feature(m, scene)
    start = time.perf_counter()
    _, win = s.render(scene, m)  # warm-up: preparation and the feature's kernel
    first = time.perf_counter() - start
    times = []
    for _ in range(frames):
        win.Render()
        times.append(m.GetLastRenderTime())
    return statistics.median(times), first, m.GetLastError(), m.GetDeviceDescription()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--markdown")
    args = ap.parse_args()
    rows, device = [], ""
    for name, make in (("tets (ironProt, 66,960)", s.iron_protein), ("mixed (mixed_mesh)", s.mixed_mesh)):
        for label, feature in FEATURES:
            seconds, first, error, device = measure(make, feature, args.size, args.frames)
            rows.append((name, label, seconds, error, first))
            print(rows[-1], file=sys.stderr, flush=True)
    text = markdown(rows, "./rqv python Testing/Benchmarks/bench_features.py --size %d --frames %d" % (args.size, args.frames),
                    args.size, args.frames, device)
    print(text)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(text + "\n")


def markdown(rows, command, size, frames, device, date=None):
    """BENCHMARKS.md's features section body: provenance, a line of legend, one row per feature with each mesh
    beside: its frame seconds and that over the plain frame's, and its first render's seconds (Mesa's cache
    off). rows: (mesh, feature, seconds, error, first render seconds)."""
    meshes = list(dict.fromkeys(r[0] for r in rows))
    plain = {m: next(r[2] for r in rows if r[0] == m) for m in meshes}
    cell = {(r[0], r[1]): "%.3f (%.2fx)%s | %.1f" % (r[2], r[2] / plain[r[0]], " " + r[3] if r[3] else "", r[4])
            for r in rows}
    lines = ["*Measured* %s on %s, %d cores, %s: `%s`." % (date or datetime.date.today(), platform.machine(),
                                                       os.cpu_count(), device, command), "",
             "Seconds a %dx%d frame (the median of %d after a warm-up) and that over the plain composite frame's. "
             "Each feature is a specialisation of the marcher: a plain frame carries none of its code. *first*: "
             "the warm-up's wall time with Mesa's shader cache off, as on a fresh machine: the preparation and "
             "lavapipe compiling the feature's kernel (one core), most of it the compile." %
             (size, size, frames), "",
             "| feature | " + " | ".join("%s | first s" % m for m in meshes) + " |",
             "|---|" + "---|---|" * len(meshes)]
    for label in dict.fromkeys(r[1] for r in rows):
        lines.append("| %s | " % label + " | ".join(cell.get((m, label), "– | –") for m in meshes) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
