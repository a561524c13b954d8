#!/usr/bin/env python3
"""BENCHMARKS.md's GPU section from the GPU bundle's results (what Testing/Benchmarks/gpu/run.sh packs into
results.tgz), so that a GPU run regenerates it as ./rqv bench regenerates the rest.

  python3 Testing/Benchmarks/gpu/report.py docs/benchmarks/gpu/RUN [RUN...] [--markdown BENCHMARKS.md]

Each RUN folder holds one session's results, extracted: kernels_*.jsonl and render_*.jsonl (rqv-bench-kernels'
and rqv-bench-render's lines, --progress marks included), Test*.log, clocks_sampled.txt, memory_sampled.txt, and
run.json: {"card", "host", "commit", "date", "calls": [the device tool's commands], "label" (a row tag for an
older run, e.g. "H200"), "min_cells" (an older run's rows kept: those of at least that many cells, e.g. its
100 M-cell rows beside a newer run of the smaller meshes), "note"; a stored run keeps "clocks" {MHz: samples}
and "peak_mb" [host, GPU] there instead of the sample files}, and memory/*.jsonl (run.sh memory: each
method's bytes by buffer). The first run is the current one; later runs add their rows, tagged. Without
--markdown the section is printed; with it, it replaces the section between the file's gpu markers.
"""
import argparse
import collections
import glob
import json
import os
import re
import sys

MESHES = {"tets": "tets", "twisted": "twisted hexes", "mixed": "mixed", "wedges": "wedge layers"}
ORDER = ["tets", "twisted", "mixed", "wedges"]
METHODS = ["bvh", "rt-bvh", "rep-faces", "shared-faces", "shared-bilinear-faces"]
PROGRESS = re.compile(r"rqv-bench-render: ([a-z-]+): ([0-9.]+) s: (.*)")


def rate(v):
    return "%.2f G/s" % (v / 1e9) if v >= 1e9 else "%.0f M/s" % (v / 1e6)


def json_lines(path):
    rows = []
    for line in open(path, encoding="utf-8", errors="replace"):
        line = line.strip()
        if line.startswith("{"):
            rows.append(json.loads(line))
    return rows


def stages(path):
    """Per method: {label: seconds} of the --progress marks."""
    marks = collections.defaultdict(dict)
    for line in open(path, encoding="utf-8", errors="replace"):
        for method, seconds, label in PROGRESS.findall(line):
            marks[method].setdefault(label.strip(), float(seconds))
    return marks


def load(folder):
    run = json.load(open(os.path.join(folder, "run.json")))
    run["queries"] = [r for f in sorted(glob.glob(os.path.join(folder, "kernels_*.jsonl"))) for r in json_lines(f)]
    run["frames"] = []
    for f in sorted(glob.glob(os.path.join(folder, "render_*.jsonl"))):
        marks = stages(f)
        for r in json_lines(f):
            m = marks.get(r["method"], {})
            built = next((t for label, t in m.items() if label.endswith(": built")), None)
            faces = m.get("sharing faces")
            marcher = m.get("marcher: cell neighbours")
            if m or "tree_s" not in r:  # (rows transcribed from an older report carry their stages)
                r["tree_s"] = built
                r["faces_s"] = marcher - faces if faces is not None and marcher is not None else None
                r["marcher_s"] = r["first_frame_s"] - marcher if marcher is not None else None
            run["frames"].append(r)
    # memory/: rows measured for their bytes by buffer (run.sh memory), not kept busy: not in the rate tables.
    run["memory"] = [r for f in sorted(glob.glob(os.path.join(folder, "memory", "*.jsonl"))) for r in json_lines(f)]
    least = run.get("min_cells", 0)
    run["queries"] = [r for r in run["queries"] if r["cells"] >= least]
    run["frames"] = [r for r in run["frames"] if r["cells"] >= least]
    run["tests"] = {}
    for f in sorted(glob.glob(os.path.join(folder, "Test*.log"))):
        text = open(f, encoding="utf-8", errors="replace").read()
        passed = re.search(r"\[  PASSED  \] (\d+) test", text)
        failed = re.search(r"\[  FAILED  \] (\d+) test", text)
        skipped = re.search(r"\[  SKIPPED \] (\d+) test", text)
        # No summary at all: the binary did not finish (its limit killed it).
        run["tests"][os.path.basename(f)[:-4]] = None if not passed and not failed else (
            int(passed.group(1)) if passed else 0, int(failed.group(1)) if failed else 0,
            int(skipped.group(1)) if skipped else 0)
    # The clocks and memory samples, or (stored runs) their summaries in run.json.
    clocks = collections.Counter(run.get("clocks", {}))
    path = os.path.join(folder, "clocks_sampled.txt")
    if os.path.exists(path):
        for line in open(path):
            parts = [p.strip() for p in line.split(",")]
            if len(parts) > 1:
                clocks[parts[1]] += 1
    run["clocks"] = clocks
    peak = run.get("peak_mb", [0, 0])
    path = os.path.join(folder, "memory_sampled.txt")
    if os.path.exists(path):
        for line in open(path):
            fields = line.split()
            if len(fields) >= 5 and fields[2].isdigit() and fields[4].isdigit():
                peak = [max(peak[0], int(fields[2])), max(peak[1], int(fields[4]))]
    run["peak_mb"] = peak
    return run


