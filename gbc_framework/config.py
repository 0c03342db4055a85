"""YAML pipeline files -> validated :class:`PipelineConfig`, in two passes, plus their JSON schema.

Pass 1 checks the outer shape (``version``, ``seed``, ``stages: {<stage>: {plugin, params}}``);
pass 2 resolves each plugin in the registry and validates its params with the plugin's own model.
Every problem is reported with the key's full path (``stages.closure.params.mu: ...``). Files are
read with ``yaml.safe_load``: a config can never execute code.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Literal, Mapping, Optional, Union

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model

from .errors import ConfigError, PluginError
from .manager import PluginManager, RegisteredPlugin
from .registration import PluginParams
from .stages import STAGES

SCHEMA_VERSION = 1
NO_PLUGIN = "none"
"""The name of a stage's do-nothing plugin (no hand, no approach)."""
FALLBACK_PARTS = 3
FALLBACK_HELP = (
    "parts tried, in the selector's ranking, until one gets a force-closure grasp (and hand grasp, "
    "approach and a grasp that holds in the check, when those stages run); 1: the first part only"
)


class StageEntry(BaseModel):
    """One stage of a pipeline file: which plugin, with which params."""

    model_config = ConfigDict(extra="forbid")
    plugin: str = Field(min_length=1)
    params: dict[str, Any] = Field(default_factory=dict)


StagesEntry = create_model(
    "StagesEntry",
    __config__=ConfigDict(extra="forbid"),
    __doc__="The ``stages`` mapping; a stage left out takes the default pipeline's choice.",
    **{stage: (Optional[StageEntry], None) for stage in STAGES},  # type: ignore[call-overload]
)


class PipelineFile(BaseModel):
    """The outer shape of a pipeline file."""

    model_config = ConfigDict(extra="forbid")
    version: Literal[1] = 1
    seed: int = Field(default=0, ge=0)
    fallback_parts: int = Field(default=FALLBACK_PARTS, ge=1, le=20, description=FALLBACK_HELP)
    stages: StagesEntry = Field(default_factory=StagesEntry)


@dataclass(frozen=True)
class StageChoice:
    """A resolved stage: the registered plugin and its validated params."""

    stage: str
    plugin: RegisteredPlugin
    params: PluginParams


@dataclass(frozen=True)
class PipelineConfig:
    """A validated pipeline: seed and one resolved plugin per stage."""

    source: str
    version: int
    seed: int
    stages: Mapping[str, StageChoice]
    fallback_parts: int = FALLBACK_PARTS

    def as_dict(self) -> dict[str, Any]:
        """The complete pipeline (defaults filled in) as plain data; re-loading it gives the same config."""
        return {
            "version": self.version,
            "seed": self.seed,
            "fallback_parts": self.fallback_parts,
            "stages": {
                s: {"plugin": c.plugin.name, "params": c.params.model_dump(mode="json")} for s, c in self.stages.items()
            },
        }


def default_pipeline_text() -> str:
    """The default pipeline shipped with the package (YAML text)."""
    return resources.files("gbc_framework").joinpath("data/default_pipeline.yaml").read_text(encoding="utf-8")


def format_errors(exc: ValidationError, prefix: tuple[Any, ...] = ()) -> list[str]:
    out = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in prefix + tuple(err["loc"]))
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            msg = "unknown key"
        out.append(f"{loc or '(top level)'}: {msg}")
    return out


def default_pipeline_data() -> dict[str, Any]:
    """The default pipeline as plain data."""
    return parse_yaml(default_pipeline_text(), "default pipeline")


