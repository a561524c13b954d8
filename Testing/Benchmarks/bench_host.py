#!/usr/bin/env python3
"""Host-locator benchmark (not a test): the "host" method (Kernels/host: C++ threads, no Vulkan) against the
ray-query kernels in the same run, on the generated 1 M-cell meshes of the query tables and two procedural
ones; the paper's synthetic uniform (cell centres, cell order) and random (random cell, random point in
it) queries, as rqv-bench-kernels makes them.

  ./rqv python Testing/Benchmarks/bench_host.py [--datasets gmsh-tet-part:1000000,...] [--methods host,bvh,rt-bvh]
                                                [--repeat 3] [--markdown FILE]

The host's rates are wall time of HostLocator::locate() (its sort of the points into Morton buckets included); the
kernels' are their kernel time (rqv-bench-kernels' own measure, transfers excluded), so the ratios favour the
kernels. "pre-sorted": the host's rate on the same random points handed over already in Morton order (as the
probe filter hands them; that sort untimed). Ids are cell ids alone, as the kernels' are; "with pcoords": the
host's random queries asking for the parametric coordinates too (as the probe filter does: then every final
hex or wedge takes Newton, which cell ids alone mostly skip; "no Newton" is the share of random points that
did). Prints BENCHMARKS.md's "Host locator" section body (provenance, the goal, one row per dataset with the
kernels beside the host), --markdown into a file as well.
"""
import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import meshes  # noqa: E402

DATASETS = "gmsh-tet-part:1000000,gmsh-warped-hex:1000000,gmsh-wedge-ocean:1000000,gmsh-mixed:1000000,tets:56,twisted:100"


def rows_for(dataset, methods, repeat, tool, scratch):
    name, size = dataset.split(":")
    if name.startswith("gmsh-"):
        grid, _ = meshes.generated(name, int(size))
        path = meshes.write_rqvmesh(os.path.join(scratch, name + ".rqvmesh"), grid)
        args = ["--mesh-file", path]
    else:
        args = ["--mesh", name, "--size", size]
    env = dict(os.environ, XDG_RUNTIME_DIR=os.environ.get("XDG_RUNTIME_DIR", "/tmp"))
    p = subprocess.run([tool] + args + ["--methods", methods, "--repeat", str(repeat)], capture_output=True,
                       text=True, env=env, timeout=3600)
    if p.returncode != 0:
        sys.stderr.write(p.stderr)
    rows = [json.loads(l) for l in p.stdout.splitlines() if l.startswith("{")]
    for r in rows:
        r["dataset"] = dataset
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--datasets", default=DATASETS)
    ap.add_argument("--methods", default="host,bvh,rt-bvh")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--markdown")
    args = ap.parse_args()
    tool = os.path.join(meshes.build_dir(), "bin", "rqv-bench-kernels")
    rows = []
    with tempfile.TemporaryDirectory(prefix="rqv-host-") as scratch:
        for ds in args.datasets.split(","):
            rows += rows_for(ds, args.methods, args.repeat, tool, scratch)
            if ds.startswith("gmsh-"):  # the converted mesh is large: one at a time
                os.remove(os.path.join(scratch, ds.split(":")[0] + ".rqvmesh"))
    device = next((r["device"] for r in rows if r["method"] != "host"), "none")
    threads = next((r["device"] for r in rows if r["method"] == "host"), "")
    command = f"./rqv python Testing/Benchmarks/bench_host.py --repeat {args.repeat}" + \
        (f" --methods {args.methods}" if args.methods != "host,bvh,rt-bvh" else "") + \
        (f" --datasets {args.datasets}" if args.datasets != DATASETS else "")
    text = markdown(rows, args.datasets.split(","), command, device, threads)
    print(text)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(text + "\n")


def markdown(rows, datasets, command, device, threads, date=None):
    """BENCHMARKS.md's host-locator section body: provenance, the goal, one row per dataset: the host's rates
    and the kernels' beside them (the host row first; without host, the first method's)."""
    first = "host" if any(r["method"] == "host" for r in rows) else (rows[0]["method"] if rows else "host")
    kernels = list(dict.fromkeys(r["method"] for r in rows if r["method"] != first))
    head = ["dataset", "cells", "method", "uniform M/s", "random M/s", "random, pre-sorted",
            "random, with pcoords (no Newton)", "prepare s", "bytes/cell"] + \
        ["%s uniform / random" % k for k in kernels] + ["× the best kernel (uniform, random)"]
    table, goal = [], []
    for ds in datasets:
        here = {r["method"]: r for r in rows if r["dataset"] == ds}
        r = here.get(first)
        if not r:
            continue
        best_u = max((here[k]["uniform_ids_per_s"] for k in kernels if k in here), default=0)
        best_r = max((here[k]["random_ids_per_s"] for k in kernels if k in here), default=0)
        presorted = f"{r['random_presorted_ids_per_s'] / 1e6:.3g}" if "random_presorted_ids_per_s" in r else "–"
        parametric = "–"
        if "random_parametric_per_s" in r:
            skipped = r["random_inside_by_planes"] / max(1, r["queries"])
            parametric = f"{r['random_parametric_per_s'] / 1e6:.3g} ({100 * skipped:.0f} %)"
        table.append([ds.split(":")[0], f"{r['cells']:,}", first, f"{r['uniform_ids_per_s'] / 1e6:.3g}",
                      f"{r['random_ids_per_s'] / 1e6:.3g}", presorted, parametric, f"{r['prepare_s']:.2f}",
                      f"{r['bytes_per_cell']:.0f}"] +
                     [f"{here[k]['uniform_ids_per_s'] / 1e6:.3g} / {here[k]['random_ids_per_s'] / 1e6:.3g}"
                      if k in here else "–" for k in kernels] +
                     [f"{r['uniform_ids_per_s'] / best_u:.1f}x, {r['random_ids_per_s'] / best_r:.1f}x"
                      if best_u and best_r else "–"])
        if r["cells"] >= 8e5:
            goal.append(r["random_ids_per_s"])
    lines = [f"*Measured* {date or datetime.date.today()} on {platform.machine()}, {os.cpu_count()} cores, "
             f"{platform.platform()}; Vulkan device {device}; {threads}: `{command}`.", "",
             "Cell ids a second, the paper's synthetic queries (uniform: cell centres in cell order; random: a random "
             "point in a random cell, in random order). The host's: the wall time of HostLocator::locate(), its own "
             "sort of the points included; *pre-sorted*: the same random points handed over in Morton order (as the "
             "probe filter hands them); *with pcoords*: asking for parametric coordinates too (the share of points "
             "that needed no Newton). The kernels': kernel time only (transfers excluded), so the ratios favour them.",
             ""]
    if goal:
        lines += ["**Goal (issue 7): random queries >= 10 M/s on 1 M cells: met on %d of %d** (the narrowest %.3g M/s)."
                  % (sum(g >= 1e7 for g in goal), len(goal), min(goal) / 1e6), ""]
    lines += ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines += ["| " + " | ".join(c) + " |" for c in table]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
