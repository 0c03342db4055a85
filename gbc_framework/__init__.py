"""GBC — Grasping By Components: where should a robot hand grasp an object it has never seen?

The core defines the records passed between stages, the stage interfaces, the pluggy hooks and the
pipeline; the stages themselves are plugins (built-ins live in ``gbc_plugins``).
"""

from __future__ import annotations

from .api import GraspResult, grasp, load_pipeline
from .hookspecs import hookimpl
from .recheck import RecheckResult, recheck_file
from .registration import CommandContext, HandModel, NoParams, PluginParams, StagePlugin, Subcommand
from .version import DISTRIBUTION, __version__

__all__ = [
    "GraspResult",
    "grasp",
    "load_pipeline",
    "RecheckResult",
    "recheck_file",
    "DISTRIBUTION",
    "__version__",
    "hookimpl",
    "CommandContext",
    "HandModel",
    "NoParams",
    "PluginParams",
    "StagePlugin",
    "Subcommand",
]
