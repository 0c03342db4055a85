"""Datasets of an ablation: a folder or glob of meshes, a labelled-objects file (``labels.json``),
or a segmentation benchmark folder (``off/`` + ``seg/``)."""

from __future__ import annotations

import glob
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..meshio import SUPPORTED_SUFFIXES


@dataclass(frozen=True)
class Item:
    """One object of a dataset: its id, mesh path, and any labels that come with it."""

    id: str
    mesh: str
    labels: dict[str, Any] | None = None  # an entry of labels.json
    segmentations: tuple[str, ...] = ()  # human .seg files
    extra: dict[str, Any] = field(default_factory=dict)


def unique_names(files: list[Path]) -> list[str]:
    """Each file's stem, or its whole name when another file shares the stem (``thing.ply`` and
    ``thing.stl``), or its path when even that repeats (same names in two folders of a glob)."""
    stems: dict[str, int] = {}
    names: dict[str, int] = {}
    for f in files:
        stems[f.stem] = stems.get(f.stem, 0) + 1
        names[f.name] = names.get(f.name, 0) + 1
    return [f.stem if stems[f.stem] == 1 else (f.name if names[f.name] == 1 else str(f)) for f in files]


def load_dataset(kind: str, path: str, limit: int | None = None) -> list[Item]:
    p = Path(path)
    if kind == "meshes":
        if p.is_dir():
            files = sorted(f for f in p.iterdir() if f.suffix.lower() in SUPPORTED_SUFFIXES)
        else:
            files = sorted(Path(f) for f in glob.glob(path) if Path(f).suffix.lower() in SUPPORTED_SUFFIXES)
        items = [Item(name, str(f)) for name, f in zip(unique_names(files), files)]
    elif kind == "labels":
        if not p.is_file():
            raise ConfigError(path, ["dataset: labels file not found"])
        entries = json.loads(p.read_text())
        items = [Item(e["name"], str(p.parent / e["file"]), labels=e) for e in entries if e.get("usable", True)]
    elif kind == "psb":
        if not (p / "off").is_dir():
            raise ConfigError(path, ["dataset: a segmentation benchmark folder needs off/ and seg/"])
        items = []
        for off in sorted((p / "off").glob("*.off"), key=lambda f: (len(f.stem), f.stem)):
            segs = tuple(str(s) for s in sorted((p / "seg" / off.stem).glob("*.seg")))
            items.append(Item(off.stem, str(off), segmentations=segs))
    else:  # pragma: no cover - validated earlier
        raise ConfigError(path, [f"dataset: unknown kind {kind!r}"])
    if not items:
        raise ConfigError(path, [f"dataset: no objects found ({kind})"])
    return items[:limit] if limit else items
