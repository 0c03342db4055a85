"""``gbc plugins``, ``hand``, ``validate``, ``schema`` and ``evaluate-segmentation``: commands that
check and describe what is installed, or score a segmentation."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..ablation.runner import make_jobs
from ..ablation.spec import is_ablation_data, load_ablation
from ..config import pipeline_json_schema, read_yaml
from ..destinations import atomic_write_text
from ..errors import GBCError
from ..evaluation import METRICS, MeshGeometry, score_against_humans
from ..hands.loading import resolve_hand
from ..hands.summary import hand_summary, summary_lines
from ..meshio import load_object
from ..output import read_seg_checked
from ..overrides import load_config
from ..registration import CommandContext, Subcommand


def json_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="machine-readable output")


def run_plugins(args: argparse.Namespace, ctx: CommandContext) -> int:
    info = ctx.manager.describe()
    if args.json:
        print(json.dumps(info, indent=1))
        return 0
    rows = [p for plugins in info["stages"].values() for p in plugins] + info["hands"]
    width = max((len(f"{r['provider']} {r['version']}") for r in rows), default=10)
    for stage, plugins in info["stages"].items():
        print(f"{stage}:")
        for p in plugins:
            print(f"  {p['name']:<16} {(p['provider'] + ' ' + p['version']):<{width}}  {p['description']}")
            if p["missing"]:
                hint = f": {p['install']}" if p["install"] else ""
                print(f"  {'':<16} {'':<{width}}  not usable here: needs {', '.join(p['missing'])}{hint}")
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


def hand_arguments(h: argparse.ArgumentParser) -> None:
    h.add_argument("hand", metavar="HAND", help="a name from `gbc plugins` or a hand description YAML")
    json_flag(h)


def run_hand(args: argparse.Namespace, ctx: CommandContext) -> int:
    info = hand_summary(resolve_hand(args.hand, ctx.manager))
    print(json.dumps(info, indent=1) if args.json else "\n".join(summary_lines(info)))
    return 0


def validate_arguments(v: argparse.ArgumentParser) -> None:
    v.add_argument("pipeline", metavar="PIPELINE.yaml")


def run_validate(args: argparse.Namespace, ctx: CommandContext) -> int:
    if is_ablation_data(read_yaml(args.pipeline)):
        ab = load_ablation(args.pipeline, ctx.manager)
        print(
            f"{args.pipeline}: valid ablation ({len(ab.variants)} variants: {', '.join(v.name for v in ab.variants)}; "
            f"{len(make_jobs(ab))} jobs)"
        )
        return 0
    config = load_config(args.pipeline, ctx.manager)
    choices = ", ".join(f"{s}={c.plugin.name}" for s, c in config.stages.items())
    print(f"{args.pipeline}: valid ({choices}; seed {config.seed})")
    return 0


def schema_arguments(sc: argparse.ArgumentParser) -> None:
    sc.add_argument("-o", "--output", metavar="FILE", help="write to FILE instead of stdout")


def run_schema(args: argparse.Namespace, ctx: CommandContext) -> int:
    text = json.dumps(pipeline_json_schema(ctx.manager), indent=1) + "\n"
    if args.output:
        atomic_write_text(args.output, text)
        print(f"wrote {args.output}")
    else:
        sys.stdout.write(text)
    return 0


def evaluate_arguments(ev: argparse.ArgumentParser) -> None:
    ev.add_argument("mesh", metavar="MESH", help="the mesh the labels refer to")
    ev.add_argument("labels", metavar="LABELS.seg", help="one label per input face")
    ev.add_argument("references", nargs="+", metavar="REFERENCE", help="reference .seg files, or folders of them")
    json_flag(ev)


def run_evaluate(args: argparse.Namespace, ctx: CommandContext) -> int:
    obj = load_object(args.mesh, bodies="all", units="m")  # labels refer to every face; the unit does not matter
    labels = read_seg_checked(args.labels, obj.face_count, "the segmentation")
    files: list[Path] = []
    for ref in args.references:
        p = Path(ref)
        files.extend(sorted(p.glob("*.seg")) if p.is_dir() else [p])
    if not files:
        raise GBCError("evaluate-segmentation: no reference .seg files found")
    refs = [read_seg_checked(f, obj.face_count, "the reference") for f in files]
    scores = score_against_humans(labels, refs, MeshGeometry.of(obj.mesh))
    if args.json:
        print(json.dumps({"mesh": str(obj.source), "references": len(refs), "scores": scores}, indent=1))
        return 0
    print(f"{obj.source}: {len(set(labels.tolist()))} parts, scored against {len(refs)} reference segmentations")
    for m in METRICS:
        v = scores[m]
        print(f"  {m:<5} {'undefined (no cut)' if v is None else f'{v:.4f}'}")
    return 0


INSPECT_COMMANDS = (
    Subcommand("plugins", run_plugins, json_flag, "list every stage's plugins and any plugin that failed to load"),
    Subcommand(
        "hand", run_hand, hand_arguments, "check a hand (registered name or description YAML) and print its kinematics"
    ),
    Subcommand(
        "validate",
        run_validate,
        validate_arguments,
        "check a pipeline (or ablation) file against the installed plugins",
    ),
    Subcommand("schema", run_schema, schema_arguments, "print the JSON schema of pipeline files"),
    Subcommand(
        "evaluate-segmentation",
        run_evaluate,
        evaluate_arguments,
        "score a segmentation against reference (human) segmentations",
    ),
)
