#!/usr/bin/env python3
"""./rqv bench: the paper's benchmarks (Morrical et al., TVCG 2020, Tables 1-3 and Section 9) measured here,
with VTK's peers in the same run, written into BENCHMARKS.md (only the sections between this driver's
<!-- rqv-bench:begin NAME --> / <!-- rqv-bench:end NAME --> markers; other sections are kept) and PNG plots.

What it measures, per dataset (VTK's real meshes, gmsh meshes generated now, the project's procedural meshes):
  queries      synthetic uniform (one query per cell at its parametric centre, cell order) and synthetic random
               (a random cell, a random point in it), cell ids and scalars, per method (rqv-bench-kernels,
               kernel time), and vtkProbeFilter + vtkStaticCellLocator on the very same points (Sequential and
               STDThread SMP backends, locator prebuilt); sample error of each method against the probe filter
  memory       (the paper's Table 1) faces, final and peak device bytes, with and without pre-splitting
  prepare      preprocessing seconds per method; vtkStaticCellLocator's build as the peer's
  specialised  specialised vs generic kernels on the same scene
  frames       VTK's three unstructured volume mappers: steady frame time and image error (RMSE, max) against
               the reference renderer (reference_render.py: vtkProbeFilter in double at a fine step)
  error/time   image error against frame time: a point per VTK mapper, a curve per adaptive setting of ours
               (one point per sample distance, rqv_mapper_frames())
The report is compact: one table per question with the peers beside, one line of provenance and one of legend.

  run_benchmarks.py [--quick] [--out DIR] [--sizes 1000000,...] [--real NAMES|all|none] [--generated NAMES|all|none]
                    [--procedural NAMES|none] [--methods a,b] [--frame-size N] [--frame-cells N] [--skip-frames]
                    [--skip-probe] [--skip-gpu-free-peers] [--large N]
--quick: the ctest smoke run: tiny procedural meshes, tiny frames, no gmsh, everything into --out (a temporary
folder), never the repository's BENCHMARKS.md.
"""
import argparse
import datetime
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time

os.environ.setdefault("VTK_SMP_BACKEND_IN_USE", "STDThread")  # this process: the reference renderer, threaded

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)

import numpy as np  # noqa: E402
import vtk  # noqa: E402

import meshes  # noqa: E402
import reference_render as rr  # noqa: E402

METHODS = ["bvh", "rt-bvh", "rep-faces", "shared-faces", "shared-bilinear-faces"]
PROCEDURAL = {  # name -> (rqv-bench-kernels --mesh, --size, vtkRayQueryMeshSource shape and options)
    "proc-tets": ("tets", 55, "tet-grid", {"Resolution": 55, "Jitter": 0.2}),
    "proc-twisted-hexes": ("twisted", 100, "hex-grid", {"Resolution": 100, "Twist": 0.6, "Jitter": 0.1}),
    "proc-mixed": ("mixed", 55, "mixed", {"Resolution": 55}),  # about 1 M cells, conforming, with pyramids
}
QUICK_PROCEDURAL = {
    "proc-tets": ("tets", 8, "tet-grid", {"Resolution": 8, "Jitter": 0.2}),
    "proc-mixed": ("mixed", 8, "mixed", {"Resolution": 8}),
}


def log(*a):
    print("bench:", *a, file=sys.stderr, flush=True)


# ---------------------------------------------------------------- the machine

def machine_description():
    cpu = platform.processor() or "?"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        kb = int(next(l for l in open("/proc/meminfo") if l.startswith("MemTotal")).split()[1])
        mem = "%.0f GiB" % (kb / 2 ** 20)
    except (OSError, StopIteration):
        pass
    osname = platform.platform()
    try:
        osname = next(l for l in open("/etc/os-release") if l.startswith("PRETTY_NAME")).split("=", 1)[1].strip().strip('"')
    except (OSError, StopIteration):
        pass
    return "%s, %d cores, %s, %s" % (cpu, os.cpu_count() or 0, mem, osname)


# ---------------------------------------------------------------- kernel runs (rqv-bench-kernels)

def tool_path():
    return os.path.join(meshes.build_dir(), "bin", "rqv-bench-kernels")


REFUSED = []  # (dataset, method, message): methods that refused a mesh


def run_tool(args, timeout=3600, dataset=None):
    """rqv-bench-kernels' JSON rows. A method that fails (an over-shared face, say) is run again alone, so
    one refusal does not lose the others; its message goes to REFUSED (rows with "error" never come back)."""
    cmd = [tool_path()] + args
    env = dict(os.environ, XDG_RUNTIME_DIR=os.environ.get("XDG_RUNTIME_DIR", "/tmp"))
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    rows = [json.loads(l) for l in p.stdout.splitlines() if l.startswith("{")]
    if p.returncode != 0:
        log("rqv-bench-kernels failed:", " ".join(cmd), p.stderr.strip()[-2000:])
        i = args.index("--methods")
        asked = args[i + 1].split(",")
        done = {r["method"] for r in rows}
        for m in asked:
            if m in done:
                continue
            one = args[:i + 1] + [m] + args[i + 2:]
            q = subprocess.run([tool_path()] + one, capture_output=True, text=True, timeout=timeout, env=env)
            got = [json.loads(l) for l in q.stdout.splitlines() if l.startswith("{")]
            rows += got
            if q.returncode != 0 and not got:
                msg = (q.stderr.strip().splitlines() or ["failed"])[-1].replace("rqv-bench-kernels: ", "")
                rows.append({"method": m, "error": msg})
    ok = [r for r in rows if "error" not in r]
    for r in rows:
        if "error" in r and dataset and (dataset, r["method"], r["error"]) not in REFUSED:
            REFUSED.append((dataset, r["method"], r["error"]))
    return ok, p.stderr


def read_points(path):
    with open(path, "rb") as f:
        nu, nr = np.frombuffer(f.read(16), dtype="<u8")
        uniform = np.frombuffer(f.read(int(nu) * 24), dtype="<f8").reshape(-1, 3)
        random = np.frombuffer(f.read(int(nr) * 24), dtype="<f8").reshape(-1, 3)
    return uniform, random


# ---------------------------------------------------------------- datasets

class Dataset:
    def __init__(self, name, kind, note, loader, tool_args=None):
        self.name, self.kind, self.note, self._loader = name, kind, note, loader
        self.tool_args = tool_args  # procedural: the tool makes the mesh itself
        self._grid = None
        self.generate_s = 0.0

    def grid(self):
        if self._grid is None:
            self._grid, self.array, self.association, self.generate_s = self._loader()
        return self._grid

    def mesh_args(self, workdir):
        if self.tool_args:
            return list(self.tool_args)
        path = os.path.join(workdir, self.name + ".rqvmesh")
        if not os.path.exists(path):
            meshes.write_rqvmesh(path, self.grid(), self.array, self.association)
        return ["--mesh-file", path]

    def release(self):
        self._grid = None


