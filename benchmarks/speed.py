"""Speed (issue 27): each stage's wall time on generated objects, real scans and subdivided scans,
the `gbc grasp` command's wall time, and the paper's Table II beside them.

    .venv/bin/python benchmarks/speed.py [--write]

Every row is `gbc grasp MESH --seed 0` in a fresh process, run alone ``--repeat`` times (3), so its
wall time includes the imports; the row shows the run of median wall time, with its stage times
(`grasp.json`'s `timings`). Run it on an idle machine.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import trimesh

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results_file import publish_timed  # noqa: E402

HERE = Path(__file__).resolve().parent
GBC = str(HERE.parent / ".venv" / "bin" / "gbc")
SHARED = HERE.parent.parent / "shared" / "data" / "objects"
STAGES = ("segmenter", "primitives", "selector", "closure", "hand", "approach")
PAPER = ((629, 2.59), (7_360, 8.87), (183_534, 267.6))
"""The paper's Table II (vertices, seconds on 2009 hardware)."""


def meshes(folder: Path) -> list[tuple[str, Path, list[str]]]:
    """(label, mesh file, extra gbc grasp arguments) for every measured case."""
    cases = []
    for name, subdivisions in (("spoon", 0), ("bottle", 0), ("mug", 2)):
        path = folder / f"{name}.ply"
        subprocess.run([GBC, "example", name, "-o", str(path)], check=True, capture_output=True)
        mesh = trimesh.load(path, process=False)
        for _ in range(subdivisions):
            mesh = mesh.subdivide()
        mesh.export(path)
        cases.append((f"generated {name}" + (f" (subdivided {subdivisions}×)" if subdivisions else ""), path, []))
    scan = SHARED / "graspit_mug.ply"
    if scan.exists():
        for times in (1, 3):
            mesh = trimesh.load(scan, process=False)
            for _ in range(times):
                mesh = mesh.subdivide_loop()
            path = folder / f"graspit_mug_loop{times}.ply"
            mesh.export(path)
            cases.append((f"GraspIt! mug, loop-subdivided {times}×", path, []))
        cases.append(
            ("GraspIt! mug, loop-subdivided 1×, DLR hand", folder / "graspit_mug_loop1.ply", ["--hand", "dlr"])
        )
        cases.append(
            (
                "GraspIt! mug, loop-subdivided 1×, DLR hand, `--grasps 1`",
                folder / "graspit_mug_loop1.ply",
                ["--hand", "dlr", "--grasps", "1"],
            )
        )
    ycb = SHARED / "ycb_025_mug.ply"
    if ycb.exists():
        cases.append(("YCB mug scan", ycb, []))
    return cases


def measure(path: Path, extra: list[str], out: Path) -> tuple[dict, float, int]:
    start = time.perf_counter()
    run = subprocess.run(
        [GBC, "grasp", str(path), "--seed", "0", "-o", str(out), *extra], capture_output=True, text=True
    )
    wall = time.perf_counter() - start
    if run.returncode not in (0, 1):
        raise SystemExit(f"{path}: gbc grasp failed: {run.stderr.strip()}")
    doc = json.loads((out / "grasp.json").read_text())
    return doc["timings"], wall, int(doc["object"]["vertices"])


def paper_ratio(vertices: int, stages: float) -> str:
    size, seconds = min(PAPER, key=lambda p: abs(p[0] - vertices) / p[0])
    return f"{stages / seconds:.2f} (vs {size:,} v)"


