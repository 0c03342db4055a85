"""Plugin registry: built-ins registered explicitly, third-party plugins from the ``gbc`` entry-point group.

Each entry point is loaded in isolation: a broken package is recorded in :attr:`PluginManager.errors`
(shown by ``gbc plugins`` and in run provenance) and never stops GBC, unless ``strict``. Provider hooks
are collected once into per-stage tables; lookups of unknown names list the choices.
"""

from __future__ import annotations

import importlib
import importlib.metadata as metadata
import os
from dataclasses import dataclass
from types import ModuleType
from typing import Any, Iterable

import pluggy
from pydantic import BaseModel

import gbc_framework.hookspecs as hookspecs

from .errors import PluginError
from .registration import HandModel, StagePlugin, Subcommand
from .stages import PROVIDER_HOOKS, STAGES
from .version import DISTRIBUTION, __version__

ENTRY_POINT_GROUP = "gbc"
AUTOLOAD_ENV = "GBC_DISABLE_PLUGIN_AUTOLOAD"
BUILTIN_PROVIDER = DISTRIBUTION


@dataclass(frozen=True)
class Registered:
    """A registration record (``spec``: a StagePlugin, HandModel or Subcommand) together with the
    package that provides it."""

    spec: Any
    provider: str
    version: str

    @property
    def name(self) -> str:
        return self.spec.name


@dataclass(frozen=True)
class RegisteredPlugin(Registered):
    """A stage plugin and its provider; ``stage`` is the stage it belongs to."""

    stage: str = ""


class RegisteredHand(Registered):
    """A hand model (``spec``: HandModel) and its provider."""


class RegisteredSubcommand(Registered):
    """A ``gbc`` subcommand (``spec``: Subcommand) and its provider."""


@dataclass(frozen=True)
class PluginLoadError:
    """A third-party plugin that could not be loaded or registered, and why."""

    provider: str
    entry_point: str
    error: str

    def as_dict(self) -> dict[str, str]:
        return {"provider": self.provider, "entry_point": self.entry_point, "error": self.error}


def autoload_disabled() -> bool:
    """True when ``GBC_DISABLE_PLUGIN_AUTOLOAD`` is set to a true value."""
    return os.environ.get(AUTOLOAD_ENV, "").strip().lower() not in ("", "0", "false", "no")


def _builtin_modules() -> tuple[ModuleType, ...]:
    from gbc_plugins import BUILTIN_PLUGINS

    return tuple(importlib.import_module(name) for name in BUILTIN_PLUGINS)


