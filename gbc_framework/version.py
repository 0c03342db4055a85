"""The distribution GBC is installed under and its version."""

from __future__ import annotations

import importlib.metadata as _metadata
from typing import Iterable

DISTRIBUTION = "gbc-grasping"
"""The name GBC is installed under (``gbc`` on the public registry is an unrelated package)."""

try:
    __version__ = _metadata.version(DISTRIBUTION)
except _metadata.PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"


def installed_versions(distributions: Iterable[str]) -> dict[str, str]:
    """The installed version of each distribution, leaving out those that are not installed."""
    found = {}
    for name in distributions:
        try:
            found[name] = _metadata.version(name)
        except _metadata.PackageNotFoundError:
            pass
    return found
