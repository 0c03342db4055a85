"""Real objects with grasp labels (``labels.json`` files) as the selector meets them: each object
segmented and fitted by the pipeline's own stages, and each segment's target, the votes of the one
labelled part it covers (Table I's rule: a segment covering two labelled parts, or none, is never
right)."""

from __future__ import annotations

import json
import re
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from gbc_framework.ablation.jobs import chosen_parts
from gbc_framework.config import build_config
from gbc_framework.errors import GBCError
from gbc_framework.manager import PluginManager
from gbc_framework.meshio import load_object, object_from_mesh
from gbc_framework.parts import parts_from_segmentation
from gbc_framework.pipeline import Pipeline
from gbc_framework.records import ObjectModel, Part, Primitive
from gbc_framework.stages import RunContext

from .catalogue import CATALOGUE, Template
from .catalogue_objects import place_parts, placed_mesh
from .fit_views import view_fitter
from .realistic import default_stages, face_parts


@dataclass(frozen=True)
class LabelledObject:
    """One entry of a ``labels.json``, with the mesh file it names."""

    name: str
    path: Path
    entry: dict
    source: str
    """The data set it comes from (the name's prefix: ycb, cdb, psb, graspit, trimesh, ag, bidex)."""
    family: str
    """Its kind of object, shared by near-copies (all mugs, cups and tankards are ``mug``)."""


FAMILIES = (
    ("mug", r"mug|cup|tankard|kettle|pitcher"),  # a body with a side handle
    ("bottle", r"bottle"),
    ("glass", r"glass"),
    ("bucket", r"bucket|pail"),
    ("knife", r"knife"),
    ("scissors", r"scissors"),
    ("utensil", r"fork|spatula|toothbrush|spoon"),
    ("tool", r"screwdriver|hammer|plier|wrench|drill"),
    ("pan", r"pan\b|frying"),
    ("container", r"\bcan\b|bowl"),
)
"""Families of categories for grouped cross-validation: objects of one family never score each other."""


def family_of(category: str) -> str:
    """The family of a labels.json ``category`` (FAMILIES, else the category itself)."""
    low = category.lower()
    # a "stacking cup (no handle)" is a container, not a mug
    if "no handle" in low:
        return "container"
    for name, pattern in FAMILIES:
        if re.search(pattern, low):
            return name
    return low


def read_labels(paths: Sequence[str | Path]) -> list[LabelledObject]:
    """Every usable entry of these ``labels.json`` files; errors name the file."""
    out = []
    for path in map(Path, paths):
        try:
            entries = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise GBCError(f"{path}: cannot read labels: {exc}") from None
        if not isinstance(entries, list):
            raise GBCError(f"{path}: labels must be a list of objects")
        for e in entries:
            if not e.get("usable", True):
                continue
            try:
                name, file, category = e["name"], e["file"], e["category"]
            except (KeyError, TypeError) as exc:
                raise GBCError(f"{path}: entry without {exc}") from None
            out.append(LabelledObject(name, path.parent / file, e, name.split("_")[0], family_of(category)))
    return out


@dataclass(frozen=True, eq=False)
class SegmentedObject:
    """A labelled object after segmentation and fitting, with each part's target."""

    item: LabelledObject
    seed: int
    obj: ObjectModel
    face_labels: np.ndarray
    parts: tuple[Part, ...]
    primitives: tuple[Primitive, ...]
    votes: np.ndarray
    """Per part: the votes of the one labelled part it covers, 0 when it covers none or several."""
    covers: tuple[tuple[str, ...], ...]
    views: tuple[tuple[Primitive, ...], ...] = ()
    """The same parts' primitives fitted again with each view's params (:func:`view_fitter`)."""

    @property
    def answerable(self) -> bool:
        """Some part would score (AO: the agreed part; CO: a part with votes)."""
        return bool(self.votes.max() > 0)


def part_votes(
    entry: dict, face_labels: np.ndarray, parts: Sequence[Part]
) -> tuple[np.ndarray, tuple[tuple[str, ...], ...]]:
    """Votes each part earns when chosen, and the labelled parts it covers."""
    votes = {p["part"]: p["votes"] for p in entry["parts"]}
    covers = tuple(tuple(chosen_parts(entry, face_labels, p.label)) for p in parts)
    return np.array([float(votes[c[0]]) if len(c) == 1 else 0.0 for c in covers]), covers


