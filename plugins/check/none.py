"""Grasp checker ``none``: no physics check (the default)."""

from __future__ import annotations

from gbc_framework import NoParams, StagePlugin, hookimpl
from gbc_framework.records import GraspCheck, GraspPlan, ObjectModel
from gbc_framework.stages import RunContext


class NoCheck:
    """Checks nothing: the grasp stands on its force-closure test and collision checks."""

    def __init__(self, params: NoParams):
        self.params = params

    def check(self, obj: ObjectModel, plan: GraspPlan, mu: float, ctx: RunContext) -> GraspCheck | None:
        return None


@hookimpl
def gbc_grasp_checkers():
    yield StagePlugin("none", NoCheck, NoParams, "no physics check")