def evaluate(repeat: int) -> list[str]:
    rows = [
        "| object | vertices | "
        + " | ".join(STAGES)
        + " | stages total | setup | wall | walls of the runs | ÷ paper's Table II |",
        "|---|---:|" + "---:|" * (len(STAGES) + 5),
    ]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for i, (label, path, extra) in enumerate(meshes(folder)):
            runs = sorted((measure(path, extra, folder / f"out{i}") for _ in range(repeat)), key=lambda r: r[1])
            timings, wall, vertices = runs[len(runs) // 2]  # the run of median wall time, every column from it
            stages = sum(timings.get(s, 0.0) for s in STAGES)
            cells = [f"{timings[s]:.2f}" if s in timings else "–" for s in STAGES]
            rows.append(
                f"| {label} | {vertices:,} | " + " | ".join(cells) + f" | **{stages:.2f}** | "
                f"{timings.get('setup', 0.0):.2f} | {wall:.2f} | {', '.join(f'{r[1]:.2f}' for r in runs)} | "
                f"{paper_ratio(vertices, stages)} |"
            )
            print(rows[-1], flush=True)
        rows += warm_rows(folder)
    return rows


def warm_path(mesh: str, hand: str | None, calls: int) -> dict:
    """One process: the pipeline built once (``load_pipeline``), then ``grasp`` on the same mesh again
    and again, each call timed from the file's name to the result (reading the mesh included)."""
    import gbc_framework

    start = time.perf_counter()
    pipeline = gbc_framework.load_pipeline(seed=0, hand=hand, grasps=1 if hand else None)
    built = time.perf_counter() - start
    times, found = [], None
    for _ in range(calls):
        start = time.perf_counter()
        found = gbc_framework.grasp(mesh, pipeline)
        times.append(time.perf_counter() - start)
    return {"built": built, "times": times, "success": bool(found and found.success)}


def warm_rows(folder: Path, calls: int = 4) -> list[str]:
    """The Python API's warm path (issue 27): what a robot loop pays per object once the imports
    and the plugins' setup are behind it."""
    scan = folder / "graspit_mug_loop1.ply"
    if not scan.exists():
        return []
    rows = [
        "",
        f"The Python API's warm path: one process builds the pipeline once with `load_pipeline`, then calls "
        f"`grasp` {calls} times on the 6,900-vertex scan (reading it each time). Seconds:",
        "",
        "| pipeline | `load_pipeline` (after the imports) | per object (median) | each call | grasp found |",
        "|---|---:|---:|---:|---|",
    ]
    for label, hand in (("default (no hand)", ""), ("DLR hand, `grasps=1`", "dlr")):
        run = subprocess.run(
            [sys.executable, __file__, "--warm-path", str(scan), hand, str(calls)],
            capture_output=True,
            text=True,
        )
        if run.returncode != 0:
            raise SystemExit(f"warm path ({label}) failed: {run.stderr.strip()[-400:]}")
        doc = json.loads(run.stdout.strip().splitlines()[-1])
        each = ", ".join(f"{t:.2f}" for t in doc["times"])
        median = sorted(doc["times"])[len(doc["times"]) // 2]
        rows.append(
            f"| {label} | {doc['built']:.2f} | **{median:.2f}** | {each} | {'yes' if doc['success'] else 'no'} |"
        )
        print(rows[-1], flush=True)
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="replace the section in benchmarks/RESULTS.md")
    ap.add_argument("--repeat", type=int, default=3, metavar="N", help="runs per row; the median run is shown")
    ap.add_argument("--warm-path", nargs=3, metavar=("MESH", "HAND", "CALLS"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.warm_path:  # the warm-path measurement, in its own fresh process (see warm_rows)
        mesh, hand, calls = args.warm_path
        print(json.dumps(warm_path(mesh, hand or None, int(calls))))
        return 0
    started = time.perf_counter()
    rows = evaluate(max(args.repeat, 1))
    about = (
        "The hand rows read the reach maps from the cache (the first DLR run of a machine samples them: "
        "about 2 s more). The paper's Table II: 629 vertices in 2.59 s, 7,360 in 8.87 s, 183,534 in 4.46 min, "
        "on 2009 hardware; the last column divides our stages total by the paper's time for the nearest size."
    )
    command = (
        "Command: `.venv/bin/python benchmarks/speed.py --write` (2 cores, one process at a time; seconds). "
        f"Each row is the run of median wall time among {max(args.repeat, 1)} (every column from that run); "
        "the walls of all runs are listed."
    )
    publish_timed("speed", "## Speed (issue 27)", [command, "", about, ""], rows, started, args.write)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
