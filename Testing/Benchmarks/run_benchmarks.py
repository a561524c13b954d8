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
  error/time   image error against frame time; the mappers' points now; our mapper's curves (one point per
               sample distance) plug in through rqv_mapper_frames() once vtkUnstructuredGridVolumeRayQueryMapper
               exists.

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


def fmt_rate(v):
    if v is None or v != v or v == 0:
        return "–"
    return "%.3g M" % (v / 1e6) if v >= 1e5 else "%.3g k" % (v / 1e3)


def mb(b):
    return "%.1f" % (b / 2 ** 20)


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c).replace("|", "/") for c in r) + " |" for r in rows]
    return "\n".join(out)


def stamp(ctx):
    return ("*Machine:* %s. *Vulkan device:* %s. *Date:* %s. *Command:* `%s`." %
            (ctx["machine"], ctx["device"], ctx["date"], ctx["command"]))


def frame_goal_lines(frames):
    """One line per dataset: our fastest frame at an RMSE no worse than the fastest VTK mapper's, and the ratio."""
    lines = []
    for f in frames:
        peers = [(m["frame_s"], name, m["rmse"]) for name, m in f["mappers"].items() if "frame_s" in m]
        if not peers or not f.get("rqv_mapper"):
            lines.append("- %s: not measured" % f["dataset"])
            continue
        t, name, rmse = min(peers)
        for o in f["rqv_mapper"]:
            if o.get("interactive"):
                budget = 1.0 / o["interactive"]
                lines.append("- %s: %s %.3g s at RMSE %.4f (goal %.3g s: %s)" % (
                    f["dataset"], o["label"], o["frame_s"], o["rmse"], budget, "met" if o["frame_s"] <= budget else "not met"))
        ok = [o for o in f["rqv_mapper"] if o["rmse"] <= rmse and not o.get("interactive")]
        if not ok:
            best = min(f["rqv_mapper"], key=lambda o: o["rmse"])
            lines.append("- %s: no sample distance reaches %s's RMSE %.4f (ours at best %.4f in %.3g s): goal not met"
                         % (f["dataset"], name.replace("vtk-", ""), rmse, best["rmse"], best["frame_s"]))
            continue
        o = min(ok, key=lambda o: o["frame_s"])
        ratio = t / o["frame_s"]
        peer_max = next(m["max"] for n, m in f["mappers"].items() if n == name)
        lines.append("- %s: %s %.3g s at RMSE %.4f (max %.3f) against %s %.3g s at %.4f (max %.3f): **%.2fx %s** "
                     "(goal 5x: %s)"
                     % (f["dataset"], o["label"], o["frame_s"], o["rmse"], o["max"], name.replace("vtk-", ""), t, rmse,
                        peer_max, ratio if ratio >= 1 else 1 / ratio, "faster" if ratio >= 1 else "slower",
                        "met" if ratio >= 5 else "not met"))
    return lines


