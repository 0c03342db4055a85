"""Errors GBC reports to users: each carries a one-line message naming what is wrong and where."""

from __future__ import annotations


class GBCError(Exception):
    """Base of every error GBC raises on purpose; the CLI prints it as one line (exit code 2)."""

    exit_code = 2


class PathError(GBCError):
    """A file GBC cannot use, with what is wrong with it: ``path: problem``."""

    def __init__(self, path: object, problem: str):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")

    def __reduce__(self):  # pickled as its arguments: it crosses process pools whole
        return type(self), (self.path, self.problem)


class MeshError(PathError):
    """An input mesh that cannot be used (missing, unreadable, empty, NaN, too large)."""


class ConfigError(GBCError):
    """A pipeline file or parameter set that does not validate; `problems` lists `path: message`."""

    def __init__(self, source: str, problems: list[str]):
        self.source = source
        self.problems = list(problems)
        joined = "; ".join(self.problems)
        super().__init__(f"{source}: {joined}")

    def __reduce__(self):
        return type(self), (self.source, self.problems)


class PluginError(GBCError):
    """An unknown, duplicate or broken plugin."""


class StageError(GBCError):
    """A stage that failed while processing one object; names the object, the stage and the plugin."""

    exit_code = 1

    def __init__(self, source: str, stage: str, plugin: str, cause: BaseException):
        self.source = source
        self.stage = stage
        self.plugin = plugin
        self.cause = cause
        detail = str(cause) or type(cause).__name__
        super().__init__(f"{source}: stage {stage} (plugin {plugin!r}) failed: {type(cause).__name__}: {detail}")

    def __reduce__(self):
        return type(self), (self.source, self.stage, self.plugin, self.cause)
