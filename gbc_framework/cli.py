"""The ``gbc`` command line: grasp, segment, plugins, validate, schema, example.

Bad arguments or input print one line (``gbc: error: ...``) and exit 2; ``--debug`` shows tracebacks.
Exit codes: 0 success; 1 a run failed or found no force-closure grasp; 2 bad arguments or input.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
import traceback
from pathlib import Path
from typing import Any, Sequence

from . import __version__
from .errors import GBCError, MeshError


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"gbc: error: {message} (see '{self.prog} --help')\n")
        raise SystemExit(2)


def _common(p: argparse.ArgumentParser, top: bool) -> None:
    default = False if top else argparse.SUPPRESS
    p.add_argument("--debug", action="store_true", default=default, help="show tracebacks of errors")
    p.add_argument("--strict-plugins", action="store_true", default=default, help="a third-party plugin that fails to load is an error")
    p.add_argument("-v", "--verbose", action="store_true", default=default, help="print progress of each stage on stderr")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="gbc", description="Grasping By Components: where should a robot hand grasp this object?")
    parser.add_argument("--version", action="version", version=f"gbc {__version__}")
    _common(parser, top=True)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    g = sub.add_parser("grasp", help="run the whole pipeline on one or more meshes")
    g.add_argument("meshes", nargs="+", metavar="MESH", help="OBJ, STL, PLY, OFF or GLB file(s), in metres")
    g.add_argument("-p", "--pipeline", metavar="PIPELINE.yaml", help="pipeline file (default: the shipped default pipeline)")
    g.add_argument("-o", "--outdir", default="gbc-out", metavar="OUTDIR", help="where grasp.json and segmentation.seg go (default: gbc-out)")
    g.add_argument("--seed", type=int, metavar="N", help="random seed (overrides the pipeline's)")
    g.add_argument("--fingers", type=int, metavar="N", help="number of fingers (overrides stages.closure.params.fingers)")
    g.add_argument("--render", action="store_true", help="also write OUTDIR/grasp.png (multi-view picture)")
    g.add_argument("--glb", action="store_true", help="also write OUTDIR/scene.glb (the 3-D scene for any glTF viewer)")
    g.add_argument("--html", action="store_true", help="also write OUTDIR/grasp.html (self-contained 3-D viewer)")
    g.add_argument("--max-seconds", type=float, metavar="S", help="stop an object's run after S seconds of wall time (default: no limit)")
    g.add_argument("--bodies", choices=("largest", "all"), default="largest",
                   help="a file of separate bodies (pieces that do not touch): grasp the largest (default), or all as one object")
    g.add_argument("--hand", metavar="HAND", help="put this hand on the object (a name from `gbc plugins` or a hand description YAML): "
                   "hand stage rlg, approach ompl unless the pipeline names one")
    _common(g, top=False)

    s = sub.add_parser("segment", help="run the segmenter alone and write one label per input face")
    s.add_argument("mesh", metavar="MESH")
    s.add_argument("-p", "--pipeline", metavar="PIPELINE.yaml")
    s.add_argument("-o", "--output", required=True, metavar="LABELS.seg")
    s.add_argument("--seed", type=int, metavar="N")
    s.add_argument("--bodies", choices=("largest", "all"), default="largest", help="separate bodies: segment the largest (default) or all")
    _common(s, top=False)

    pl = sub.add_parser("plugins", help="list every stage's plugins and any plugin that failed to load")
    pl.add_argument("--json", action="store_true", help="machine-readable output")
    _common(pl, top=False)

    r = sub.add_parser("render", help="draw a grasp result: multi-view PNG (and optionally a GLB scene)")
    r.add_argument("grasp", metavar="GRASP.json", help="a grasp.json written by gbc grasp (its mesh and segmentation.seg are found from it)")
    r.add_argument("-o", "--output", default=None, metavar="PNG", help="picture to write (default: next to GRASP.json, grasp.png)")
    r.add_argument("--glb", metavar="GLB", help="also export the scene as binary glTF")
    r.add_argument("--mesh", metavar="MESH", help="the object mesh, if it moved since the run")
    r.add_argument("--size", default="1200x900", metavar="WxH", help="picture size in pixels (default 1200x900)")
    _common(r, top=False)

    vw = sub.add_parser("view", help="write a self-contained HTML 3-D viewer of a grasp result (three.js inlined, works offline)")
    vw.add_argument("grasp", metavar="GRASP.json")
    vw.add_argument("-o", "--output", default=None, metavar="HTML", help="file to write (default: next to GRASP.json, grasp.html)")
    vw.add_argument("--mesh", metavar="MESH", help="the object mesh, if it moved since the run")
    _common(vw, top=False)

    rp = sub.add_parser("report", help="(re)write an ablation run's report.html with a thumbnail and a viewer per job")
    rp.add_argument("rundir", metavar="RUNDIR", help="the -o folder of gbc ablate")
    rp.add_argument("--no-pictures", action="store_true", help="tables and plots only")
    _common(rp, top=False)

    h = sub.add_parser("hand", help="check a hand (registered name or description YAML) and print its kinematics")
    h.add_argument("hand", metavar="HAND", help="a name from `gbc plugins` or a hand description YAML")
    h.add_argument("--json", action="store_true", help="machine-readable output")
    _common(h, top=False)

    v = sub.add_parser("validate", help="check a pipeline (or ablation) file against the installed plugins")
    v.add_argument("pipeline", metavar="PIPELINE.yaml")
    _common(v, top=False)

    sc = sub.add_parser("schema", help="print the JSON schema of pipeline files")
    sc.add_argument("-o", "--output", metavar="FILE", help="write to FILE instead of stdout")
    _common(sc, top=False)

    ev = sub.add_parser("evaluate-segmentation", help="score a segmentation against reference (human) segmentations")
    ev.add_argument("mesh", metavar="MESH", help="the mesh the labels refer to")
    ev.add_argument("labels", metavar="LABELS.seg", help="one label per input face")
    ev.add_argument("references", nargs="+", metavar="REFERENCE", help="reference .seg files, or folders of them")
    ev.add_argument("--json", action="store_true", help="machine-readable output")
    _common(ev, top=False)

    e = sub.add_parser("example", help="write a procedurally generated example object")
    e.add_argument("name", nargs="?", metavar="NAME", help="example name (see --list)")
    e.add_argument("-o", "--output", metavar="MESH", help="output mesh file (.ply, .obj, .stl, .off, .glb)")
    e.add_argument("--list", action="store_true", help="list the examples")
    e.add_argument("--catalogue", action="store_true", help="print the catalogue of synthetic objects (with the part people grasp) as a markdown table")
    e.add_argument("--seed", type=int, default=0, metavar="N", help="variant of a catalogue object (sizes are drawn from its ranges)")
    _common(e, top=False)
    ab = sub.add_parser("ablate", help="run a comparative ablation (variants × dataset × seeds)")
    ab.add_argument("ablation", metavar="ABLATION.yaml")
    ab.add_argument("-o", "--outdir", required=True, metavar="RUNDIR", help="results.jsonl, results.csv, manifest.json, summary.md, plots")
    ab.add_argument("--workers", type=int, default=1, metavar="N", help="worker processes (default 1)")
    ab.add_argument("--executor", choices=("local", "dask"), default="local", help="local processes, or a Dask cluster")
    ab.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address (default: a LocalCluster)")
    ab.add_argument("--resume", action="store_true", help="continue a run: skip the jobs already in results.jsonl")
    _common(ab, top=False)

    tr = sub.add_parser("train-selector", help="train the MLP grasp-part selector on the synthetic catalogue")
    tr.add_argument("--seed", type=int, default=0, metavar="N", help="random seed (the shipped weights use 0)")
    tr.add_argument("-o", "--output", metavar="WEIGHTS", help="weights file to write (default: the package's own weights file)")
    tr.add_argument("--variants", type=int, default=400, metavar="N", help="variants of each catalogue object")
    tr.add_argument("--epochs", type=int, default=60, metavar="N")
    tr.add_argument("--members", type=int, default=5, metavar="N", help="MLPs trained (own draws and initialisations) whose mean decides (default 5)")
    tr.add_argument("--workers", type=int, default=min(os.cpu_count() or 1, 8), metavar="N",
                    help="processes sharing the work (default: one per CPU); the weights do not depend on it")
    tr.add_argument("--realistic", type=int, default=3, metavar="N",
                    help="also train on N segmented and fitted variants of every catalogue object (default 3; 0: exact descriptions only)")
    tr.add_argument("--fragments", type=float, default=None, metavar="P",
                    help="probability that a long part people do not grasp (shaft, blade) is cut into 2-4 pieces in a variant, "
                         "as real segmentations cut them (default 0.25; 0: whole parts only)")
    _common(tr, top=False)

    rk = sub.add_parser("train-ranker", help="train the ranker grasp-part selector on real labelled objects and the catalogue")
    rk.add_argument("labels", nargs="+", metavar="LABELS.json", help="labels.json files of real objects (their meshes beside them)")
    rk.add_argument("-o", "--output", metavar="WEIGHTS", help="weights file to write (default: the package's own weights file)")
    rk.add_argument("--workers", type=int, default=min(os.cpu_count() or 1, 8), metavar="N",
                    help="processes segmenting and fitting the objects (default: one per CPU); the weights do not depend on it")
    rk.add_argument("--catalogue-variants", type=int, default=3, metavar="N", help="segmented variants of every catalogue object also trained on (default 3; 0: none)")
    _common(rk, top=False)
    return parser


def _manager(args: argparse.Namespace, progress: bool = False):
    from .manager import PluginManager

    pm = PluginManager(strict=args.strict_plugins)
    pm.hands()  # collect every table now, so name conflicts are reported with the load failures below
    if progress and args.verbose:
        from .observers import ProgressPrinter

        pm.register(ProgressPrinter(), provider="gbc")
    for err in pm.errors:
        sys.stderr.write(f"gbc: warning: plugin {err.entry_point} ({err.provider}) not loaded: {err.error}\n")
    return pm


def _warn(lines: Sequence[str]) -> None:
    for line in lines:
        sys.stderr.write(f"gbc: warning: {line}\n")


# ---------------------------------------------------------------------- commands


def cmd_grasp(args: argparse.Namespace) -> int:
    from .config import load_config
    from .destinations import check_folder
    from .meshio import load_object
    from .output import RESULT_FILES, write_result
    from .pipeline import Pipeline
    from .timelimit import TimeLimitExceeded, time_limit

    if args.max_seconds is not None and not (args.max_seconds > 0 and args.max_seconds < float("inf")):
        raise GBCError(f"grasp: --max-seconds must be a positive number of seconds (got {args.max_seconds})")
    several = len(args.meshes) > 1
    outdir = check_folder(args.outdir, ("batch.json",) if several else RESULT_FILES)  # before any work
    pm = _manager(args, progress=True)
    config = load_config(args.pipeline, pm, seed=args.seed, fingers=args.fingers, hand=args.hand)
    pipeline = Pipeline(config, pm)
    status = 0
    batch: list[dict[str, Any]] = []
    used: set[str] = set()
    for mesh_path in args.meshes:
        name = Path(mesh_path).stem
        while several and name in used:
            name += "_"
        used.add(name)
        target = outdir / name if several else outdir
        row: dict[str, Any] = {"mesh": str(mesh_path), "outdir": str(target)}
        try:
            check_folder(target, RESULT_FILES)  # a blocked output fails this object alone, before its run
            with time_limit(args.max_seconds, what=f"{mesh_path}: the run"):
                obj = load_object(mesh_path, bodies=args.bodies)
                result = pipeline.run(obj)
            json_path, seg_path = write_result(result, target)
        except (GBCError, TimeLimitExceeded, OSError) as exc:
            if isinstance(exc, OSError):  # a write that failed (disk full, permissions): this object's failure
                exc = GBCError(f"{target}: cannot write the results: {exc.strerror or exc}")
            elif isinstance(exc, TimeLimitExceeded):
                exc = GBCError(f"{exc} (--max-seconds)")
            if args.debug:
                traceback.print_exc()
            sys.stderr.write(f"gbc: error: {exc}\n")
            status = max(status, 2 if isinstance(exc, MeshError) else 1)
            row.update(ok=False, error=str(exc), error_type=type(exc).__name__)
            batch.append(row)
            if several:
                _write_batch(outdir, batch)
            continue
        _warn(result.warnings)
        print(_summary(result))
        print(f"  -> {json_path}  {seg_path}")
        if args.render or args.glb or args.html:
            try:
                _pictures(json_path, args.render, args.glb, args.html, pm)
            except (GBCError, OSError) as exc:  # the grasp is written; a picture that fails is a warning
                _warn([f"{target}: pictures not written: {exc}"])
        row.update(ok=result.success, grasp=str(json_path), force_closure=result.closure.found, epsilon=result.closure.best.epsilon if result.closure.best else None)
        batch.append(row)
        if not result.success:
            status = max(status, 1)
        if several:  # after every object: a process killed mid-batch keeps the record of the finished ones
            _write_batch(outdir, batch)
    if several:
        _write_batch(outdir, batch)
        done = sum(1 for r in batch if r.get("ok"))
        print(f"{done}/{len(batch)} objects grasped; summary: {outdir / 'batch.json'}")
    return status


def _write_batch(outdir: Path, batch: list[dict[str, Any]]) -> None:
    from .destinations import atomic_write_text

    atomic_write_text(outdir / "batch.json", json.dumps({"schema": "gbc.batch/1", "objects": batch}, indent=1) + "\n")


def _pictures(json_path: Path, png: bool, glb: bool, page: bool, pm) -> None:
    from .render import export_glb, render_png
    from .scene import load_scene
    from .viewer import write_viewer

    scene = load_scene(json_path, manager=pm)
    _warn(scene.notes)
    written = []
    if png:
        written.append(render_png(scene, json_path.parent / "grasp.png"))
    if glb:
        written.append(export_glb(scene, json_path.parent / "scene.glb"))
    if page:
        written.append(write_viewer(scene, json_path.parent / "grasp.html"))
    print("  -> " + "  ".join(str(w) for w in written))


def cmd_render(args: argparse.Namespace) -> int:
    from .destinations import check_file
    from .render import export_glb, render_png
    from .scene import load_scene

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
    scene = load_scene(args.grasp, args.mesh, manager=_manager(args))
    _warn(scene.notes)
    render_png(scene, out, size=(w, h))
    print(f"wrote {out}")
    if args.glb:
        print(f"wrote {export_glb(scene, args.glb)}")
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    from .destinations import check_file
    from .scene import load_scene
    from .viewer import write_viewer

    out = check_file(Path(args.output) if args.output else Path(args.grasp).parent / "grasp.html")
    scene = load_scene(args.grasp, args.mesh, manager=_manager(args))
    _warn(scene.notes)
    print(f"wrote {write_viewer(scene, out)} (open it in any browser; no network needed)")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from .ablation.report import write_report
    from .ablation.runner import read_results

    d = Path(args.rundir)
    rows = read_results(d / "results.jsonl")
    if not rows:
        raise GBCError(f"report: {d / 'results.jsonl'}: no results (run gbc ablate first)")
    write_report(rows, d, pictures=not args.no_pictures)
    print(f"wrote {d / 'report.html'} ({len(rows)} jobs)")
    return 0


def _summary(result) -> str:
    best = result.closure.best
    n_parts = len(result.parts)
    parts = f"{n_parts} part{'s' if n_parts != 1 else ''} ({result.segmentation.method})"
    chosen = f"chose part {result.selection.part_label} ({result.selection.method})"
    if result.selected_part.label != result.selection.part_label:
        chosen += f", grasped part {result.selected_part.label} (next in the ranking)"
    if result.closure.found and best is not None:
        fc = f"force closure: yes, eps = {best.epsilon:.4f}, {best.fingers} fingers"
    else:
        fc = f"force closure: no ({result.closure.reason or 'no grasp'})"
    extra = ""
    if result.hand is not None:
        extra += f", hand {result.hand.hand}: {'ok' if result.hand.success else 'failed (' + result.hand.reason + ')'}"
    if result.approach is not None:
        extra += f", approach: {'found' if result.approach.found else 'not found (' + result.approach.reason + ')'}"
    return f"{result.object.source}: {parts}, {chosen}, {fc}{extra}, {result.timings.get('total', 0.0):.2f} s"


def cmd_segment(args: argparse.Namespace) -> int:
    from .config import load_config
    from .destinations import check_file
    from .meshio import load_object
    from .output import write_seg
    from .pipeline import Pipeline

    check_file(args.output)
    pm = _manager(args, progress=True)
    pipeline = Pipeline(load_config(args.pipeline, pm, seed=args.seed), pm)
    obj = load_object(args.mesh, bodies=args.bodies)
    _warn(obj.warnings)
    seg = pipeline.segment(obj)
    write_seg(args.output, obj.labels_for_input(seg.face_labels))
    parts = f"{seg.part_count} part{'s' if seg.part_count != 1 else ''}"
    print(f"{obj.source}: {parts} ({seg.method}), {obj.face_count} face labels -> {args.output}")
    return 0


def cmd_hand(args: argparse.Namespace) -> int:
    import numpy as np

    from gbc_plugins.hands.hand_cache import resolve_hand
    from gbc_plugins.hands.workspace import finger_workspaces

    pm = _manager(args)
    hand = resolve_hand(args.hand, pm)
    ws = finger_workspaces(hand)
    info = {
        "name": hand.name, "source": hand.desc.source, "dofs": hand.dofs, "aperture_m": round(ws.aperture, 4),
        "joints": [{"name": n, "lower": float(lo), "upper": float(hi)} for n, lo, hi in zip(hand.dof_joints, hand.lower, hand.upper)],
        "coupled": [n for n in hand.joint_names if n not in hand.dof_joints],
        "fingers": [{"name": f.name, "tip_link": f.tip_link, "pad_radius_m": f.pad_radius, "pad_angle_deg": f.pad_angle,
                     "dofs": [hand.dof_joints[i] for i in hand.finger_dofs(f.name)],
                     "workspace_centre_m": [round(float(v), 4) for v in ws.centres[i]], "workspace_radius_m": round(float(ws.radii[i]), 4)}
                    for i, f in enumerate(hand.fingers)],
        "collision_shapes": len(hand.shapes),
    }
    if args.json:
        print(json.dumps(info, indent=1))
        return 0
    print(f"{hand.name} ({hand.desc.source}): {hand.dofs} DOF, {len(hand.fingers)} fingers, {len(hand.shapes)} collision shapes, "
          f"max aperture {ws.aperture:.3f} m")
    if info["coupled"]:
        print(f"  coupled joints (driven by GBC): {', '.join(info['coupled'])}")
    for f in info["fingers"]:
        print(f"  {f['name']:<8} tip {f['tip_link']}, pad r {1000 * f['pad_radius_m']:.1f} mm, DOFs {', '.join(f['dofs'])}; "
              f"workspace sphere r {1000 * f['workspace_radius_m']:.0f} mm at {np.round(np.array(f['workspace_centre_m']) * 1000).tolist()} mm")
    return 0


def cmd_plugins(args: argparse.Namespace) -> int:
    pm = _manager(args)
    info = pm.describe()
    if args.json:
        print(json.dumps(info, indent=1))
        return 0
    rows = [p for plugins in info["stages"].values() for p in plugins] + info["hands"]
    width = max((len(f"{r['provider']} {r['version']}") for r in rows), default=10)
    for stage, plugins in info["stages"].items():
        print(f"{stage}:")
        for p in plugins:
            print(f"  {p['name']:<16} {(p['provider'] + ' ' + p['version']):<{width}}  {p['description']}")
    print("hands:")
    for h in info["hands"]:
        print(f"  {h['name']:<16} {(h['provider'] + ' ' + h['version']):<{width}}  {h['description']}")
    if not info["hands"]:
        print("  (none)")
    if info["errors"]:
        print("failed to load:")
        for e in info["errors"]:
            print(f"  {e['entry_point']} ({e['provider']}): {e['error']}")
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    from .config import load_config, read_yaml

    data = read_yaml(args.pipeline)
    if isinstance(data, dict) and ("axes" in data or "dataset" in data):  # an ablation file
        from .ablation.runner import make_jobs
        from .ablation.spec import load_ablation

        ab = load_ablation(args.pipeline, _manager(args))
        print(f"{args.pipeline}: valid ablation ({len(ab.variants)} variants: {', '.join(v.name for v in ab.variants)}; "
              f"{len(make_jobs(ab))} jobs)")
        return 0
    config = load_config(args.pipeline, _manager(args))
    choices = ", ".join(f"{s}={c.plugin.name}" for s, c in config.stages.items())
    print(f"{args.pipeline}: valid ({choices}; seed {config.seed})")
    return 0


def cmd_schema(args: argparse.Namespace) -> int:
    from .config import pipeline_json_schema

    text = json.dumps(pipeline_json_schema(_manager(args)), indent=1) + "\n"
    if args.output:
        from .destinations import atomic_write_text

        atomic_write_text(args.output, text)
        print(f"wrote {args.output}")
    else:
        sys.stdout.write(text)
    return 0


def _read_labels(path: str | Path, faces: int, role: str):
    from .output import read_seg

    p = Path(path)
    try:
        labels = read_seg(p)
    except FileNotFoundError:
        raise GBCError(f"{p}: file not found") from None
    except ValueError as exc:
        raise GBCError(f"{p}: not a .seg file (one integer label per line): {exc}") from None
    if labels.shape != (faces,):
        raise GBCError(f"{p}: {role} has {labels.shape[0]} labels, the mesh has {faces} faces")
    return labels


def cmd_evaluate_segmentation(args: argparse.Namespace) -> int:
    from .evaluation import METRICS, MeshGeometry, score_against_humans
    from .meshio import load_object

    obj = load_object(args.mesh, bodies="all")  # labels refer to every face of the file
    labels = _read_labels(args.labels, obj.face_count, "the segmentation")
    files: list[Path] = []
    for ref in args.references:
        p = Path(ref)
        files.extend(sorted(p.glob("*.seg")) if p.is_dir() else [p])
    if not files:
        raise GBCError("evaluate-segmentation: no reference .seg files found")
    refs = [_read_labels(f, obj.face_count, "the reference") for f in files]
    scores = score_against_humans(labels, refs, MeshGeometry.of(obj.mesh))
    if args.json:
        print(json.dumps({"mesh": str(obj.source), "references": len(refs), "scores": scores}, indent=1))
    else:
        print(f"{obj.source}: {len(set(labels.tolist()))} parts, scored against {len(refs)} reference segmentations")
        for m in METRICS:
            v = scores[m]
            print(f"  {m:<5} {'undefined (no cut)' if v is None else f'{v:.4f}'}")
    return 0


def cmd_example(args: argparse.Namespace) -> int:
    import numpy as np

    from .examples import EXAMPLES, make_example
    from gbc_plugins.selectors.catalogue import TEMPLATES, catalogue_table, object_mesh

    if args.catalogue:
        print(catalogue_table())
        return 0
    if args.list or not args.name:
        for t in TEMPLATES.values():
            print(f"  {t.name:<16} {', '.join(p.name for p in t.parts)} (people grasp the {' or '.join(t.grasp)})")
        for e in EXAMPLES.values():
            if e.name not in TEMPLATES:
                print(f"  {e.name:<16} {e.description}")
        return 0
    if not args.output:
        raise GBCError("example: give an output file with -o MESH")
    if args.name in TEMPLATES:  # the catalogue's generator, as the selector is trained on
        mesh = object_mesh(TEMPLATES[args.name], np.random.default_rng(args.seed))[0]
    elif args.name in EXAMPLES:
        mesh = make_example(args.name)
    else:
        names = list(TEMPLATES) + [e for e in EXAMPLES if e not in TEMPLATES]
        raise GBCError(f"unknown example {args.name!r}; choose one of: {', '.join(names)}")
    out = Path(args.output)
    if out.suffix.lower() not in (".ply", ".obj", ".stl", ".off", ".glb"):
        raise GBCError(f"example: cannot write {out.suffix or 'a file without extension'}; use .ply, .obj, .stl, .off or .glb")
    from .destinations import atomic_write

    atomic_write(out, lambda tmp: mesh.export(tmp, file_type=out.suffix.lower()[1:]))
    print(f"wrote {out}: {args.name}, {len(mesh.faces)} faces, {len(mesh.vertices)} vertices")
    return 0


def cmd_ablate(args: argparse.Namespace) -> int:
    from .ablation.report import write_report
    from .ablation.runner import make_jobs, run_ablation
    from .ablation.spec import load_ablation

    if args.workers < 1:
        raise GBCError("ablate: --workers must be at least 1")
    ab = load_ablation(args.ablation, _manager(args))
    total = len(make_jobs(ab))
    print(f"{args.ablation}: {len(ab.variants)} variants × {total // max(len(ab.variants) * len(ab.seeds), 1)} objects × {len(ab.seeds)} seeds = {total} jobs")
    rows = run_ablation(ab, args.outdir, workers=args.workers, executor=args.executor, scheduler=args.scheduler, resume=args.resume)
    summary = write_report(rows, args.outdir)
    failed = sum(1 for r in rows if not r.get("ok"))
    print(summary.read_text())
    print(f"{len(rows)} rows ({failed} failed) -> {Path(args.outdir) / 'results.jsonl'}, results.csv, summary.md, report.html")
    return 0


def cmd_train_selector(args: argparse.Namespace) -> int:
    from .destinations import atomic_write, check_file
    from gbc_plugins.selectors.fragments import FRAGMENT_RATE
    from gbc_plugins.selectors.mlp_model import default_weights_path, train

    out = check_file(Path(args.output) if args.output else default_weights_path())
    if args.members < 1:
        raise GBCError(f"train-selector: --members must be at least 1 (got {args.members})")
    if args.workers < 1:
        raise GBCError(f"train-selector: --workers must be at least 1 (got {args.workers})")
    fragments = FRAGMENT_RATE if args.fragments is None else args.fragments
    if not 0.0 <= fragments <= 1.0:
        raise GBCError(f"train-selector: --fragments must be a probability between 0 and 1 (got {fragments})")
    weights, figures = train(seed=args.seed, variants=args.variants, epochs=args.epochs, realistic=args.realistic, members=args.members,
                             workers=args.workers, fragments=fragments)
    atomic_write(out, weights.save)
    print(f"trained {weights.members} MLP{'s' if weights.members > 1 else ''} on {weights.meta['samples']:,} pairs in {figures['train_seconds']:.1f} s (seed {args.seed})")
    print(f"held-back variants: pair accuracy {figures['pair_accuracy']:.1%} (clean), {figures['pair_accuracy_perturbed']:.1%} (perturbed); "
          f"object accuracy {figures['object_accuracy']:.1%}")
    print(f"-> {out}")
    return 0


def cmd_train_ranker(args: argparse.Namespace) -> int:
    from .destinations import atomic_write, check_file
    from gbc_plugins.selectors.ranker_model import default_weights_path
    from gbc_plugins.selectors.ranker_training import train_ranker

    if args.workers < 1:
        raise GBCError(f"train-ranker: --workers must be at least 1 (got {args.workers})")
    if args.catalogue_variants < 0:
        raise GBCError(f"train-ranker: --catalogue-variants must be 0 or more (got {args.catalogue_variants})")
    out = check_file(Path(args.output) if args.output else default_weights_path())
    start = time.perf_counter()
    weights, meta = train_ranker(args.labels, catalogue_variants=args.catalogue_variants, workers=args.workers)
    atomic_write(out, weights.save)
    print(f"trained on {meta['real_objects']} real objects × {len(meta['pipeline_seeds'])} pipeline seeds and "
          f"{meta['catalogue_objects']} catalogue objects in {time.perf_counter() - start:.0f} s")
    print(f"training objects: best part chosen on {meta['training_right']}/{meta['training_answerable']} that have one "
          "(not a measure of generalisation: benchmarks/selection_cv.py cross-validates)")
    print(f"-> {out}")
    return 0


COMMANDS = {
    "grasp": cmd_grasp,
    "segment": cmd_segment,
    "plugins": cmd_plugins,
    "hand": cmd_hand,
    "render": cmd_render,
    "view": cmd_view,
    "report": cmd_report,
    "validate": cmd_validate,
    "schema": cmd_schema,
    "evaluate-segmentation": cmd_evaluate_segmentation,
    "example": cmd_example,
    "train-selector": cmd_train_selector,
    "train-ranker": cmd_train_ranker,
    "ablate": cmd_ablate,
}


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        code = COMMANDS[args.command](args)
        sys.stdout.flush()  # inside the try: a reader that went away is met here, not at exit
        return code
    except GBCError as exc:
        if args.debug:
            traceback.print_exc()
        sys.stderr.write(f"gbc: error: {exc}\n")
        return exc.exit_code
    except KeyboardInterrupt:
        sys.stderr.write("gbc: interrupted\n")
        return 130
    except BrokenPipeError:  # the reader went away (`gbc plugins | head -1`): stop quietly, as a pipeline expects
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except Exception as exc:  # a bug: say so in one line unless debugging
        if args.debug:
            raise
        sys.stderr.write(f"gbc: internal error: {type(exc).__name__}: {exc} (run with --debug for the traceback)\n")
        return 1


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
