"""Hand ``none`` and approach ``none``: stop at the contact grasp (no hand model, no motion plan)."""

from __future__ import annotations

from gbc_framework import NoParams, StagePlugin, hookimpl
from gbc_framework.records import ClosureResult, HandGrasp, ObjectModel, Part
from gbc_framework.stages import RunContext


class NoHand:
    """Places no hand: the result is the contact grasp alone."""

    def __init__(self, params: NoParams):
        self.params = params

    def place(self, obj: ObjectModel, part: Part, closure: ClosureResult, ctx: RunContext) -> HandGrasp | None:
        return None


class NoApproach:
    """Plans no motion."""

    def __init__(self, params: NoParams):
        self.params = params

    def plan(self, obj: ObjectModel, grasp: HandGrasp | None, ctx: RunContext):
        return None


@hookimpl
def gbc_hand_placers():
    yield StagePlugin("none", NoHand, NoParams, "no hand: contacts only")


@hookimpl
def gbc_approach_planners():
    yield StagePlugin("none", NoApproach, NoParams, "no approach motion")