def segment_labelled(
    item: LabelledObject,
    seed: int,
    pipeline_config: dict[str, Any] | None = None,
    views: Sequence[dict[str, Any]] = (),
) -> SegmentedObject:
    """Load, segment and fit one object as ``gbc grasp --seed SEED`` would (the pipeline's stages),
    and fit its parts again for each of ``views`` (primitives params). The selector is never run
    here: a weightless one stands in, so that a ranker whose weights are being retrained for new
    features (which it would refuse to load) does not stop its own training."""

    pm = PluginManager(autoload=False)
    config = {**(pipeline_config or {}), "seed": seed}
    config["stages"] = {**config.get("stages", {}), "selector": {"plugin": "largest"}}
    pipeline = Pipeline(build_config(config, pm), pm)
    obj = load_object(item.path, bodies="all")  # labels count every face of the file
    seg = pipeline.segment(obj)
    parts = parts_from_segmentation(obj, seg)
    prims = tuple(pipeline.plugins["primitives"].fit(obj, parts, pipeline.context("primitives")))
    refits = tuple(tuple(view_fitter(view, config).fit(obj, parts, pipeline.context("primitives"))) for view in views)
    votes, covers = part_votes(item.entry, seg.face_labels, parts)
    return SegmentedObject(item, seed, obj, np.asarray(seg.face_labels), parts, prims, votes, covers, refits)


def _segment_job(job: tuple) -> SegmentedObject:
    return segment_labelled(*job)


def segment_all(
    items: Sequence[LabelledObject],
    seeds: Sequence[int],
    workers: int = 1,
    pipeline_config: dict[str, Any] | None = None,
    views: Sequence[dict[str, Any]] = (),
) -> list[SegmentedObject]:
    """:func:`segment_labelled` for every object and pipeline seed (objects first, seeds inside),
    on ``workers`` processes; the result does not depend on their number."""
    jobs = [(item, seed, pipeline_config, tuple(views)) for item in items for seed in seeds]
    return _map(_segment_job, jobs, workers)


def segment_catalogue(
    template_index: int,
    variant: int,
    seed: int = 0,
    templates: Sequence[Template] = CATALOGUE,
    views: Sequence[dict[str, Any]] = (),
) -> SegmentedObject:
    """A catalogue object (:mod:`.catalogue`, or ``templates``) meshed, segmented and fitted as the
    training does (:func:`.realistic.default_stages`); a part earns 7 votes when it lies mostly on
    one of the template's grasp parts."""

    template = templates[template_index]
    rng = np.random.default_rng([seed, template_index, variant])
    placed = place_parts(template, rng)
    obj = object_from_mesh(placed_mesh(placed, 40, 64), source=f"catalogue/{template.name}-{variant}", bodies="all")
    segmenter, fitter = default_stages()
    seg = segmenter.segment(
        obj, RunContext(seed, np.random.default_rng([seed, template_index, variant, 0]), "segmenter")
    )
    parts = parts_from_segmentation(obj, seg)

    def context() -> RunContext:
        return RunContext(seed, np.random.default_rng([seed, template_index, variant, 1]), "primitives")

    prims = tuple(fitter.fit(obj, parts, context()))
    refits = tuple(tuple(view_fitter(view).fit(obj, parts, context())) for view in views)
    owner = face_parts(obj.mesh, placed)
    votes, covers = [], []
    for p in parts:
        counts = np.bincount(owner[p.face_ids], weights=obj.mesh.area_faces[p.face_ids], minlength=len(placed))
        name = placed[int(np.argmax(counts))].part.name
        votes.append(7.0 if name in template.grasp else 0.0)
        covers.append((name,))
    item = LabelledObject(
        f"catalogue_{template.name}_{variant}",
        Path(obj.source),
        {"class": "AO", "parts": []},
        "catalogue",
        template.name,
    )
    return SegmentedObject(
        item, seed, obj, np.asarray(seg.face_labels), parts, prims, np.array(votes), tuple(covers), refits
    )


def _catalogue_job(job: tuple) -> SegmentedObject:
    return segment_catalogue(*job)


def segment_catalogue_all(
    workers: int = 1,
    variants: int = 3,
    seed: int = 0,
    templates: Sequence[Template] = CATALOGUE,
    views: Sequence[dict[str, Any]] = (),
) -> list[SegmentedObject]:
    """:func:`segment_catalogue` for every template and ``variants`` variants of each (and its
    parts fitted again for each of ``views``)."""
    jobs = [(t, v, seed, tuple(templates), tuple(views)) for t in range(len(templates)) for v in range(variants)]
    return _map(_catalogue_job, jobs, workers)


def _map(fn, jobs: list, workers: int) -> list:
    """``fn`` over the jobs, in order, here or on ``workers`` processes (the results are the same)."""
    if workers <= 1:
        return [fn(j) for j in jobs]
    with ProcessPoolExecutor(workers) as pool:
        return list(pool.map(fn, jobs, chunksize=1))
