"""The distribution GBC is installed under and its version."""

from __future__ import annotations

import importlib.metadata as _metadata

DISTRIBUTION = "gbc-grasping"
"""The name GBC is installed under (``gbc`` on the public registry is an unrelated package)."""

try:
    __version__ = _metadata.version(DISTRIBUTION)
except _metadata.PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"
