"""Built-in observer plugin: progress lines on stderr (``gbc -v``), written with the observer hooks."""

from __future__ import annotations

import sys
from typing import Any, TextIO

from .hookspecs import hookimpl


class ProgressPrinter:
    """Prints one line per stage and per object."""

    def __init__(self, stream: TextIO | None = None):
        self.stream = stream or sys.stderr

    def _say(self, text: str) -> None:
        print(text, file=self.stream, flush=True)

    @hookimpl
    def gbc_before_pipeline(self, obj, config: dict[str, Any]) -> None:
        self._say(f"[gbc] {obj.source}: {obj.face_count} faces, {obj.vertex_count} vertices")

    @hookimpl
    def gbc_after_stage(self, stage: str, plugin: str, obj, output: Any, seconds: float) -> None:
        self._say(f"[gbc]   {stage:<10} {plugin:<14} {seconds * 1000:8.1f} ms")

    @hookimpl
    def gbc_on_stage_error(self, stage: str, plugin: str, obj, error: BaseException) -> None:
        self._say(f"[gbc]   {stage:<10} {plugin:<14} failed: {type(error).__name__}: {error}")

    @hookimpl
    def gbc_after_pipeline(self, obj, result) -> None:
        self._say(f"[gbc] {obj.source}: done in {result.timings.get('total', 0.0):.3f} s")
