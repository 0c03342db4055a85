"""The ``gbc`` command line: parse the arguments, call the library, print.

Bad arguments or input print one line (``gbc: error: ...``) and exit 2; ``--debug`` shows tracebacks.
Exit codes: 0 success; 1 a run failed or found no force-closure grasp; 2 bad arguments or input.
The core's commands are listed in :data:`CORE_COMMANDS`; plugins add theirs through the
``gbc_subcommands`` hook (``train-selector``, ``train-ranker`` and ``example`` come that way).
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from typing import Sequence

from ..errors import GBCError
from ..manager import PluginManager
from ..registration import CommandContext, Subcommand
from ..version import __version__
from .check_commands import CHECK_COMMANDS
from .common import OneLineErrorParser, add_common_flags, warn
from .export_commands import EXPORT_COMMANDS
from .inspect_commands import INSPECT_COMMANDS
from .run_commands import RUN_COMMANDS
from .view_commands import VIEW_COMMANDS

CORE_COMMANDS: tuple[Subcommand, ...] = (
    RUN_COMMANDS + CHECK_COMMANDS + VIEW_COMMANDS + EXPORT_COMMANDS + INSPECT_COMMANDS
)
"""The core's subcommands, in the order ``gbc --help`` lists them (plugins' commands follow)."""


def commands(manager: PluginManager) -> dict[str, Subcommand]:
    """Every subcommand: the core's, then the plugins' (a plugin's command with a core name is refused)."""
    table = {c.name: c for c in CORE_COMMANDS}
    for name, registered in manager.subcommands().items():
        if name in table:
            warn([f"subcommand {name!r} of {registered.provider} ignored: the name of a core command"])
            continue
        table[name] = registered.spec
    return table


def build_parser(manager: PluginManager | None = None) -> argparse.ArgumentParser:
    """The ``gbc`` argument parser with every subcommand (the plugins' too)."""
    manager = manager or PluginManager()
    parser = OneLineErrorParser(
        prog="gbc", description="Grasping By Components: where should a robot hand grasp this object?"
    )
    parser.add_argument("--version", action="version", version=f"gbc {__version__}")
    add_common_flags(parser, top=True)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineErrorParser)
    sub.required = True
    for command in commands(manager).values():
        p = sub.add_parser(command.name, help=command.help)
        command.add_arguments(p)
        add_common_flags(p, top=False)
        p.set_defaults(run=command.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    try:  # plugins are loaded before parsing: they may add subcommands (pytest pre-parses -p the same way)
        manager = PluginManager(strict="--strict-plugins" in argv)
        manager.hands()  # collect every table now, so name conflicts are reported with the load failures
    except GBCError as exc:
        if debug:
            traceback.print_exc()
        sys.stderr.write(f"gbc: error: {exc}\n")
        return exc.exit_code
    args = build_parser(manager).parse_args(argv)
    warn([f"plugin {e.entry_point} ({e.provider}) not loaded: {e.error}" for e in manager.errors])
    try:
        code = args.run(args, CommandContext(manager, warn))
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
