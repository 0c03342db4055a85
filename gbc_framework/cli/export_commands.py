"""``gbc export``: a result's hand grasps for MoveIt (``moveit_msgs/Grasp`` YAML) or GraspIt! (world XML)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..destinations import atomic_write_text, check_file
from ..documents import read_document
from ..errors import GBCError
from ..export.graspit import graspit_world
from ..export.hand_grasps import hand_grasps
from ..export.moveit import moveit_yaml
from ..registration import CommandContext, Subcommand

FORMATS = ("moveit", "graspit")


def export_arguments(e: argparse.ArgumentParser) -> None:
    e.add_argument("grasp", metavar="GRASP.json", help="a grasp.json of gbc grasp --hand HAND")
    e.add_argument(
        "--format", required=True, choices=FORMATS, help="moveit: moveit_msgs/Grasp YAML; graspit: a world file"
    )
    e.add_argument("-o", "--output", required=True, metavar="FILE", help="file to write")
    e.add_argument("--mesh", metavar="MESH", help="graspit: the object file to name (default: the run's input file)")


def run_export(args: argparse.Namespace, ctx: CommandContext) -> int:
    out = check_file(args.output)
    path = Path(args.grasp)
    doc = read_document(path, "grasp result", json_format=True)
    if not isinstance(doc, dict):
        raise GBCError(f"{path}: not a GBC grasp result")
    grasps = hand_grasps(doc, str(path))
    if args.format == "moveit":
        atomic_write_text(out, moveit_yaml(grasps))
        print(f"wrote {out}: {len(grasps)} moveit_msgs/Grasp (frame 'object' = the input file's coordinates)")
    else:
        mesh = args.mesh or (doc.get("object") or {}).get("source", "")
        atomic_write_text(out, graspit_world(grasps[0], mesh))
        print(f"wrote {out}: GraspIt! world with the best of {len(grasps)} hand grasp(s)")
    return 0


EXPORT_COMMANDS = (
    Subcommand(
        "export", run_export, export_arguments, "write a result's hand grasps for MoveIt (YAML) or GraspIt! (world XML)"
    ),
)