def real_dataset(name):
    entry = next(e for e in meshes.REAL if e[0] == name)

    def load():
        g, a, assoc = meshes.load_real(name)
        return g, a, assoc, 0.0

    return Dataset(name, "real", entry[3], load)


def generated_dataset(name, cells):
    def load():
        g, s = meshes.generated(name, cells)
        return g, "field", "points", s

    return Dataset("%s-%s" % (name, human(cells)), "gmsh", meshes.GENERATED[name][1], load)


def procedural_dataset(name, spec):
    mesh, size, shape, opts = spec

    def load():
        import rayqueryvolume as rqv
        src = rqv.vtkRayQueryMeshSource()
        src.SetShape(shape)
        for k, v in opts.items():
            getattr(src, "Set" + k)(v)
        src.Update()
        g = vtk.vtkUnstructuredGrid()
        g.ShallowCopy(src.GetOutput())
        return g, "field", "points", 0.0

    # the tool builds the same mesh itself (the same generator under both)
    return Dataset(name, "procedural", "procedural %s (Data/Procedural)" % shape, load, ["--mesh", mesh, "--size", str(size)])


def human(n):
    return "%gM" % (n / 1e6) if n >= 1e6 else "%gk" % (n / 1e3) if n >= 1e3 else str(n)


# ---------------------------------------------------------------- the probe-filter peer (a subprocess per SMP backend)

def probe_worker(argv):
    """--probe-worker DATASET_SPEC POINTS OUT: vtkProbeFilter rates on the dumped points, JSON into OUT."""
    import vtk_peers
    spec, points, out = argv
    kind, name, extra = spec.split(":", 2)
    if kind == "real":
        g, a, assoc = meshes.load_real(name)
    elif kind == "gmsh":
        g, _ = meshes.generated(name, int(extra))
        a, assoc = "field", "points"
    else:
        import rayqueryvolume as rqv
        mesh, size, shape, opts = json.loads(extra)
        src = rqv.vtkRayQueryMeshSource()
        src.SetShape(shape)
        for k, v in opts.items():
            getattr(src, "Set" + k)(v)
        src.Update()
        g, a, assoc = src.GetOutput(), "field", "points"
    uniform, random = read_points(points)
    res = {"backend": os.environ.get("VTK_SMP_BACKEND_IN_USE", "Sequential")}
    for label, xyz in (("uniform", uniform), ("random", random)):
        build, secs, valid = vtk_peers.probe_rate(g, a, xyz, assoc)
        res[label + "_per_s"] = len(xyz) / secs
        res[label + "_valid"] = valid
        res["locator_build_s"] = build
    json.dump(res, open(out, "w"))


def dataset_spec(ds):
    if ds.kind == "real":
        return "real:%s:" % ds.name
    if ds.kind == "gmsh":
        base, size = ds._spec
        return "gmsh:%s:%d" % (base, size)
    return "proc:%s:%s" % (ds.name, json.dumps(ds._spec))


def probe_peer(ds, points, workdir):
    out = {}
    for backend in ("Sequential", "STDThread"):
        path = os.path.join(workdir, "probe-%s-%s.json" % (ds.name, backend))
        env = dict(os.environ, VTK_SMP_BACKEND_IN_USE=backend)
        p = subprocess.run([sys.executable, os.path.abspath(__file__), "--probe-worker", dataset_spec(ds), points, path],
                           env=env, capture_output=True, text=True)
        if p.returncode != 0 or not os.path.exists(path):
            log("probe peer failed on", ds.name, backend, p.stderr[-1500:])
            continue
        out[backend] = json.load(open(path))
    return out


# ---------------------------------------------------------------- sample error of the methods (VTK layer)

def sample_errors(ds, random_points, methods, count):
    """Max and RMS |value - vtkProbeFilter's| of SampleScalars on `count` of the random points, per method,
    relative to the array's range; and the fraction of points whose cell the method found (ids != -1)."""
    import rayqueryvolume as rqv
    from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
    grid = ds.grid()
    xyz = random_points[:count]
    prober = rr.Prober(grid, ds.array, ds.association)
    truth, valid = prober(xyz)
    data = grid.GetPointData() if ds.association == "points" else grid.GetCellData()
    lo, hi = data.GetArray(ds.array).GetRange(-1)
    span = (hi - lo) or 1.0
    pts = vtk.vtkPoints()
    pts.SetDataTypeToDouble()
    pts.SetData(numpy_to_vtk(np.ascontiguousarray(xyz), deep=1))
    out = {}
    for m in methods:
        loc = rqv.vtkRayQueryLocator()
        loc.SetDataSet(grid)
        loc.SetMethod(m)
        loc.SetScalarArrayName(ds.array)
        loc.SetScalarAssociation(vtk.vtkDataObject.FIELD_ASSOCIATION_POINTS if ds.association == "points"
                                 else vtk.vtkDataObject.FIELD_ASSOCIATION_CELLS)
        values = vtk.vtkFloatArray()
        if not loc.SampleScalars(pts, values):
            out[m] = {"error": loc.GetLastError()}
            continue
        v = vtk_to_numpy(values).astype(np.float64)
        found = np.isfinite(v) & valid
        d = np.abs(v[found] - truth[found]) / span
        out[m] = {"max": float(d.max()) if len(d) else 0.0, "rms": float(np.sqrt(np.mean(d ** 2))) if len(d) else 0.0,
                  "missed": float(np.mean(~np.isfinite(v) & valid))}
    return out


# ---------------------------------------------------------------- frames

def frame_scene(grid, array, association):
    data = grid.GetPointData() if association == "points" else grid.GetCellData()
    rng = data.GetArray(array).GetRange(-1)
    b = np.array(grid.GetBounds()).reshape(3, 2)
    diag = float(np.linalg.norm(b[:, 1] - b[:, 0]))
    import vtk_peers
    prop = vtk_peers.volume_property(rng, diag / 25)
    cam = rr.Camera.looking_at(grid.GetBounds(), azimuth=35, elevation=25, distance_factor=0.95)
    return prop, cam, diag