def key(r):
    return (r["cells"] >= 50_000_000, ORDER.index(r["mesh"]) if r["mesh"] in ORDER else 9,
            METHODS.index(r["method"]) if r["method"] in METHODS else 9)


def mesh_cell(r, tag, previous):
    label = "%s (%s)" % (MESHES.get(r["mesh"], r["mesh"]), "{:,}".format(r["cells"]))
    if r["cells"] >= 50_000_000:
        label = "**%s**" % label
    if tag:
        label += ", " + tag
    return label if label != previous else ""


def section(runs):
    current = runs[0]
    out = ["## GPU", ""]
    device = next((r["device"] for r in current["queries"] + current["frames"]), current.get("card", "?"))
    out.append("*Measured* %s on one %s (the ray-tracing-pipeline path where the driver offers no ray queries), %s, "
               "commit %s's build (`bash Testing/Benchmarks/gpu/bundle.sh build`); the device tool's calls: %s."
               % (current["date"], device, current["host"], current["commit"],
                  ", ".join("`%s`" % c for c in current["calls"])))
    if current.get("note"):
        out[-1] += " " + current["note"][0].upper() + current["note"][1:] + "."
    tests = current["tests"]
    if tests:
        out.append("Kernel tests on that GPU: " + ", ".join(
            "%s did not finish" % name if counts is None else "%s %d passed%s%s" % (
                name, counts[0], ", %d failed" % counts[1] if counts[1] else "",
                " (%d skipped)" % counts[2] if counts[2] else "")
            for name, counts in sorted(tests.items())) + ".")
    if current["clocks"]:
        top = current["clocks"].most_common(3)
        out.append("SM clock samples (200 ms): " + ", ".join("%s in %d" % (c, n) for c, n in top) + ".")
    for run in runs[1:]:
        out.append("Rows tagged %s: %s, commit %s, %s%s" % (run["label"], run["date"], run["commit"], run["card"],
                                                           (": " + run["note"]) if run.get("note") else "."))
    out += ["", "Points a second: *device* the kernel's time (each submission launched back to back: `launches`), "
            "*call* what a caller of `Scene::locate` sees (conversion, transfers and renumbering on the host). *wrong*: "
            "random answers whose cell does not hold the point as the device sees it (float, within 1e-4). *B/cell*: "
            "final / peak while preparing. *prepare*: `Scene::prepare`, after the scene's conversion and upload (*scene*).",
            "",
            "| mesh (cells) | method | uniform, device | random, device | uniform, call | random, call | wrong (random) | B/cell | prepare s | scene s |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    previous = None
    for run in runs:
        tag = run.get("label", "")
        for r in sorted(run["queries"], key=key):
            label = mesh_cell(r, tag, previous)
            previous = label or previous
            peak = r["peak_bytes"] / r["cells"]
            per_cell = "%.1f" % r["bytes_per_cell"] + (" / %.1f" % peak if peak > 1.01 * r["bytes_per_cell"] else "")
            wrong = r.get("random_ids_wrong", 0)
            method = r["method"] + (" (%s M points)" % round(r["queries"] / 1e6) if r.get("queries") and r["queries"] < r["cells"] else "")
            out.append("| %s | %s | %s | %s | %s | %s | %s | %s | %.1f | %.1f |" % (
                label, method, rate(r["uniform_gpu_ids_per_s"]), rate(r["random_gpu_ids_per_s"]),
                rate(r["uniform_call_ids_per_s"]), rate(r["random_call_ids_per_s"]),
                "**%d**" % wrong if wrong else "0", per_cell, r["prepare_s"], r["scene_s"]))
    out += where_bytes_go(runs)
    peak = current["peak_mb"]
    out += ["", "1024² frames back to back, device time; *first frame* includes every stage after the scene, in "
            "seconds as `--progress` marks them: *tree* (bvh's tree or rt-bvh's structure), *faces* (the face "
            "sharing), *marcher* (neighbours, shell, kernel compile, grids, up to the frame)." +
            (" The largest run peaked at %.1f GB of host memory and %.1f GB of GPU memory (each second)."
             % (peak[0] / 1000, peak[1] / 1000) if peak[0] else ""),
            "",
            "| mesh | method | frame (device) | FPS | first frame | tree | faces | marcher |",
            "|---|---|---|---|---|---|---|---|"]
    previous = None
    fmt = lambda v: "%.1f" % v if v is not None else ""
    for run in runs:
        tag = run.get("label", "")
        for r in sorted(run["frames"], key=key):
            label = mesh_cell(r, tag, previous)
            previous = label or previous
            frame = r["coherent_gpu_frame_s"]
            out.append("| %s | %s | %.1f ms | %.0f | %.1f s | %s | %s | %s |" % (
                label, r["method"], 1e3 * frame, 1.0 / frame, r["first_frame_s"], fmt(r["tree_s"]), fmt(r["faces_s"]),
                fmt(r["marcher_s"])))
    out += ["", goals(runs)]
    return "\n".join(out) + "\n"


def where_bytes_go(runs):
    """The first run's memory rows: each method's bytes a cell by buffer, the largest first."""
    run = next((run for run in runs if run["memory"]), None)
    if not run:
        return []
    parts = []
    for r in sorted(run["memory"], key=key):
        if "buffers" not in r:
            continue
        cells = r["cells"]
        items = sorted(r["buffers"].items(), key=lambda kv: -kv[1])
        text = "%s %.1f = %s" % (r["method"], r["bytes_per_cell"],
                                 " + ".join("%s %.1f" % (name, b / cells) for name, b in items if b / cells >= 0.05))
        if r.get("faces"):
            text += " (blas %.1f B a triangle, %.2f triangles a cell)" % (r["buffers"].get("blas", 0) / r["faces"],
                                                                           r["faces"] / cells)
        parts.append(text)
    cells = run["memory"][0]["cells"]
    return ["", "Where the bytes go, B/cell by buffer (%s, %s cells, commit %s, %s; `bash .gpu/run.sh memory`): %s." % (
        MESHES.get(run["memory"][0]["mesh"], run["memory"][0]["mesh"]), "{:,}".format(cells), run["commit"],
        run["card"], "; ".join(parts))]


def goals(runs):
    # Each row with its run's tag (empty for the current run), which a goal's best row names.
    queries = [dict(r, tag=run.get("label", "")) for run in runs for r in run["queries"]]
    frames = [dict(r, tag=run.get("label", "")) for run in runs for r in run["frames"]]
    at = lambda r: ", " + r["tag"] if r["tag"] else ""
    big = [r for r in frames if r["cells"] >= 90_000_000]
    tets = [r for r in frames if r["mesh"] == "tets" and 10_000_000 < r["cells"] < 20_000_000]
    shared = [r for r in queries if r["method"] == "shared-faces" and r["mesh"] == "tets" and r["cells"] < 20_000_000]
    bvh = [r for r in queries if r["method"] == "bvh" and r["mesh"] == "tets" and r["cells"] < 20_000_000]
    parts = []
    if big:
        best = max(big, key=lambda r: 1.0 / r["coherent_gpu_frame_s"])
        fps = 1.0 / best["coherent_gpu_frame_s"]
        parts.append("100 M cells at 60 FPS kept busy: %s (best %.0f FPS, %s on the %s M-cell %s mesh%s)" % (
            "met" if fps >= 60 else "not met", fps, best["method"], round(best["cells"] / 1e6, 1), best["mesh"],
            at(best)))
    if tets:
        first = min(tets, key=lambda r: r["first_frame_s"])
        parts.append("the first frame of the 12.3 M tets in 3 s: %s (%.1f s with %s%s)" % (
            "met" if first["first_frame_s"] <= 3 else "not met", first["first_frame_s"], first["method"], at(first)))
    if shared:
        b = shared[0]["bytes_per_cell"]
        parts.append("shared-faces at most 80 B/cell: %s (%.1f, %.1fx%s)" % ("met" if b <= 80 else "not met", b, b / 80,
                                                                          at(shared[0])))
    if bvh:
        r = bvh[0]
        ok = r["random_call_ids_per_s"] >= 1e9 and r["uniform_call_ids_per_s"] >= 3e9
        parts.append("random 1 G/s and uniform 3 G/s as a caller sees them: %s (%.2f and %.2f G/s with bvh, "
                     "against %.2f and %.2f on the device%s)" % (
                         "met" if ok else "not met", r["random_call_ids_per_s"] / 1e9, r["uniform_call_ids_per_s"] / 1e9,
                         r["random_gpu_ids_per_s"] / 1e9, r["uniform_gpu_ids_per_s"] / 1e9, at(r)))
    return "**Goals (the GPU issue): " + "; ".join(parts) + ".**"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="result folders, the current run first")
    ap.add_argument("--markdown", help="the report whose gpu section to replace")
    args = ap.parse_args()
    text = section([load(f) for f in args.runs])
    if not args.markdown:
        sys.stdout.write(text)
        return
    report = open(args.markdown, encoding="utf-8").read()
    block = "<!-- rqv-bench:begin gpu -->\n%s<!-- rqv-bench:end gpu -->" % text
    pattern = re.compile(r"<!-- rqv-bench:begin gpu -->.*?<!-- rqv-bench:end gpu -->", re.S)
    if not pattern.search(report):
        sys.exit("%s has no gpu markers" % args.markdown)
    open(args.markdown, "w", encoding="utf-8").write(pattern.sub(lambda _: block, report))


if __name__ == "__main__":
    main()
