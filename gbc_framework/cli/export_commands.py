"""``gbc export``: a result's hand grasps for MoveIt (``moveit_msgs/Grasp`` YAML) or GraspIt! (world XML)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..destinations import atomic_write, atomic_write_text, check_file
from ..documents import read_document
from ..errors import GBCError
from ..export.graspit import graspit_world
from ..export.hand_grasps import hand_grasps
from ..export.moveit import moveit_yaml
from ..meshio import load_object
from ..registration import CommandContext, Subcommand
from ..units import UNIT_SCALES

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
        mesh = args.mesh or graspable_file(doc, out)
        atomic_write_text(out, graspit_world(grasps[0], mesh))
        print(f"wrote {out}: GraspIt! world with the best of {len(grasps)} hand grasp(s), object {mesh}")
    return 0


def graspable_file(doc: dict, out: Path) -> str:
    """The object file a GraspIt! world names: the run's input mesh; for a point cloud, its surface
    reconstructed again and written next to the world file (``NAME.object.ply``, millimetres)."""
    obj = doc.get("object") or {}
    source = str(obj.get("source", ""))
    if (obj.get("input") or {}).get("kind") != "points":
        return source
    given = obj.get("units")
    surface = load_object(source, units=given if given in UNIT_SCALES else None).mesh.copy()
    surface.apply_scale(1000.0)  # GraspIt! reads geometry in millimetres
    target = out.with_name(out.stem + ".object.ply")
    atomic_write(target, lambda path: surface.export(path, file_type="ply"))
    return str(target)


EXPORT_COMMANDS = (
    Subcommand(
        "export", run_export, export_arguments, "write a result's hand grasps for MoveIt (YAML) or GraspIt! (world XML)"
    ),
)