class PluginManager:
    """GBC's registry of stage plugins and hand models, built on a pluggy PluginManager."""

    def __init__(self, *, autoload: bool | None = None, strict: bool = False, plugins: Iterable[object] = ()):
        self.strict = strict
        self.pm = pluggy.PluginManager(hookspecs.PROJECT)
        self.pm.add_hookspecs(hookspecs)
        self.errors: list[PluginLoadError] = []
        self._providers: dict[str, tuple[str, str]] = {}
        for module in _builtin_modules():
            self._register(module, module.__name__, BUILTIN_PROVIDER, __version__)
        if autoload is None:
            autoload = not autoload_disabled()
        if autoload:
            self._load_entry_points()
        for i, plugin in enumerate(plugins):
            name = getattr(plugin, "__name__", None) or f"{type(plugin).__name__}-{i}"
            self._register(plugin, name, getattr(plugin, "gbc_provider", name), getattr(plugin, "gbc_version", ""))
        self._stages: dict[str, dict[str, RegisteredPlugin]] | None = None
        self._hands: dict[str, RegisteredHand] | None = None
        self._subcommands: dict[str, RegisteredSubcommand] | None = None
        self._ambiguous: dict[str, dict[str, list[str]]] = {}

    # ---------------------------------------------------------------- loading

    def _register(self, plugin: object, name: str, provider: str, version: str) -> None:
        """Register one plugin; a hook implementation with no matching spec (a typo) is refused."""
        self.pm.register(plugin, name=name)
        try:
            self.pm.check_pending()
        except pluggy.PluginValidationError:
            self.pm.unregister(name=name)
            raise
        self._providers[name] = (provider, version)

    def _fail(self, provider: str, entry_point: str, error: str) -> None:
        failure = PluginLoadError(provider, entry_point, error)
        if self.strict:
            raise PluginError(f"plugin {entry_point} from {provider} failed: {error}")
        if failure not in self.errors:  # a rebuild after register() meets the same conflicts again
            self.errors.append(failure)

    def _load_entry_points(self) -> None:
        for ep in sorted(metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
            dist = getattr(ep, "dist", None)
            provider = dist.metadata["Name"] if dist is not None else "?"
            version = dist.version if dist is not None else ""
            label = f"{ep.name} = {ep.value}"
            try:
                plugin = ep.load()
                self._register(plugin, f"{provider}:{ep.name}", provider, version)
            except (
                Exception,
                SystemExit,
            ) as exc:  # isolation: any failure of a third-party package (even sys.exit) is reported
                self._fail(f"{provider} {version}".strip(), label, f"{type(exc).__name__}: {exc}")

    def register(self, plugin: object, provider: str = "local", version: str = "") -> None:
        """Register a plugin object (module or instance with hookimpls) after construction."""
        name = getattr(plugin, "__name__", None) or f"{provider}-{id(plugin):x}"
        self._register(plugin, name, provider, version)
        self._stages = None
        self._hands = None
        self._subcommands = None

    # ---------------------------------------------------------------- collecting

    def _collect(self, hook_name: str, record_type: type) -> list[tuple[Any, str, str]]:
        """Call one provider hook implementation at a time, so one broken plugin is isolated."""
        out: list[tuple[Any, str, str]] = []
        hook = getattr(self.pm.hook, hook_name)
        for impl in reversed(hook.get_hookimpls()):
            provider, version = self._providers.get(impl.plugin_name, (impl.plugin_name, ""))
            try:
                records = list(impl.function() or ())
                for record in records:
                    _check_record(record, record_type, hook_name)
            except (Exception, SystemExit) as exc:
                if provider == BUILTIN_PROVIDER:
                    raise
                self._fail(
                    f"{provider} {version}".strip(), f"{impl.plugin_name}.{hook_name}", f"{type(exc).__name__}: {exc}"
                )
                continue
            out.extend((record, provider, version) for record in records)
        return out

    def _add(self, table: dict[str, Any], ambiguous: dict[str, list[str]], what: str, entry: Any) -> None:
        """Put ``entry`` in ``table`` under its name. A name taken by a built-in stays the built-in's;
        a name two third-party packages claim belongs to neither (a pipeline naming it fails). Either
        conflict is reported like a load failure, naming both providers."""
        name = entry.name
        who = f"{entry.provider} {entry.version}".strip()
        if name in ambiguous:
            ambiguous[name].append(who)
            self._fail(who, f"{what} {name!r}", f"name also claimed by {', '.join(ambiguous[name][:-1])}: not used")
            return
        other = table.get(name)
        if other is None:
            table[name] = entry
            return
        theirs = f"{other.provider} {other.version}".strip()
        if other.provider == BUILTIN_PROVIDER and entry.provider == BUILTIN_PROVIDER:
            raise PluginError(f"duplicate {what} plugin {name!r} among the built-in plugins")
        if BUILTIN_PROVIDER in (other.provider, entry.provider):
            builtin, intruder = (other, who) if other.provider == BUILTIN_PROVIDER else (entry, theirs)
            table[name] = builtin
            self._fail(
                intruder,
                f"{what} {name!r}",
                f"the name of a built-in {what} plugin of {BUILTIN_PROVIDER}: ignored, the built-in is used",
            )
            return
        del table[name]
        ambiguous[name] = [theirs, who]
        self._fail(
            who, f"{what} {name!r}", f"name also claimed by {theirs}: neither is used; a pipeline naming it is an error"
        )

    def _build(self) -> None:
        stages: dict[str, dict[str, RegisteredPlugin]] = {}
        self._ambiguous: dict[str, dict[str, list[str]]] = {}
        for stage in STAGES:
            table: dict[str, RegisteredPlugin] = {}
            ambiguous = self._ambiguous.setdefault(stage, {})
            for spec, provider, version in self._collect(PROVIDER_HOOKS[stage], StagePlugin):
                self._add(table, ambiguous, stage, RegisteredPlugin(spec, provider, version, stage))
            stages[stage] = dict(sorted(table.items()))
        hands: dict[str, RegisteredHand] = {}
        ambiguous = self._ambiguous.setdefault("hand", {})
        for spec, provider, version in self._collect("gbc_hands", HandModel):
            self._add(hands, ambiguous, "hand", RegisteredHand(spec, provider, version))
        commands: dict[str, RegisteredSubcommand] = {}
        ambiguous = self._ambiguous.setdefault("subcommand", {})
        for spec, provider, version in self._collect("gbc_subcommands", Subcommand):
            self._add(commands, ambiguous, "subcommand", RegisteredSubcommand(spec, provider, version))
        self._stages = stages
        self._hands = dict(sorted(hands.items()))
        self._subcommands = dict(sorted(commands.items()))

    # ---------------------------------------------------------------- lookups

    def stage_plugins(self, stage: str) -> dict[str, RegisteredPlugin]:
        """All plugins of one stage, by name (sorted)."""
        if stage not in STAGES:
            raise PluginError(f"unknown stage {stage!r}; choose one of: {', '.join(STAGES)}")
        if self._stages is None:
            self._build()
        assert self._stages is not None
        return self._stages[stage]

    def get(self, stage: str, name: str) -> RegisteredPlugin:
        """The plugin ``name`` of ``stage``; an unknown name says which names exist."""
        table = self.stage_plugins(stage)
        if name not in table:
            self._refuse_ambiguous(stage, name)
            raise PluginError(f"unknown {stage} {name!r}; choose one of: {', '.join(table) or '(none installed)'}")
        return table[name]

    def _refuse_ambiguous(self, kind: str, name: str) -> None:
        providers = self._ambiguous.get(kind, {}).get(name)
        if providers:
            raise PluginError(
                f"{kind} {name!r} is ambiguous: provided by {' and by '.join(providers)}; uninstall one of them"
            )

    def hands(self) -> dict[str, RegisteredHand]:
        """All hand models, by name (sorted)."""
        if self._hands is None:
            self._build()
        assert self._hands is not None
        return self._hands

    def hand(self, name: str) -> RegisteredHand:
        """The hand model ``name``; an unknown name says which hands exist."""
        hands = self.hands()
        if name not in hands:
            self._refuse_ambiguous("hand", name)
            raise PluginError(f"unknown hand {name!r}; choose one of: {', '.join(hands) or '(none installed)'}")
        return hands[name]

    def subcommands(self) -> dict[str, RegisteredSubcommand]:
        """The ``gbc`` subcommands plugins provide, by name (sorted)."""
        if self._subcommands is None:
            self._build()
        assert self._subcommands is not None
        return self._subcommands

    # ---------------------------------------------------------------- observers

    def notify(self, hook_name: str, **kwargs: Any) -> list[str]:
        """Call every implementation of an observer hook; return warnings for those that raised."""
        problems: list[str] = []
        for impl in reversed(getattr(self.pm.hook, hook_name).get_hookimpls()):
            try:
                impl.function(**{k: kwargs[k] for k in impl.argnames})
            except (Exception, SystemExit) as exc:
                problems.append(f"observer {impl.plugin_name}.{hook_name} raised {type(exc).__name__}: {exc}")
        return problems

    # ---------------------------------------------------------------- listing

    def describe(self) -> dict[str, Any]:
        """Everything installed, as plain data (what ``gbc plugins --json`` prints)."""
        self.stage_plugins(STAGES[0])
        stages = {
            stage: [
                {
                    "name": p.name,
                    "description": p.spec.description,
                    "provider": p.provider,
                    "version": p.version,
                    "params": p.spec.params.model_json_schema(),
                    "missing": list(p.spec.missing()),
                    "install": p.spec.install,
                }
                for p in self.stage_plugins(stage).values()
            ]
            for stage in STAGES
        }
        hands = [
            {
                "name": h.name,
                "description": h.spec.description,
                "fingers": h.spec.fingers,
                "provider": h.provider,
                "version": h.version,
            }
            for h in self.hands().values()
        ]
        return {"stages": stages, "hands": hands, "errors": [e.as_dict() for e in self.errors]}


def _check_record(record: Any, record_type: type, hook_name: str) -> None:
    if not isinstance(record, record_type):
        raise TypeError(f"{hook_name} yielded {type(record).__name__}, expected {record_type.__name__}")
    if not isinstance(record.name, str) or not record.name.strip():
        raise TypeError(f"{hook_name} yielded a {record_type.__name__} without a name")
    if not callable(getattr(record, "factory", None) or getattr(record, "load", None) or getattr(record, "run", None)):
        raise TypeError(f"{hook_name}: {record.name!r} has no callable factory")
    if record_type is Subcommand and not callable(record.add_arguments):
        raise TypeError(f"{hook_name}: {record.name!r} add_arguments is not callable")
    if record_type is StagePlugin and not (isinstance(record.params, type) and issubclass(record.params, BaseModel)):
        raise TypeError(f"{hook_name}: {record.name!r} params must be a pydantic model class")