def read_yaml(path: str | Path) -> Any:
    """Read a YAML file safely; syntax errors are reported with their line number."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(str(p), ["file not found"]) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(str(p), [f"cannot read: {exc}"]) from None
    return parse_yaml(text, str(p))


def parse_yaml(text: str, source: str) -> Any:
    try:
        return yaml.safe_load(text)
    except RecursionError:
        raise ConfigError(source, ["invalid YAML: nested too deeply"]) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(source, [f"{where}invalid YAML: {problem}"]) from None


def _outer(data: Any, source: str) -> PipelineFile:
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(
            source, [f"(top level): expected a mapping with keys version, seed, stages; got {type(data).__name__}"]
        )
    try:
        return PipelineFile.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(source, format_errors(exc)) from None
    except RecursionError:
        raise ConfigError(source, ["(top level): nested too deeply"]) from None


def _resolve(stage: str, entry: StageEntry, manager: PluginManager) -> tuple[StageChoice | None, list[str]]:
    """One stage's plugin and validated params, or the problems (each with the key's path)."""
    try:
        plugin = manager.get(stage, entry.plugin)
    except PluginError as exc:
        return None, [f"stages.{stage}.plugin: {exc}"]
    try:
        choice = StageChoice(stage, plugin, plugin.spec.params.model_validate(dict(entry.params)))
    except ValidationError as exc:
        return None, format_errors(exc, ("stages", stage, "params"))
    missing = plugin.spec.missing()
    if missing:
        hint = f": {plugin.spec.install}" if plugin.spec.install else ""
        return None, [f"stages.{stage}.plugin: {entry.plugin!r} needs {', '.join(missing)}, not installed{hint}"]
    problems = []
    if plugin.spec.check is not None:
        problems = [f"stages.{stage}.params.{p}" for p in plugin.spec.check(choice.params, manager)]
    return (None if problems else choice), problems


def stage_choice(stage: str, data: Any, manager: PluginManager, source: str) -> StageChoice:
    """One stage's entry (``{"plugin", "params"}``) resolved alone, for a tool that runs only that stage."""
    try:
        entry = StageEntry.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(source, format_errors(exc, ("stages", stage))) from None
    choice, problems = _resolve(stage, entry, manager)
    if problems or choice is None:
        raise ConfigError(source, problems)
    return choice


def build_config(data: Any, manager: PluginManager, source: str = "<pipeline>") -> PipelineConfig:
    """Validate pipeline data (parsed YAML) against the registry; fill omitted stages from the default.
    Command-line overrides are applied to the data first (:func:`.overrides.apply_overrides`)."""
    user = _outer(data, source)
    default = _outer(parse_yaml(default_pipeline_text(), "default pipeline"), "default pipeline")
    problems: list[str] = []
    stages: dict[str, StageChoice] = {}
    for stage in STAGES:
        entry: StageEntry | None = getattr(user.stages, stage) or getattr(default.stages, stage)
        assert entry is not None, f"default pipeline lacks stage {stage}"
        choice, found = _resolve(stage, entry, manager)
        problems.extend(found)
        if choice is not None:
            stages[stage] = choice
    for stage, choice in stages.items():
        for needed in choice.plugin.spec.needs:
            if needed in stages and stages[needed].plugin.name == NO_PLUGIN:
                problems.append(
                    f"stages.{stage}: plugin {choice.plugin.name!r} needs a {needed} stage, but stages.{needed} is "
                    f"{NO_PLUGIN!r}"
                )
    if problems:
        raise ConfigError(source, problems)
    return PipelineConfig(source, user.version, user.seed, stages, user.fallback_parts)


def pipeline_json_schema(manager: PluginManager) -> dict[str, Any]:
    """JSON schema of a pipeline file for the installed plugins (each plugin's params included)."""
    stage_fields: dict[str, Any] = {}
    for stage in STAGES:
        variants = []
        for plugin in manager.stage_plugins(stage).values():
            model = create_model(
                f"{stage.capitalize()}_{plugin.name.replace('-', '_')}",
                __config__=ConfigDict(extra="forbid"),
                plugin=(Literal[plugin.name], ...),  # type: ignore[valid-type]
                params=(plugin.spec.params, Field(default_factory=plugin.spec.params)),
            )
            variants.append(model)
        if not variants:
            continue
        union = variants[0] if len(variants) == 1 else Union[tuple(variants)]  # type: ignore[valid-type]
        stage_fields[stage] = (Optional[union], None)  # type: ignore[valid-type]
    stages_model = create_model("Stages", __config__=ConfigDict(extra="forbid"), **stage_fields)
    root = create_model(
        "GBCPipeline",
        __config__=ConfigDict(extra="forbid"),
        version=(Literal[1], 1),
        seed=(int, Field(default=0, ge=0)),
        fallback_parts=(int, Field(default=FALLBACK_PARTS, ge=1, le=20, description=FALLBACK_HELP)),
        stages=(stages_model, Field(default_factory=stages_model)),
    )
    schema = root.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "GBC pipeline file"
    return schema
