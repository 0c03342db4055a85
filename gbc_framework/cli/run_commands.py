"""``gbc grasp``, ``gbc segment`` and ``gbc ablate``: the commands that run the pipeline."""

from __future__ import annotations

import argparse
import sys
import traceback
from pathlib import Path

from ..ablation.report import write_report
from ..ablation.runner import make_jobs, run_ablation
from ..ablation.spec import load_ablation
from ..batch import ObjectRun, check_outputs, grasp_file, output_folders, write_batch
from ..destinations import check_file
from ..errors import GBCError
from ..meshio import load_object
from ..observers import ProgressPrinter
from ..output import summary_line, write_seg
from ..overrides import load_config
from ..pipeline import Pipeline
from ..registration import CommandContext, Subcommand
from ..units import UNIT_SCALES
from .view_commands import write_pictures

BODIES = ("largest", "all")
UNITS = tuple(UNIT_SCALES)
UNITS_HELP = "the unit of the file's coordinates (default: the unit the file declares, else metres)"


def grasp_arguments(g: argparse.ArgumentParser) -> None:
    g.add_argument(
        "meshes",
        nargs="+",
        metavar="MESH",
        help="OBJ, STL, PLY, OFF or GLB file(s), or point clouds (XYZ, PCD, NPY, PLY)",
    )
    g.add_argument(
        "-p", "--pipeline", metavar="PIPELINE.yaml", help="pipeline file (default: the shipped default pipeline)"
    )
    g.add_argument(
        "-o",
        "--outdir",
        default="gbc-out",
        metavar="OUTDIR",
        help="where grasp.json and segmentation.seg go (default: gbc-out)",
    )
    g.add_argument("--seed", type=int, metavar="N", help="random seed (overrides the pipeline's)")
    g.add_argument(
        "--fingers", type=int, metavar="N", help="number of fingers (overrides stages.closure.params.fingers)"
    )
    g.add_argument("--render", action="store_true", help="also write OUTDIR/grasp.png (multi-view picture)")
    g.add_argument("--glb", action="store_true", help="also write OUTDIR/scene.glb (the 3-D scene for any glTF viewer)")
    g.add_argument("--html", action="store_true", help="also write OUTDIR/grasp.html (self-contained 3-D viewer)")
    g.add_argument(
        "--max-seconds",
        type=float,
        metavar="S",
        help="stop an object's run after S seconds of wall time (default: no limit)",
    )
    g.add_argument(
        "--bodies",
        choices=BODIES,
        default="largest",
        help="a file of separate bodies (pieces that do not touch): grasp the largest (default), or all as one object",
    )
    g.add_argument("--units", choices=UNITS, help=UNITS_HELP)
    g.add_argument(
        "--hand",
        metavar="HAND",
        help="put this hand on the object (a name from `gbc plugins` or a hand description YAML): "
        "hand stage rlg, approach ompl unless the pipeline names one",
    )
    g.add_argument(
        "--check",
        metavar="PLUGIN",
        help="check every hand grasp with this plugin (mujoco: a simulated lift and shake; sets stages.check)",
    )
    g.add_argument(
        "--grasps",
        type=int,
        metavar="K",
        help="hand grasps to find and rank, each with its approach (overrides stages.hand.params.grasps; rlg: 5)",
    )


def run_grasp(args: argparse.Namespace, ctx: CommandContext) -> int:
    if args.max_seconds is not None and not (0 < args.max_seconds < float("inf")):
        raise GBCError(f"grasp: --max-seconds must be a positive number of seconds (got {args.max_seconds})")
    several = len(args.meshes) > 1
    outdir = check_outputs(args.meshes, args.outdir)  # before any work
    if args.verbose:
        ctx.manager.register(ProgressPrinter(), provider="gbc")
    pipeline = Pipeline(
        load_config(
            args.pipeline,
            ctx.manager,
            seed=args.seed,
            fingers=args.fingers,
            hand=args.hand,
            grasps=args.grasps,
            stages={"check": args.check} if args.check else None,
        ),
        ctx.manager,
    )
    runs: list[ObjectRun] = []
    for mesh, target in zip(args.meshes, output_folders(args.meshes, outdir)):
        run = grasp_file(pipeline, mesh, target, bodies=args.bodies, max_seconds=args.max_seconds, units=args.units)
        runs.append(run)
        if run.error is not None:
            if args.debug:
                traceback.print_exception(run.error)
            sys.stderr.write(f"gbc: error: {run.error}\n")
        else:
            assert run.result is not None
            ctx.warn(run.result.warnings)
            print(summary_line(run.result))
            print(f"  -> {run.files[0]}  {run.files[1]}")
            if args.render or args.glb or args.html:
                try:
                    written = write_pictures(run.files[0], ctx, png=args.render, glb=args.glb, page=args.html)
                    print("  -> " + "  ".join(str(w) for w in written))
                except (GBCError, OSError) as exc:  # the grasp is written; a picture that fails is a warning
                    ctx.warn([f"{target}: pictures not written: {exc}"])
        if several:  # after every object: a process killed mid-batch keeps the record of the finished ones
            write_batch(outdir, runs)
    if several:
        print(
            f"{sum(1 for r in runs if r.exit_code == 0)}/{len(runs)} objects grasped; summary: {outdir / 'batch.json'}"
        )
    return max(r.exit_code for r in runs)