def rqv_mapper_frames(grid, array, association, camera, size, prop, diag, steps, frames=3, method="auto",
                      adaptive=(), defaults=True):
    """Our mapper's frames, for the frames table and the error-vs-time curves: a list of
    {"label", "sample_distance", "frame_s", "first_frame_s", "image"} (image as vtk_peers.grab returns it: float
    RGB, row 0 at the bottom), one per sample distance diag / n for n in `steps`, rendered exactly as the VTK
    peers are (vtk_peers.render_frames: the same window, property and camera, a warm-up frame, the median of
    the timed frames). `adaptive`: (block, tolerance) pairs, each one more row per sample distance with
    AdaptiveBlockSize and AdaptiveTolerance set (and "traced", the fraction of rays it traced)."""
    import rayqueryvolume as rqv
    import vtk_peers
    results = []

    def render(configure, frame_count=frames, rate=None):
        """Frames of a mapper that `configure` sets up: (timings, image, the last mapper made)."""
        made = []

        def make_mapper():
            m = rqv.vtkUnstructuredGridVolumeRayQueryMapper()
            m.SetMethod(method)
            configure(m)
            made.append(m)
            return m
        vtk_peers.MAPPERS["rqv"] = (make_mapper, False)
        try:
            r, image = vtk_peers.render_frames("rqv", grid, array, association, camera, size, prop,
                                               frames=frame_count, desired_update_rate=rate)
        finally:
            del vtk_peers.MAPPERS["rqv"]
        return r, image, made[-1]

    def add(label, r, image, m, **extra):
        results.append({"label": label, "frame_s": r["frame_s"], "first_frame_s": r["first_frame_s"], "image": image,
                        "adaptive_block": m.GetAdaptiveBlockSize(), "adaptive_tolerance": m.GetAdaptiveTolerance(),
                        "traced": m.GetLastTracedFraction()} | extra)
        log("  frames: %s: %.3f s a frame (first %.3f s)" % (label, r["frame_s"], r["first_frame_s"]))

    # The mapper as a user gets it: every setting its default, a still render and an interactive one at
    # ParaView's 15 frames/s (VTK's render budget: the image sample distance follows the allocated time).
    for rate in ((None, 15.0) if defaults else ()):
        r, image, m = render(lambda m: None, frames if rate is None else max(frames, 8), rate)
        add("rqv %s defaults, %s" % (m.GetResolvedMethod(), "still" if rate is None else
            "interactive at %g frames/s (image sample distance %.2g)" % (rate, m.GetImageSampleDistance())),
            r, image, m, sample_distance=0.0, interactive=rate)
    for n, (block, tolerance) in [(n, v) for n in steps for v in [(1, 0.0)] + list(adaptive)]:
        def configure(m, distance=diag / n, block=block, tolerance=tolerance):
            m.SetSampleDistance(distance)
            m.SetAdaptiveBlockSize(block)
            m.SetAdaptiveTolerance(tolerance)
        r, image, m = render(configure)
        add("rqv %s d=1/%d" % (m.GetResolvedMethod(), n) + (" adaptive %d/%g" % (block, tolerance) if block > 1 else ""),
            r, image, m, sample_distance=diag / n)
    return results


