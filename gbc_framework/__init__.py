"""GBC — Grasping By Components: where should a robot hand grasp an object it has never seen?

The core defines the records passed between stages, the stage interfaces, the pluggy hooks and the
pipeline; the stages themselves are plugins (built-ins live in ``gbc_plugins``).
"""

from __future__ import annotations

import importlib.metadata as _metadata

DISTRIBUTION = "gbc-grasping"
"""The name GBC is installed under (``gbc`` on the public registry is an unrelated package)."""

try:
    __version__ = _metadata.version(DISTRIBUTION)
except _metadata.PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

from .hookspecs import hookimpl  # noqa: E402
from .registration import CommandContext, HandModel, NoParams, PluginParams, StagePlugin, Subcommand  # noqa: E402

__all__ = [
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