def segment_arguments(s: argparse.ArgumentParser) -> None:
    s.add_argument("mesh", metavar="MESH")
    s.add_argument("-p", "--pipeline", metavar="PIPELINE.yaml")
    s.add_argument("-o", "--output", required=True, metavar="LABELS.seg")
    s.add_argument("--seed", type=int, metavar="N")
    s.add_argument(
        "--bodies", choices=BODIES, default="largest", help="separate bodies: segment the largest (default) or all"
    )
    s.add_argument("--units", choices=UNITS, help=UNITS_HELP)


def run_segment(args: argparse.Namespace, ctx: CommandContext) -> int:
    check_file(args.output)
    if args.verbose:
        ctx.manager.register(ProgressPrinter(), provider="gbc")
    pipeline = Pipeline(load_config(args.pipeline, ctx.manager, seed=args.seed), ctx.manager)
    obj = load_object(args.mesh, bodies=args.bodies, units=args.units)
    ctx.warn(obj.warnings)
    seg = pipeline.segment(obj)
    labels = obj.labels_for_input(seg.face_labels)
    write_seg(args.output, labels)
    parts = f"{seg.part_count} part{'s' if seg.part_count != 1 else ''}"
    per = "point" if obj.cloud is not None else "face"
    print(f"{obj.source}: {parts} ({seg.method}), {len(labels)} labels, one per input {per} -> {args.output}")
    return 0


def ablate_arguments(ab: argparse.ArgumentParser) -> None:
    ab.add_argument("ablation", metavar="ABLATION.yaml")
    ab.add_argument(
        "-o",
        "--outdir",
        required=True,
        metavar="RUNDIR",
        help="results.jsonl, results.csv, manifest.json, summary.md, plots",
    )
    ab.add_argument("--workers", type=int, default=1, metavar="N", help="worker processes (default 1)")
    ab.add_argument("--executor", choices=("local", "dask"), default="local", help="local processes, or a Dask cluster")
    ab.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address (default: a LocalCluster)")
    ab.add_argument("--resume", action="store_true", help="continue a run: skip the jobs already in results.jsonl")


def run_ablate(args: argparse.Namespace, ctx: CommandContext) -> int:
    if args.workers < 1:
        raise GBCError("ablate: --workers must be at least 1")
    ab = load_ablation(args.ablation, ctx.manager)
    total = len(make_jobs(ab))
    print(
        f"{args.ablation}: {len(ab.variants)} variants × {total // max(len(ab.variants) * len(ab.seeds), 1)} objects × "
        f"{len(ab.seeds)} seeds = {total} jobs"
    )
    rows = run_ablation(
        ab, args.outdir, workers=args.workers, executor=args.executor, scheduler=args.scheduler, resume=args.resume
    )
    summary = write_report(rows, args.outdir)
    failed = sum(1 for r in rows if not r.get("ok"))
    print(summary.read_text())
    print(
        f"{len(rows)} rows ({failed} failed) -> {Path(args.outdir) / 'results.jsonl'}, results.csv, summary.md, "
        "report.html"
    )
    return 0


RUN_COMMANDS = (
    Subcommand("grasp", run_grasp, grasp_arguments, "run the whole pipeline on one or more meshes"),
    Subcommand("segment", run_segment, segment_arguments, "run the segmenter alone and write one label per input face"),
    Subcommand("ablate", run_ablate, ablate_arguments, "run a comparative ablation (variants × dataset × seeds)"),
)
