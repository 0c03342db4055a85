"""Ablation files: a base pipeline, axes whose values are complete stage variants, a dataset, seeds.

```yaml
version: 1
pipeline: {stages: {closure: {plugin: prop1}}}   # or a path to a pipeline file
axes:
  segmenter:                      # axis name
    stage: segmenter
    variants:
      curvature: {plugin: curvature}
      spectral: {plugin: spectral, params: {max_parts: 5}}
dataset: {kind: labels, path: ../shared/data/objects/labels.json}
seeds: [0]
timeout: 120                      # seconds per job
```

Variants are the product of the axes (each value a whole ``{plugin, params}`` stage, so no invalid
mixture of parameters can arise); every variant is validated before any job runs.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ..config import StageEntry, build_config, format_errors, read_yaml
from ..errors import ConfigError
from ..manager import PluginManager
from ..stages import STAGES


class AxisEntry(BaseModel):
    model_config = ConfigDict(extra="forbid")
    stage: Literal[STAGES]  # type: ignore[valid-type]
    variants: dict[str, StageEntry] = Field(min_length=1)


class DatasetEntry(BaseModel):
    model_config = ConfigDict(extra="forbid")
    kind: Literal["meshes", "labels", "psb"]
    path: str
    limit: Optional[int] = Field(None, ge=1)


class AblationFile(BaseModel):
    model_config = ConfigDict(extra="forbid")
    version: Literal[1] = 1
    pipeline: Union[str, dict[str, Any]] = Field(default_factory=dict)
    axes: dict[str, AxisEntry] = Field(default_factory=dict)
    dataset: DatasetEntry
    seeds: list[int] = Field(default_factory=lambda: [0], min_length=1)
    timeout: float = Field(300.0, gt=0)


@dataclass(frozen=True)
class Variant:
    """One point of the axes' product: a name and the complete validated pipeline (as data)."""

    name: str
    choices: dict[str, str]
    pipeline: dict[str, Any]


@dataclass(frozen=True)
class Ablation:
    source: str
    variants: tuple[Variant, ...]
    dataset: DatasetEntry
    seeds: tuple[int, ...]
    timeout: float
    raw: dict[str, Any]


def is_ablation_data(data: Any) -> bool:
    """Whether parsed YAML is an ablation file (it has ``axes`` or ``dataset``) rather than a pipeline."""
    return isinstance(data, dict) and ("axes" in data or "dataset" in data)


def load_ablation(path: str | Path, manager: PluginManager) -> Ablation:
    """Read and validate an ablation file and every variant it makes."""
    p = Path(path)
    data = read_yaml(p)
    if not isinstance(data, dict):
        raise ConfigError(str(p), ["(top level): expected a mapping"])
    try:
        spec = AblationFile.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(str(p), format_errors(exc)) from None
    base = spec.pipeline
    if isinstance(base, str):
        base_path = (p.parent / base) if not Path(base).is_absolute() else Path(base)
        base = read_yaml(base_path) or {}
    base = dict(base)
    names = list(spec.axes)
    problems: list[str] = []
    variants = []
    for combo in itertools.product(*[list(spec.axes[a].variants.items()) for a in names]):
        stages = dict(base.get("stages") or {})
        choices = {}
        for axis, (vname, entry) in zip(names, combo):
            stages[spec.axes[axis].stage] = entry.model_dump()
            choices[axis] = vname
        pipeline = dict(base, stages=stages)
        label = "+".join(choices.values()) or "base"
        try:
            config = build_config(pipeline, manager, f"{p} variant {label}")
        except ConfigError as exc:
            problems.extend(f"variant {label}: {q}" for q in exc.problems)
            continue
        variants.append(Variant(label, choices, config.as_dict()))
    if problems:
        raise ConfigError(str(p), problems)
    dataset = spec.dataset
    if not Path(dataset.path).is_absolute():
        dataset = dataset.model_copy(update={"path": str((p.parent / dataset.path))})
    return Ablation(str(p), tuple(variants), dataset, tuple(spec.seeds), spec.timeout, data)
