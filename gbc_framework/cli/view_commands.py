"""``gbc render``, ``gbc view`` and ``gbc report``: pictures and pages of results already written."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..ablation.report import write_report
from ..ablation.runner import read_results
from ..destinations import check_file
from ..errors import GBCError
from ..registration import CommandContext, Subcommand
from ..render import export_glb, render_png
from ..scene import load_scene
from ..viewer import write_viewer


def write_pictures(json_path: Path, ctx: CommandContext, png: bool, glb: bool, page: bool) -> list[Path]:
    """The pictures ``gbc grasp --render/--glb/--html`` asks for, next to grasp.json."""
    scene = load_scene(json_path, manager=ctx.manager)
    ctx.warn(scene.notes)
    written = []
    if png:
        written.append(render_png(scene, json_path.parent / "grasp.png"))
    if glb:
        written.append(export_glb(scene, json_path.parent / "scene.glb"))
    if page:
        written.append(write_viewer(scene, json_path.parent / "grasp.html"))
    return written


def render_arguments(r: argparse.ArgumentParser) -> None:
    r.add_argument(
        "grasp",
        metavar="GRASP.json",
        help="a grasp.json written by gbc grasp (its mesh and segmentation.seg are found from it)",
    )
    r.add_argument(
        "-o", "--output", default=None, metavar="PNG", help="picture to write (default: next to GRASP.json, grasp.png)"
    )
    r.add_argument("--glb", metavar="GLB", help="also export the scene as binary glTF")
    r.add_argument("--mesh", metavar="MESH", help="the object mesh, if it moved since the run")
    r.add_argument("--size", default="1200x900", metavar="WxH", help="picture size in pixels (default 1200x900)")


def run_render(args: argparse.Namespace, ctx: CommandContext) -> int:
    try:
        w, h = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        raise GBCError(f"render: --size must look like 1200x900, got {args.size!r}") from None
    out = Path(args.output) if args.output else Path(args.grasp).parent / "grasp.png"
    if out.suffix.lower() != ".png":
        raise GBCError(f"render: {out}: the picture must be a .png file (use --glb for 3-D)")
    check_file(out)
    if args.glb:
        check_file(args.glb)
    scene = load_scene(args.grasp, args.mesh, manager=ctx.manager)
    ctx.warn(scene.notes)
    render_png(scene, out, size=(w, h))
    print(f"wrote {out}")
    if args.glb:
        print(f"wrote {export_glb(scene, args.glb)}")
    return 0


def view_arguments(vw: argparse.ArgumentParser) -> None:
    vw.add_argument("grasp", metavar="GRASP.json")
    vw.add_argument(
        "-o", "--output", default=None, metavar="HTML", help="file to write (default: next to GRASP.json, grasp.html)"
    )
    vw.add_argument("--mesh", metavar="MESH", help="the object mesh, if it moved since the run")


def run_view(args: argparse.Namespace, ctx: CommandContext) -> int:
    out = check_file(Path(args.output) if args.output else Path(args.grasp).parent / "grasp.html")
    scene = load_scene(args.grasp, args.mesh, manager=ctx.manager)
    ctx.warn(scene.notes)
    print(f"wrote {write_viewer(scene, out)} (open it in any browser; no network needed)")
    return 0


def report_arguments(rp: argparse.ArgumentParser) -> None:
    rp.add_argument("rundir", metavar="RUNDIR", help="the -o folder of gbc ablate")
    rp.add_argument("--no-pictures", action="store_true", help="tables and plots only")


def run_report(args: argparse.Namespace, ctx: CommandContext) -> int:
    d = Path(args.rundir)
    rows = read_results(d / "results.jsonl")
    if not rows:
        raise GBCError(f"report: {d / 'results.jsonl'}: no results (run gbc ablate first)")
    write_report(rows, d, pictures=not args.no_pictures)
    print(f"wrote {d / 'report.html'} ({len(rows)} jobs)")
    return 0


VIEW_COMMANDS = (
    Subcommand(
        "render", run_render, render_arguments, "draw a grasp result: multi-view PNG (and optionally a GLB scene)"
    ),
    Subcommand(
        "view",
        run_view,
        view_arguments,
        "write a self-contained HTML 3-D viewer of a grasp result (three.js inlined, works offline)",
    ),
    Subcommand(
        "report",
        run_report,
        report_arguments,
        "(re)write an ablation run's report.html with a thumbnail and a viewer per job",
    ),
)