def write_report(ctx, kernel_rows, presplit_rows, generic_rows, probes, errors, frames, md_path, plots_rel,
                 refused=()):
    s = {}
    refused_lines = ["", "Refused (the method declined the mesh; no numbers): " + "; ".join(
        "%s on %s: %s" % (m, d, e) for d, m, e in refused) + "."] if refused else []
    s["machine"] = "\n".join([
        "## How these were measured", "",
        stamp(ctx), "",
        "Query rates are kernel time only (the host's wall time around each submission of the kernel: recording, "
        "submission, device work and the wait, no transfers: `Scene::lastKernelSeconds`; the device's own "
        "timestamps are `Scene::lastGpuSeconds`), the best of %d runs. vtkProbeFilter's are the wall time of `Update()` with its vtkStaticCellLocator built beforehand "
        "(the build is in the preprocessing table), probing one array, on the very same points (the kernel tool "
        "dumps them), best of 1 run, under VTK's Sequential and STDThread SMP backends. Generated meshes come from "
        "gmsh %s at benchmark time (cached in the build folder, never committed); the generation seconds are in "
        "the datasets table. Plots: [`%s`](%s)." % (ctx["repeat"], ctx.get("gmsh", "?"), plots_rel, plots_rel),
    ] + [""] + ["**Note:** " + n for n in ctx.get("notes", [])])
    # datasets
    drows = []
    for d in ctx["datasets"]:
        drows.append([d["name"], d["kind"], "{:,}".format(d["cells"]), d.get("types", ""), d.get("nonplanar", "–"),
                      "%.1f" % d["generate_s"] if d.get("generate_s") else "–",
                      "%.1f" % d["load1"] if d.get("load1") is not None else "–", d["note"]])
    s["datasets"] = "\n".join(["## Datasets", "", stamp(ctx), "",
                               table(["dataset", "source", "cells", "types", "non-planar quads", "generated (s)",
                                      "load after (1 min avg, 2 cores)", "note"], drows)])
    # queries (Tables 2 and 3)
    qrows = []
    for r in kernel_rows:
        if r.get("memory_only"):
            continue
        p = probes.get(r["dataset"], {})
        seq, thr = p.get("Sequential", {}), p.get("STDThread", {})
        best_peer = max(thr.get("random_per_s", 0), seq.get("random_per_s", 0)) or None
        ratio = "%.1fx" % (r["random_ids_per_s"] / best_peer) if best_peer and r["random_ids_per_s"] else "–"
        e = errors.get(r["dataset"], {}).get(r["method"], {})
        qrows.append([r["dataset"], "{:,}".format(r["cells"]), r["method"], fmt_rate(r["uniform_ids_per_s"]),
                      fmt_rate(r["uniform_scalars_per_s"]), fmt_rate(r["random_ids_per_s"]),
                      fmt_rate(r["random_scalars_per_s"]), ratio,
                      ("%.1e / %.1e" % (e["max"], e["rms"])) if "max" in e else "–",
                      ("%.2g %%" % (100 * e["missed"])) if "missed" in e else "–"])
    prow = []
    for d, p in probes.items():
        for backend in ("Sequential", "STDThread"):
            if backend in p:
                prow.append([d, backend, fmt_rate(p[backend]["uniform_per_s"]), fmt_rate(p[backend]["random_per_s"]),
                             "%.2f" % p[backend]["locator_build_s"]])
    goal = [r for r in kernel_rows if r["cells"] >= 9e5]
    goal_line = ""
    if goal:
        best = max(goal, key=lambda r: r["random_ids_per_s"])
        goal_line = ("**Goal (issue 7): random queries >= 10 M/s on 1 M cells on the 2-core CPU.** Best measured: "
                     "%s on %s (%s cells): %s cell ids/s, %s scalars/s — %s." %
                     (best["method"], best["dataset"], "{:,}".format(best["cells"]), fmt_rate(best["random_ids_per_s"]),
                      fmt_rate(best["random_scalars_per_s"]),
                      "met" if best["random_ids_per_s"] >= 1e7 else "**not met** (%.0fx short)" % (1e7 / best["random_ids_per_s"])))
    s["queries"] = "\n".join([
        "## Point queries (the paper's Tables 2 and 3: synthetic uniform and synthetic random)", "", stamp(ctx), "",
        "Rates in queries per second. *vs probe*: random cell-id rate over vtkProbeFilter's best random rate on the same "
        "points. *sample error*: max / RMS of |SampleScalars − vtkProbeFilter| over the array's range on %d of the "
        "random points (the VTK layer), *missed*: points inside a cell that came back outside." % ctx["error_points"], "",
        goal_line, "",
        table(["dataset", "cells", "method", "uniform ids", "uniform scalars", "random ids", "random scalars",
               "vs probe", "sample error", "missed"], qrows)] + refused_lines + ["",
        "vtkProbeFilter + vtkStaticCellLocator (probe wall time, locator prebuilt):", "",
        table(["dataset", "SMP backend", "uniform", "random", "locator build (s)"], prow), "",
        "![random queries](%s/queries.png)" % plots_rel,
    ])
    # memory (Table 1)
    split = {(r["dataset"], r["method"]): r for r in presplit_rows}
    mrows = []
    for r in kernel_rows:
        n = split.get((r["dataset"], r["method"]))
        faces = r["replicated_faces"] if r["method"] == "rep-faces" else r["faces"] if r["faces"] else "–"
        mrows.append([r["dataset"], r["method"], "{:,}".format(faces) if faces != "–" else faces,
                      r.get("nonplanar_quads") or "–", mb(r["final_bytes"]), mb(r["peak_bytes"]),
                      "%.0f" % r["bytes_per_cell"], mb(n["final_bytes"]) if n else "–", mb(n["peak_bytes"]) if n else "–"])
    s["memory"] = "\n".join([
        "## Device memory (the paper's Table 1)", "", stamp(ctx), "",
        "MiB of device memory the method's queries read (final) and the high-water mark while preparing it (peak), "
        "with the default pre-splitting (one BLAS per 2^20 primitives under one TLAS) and without it (one BLAS). "
        "Faces: replicated faces for rep-faces, unique faces for the shared-face methods.", "",
        table(["dataset", "method", "faces", "non-planar quads", "final MiB", "peak MiB", "B/cell",
               "final MiB, no pre-split", "peak MiB, no pre-split"], mrows)] + refused_lines + ["",
        "![memory](%s/memory.png)" % plots_rel,
    ])
    prows = []
    for r in kernel_rows:
        p = probes.get(r["dataset"], {})
        build = p.get("STDThread", p.get("Sequential", {})).get("locator_build_s")
        prows.append([r["dataset"], "{:,}".format(r["cells"]), r["method"], "%.3f" % r["scene_s"], "%.3f" % r["prepare_s"],
                      "%.3f" % build if build is not None else "–"])
    s["prepare"] = "\n".join([
        "## Preprocessing", "", stamp(ctx), "",
        "Seconds: *scene* validates, Morton-sorts and uploads the mesh; *prepare* builds what the method reads "
        "(faces and their sharing, BVH, acceleration structures). The peer's is vtkStaticCellLocator::BuildLocator.", "",
        table(["dataset", "cells", "method", "scene (s)", "prepare (s)", "vtkStaticCellLocator (s)"], prows),
    ])
    spec = {(r["dataset"], r["method"]): r for r in kernel_rows}
    grows = []
    for g in generic_rows:
        r = spec.get((g["dataset"], g["method"]))
        if not r:
            continue
        grows.append([g["dataset"], g["method"], fmt_rate(r["random_ids_per_s"]), fmt_rate(g["random_ids_per_s"]),
                      "%.2fx" % (r["random_ids_per_s"] / g["random_ids_per_s"]) if g["random_ids_per_s"] else "–",
                      fmt_rate(r["random_scalars_per_s"]), fmt_rate(g["random_scalars_per_s"]),
                      "%.2fx" % (r["random_scalars_per_s"] / g["random_scalars_per_s"]) if g["random_scalars_per_s"] else "–"])
    s["specialised"] = "\n".join([
        "## Specialised vs generic kernels (same scene)", "", stamp(ctx), "",
        "Generic: every cell type's test compiled in (Newton–Raphson for a tets-only scene), bilinear test on; the "
        "layout and association as the scene has them. Random queries; the ratio is specialised over generic.", "",
        table(["dataset", "method", "random ids, specialised", "generic", "ratio", "random scalars, specialised",
               "generic", "ratio"], grows),
    ])
    frows = []
    for f in frames:
        fastest = min((m["frame_s"] for m in f["mappers"].values() if "frame_s" in m), default=None)
        for name, r in f["mappers"].items():
            if "error" in r:
                frows.append([f["dataset"], "{:,}".format(f["cells"]), name, "failed: " + r["error"][:80], "", "", "", ""])
                continue
            frows.append([f["dataset"], "{:,}".format(f["cells"]), name, "%.3g" % r["frame_s"], "%.3g" % r["first_frame_s"],
                          "%.2fx" % (r["frame_s"] / fastest), "%.4f" % r["rmse"], "%.3f" % r["max"]])
        if f.get("rqv_mapper"):
            for o in f["rqv_mapper"]:
                label = o["label"] + (", %.1f %% of rays" % (100 * o["traced"]) if o.get("adaptive_block", 1) > 1 else "")
                frows.append([f["dataset"], "{:,}".format(f["cells"]), label, "%.3g" % o["frame_s"],
                              "%.3g" % o["first_frame_s"] if o.get("first_frame_s") else "",
                              "%.2fx" % (o["frame_s"] / fastest) if fastest else "", "%.4f" % o["rmse"], "%.3f" % o["max"]])
        else:
            frows.append([f["dataset"], "{:,}".format(f["cells"]), "rqv mapper", "not measured", "", "", "", ""])
    refs = ["%s: step 1/%.0f of the diagonal, %s; same scene at twice the step differs by RMSE %.1e (a quarter-size image)"
            % (f["dataset"], 1 / f["reference_step_rel"], "%.0f s" % f["reference_s"] if f.get("reference_s") else "cached",
               f["reference_self_rmse_2x_step"]) for f in frames]
    # Frames merged from another run than the queries' carry that run's date, command and device.
    measured = [f.get("measured") for f in frames]
    frames_ctx = ctx
    if measured and measured[0] and all(m == measured[0] for m in measured):
        frames_ctx = dict(ctx, **measured[0])
    s["frames"] = "\n".join([
        "## Frames: VTK's unstructured volume mappers against the reference", "", stamp(frames_ctx), "",
        "Offscreen %s frames (Xvfb, llvmpipe OpenGL), steady frame time = median of %d frames after one warm-up; "
        "*first* includes the mapper's own preprocessing; *vs fastest*: over the fastest VTK mapper here. Bunyk ray "
        "cast and projected tetrahedra get vtkDataSetTriangleFilter's tetrahedra (their cell count in the table is "
        "the input's), Z-sweep the mesh itself. Image error: RGB in [0, 1] against the reference "
        "(reference_render.py: the same camera rays sampled with vtkProbeFilter in double at a fine step, "
        "composited front to back with the same transfer functions in VTK's opacity model for unstructured grids)."
        % ("x".join(map(str, frames_ctx["frame_size"])), frames_ctx["frames"]), "",
        "**Goal (issue 31): a still 1024² frame at least 5x faster than the fastest VTK mapper at equal or lower error; "
        "an interactive one within 1/15 s.** "
        "Per dataset, our fastest frame whose RMSE is at most the fastest VTK mapper's, against that mapper:", "",
        "\n".join(frame_goal_lines(frames)), "",
        "Our rows: `vtkUnstructuredGridVolumeRayQueryMapper`, the method `auto` resolves to, one row per sample "
        "distance (*d* as a fraction of the bounding-box diagonal; the mapper's default is half the mean cell size), "
        "coherent marcher; *adaptive B/T*: adaptive sampling (AdaptiveBlockSize B, AdaptiveTolerance T: rays "
        "through the corners of B-pixel blocks, blocks whose corners agree to T interpolated, the others split "
        "in four and refined down to pixels), with the share of the image's rays it traced; *vs fastest* below "
        "1 means faster than the fastest VTK mapper.", "",
        table(["dataset", "cells", "mapper", "frame (s)", "first (s)", "vs fastest", "RMSE", "max"], frows), "",
        "References: " + "; ".join(refs) + ".", "",
        " ".join("![%s](%s/frames-%s.png)" % (f["dataset"], plots_rel, f["dataset"]) for f in frames),
    ])
    s["error-vs-time"] = "\n".join([
        "## Image error against frame time", "", stamp(frames_ctx), "",
        "One point per VTK mapper (none of them has a sample distance: Bunyk and projected tetrahedra integrate "
        "cell by cell, Z-sweep too); our mapper has one curve per adaptive-sampling setting (plain: every pixel "
        "traced), one point per sample distance, coarse to fine (the frames table's rows).", "",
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