def frames_for(ds, size, workdir, plots, frames, skip_peers, reference_steps=1000, steps=(50, 100, 200, 400, 800),
               adaptive=()):
    import vtk_peers
    grid = ds.grid()
    prop, cam, diag = frame_scene(grid, ds.array, ds.association)
    res = {"dataset": ds.name, "cells": grid.GetNumberOfCells(), "size": size, "mappers": {}}
    step = diag / reference_steps
    key = "%s-%dx%d-%g" % (ds.name, size[0], size[1], step)
    ref_path = os.path.join(meshes.cache_dir(), "reference-%s-v1.npy" % key)
    t0 = time.perf_counter()
    if os.path.exists(ref_path):
        ref = np.load(ref_path)
        res["reference_s"] = None
    else:
        ref = rr.render(grid, ds.array, cam, size, step, association=ds.association, volume_property=prop)
        res["reference_s"] = time.perf_counter() - t0
        np.save(ref_path, ref)
    ref_rgb = rr.over(ref)
    res["reference_step"] = step
    res["reference_step_rel"] = step / diag
    # how converged the reference is: the same at twice the step
    half = rr.render(grid, ds.array, cam, (max(8, size[0] // 4), max(8, size[1] // 4)), 2 * step,
                     association=ds.association, volume_property=prop)
    quarter_ref = rr.render(grid, ds.array, cam, (max(8, size[0] // 4), max(8, size[1] // 4)), step,
                            association=ds.association, volume_property=prop)
    res["reference_self_rmse_2x_step"] = rr.image_error(rr.over(half), rr.over(quarter_ref))[0]
    images = {"reference": ref_rgb}
    if not skip_peers:
        for name in vtk_peers.MAPPERS:
            log("  frames:", name, ds.name, "%dx%d" % size)
            try:
                r, img = vtk_peers.render_frames(name, grid, ds.array, ds.association, cam, size, prop,
                                                 frames=frames, warmup=1)
            except Exception as e:  # a mapper that fails is reported, not hidden
                res["mappers"][name] = {"error": str(e)}
                continue
            r["rmse"], r["max"] = rr.image_error(img, ref_rgb)
            res["mappers"][name] = r
            images[name] = img
    ours = rqv_mapper_frames(grid, ds.array, ds.association, cam, size, prop, diag, steps, frames=frames,
                             adaptive=adaptive)
    res["rqv_mapper"] = None
    if ours:
        res["rqv_mapper"] = []
        for o in ours:
            e = rr.image_error(o["image"], ref_rgb)
            res["rqv_mapper"].append({k: o[k] for k in ("label", "sample_distance", "frame_s", "first_frame_s",
                                                         "adaptive_block", "adaptive_tolerance", "traced")} |
                                     {"rmse": e[0], "max": e[1], "interactive": o.get("interactive")})
            images[o["label"]] = o["image"]
    if plots:
        montage(images, os.path.join(plots, "frames-%s.png" % ds.name), ds.name)
    return res


# ---------------------------------------------------------------- plots

def plt_module():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def montage(images, path, title):
    plt = plt_module()
    n = len(images)
    fig, axes = plt.subplots(1, n, figsize=(2.2 * n, 2.5))
    axes = np.atleast_1d(axes)
    for ax, (name, img) in zip(axes, images.items()):
        ax.imshow(np.clip(np.flipud(img), 0, 1), interpolation="nearest")
        ax.set_title(name.replace("vtk-", ""), fontsize=7)
        ax.axis("off")
    fig.suptitle(title, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_queries(rows, probes, path):
    plt = plt_module()
    names = list(dict.fromkeys(r["dataset"] for r in rows))
    fig, ax = plt.subplots(figsize=(max(6, 0.9 * len(names) + 2), 3.6))
    width = 0.8 / (len(METHODS) + 1)
    x = np.arange(len(names))
    for k, m in enumerate(METHODS):
        vals = [next((r["random_ids_per_s"] for r in rows if r["dataset"] == d and r["method"] == m), np.nan) for d in names]
        ax.bar(x + k * width, vals, width, label=m)
    peer = [probes.get(d, {}).get("STDThread", {}).get("random_per_s", np.nan) for d in names]
    ax.bar(x + len(METHODS) * width, peer, width, label="vtkProbeFilter (STDThread)", color="k")
    ax.set_yscale("log")
    ax.set_ylabel("random point queries / s (cell ids)")
    ax.set_xticks(x + 0.4)
    ax.set_xticklabels(names, rotation=30, ha="right", fontsize=7)
    ax.legend(fontsize=6, ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_memory(rows, path):
    plt = plt_module()
    names = list(dict.fromkeys(r["dataset"] for r in rows))
    fig, ax = plt.subplots(figsize=(max(6, 0.9 * len(names) + 2), 3.6))
    width = 0.8 / len(METHODS)
    x = np.arange(len(names))
    for k, m in enumerate(METHODS):
        fin = [next((r["final_bytes"] / r["cells"] for r in rows if r["dataset"] == d and r["method"] == m), np.nan) for d in names]
        peak = [next((r["peak_bytes"] / r["cells"] for r in rows if r["dataset"] == d and r["method"] == m), np.nan) for d in names]
        ax.bar(x + k * width, peak, width, color="C%d" % k, alpha=0.35)
        ax.bar(x + k * width, fin, width, color="C%d" % k, label=m)
    ax.set_ylabel("device bytes / cell (solid final, pale peak)")
    ax.set_xticks(x + 0.4)
    ax.set_xticklabels(names, rotation=30, ha="right", fontsize=7)
    ax.legend(fontsize=6, ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_error_vs_time(frames, path):
    plt = plt_module()
    n = len(frames)
    fig, axes = plt.subplots(1, max(1, n), figsize=(3.3 * max(1, n), 3.2), squeeze=False)
    markers = {"vtk-bunyk-raycast": "o", "vtk-projected-tetra": "s", "vtk-zsweep": "^"}
    for ax, f in zip(axes[0], frames):
        for name, r in f["mappers"].items():
            if "rmse" in r:
                ax.scatter([r["frame_s"]], [r["rmse"]], marker=markers.get(name, "x"), label=name.replace("vtk-", ""))
        if f.get("rqv_mapper"):
            # One curve per adaptive setting (block 1: every pixel traced), each over the sample distances.
            # The defaults' rows are points of their own.
            stepped = [p for p in f["rqv_mapper"] if p["sample_distance"] > 0]
            settings = sorted({(p.get("adaptive_block", 1), p.get("adaptive_tolerance", 0.0)) for p in stepped})
            for block, tolerance in settings:
                pts = sorted((p for p in stepped if (p.get("adaptive_block", 1), p.get("adaptive_tolerance", 0.0))
                              == (block, tolerance)), key=lambda p: p["sample_distance"], reverse=True)
                ax.plot([p["frame_s"] for p in pts], [p["rmse"] for p in pts], "-x",
                        label="rqv" + (" adaptive %d/%g" % (block, tolerance) if block > 1 else ""))
            for p in f["rqv_mapper"]:
                if p["sample_distance"] == 0:
                    ax.scatter([p["frame_s"]], [p["rmse"]], marker="*" if not p.get("interactive") else "P",
                               label="rqv defaults, " + ("interactive" if p.get("interactive") else "still"))
        else:
            ax.text(0.02, 0.02, "rqv mapper: not measured yet", transform=ax.transAxes, fontsize=6)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.margins(0.25)
        ax.set_xlabel("frame time (s), %dx%d" % tuple(f["size"]), fontsize=7)
        ax.set_ylabel("image RMSE vs reference", fontsize=7)
        ax.set_title(f["dataset"], fontsize=8)
        ax.tick_params(labelsize=6)
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


# ---------------------------------------------------------------- BENCHMARKS.md

def replace_sections(path, sections, order):
    """Writes each section between its markers; sections this driver did not write are kept as they are."""
    text = open(path, encoding="utf-8").read() if os.path.exists(path) else "# Benchmarks\n\n"
    for name in order:
        body = sections[name].rstrip() + "\n"
        block = "<!-- rqv-bench:begin %s -->\n%s<!-- rqv-bench:end %s -->" % (name, body, name)
        pattern = re.compile(r"<!-- rqv-bench:begin %s -->.*?<!-- rqv-bench:end %s -->" % (re.escape(name), re.escape(name)), re.S)
        if pattern.search(text):
            text = pattern.sub(lambda _: block, text)
        else:
            text = text.rstrip() + "\n\n" + block + "\n"
    open(path + ".tmp", "w", encoding="utf-8").write(text)
    os.replace(path + ".tmp", path)


def mrate(v):
    """Millions a second, three digits; '–' for nothing measured."""
    return "–" if not v or v != v else "%.3g" % (v / 1e6)


def mb(b):
    return "%.1f" % (b / 2 ** 20)


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c).replace("|", "/") for c in r) + " |" for r in rows]
    return "\n".join(out)


def stamp(ctx, device=None):
    """A section's one line of provenance: date, command (the machine is the first section's, unless the
    section's run had another device)."""
    other = " on %s" % ctx["device"] if device and ctx.get("device") != device else ""
    return "*Measured* %s%s: `%s`." % (ctx["date"], other, ctx["command"])


def methods_of(rows):
    """The methods in the rows, in METHODS' order, then any others."""
    seen = list(dict.fromkeys(r["method"] for r in rows))
    return [m for m in METHODS if m in seen] + [m for m in seen if m not in METHODS]


def worst(values):
    """(value, method) pairs -> the largest, named only where the methods disagree."""
    values = [(v, m) for v, m in values if v is not None]
    if not values:
        return None, ""
    hi, lo = max(values), min(values)
    return hi[0], ("" if hi[0] <= 1.1 * lo[0] else hi[1])


def frame_goal(f):
    """Our fastest still frame at no more RMSE than the fastest VTK mapper, against it:
    (peer name, peer row, our row or None)."""
    peers = [(m["frame_s"], name) for name, m in f["mappers"].items() if "frame_s" in m]
    if not peers or not f.get("rqv_mapper"):
        return None, None, None
    name = min(peers)[1]
    peer = f["mappers"][name]
    ok = [o for o in f["rqv_mapper"] if o["rmse"] <= peer["rmse"] and not o.get("interactive")]
    return name, peer, min(ok, key=lambda o: o["frame_s"]) if ok else None


def frame_cell(r):
    """A frame as the frames table shows it: seconds, RMSE / max."""
    return "%.3g s, %.4f / %.2f" % (r["frame_s"], r["rmse"], r["max"]) if r and "frame_s" in r else "–"


def write_report(ctx, kernel_rows, presplit_rows, generic_rows, probes, errors, frames, md_path, plots_rel,
                 refused=()):
    """The generated sections of BENCHMARKS.md: one compact table per question, the peers beside, a line of
    provenance and a line of legend each; the plots linked."""
    s = {}
    device = ctx.get("device")
    query_rows = [r for r in kernel_rows if not r.get("memory_only")]
    methods = methods_of(kernel_rows)
    s["machine"] = "\n".join([
        "## How these were measured", "",
        "Lavapipe runs: %s; Vulkan device %s. Query rates are kernel time only (`Scene::lastKernelSeconds`: "
        "recording, submission, device work and the wait, no transfers), the best of %d runs; vtkProbeFilter's "
        "are the wall time of `Update()` with its vtkStaticCellLocator built beforehand, on the very same points, "
        "under VTK's Sequential and STDThread SMP backends. The gmsh meshes are generated by gmsh %s at benchmark "
        "time (cached in the build folder). Each section names its date and command; the plots are in [`%s`](%s)."
        % (ctx["machine"], device, ctx["repeat"], ctx.get("gmsh", "?"), plots_rel, plots_rel),
    ] + ([""] + ["- " + n for n in ctx.get("notes", [])] if ctx.get("notes") else []))
    # datasets
    timed = any(d.get("generate_s") for d in ctx["datasets"])
    drows = [[d["name"], d["kind"], "{:,}".format(d["cells"]), d.get("types", ""), d.get("nonplanar", "–")] +
             (["%.1f" % d["generate_s"] if d.get("generate_s") else "–"] if timed else []) + [d["note"]]
             for d in ctx["datasets"]]
    s["datasets"] = "\n".join(["## Datasets", "", stamp(ctx), "",
                               table(["dataset", "source", "cells", "types", "non-planar quads"] +
                                     (["generated (s)"] if timed else []) + ["note"], drows)])
    # queries (Tables 2 and 3): one row per dataset, the methods beside, vtkProbeFilter last
    refused_by = {(d, m) for d, m, _ in refused}
    names = list(dict.fromkeys(r["dataset"] for r in query_rows))
    qrows, scalar_ratio = [], []
    for d in names:
        here = {r["method"]: r for r in query_rows if r["dataset"] == d}
        cells = [("%s / %s" % (mrate(here[m]["uniform_ids_per_s"]), mrate(here[m]["random_ids_per_s"])) if m in here
                  else "refused" if (d, m) in refused_by else "–") for m in methods]
        scalar_ratio += [r["random_scalars_per_s"] / r["random_ids_per_s"] for r in here.values() if r["random_ids_per_s"]]
        p = probes.get(d, {})
        seq, thr = p.get("Sequential", {}).get("random_per_s"), p.get("STDThread", {}).get("random_per_s")
        best = max(r["random_ids_per_s"] for r in here.values())
        peer = max(seq or 0, thr or 0)
        e = errors.get(d, {})
        err, err_m = worst([(v.get("max"), m) for m, v in e.items()])
        miss, miss_m = worst([(v.get("missed"), m) for m, v in e.items()])
        qrows.append([d, "{:,}".format(next(iter(here.values()))["cells"])] + cells +
                     ["%s / %s" % (mrate(seq), mrate(thr)), "%.1fx" % (best / peer) if peer else "–",
                      "–" if err is None else "%.1e" % err + (" (%s)" % err_m if err_m else ""),
                      "–" if miss is None else ("0" if not miss else "%.2g %%" % (100 * miss)) +
                      (" (%s)" % miss_m if miss_m and miss else "")])
    goal = [r for r in query_rows if r["cells"] >= 9e5]
    goal_line = ""
    if goal:
        best = max(goal, key=lambda r: r["random_ids_per_s"])
        goal_line = ("**Goal (issue 7): random queries >= 10 M/s on 1 M cells on the 2-core CPU.** The kernels' best: "
                     "%s on %s, %s M/s: %s (the host locator's are below)." %
                     (best["method"], best["dataset"], mrate(best["random_ids_per_s"]),
                      "met" if best["random_ids_per_s"] >= 1e7 else "not met, %.0fx short" % (1e7 / best["random_ids_per_s"])))
    refusals = {}
    for d, m, e in refused:
        refusals.setdefault((d, e), []).append(m)
    s["queries"] = "\n".join([
        "## Point queries (the paper's Tables 2 and 3)", "", stamp(ctx), "",
        "M cell ids/s, *uniform / random* (uniform: each cell's parametric centre, in cell order; random: a random point "
        "in a random cell). vtkProbeFilter: random, Sequential / STDThread. *best / VTK*: the fastest method's random "
        "rate over vtkProbeFilter's best. *max error*: the largest |SampleScalars − vtkProbeFilter| over the array's "
        "range on %d random points, *missed*: points inside a cell answered outside; both the worst method's, named "
        "where the methods differ. Scalar rates are %.2g to %.2gx the id rates." %
        (ctx["error_points"], min(scalar_ratio or [0]), max(scalar_ratio or [0])), ""] +
        ([goal_line, ""] if goal_line else []) +
        [table(["dataset", "cells"] + methods + ["vtkProbeFilter", "best / VTK", "max error", "missed"], qrows)] +
        (["", "Refused: " + "; ".join("%s on %s (%s)" % (" and ".join(ms), d, e) for (d, e), ms in refusals.items()) +
          "."] if refusals else []) + ["",
        "![random queries](%s/queries.png)" % plots_rel,
    ])
    # memory (Table 1): one row per dataset, final / peak MiB per method
    split = {(r["dataset"], r["method"]): r for r in presplit_rows}
    mrows, per_cell, worst_split = [], {}, None
    for d in dict.fromkeys(r["dataset"] for r in kernel_rows):
        here = {r["method"]: r for r in kernel_rows if r["dataset"] == d}
        unique = next((r["faces"] for r in here.values() if r["method"] != "rep-faces" and r.get("faces")), None)
        rep = here.get("rep-faces", {}).get("replicated_faces")
        for m, r in here.items():
            per_cell.setdefault(m, []).append(r["bytes_per_cell"])
            n = split.get((d, m))
            if n and r["peak_bytes"] and (worst_split is None or n["peak_bytes"] / r["peak_bytes"] > worst_split[0]):
                worst_split = (n["peak_bytes"] / r["peak_bytes"], d, m, n["peak_bytes"], r["peak_bytes"])
        mrows.append([d, "{:,}".format(next(iter(here.values()))["cells"]),
                      "%s / %s" % ("{:,}".format(unique) if unique else "–", "{:,}".format(rep) if rep else "–")] +
                     [("%s / %s" % (mb(here[m]["final_bytes"]), mb(here[m]["peak_bytes"])) if m in here
                       else "refused" if (d, m) in refused_by else "–") for m in methods])
    final_diff = max((abs(split[k]["final_bytes"] / r["final_bytes"] - 1) for r in kernel_rows
                      for k in [(r["dataset"], r["method"])] if k in split and r["final_bytes"]), default=0)
    s["memory"] = "\n".join([
        "## Device memory (the paper's Table 1)", "", stamp(ctx), "",
        "MiB of device memory, *final / peak*: what the method's queries read, and the high-water mark while preparing "
        "it (acceleration structures pre-split: one BLAS per 2^20 primitives under one TLAS). Faces: unique / "
        "replicated. Bytes a cell: " + ", ".join("%s %.0f to %.0f" % (m, min(per_cell[m]), max(per_cell[m]))
                                                  for m in methods if m in per_cell) + "." +
        ((" Without the pre-split (one BLAS) the final sizes are within %.2g %% and the peaks up to %.2fx higher "
          "(%s on %s: %s against %s MiB)." % (100 * final_diff, worst_split[0], worst_split[2], worst_split[1],
                                              mb(worst_split[3]), mb(worst_split[4])))
         if worst_split else ""), "",
        table(["dataset", "cells", "faces"] + methods, mrows), "",
        "![memory](%s/memory.png)" % plots_rel,
    ])
    # preprocessing: one row per dataset, each method's preparation beside the scene and the peer's locator
    prows = []
    for d in dict.fromkeys(r["dataset"] for r in kernel_rows):
        here = {r["method"]: r for r in kernel_rows if r["dataset"] == d}
        p = probes.get(d, {})
        build = p.get("STDThread", p.get("Sequential", {})).get("locator_build_s")
        prows.append([d, "{:,}".format(next(iter(here.values()))["cells"]),
                      "%.3f" % min(r["scene_s"] for r in here.values())] +
                     [("%.3f" % here[m]["prepare_s"] if m in here else "refused" if (d, m) in refused_by else "–")
                      for m in methods] + ["%.3f" % build if build is not None else "–"])
    s["prepare"] = "\n".join([
        "## Preprocessing", "", stamp(ctx), "",
        "Seconds. *scene*: validating, Morton-sorting and uploading the mesh (the same for every method; the fastest "
        "of their runs); per method, building what it reads (faces and their sharing, BVH, acceleration structures); "
        "the peer's is vtkStaticCellLocator::BuildLocator.", "",
        table(["dataset", "cells", "scene"] + methods + ["vtkStaticCellLocator"], prows),
    ])
    # specialised against generic kernels: one row per dataset, the ratio per method
    spec = {(r["dataset"], r["method"]): r for r in kernel_rows}
    gmethods = methods_of(generic_rows)
    grows = []
    for d in dict.fromkeys(g["dataset"] for g in generic_rows):
        cells = []
        for m in gmethods:
            g, r = next((g for g in generic_rows if g["dataset"] == d and g["method"] == m), None), spec.get((d, m))
            cells.append("%.2f / %.2f" % (r["random_ids_per_s"] / g["random_ids_per_s"],
                                          r["random_scalars_per_s"] / g["random_scalars_per_s"])
                         if g and r and g["random_ids_per_s"] and g["random_scalars_per_s"] else "–")
        grows.append([d] + cells)
    s["specialised"] = "\n".join([
        "## Specialised vs generic kernels (same scene)", "", stamp(ctx), "",
        "Random-query rate of the kernel specialised to the scene over the generic one (every cell type's test "
        "compiled in, Newton–Raphson even for tets, the bilinear test on), *cell ids / scalars*; above 1, "
        "specialising pays.", "",
        table(["dataset"] + gmethods, grows),
    ])
    # frames: one row per dataset, VTK's mappers beside ours
    peers = list(dict.fromkeys(n for f in frames for n in f["mappers"]))
    frows, met, interactive = [], [], []
    for f in frames:
        ours = f.get("rqv_mapper") or []
        still = next((o for o in ours if "defaults, still" in o["label"]), None)
        inter = next((o for o in ours if o.get("interactive")), None)
        name, peer, best = frame_goal(f)
        if inter:
            interactive.append(inter["frame_s"] <= 1.0 / inter["interactive"])
        if name is None:
            cell, ratio = "not measured", "–"
        elif best is None:
            low = min(ours, key=lambda o: o["rmse"])
            cell, ratio = "none: at best %.4f in %.3g s" % (low["rmse"], low["frame_s"]), "–"
            met.append(False)
        else:
            r = peer["frame_s"] / best["frame_s"]
            cell = frame_cell(best) + " (%s%s)" % (best["label"].split(" ", 2)[-1], ", %.1f %% of rays" %
                                                  (100 * best["traced"]) if best.get("adaptive_block", 1) > 1 else "")
            ratio = "%.2fx %s" % (r if r >= 1 else 1 / r, "faster" if r >= 1 else "slower")
            met.append(r >= 5)
        frows.append([f["dataset"], "{:,}".format(f["cells"])] +
                     [frame_cell(f["mappers"].get(n)) if "error" not in f["mappers"].get(n, {}) else "failed"
                      for n in peers] +
                     [frame_cell(still), frame_cell(inter) + (" (image sample distance %s)" % inter["label"].split(
                         "image sample distance ")[-1].rstrip(")") if inter and "image sample distance" in inter["label"]
                         else ""), cell, ratio,
                      "%.3g / %.3g" % (still["first_frame_s"], peer["first_frame_s"]) if still and peer else "–"])
    measured = [f.get("measured") for f in frames]
    frames_ctx = ctx
    if measured and measured[0] and all(m == measured[0] for m in measured):
        frames_ctx = dict(ctx, **measured[0])
    size = "x".join(map(str, frames_ctx["frame_size"])) if frames else "?"
    selfs = [f["reference_self_rmse_2x_step"] for f in frames]
    steps = sorted({round(1 / f["reference_step_rel"]) for f in frames})
    s["frames"] = "\n".join([
        "## Frames: VTK's unstructured volume mappers against ours", "", stamp(frames_ctx, device), "",
        "Offscreen %s frames (Xvfb, llvmpipe OpenGL), the median of %d after a warm-up; each cell *seconds, RMSE / max* "
        "of the RGB image against the reference (the same rays sampled with vtkProbeFilter in double at 1/%s of the "
        "diagonal, composited in VTK's opacity model; at twice the step it moves by RMSE %.1e to %.1e). Bunyk and "
        "projected tetrahedra get vtkDataSetTriangleFilter's tets. Ours: `auto`'s method, *d* the sample distance "
        "over the diagonal, *adaptive B/T* AdaptiveBlockSize/AdaptiveTolerance; every row is in the plot below."
        % (size, frames_ctx["frames"], "/".join(map(str, steps)), min(selfs or [0]), max(selfs or [0])), "",
        "**Goal (issue 31): a still 1024² frame 5x faster than the fastest VTK mapper at no more RMSE: met on %d of %d; "
        "an interactive one within 1/15 s: met on %d of %d.**" % (sum(met), len(met), sum(interactive), len(interactive)),
        "",
        table(["dataset", "cells"] + [n.replace("vtk-", "") for n in peers] +
              ["ours, defaults, still", "ours, defaults, interactive at 15 frames/s",
               "ours, fastest at no more RMSE than the fastest VTK mapper", "against it", "first frame s, ours still / it"],
              frows), "",
        " ".join("![%s](%s/frames-%s.png)" % (f["dataset"], plots_rel, f["dataset"]) for f in frames),
    ])
    s["error-vs-time"] = "\n".join([
        "## Image error against frame time", "",
        "The frames above: one point per VTK mapper (they have no sample distance), one curve per adaptive setting "
        "of ours over the sample distances, the defaults as points of their own.", "",
        "![error vs time](%s/error_vs_time.png)" % plots_rel,
    ])
    order = ["machine", "datasets", "queries", "memory", "prepare", "specialised", "frames", "error-vs-time"]
    if not frames:
        order = [o for o in order if o not in ("frames", "error-vs-time")]
    replace_sections(md_path, s, order)


# ---------------------------------------------------------------- main

def merge_results(parts):
    """results.json contents merged: each later part's datasets replace the earlier parts' rows of the same name."""
    out = json.loads(json.dumps(parts[0]))
    for part in parts[1:]:
        names = {d["name"] for d in part["context"]["datasets"]}
        frame_names = {f["dataset"] for f in part["frames"]}
        for key in ("kernels", "no_presplit", "generic"):
            out[key] = [r for r in out[key] if r["dataset"] not in names] + part[key]
        out["refused"] = [r for r in out.get("refused", []) if r[0] not in names] + part.get("refused", [])
        for key in ("probe", "sample_errors"):
            out[key] = {k: v for k, v in out[key].items() if k not in names} | part[key]
        # A dataset's frames come whole from one run (the peers and ours together), which they name.
        for run, run_frames in ((out, out["frames"]), (part, part["frames"])):
            for f in run_frames:
                f.setdefault("measured", {k: run["context"][k] for k in ("date", "command", "device", "frames")})
        out["frames"] = [f for f in out["frames"] if f["dataset"] not in frame_names] + part["frames"]
        ctx = out["context"]
        ctx["datasets"] = [d for d in ctx["datasets"] if d["name"] not in names] + part["context"]["datasets"]
        if part["context"]["datasets"]:  # a frames-only part's command goes with its frames ("measured")
            ctx["command"] += "`, then `" + part["context"]["command"]
        ctx["notes"] = ctx.get("notes", []) + part["context"].get("notes", [])
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="smoke run: tiny procedural meshes, tiny frames")
    ap.add_argument("--out", help="folder for BENCHMARKS.md and plots (default: the repository; --quick: required)")
    ap.add_argument("--sizes", default="1000000", help="cell counts of the generated meshes, comma separated")
    ap.add_argument("--real", default="all", help="real datasets: all, none, or names")
    ap.add_argument("--generated", default="all", help="gmsh meshes: all, none, or names (%s)" % ", ".join(meshes.GENERATED))
    ap.add_argument("--procedural", default="none", help="procedural meshes: all, none, or names (%s)" % ", ".join(PROCEDURAL))
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--max-random", type=int, default=1000000, help="random queries per dataset at most")
    ap.add_argument("--min-random", type=int, default=200000, help="random queries per dataset at least")
    ap.add_argument("--frame-size", type=int, default=1024)
    ap.add_argument("--frames", type=int, default=3, help="timed frames per mapper after the warm-up")
    ap.add_argument("--frame-steps", default="50,100,200,400,800",
                    help="our mapper's sample distances: the bounding-box diagonal over each of these")
    ap.add_argument("--frame-adaptive", default="16:0.3,16:0.5,8:0.3",
                    help="our mapper's adaptive-sampling rows, BLOCK:TOLERANCE comma separated ('' for none)")
    ap.add_argument("--frame-cells", type=int, default=100000, help="cells of the gmsh meshes the frames use")
    ap.add_argument("--frame-datasets", default="ironProt.vtk,gmsh-tet-part,gmsh-wedge-ocean,gmsh-warped-hex,gmsh-mixed")
    ap.add_argument("--skip-frames", action="store_true")
    ap.add_argument("--reference-steps", type=int, default=1000,
                    help="the reference renderer's step is the bounding-box diagonal over this")
    ap.add_argument("--skip-probe", action="store_true", help="no vtkProbeFilter peer for queries")
    ap.add_argument("--skip-gpu-free-peers", action="store_true", help="no VTK peers at all (queries or frames)")
    ap.add_argument("--large", type=int, default=0, help="also a tet part of this many cells: memory and preprocessing only")
    ap.add_argument("--error-points", type=int, default=100000)
    ap.add_argument("--generic-datasets", default="gmsh-tet-part,gmsh-warped-hex,gmsh-mixed",
                    help="datasets (name prefixes) for specialised vs generic")
    ap.add_argument("--note", action="append", default=[], help="a line for the report's first section")
    ap.add_argument("--report-only", metavar="RESULTS_JSON", nargs="+",
                    help="rewrite BENCHMARKS.md and the summary plots from results.json files (merged in order; "
                         "a later file's dataset replaces an earlier one's), measuring nothing")
    ap.add_argument("--probe-worker", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.probe_worker:
        return probe_worker(args.probe_worker)
    if args.quick and not args.out:
        ap.error("--quick writes into --out DIR (never the repository's BENCHMARKS.md)")
    if args.skip_gpu_free_peers:
        args.skip_probe = True
    methods = args.methods.split(",")
    out = os.path.abspath(args.out) if args.out else SOURCE
    plots = os.path.join(out, "docs", "benchmarks")
    os.makedirs(plots, exist_ok=True)
    md_path = os.path.join(out, "BENCHMARKS.md")
    if args.report_only:
        res = merge_results([json.load(open(p)) for p in args.report_only])
        ctx = res["context"]
        ctx["notes"] = ctx.get("notes", []) + args.note
        kernel_rows = res["kernels"]
        plot_queries([r for r in kernel_rows if not r.get("memory_only")], res["probe"], os.path.join(plots, "queries.png"))
        plot_memory(kernel_rows, os.path.join(plots, "memory.png"))
        if res["frames"]:
            plot_error_vs_time(res["frames"], os.path.join(plots, "error_vs_time.png"))
        write_report(ctx, kernel_rows, res["no_presplit"], res["generic"], res["probe"], res["sample_errors"],
                     res["frames"], md_path, os.path.relpath(plots, os.path.dirname(md_path)),
                     [tuple(r) for r in res.get("refused", [])])
        res["context"] = ctx
        json.dump(res, open(os.path.join(plots, "results.json"), "w"), indent=1, default=str)
        return 0
    workdir = tempfile.mkdtemp(prefix="rqv-bench-")
    started = time.perf_counter()

    if not os.path.exists(tool_path()):
        sys.exit("bench: %s is missing (build first)" % tool_path())
    datasets = []
    if args.quick:
        for name, spec in QUICK_PROCEDURAL.items():
            ds = procedural_dataset(name, spec)
            ds._spec = spec
            datasets.append(ds)
        args.max_random = args.min_random = 2000
        args.repeat = 1
        args.frame_size = 48
        args.frames = 1
        args.error_points = 500
        frame_sets = [datasets[0]]
    else:
        if args.real != "none":
            names = [e[0] for e in meshes.REAL] if args.real == "all" else args.real.split(",")
            datasets += [real_dataset(n) for n in names]
        if args.generated != "none":
            names = list(meshes.GENERATED) if args.generated == "all" else args.generated.split(",")
            for size in [int(s) for s in args.sizes.split(",")]:
                for n in names:
                    ds = generated_dataset(n, size)
                    ds._spec = (n, size)
                    datasets.append(ds)
        if args.procedural != "none":
            names = list(PROCEDURAL) if args.procedural == "all" else args.procedural.split(",")
            for n in names:
                ds = procedural_dataset(n, PROCEDURAL[n])
                ds._spec = PROCEDURAL[n]
                datasets.append(ds)
        frame_sets = []
        for n in args.frame_datasets.split(","):
            if n in meshes.GENERATED:
                ds = generated_dataset(n, args.frame_cells)
                ds._spec = (n, args.frame_cells)
                frame_sets.append(ds)
            elif n:
                frame_sets.append(real_dataset(n))

    kernel_rows, presplit_rows, generic_rows, probes, errors, dinfo = [], [], [], {}, {}, []
    device = "?"
    for ds in datasets:
        log("dataset", ds.name)
        g = ds.grid()
        cells = g.GetNumberOfCells()
        count = int(min(max(cells, args.min_random), args.max_random))
        margs = ds.mesh_args(workdir)
        points = os.path.join(workdir, ds.name + ".points")
        rows, _ = run_tool(margs + ["--methods", ",".join(methods), "--count", str(count), "--repeat", str(args.repeat),
                                    "--dump-points", points, "--face-stats"], dataset=ds.name)
        for r in rows:
            r["dataset"] = ds.name
            device = "%s, %s path" % (r["device"], r["path"])
        kernel_rows += rows
        info = {"name": ds.name, "kind": ds.kind, "note": ds.note, "cells": rows[0]["cells"] if rows else cells,
                "generate_s": ds.generate_s,
                "types": ", ".join("%s %s" % (v, k) for k, v in meshes.cell_type_counts(g).items())}
        if rows and "face_stats" in rows[0]:
            fs = rows[0]["face_stats"]
            info["nonplanar"] = "{:,}".format(fs["nonplanar_quads"])
            if fs["same_winding"] or fs["over_shared"]:
                info["note"] += "; %d interior faces wound the same way by both cells, %d over-shared (mesh defects)" % (
                    fs["same_winding"], fs["over_shared"])
        dinfo.append(info)
        rt = [m for m in methods if m != "bvh"]
        if rt:
            nrows, _ = run_tool(margs + ["--methods", ",".join(rt), "--no-presplit", "--no-queries"], dataset=ds.name)
            for r in nrows:
                r["dataset"] = ds.name
            presplit_rows += nrows
        if args.quick or any(ds.name.startswith(p) for p in args.generic_datasets.split(",") if p):
            grows, _ = run_tool(margs + ["--methods", ",".join(methods), "--generic", "--count", str(count),
                                         "--repeat", "1"], dataset=ds.name)
            for r in grows:
                r["dataset"] = ds.name
            generic_rows += grows
        if not args.skip_probe and os.path.exists(points):
            probes[ds.name] = probe_peer(ds, points, workdir)
            try:
                errors[ds.name] = sample_errors(ds, read_points(points)[1], methods, args.error_points)
            except Exception as e:
                log("sample errors failed on", ds.name, e)
        if os.path.exists(points):
            os.remove(points)
        ds.release()
        info["load1"] = os.getloadavg()[0]
        log("  done at %.0f s" % (time.perf_counter() - started))
    if args.large:
        ds = generated_dataset("gmsh-tet-part", args.large)
        ds._spec = ("gmsh-tet-part", args.large)
        log("dataset", ds.name, "(memory and preprocessing)")
        margs = ds.mesh_args(workdir)
        g = ds.grid()
        dinfo.append({"name": ds.name, "kind": ds.kind, "note": ds.note + "; memory and preprocessing only",
                      "cells": g.GetNumberOfCells(), "generate_s": ds.generate_s,
                      "types": ", ".join("%s %s" % (v, k) for k, v in meshes.cell_type_counts(g).items())})
        ds.release()
        rows, _ = run_tool(margs + ["--methods", ",".join(methods), "--no-queries"], dataset=ds.name)
        nrows, _ = run_tool(margs + ["--methods", ",".join(m for m in methods if m != "bvh"), "--no-presplit",
                                     "--no-queries"], dataset=ds.name)
        for r in rows + nrows:
            r["dataset"] = ds.name
            r["memory_only"] = True
        kernel_rows += rows
        presplit_rows += nrows

    frames = []
    if not args.skip_frames and not args.skip_gpu_free_peers:
        if not os.environ.get("DISPLAY"):
            log("no DISPLAY: frames skipped (./rqv bench starts Xvfb)")
        else:
            for ds in frame_sets:
                log("frames", ds.name)
                try:
                    frames.append(frames_for(ds, (args.frame_size, args.frame_size), workdir, plots, args.frames,
                                             False, args.reference_steps,
                                             [int(n) for n in args.frame_steps.split(",")],
                                             [(int(b), float(t)) for b, t in
                                              (v.split(":") for v in args.frame_adaptive.split(",") if v)]))
                except Exception as e:  # reported, and the rest of the run goes on
                    log("frames failed on", ds.name, repr(e))
                ds.release()
                log("  done at %.0f s" % (time.perf_counter() - started))

    plot_queries([r for r in kernel_rows if not r.get("memory_only")], probes, os.path.join(plots, "queries.png"))
    plot_memory(kernel_rows, os.path.join(plots, "memory.png"))
    if frames:
        plot_error_vs_time(frames, os.path.join(plots, "error_vs_time.png"))
    gm = "?"
    try:
        gm = meshes.import_gmsh().__version__ if not args.quick else "(not used by --quick)"
    except Exception:
        pass
    if device == "?":  # a frames-only run: name the device the kernels run on all the same
        probe_rows, _ = run_tool(["--mesh", "tets", "--size", "2", "--methods", "bvh", "--count", "10", "--repeat", "1"])
        if probe_rows:
            device = "%s, %s path" % (probe_rows[0]["device"], probe_rows[0]["path"])
    ctx = {"machine": machine_description(), "device": device, "date": datetime.date.today().isoformat(),
           "command": "./rqv bench " + " ".join(sys.argv[1:]), "repeat": args.repeat, "datasets": dinfo,
           "frame_size": (args.frame_size, args.frame_size), "frames": args.frames, "gmsh": gm,
           "error_points": args.error_points, "notes": args.note}
    rel = os.path.relpath(plots, os.path.dirname(md_path))
    write_report(ctx, kernel_rows, presplit_rows, generic_rows, probes, errors, frames, md_path, rel, REFUSED)
    json.dump({"context": ctx, "kernels": kernel_rows, "no_presplit": presplit_rows, "generic": generic_rows,
               "probe": probes, "sample_errors": errors, "frames": frames, "refused": REFUSED},
              open(os.path.join(plots, "results.json"), "w"), indent=1, default=str)
    shutil.rmtree(workdir, ignore_errors=True)
    log("wrote %s and %s in %.0f s" % (md_path, plots, time.perf_counter() - started))
    if not kernel_rows and not frames:
        sys.exit("bench: no results")


if __name__ == "__main__":
    sys.exit(main())
