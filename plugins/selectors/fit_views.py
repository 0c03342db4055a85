"""Second fits of an object's parts: the same parts fitted with other primitives params (a view).

The ranker is trained on every object's default fits and on its fits kept within their points
(FIT_VIEWS). At run time it fits again only the parts whose default fit reaches past their points
(:func:`refit_reaching`), and ranks each part by its mean score over the two fits.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from gbc_framework.config import build_config
from gbc_framework.manager import PluginManager
from gbc_framework.records import ObjectModel, Part, Primitive
from gbc_framework.stages import PrimitiveFitter, RunContext
from gbc_framework.superquadric import to_canonical

FIT_VIEWS: tuple[dict, ...] = ({"overreach_weight": 0.3},)
"""Primitives params of the second fit: fits kept within their points, which differ from the
default's where a sheet of points lets a model grow (docs/primitives.md)."""

REACH_SLACK = 1.1
"""A semi-axis reaching more than this times the part's farthest vertex on either side of it
reaches past the part: the slack the fitter's own overreach cost allows."""


def view_fitter(view: dict[str, Any], pipeline_config: dict[str, Any] | None = None) -> PrimitiveFitter:
    """The primitives stage of ``pipeline_config`` (the default pipeline's when None) with the params
    of ``view`` on top: a second fit of the same parts."""
    pm = PluginManager(autoload=False)
    config = dict(pipeline_config or {})
    stages = dict(config.get("stages", {}))
    primitives = dict(stages.get("primitives", {}))
    primitives["plugin"] = build_config(config, pm).stages["primitives"].plugin.name
    primitives["params"] = {**primitives.get("params", {}), **view}
    stages["primitives"] = primitives
    config["stages"] = stages
    choice = build_config(config, pm).stages["primitives"]
    return choice.plugin.spec.factory(choice.params)


def reaches_past(obj: ObjectModel, part: Part, primitive: Primitive) -> bool:
    """Whether a semi-axis of ``primitive`` reaches past the part's vertices (in the model's own,
    unbent and untapered, frame) by more than REACH_SLACK on either side."""
    if primitive.kind == "unknown":
        return False
    points = obj.mesh.vertices[np.unique(obj.mesh.faces[part.face_ids])]
    canonical = to_canonical(points, primitive.parameters())
    reach = np.concatenate([canonical.max(axis=0), -canonical.min(axis=0)])
    return bool(np.any(np.tile(primitive.sizes, 2) > REACH_SLACK * reach))


def refit_reaching(
    fitter: PrimitiveFitter,
    obj: ObjectModel,
    parts: Sequence[Part],
    primitives: Sequence[Primitive],
    ctx: RunContext,
    draw: int = 0,
) -> tuple[Primitive, ...]:
    """``primitives`` with the fit of every one of ``parts`` that reaches past its vertices made
    again by ``fitter``. Each refit has its own generator (the run's seed, the part's label and, past
    the first, the ``draw``), so a part's second fit does not depend on which others were fitted
    again; a refit that fails keeps the first fit, and its warning goes to ``ctx``."""
    by_label = {p.part_label: p for p in primitives}
    reaching = [part for part in parts if part.label in by_label and reaches_past(obj, part, by_label[part.label])]
    return refit(fitter, obj, reaching, primitives, ctx, (5, draw), "second fit")


def redraw(
    fitter: PrimitiveFitter,
    obj: ObjectModel,
    parts: Sequence[Part],
    primitives: Sequence[Primitive],
    ctx: RunContext,
    draw: int,
) -> tuple[Primitive, ...]:
    """``primitives`` with every one of ``parts`` fitted again by ``fitter`` on another random draw
    of its points (generator: the run's seed, the ``draw``, the part's label): how much a part's
    features hang on the one draw the pipeline made. A redraw by another method than the first fit's
    (a pipeline with other primitives) is not kept."""
    return refit(fitter, obj, parts, primitives, ctx, (6, draw), f"draw {draw}", same_method=True)


def refit(
    fitter: PrimitiveFitter,
    obj: ObjectModel,
    parts: Sequence[Part],
    primitives: Sequence[Primitive],
    ctx: RunContext,
    stream: tuple[int, int],
    what: str,
    same_method: bool = False,
) -> tuple[Primitive, ...]:
    """``primitives`` with each of ``parts`` fitted again by ``fitter``, each with its own generator
    (the run's seed, ``stream``, the part's label; a stream's draw 0 leaves the draw out); a refit
    that fails (or, with ``same_method``, comes from another method) keeps the first fit, and its
    warning goes to ``ctx`` prefixed with ``what``."""
    kind, draw = stream
    by_label = {p.part_label: p for p in primitives}
    again = {}
    for part in parts:
        first = by_label.get(part.label)
        if first is None:
            continue
        key = [ctx.seed, kind, part.label] if draw == 0 else [ctx.seed, kind, part.label, draw]
        own = RunContext(ctx.seed, np.random.default_rng(key), "primitives")
        fitted = list(fitter.fit(obj, [part], own))
        for warning in own.warnings:
            ctx.warn(f"{what}: {warning}")
        usable = len(fitted) == 1 and fitted[0].part_label == part.label and fitted[0].kind != "unknown"
        if usable and (not same_method or fitted[0].method == first.method):
            again[part.label] = fitted[0]
    return tuple(again.get(p.part_label, p) for p in primitives)
