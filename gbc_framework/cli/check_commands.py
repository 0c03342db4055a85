"""``gbc check``: re-run the physics check on the hand grasps of a recorded grasp.json."""

from __future__ import annotations

import argparse
import json

from ..destinations import atomic_write_text, check_file
from ..recheck import recheck_file
from ..registration import CommandContext, Subcommand


def check_arguments(c: argparse.ArgumentParser) -> None:
    c.add_argument("grasp", metavar="GRASP.json", help="a grasp.json of gbc grasp --hand HAND (it may be edited)")
    c.add_argument("--mesh", metavar="MESH", help="the object file (default: the run's input file)")
    c.add_argument(
        "-p",
        "--pipeline",
        metavar="PIPELINE.yaml",
        help="take the check stage (plugin and params) from this file (default: the run's, else mujoco)",
    )
    c.add_argument("-o", "--output", metavar="OUT.json", help="write the grasp.json with the new verdicts here")


def run_check(args: argparse.Namespace, ctx: CommandContext) -> int:
    out = check_file(args.output) if args.output else None
    result = recheck_file(args.grasp, mesh=args.mesh, pipeline=args.pipeline, manager=ctx.manager)
    for rank, check in enumerate(result.checks, 1):
        if check is None:
            print(f"grasp {rank}: not checked ({result.checker})")
        elif check.success:
            forces = ", ".join(f"{k} {v:.1f} N" for k, v in sorted(check.finger_forces.items()))
            print(f"grasp {rank}: holds (slip {100 * check.slip:.1f} cm; {forces})")
        else:
            print(f"grasp {rank}: fails ({check.reason})")
    if out is not None:
        atomic_write_text(out, json.dumps(result.document, indent=1) + "\n")
        print(f"wrote {out}")
    first = result.checks[0]
    return 0 if first is not None and first.success else 1


CHECK_COMMANDS = (
    Subcommand(
        "check",
        run_check,
        check_arguments,
        "re-run the physics check (MuJoCo lift and shake) on a grasp.json's hand grasps",
    ),
)
