"""Training pairs as the selector meets them at run time: catalogue objects are meshed, segmented and
fitted by the real stages, and each segment takes the catalogue part it mostly lies on. The pairs
(grasp segment, other segment) then carry the real segmenter's splits and the fitter's class
confusions, which the exact catalogue descriptions do not (issue 6: handles fitted as plain boxes,
bodies in several segments)."""

from __future__ import annotations

import numpy as np

from .catalogue import CATALOGUE, Template
from .catalogue_objects import place_parts, placed_mesh
from .features import PAIR_FEATURES, pair_features, position_features
from .pair_model import fitted_parameters, part_description
from .training_pool import run_here


def face_parts(mesh, placed) -> np.ndarray:
    """Index of the catalogue part each face lies on (the model whose surface passes closest)."""
    from gbc_framework.superquadric import log_inside_outside, to_canonical

    centres = mesh.triangles_center
    scores = []
    for p in placed:
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            v = np.abs(log_inside_outside(to_canonical(centres, p.params), p.params))
        scores.append(np.where(np.isfinite(v), v, np.inf))
    return np.argmin(np.array(scores), axis=0)


def realistic_samples(
    templates: tuple[Template, ...] = CATALOGUE,
    variants: int = 3,
    seed: int = 0,
    min_area_fraction: float = 0.01,
    run=None,
):
    """(features, labels, template index) of pairs from segmented and fitted catalogue meshes. Each
    template has its own seed ([seed, template index]); ``run(fn, jobs)`` may map the templates
    over worker processes (:func:`.training_pool.worker_pool`)."""
    return combine_samples(
        (run or run_here)(template_samples, realistic_jobs(templates, variants, seed, min_area_fraction))
    )


def realistic_jobs(
    templates: tuple[Template, ...], variants: int, seed: int, min_area_fraction: float = 0.01
) -> list[tuple]:
    """One :func:`template_samples` job per template (each with its own seed)."""
    return [(t, ti, variants, seed, min_area_fraction) for ti, t in enumerate(templates)]


def combine_samples(out: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The templates' (features, labels, template index) joined, in job order."""
    return (
        np.concatenate([f for f, _, _ in out]),
        np.concatenate([y for _, y, _ in out]),
        np.concatenate([t for _, _, t in out]).astype(int),
    )


_STAGES: dict = {}
CATALOGUE_SEGMENTER = {"plugin": "curvature", "params": {"smoothed_retry": 0}}
"""How the training segments the catalogue's meshes: the default segmenter without its retry after
smoothing, which is there for noisy scans and these meshes are noise-free (the shipped weights were
trained so)."""


def default_stages():
    """The segmenter (CATALOGUE_SEGMENTER) and the default fitter the training meshes the catalogue
    with, built once per process."""
    if not _STAGES:
        from gbc_framework.config import build_config
        from gbc_framework.manager import PluginManager

        cfg = build_config({"stages": {"segmenter": CATALOGUE_SEGMENTER}}, PluginManager(autoload=False))
        _STAGES["segmenter"] = cfg.stages["segmenter"].plugin.spec.factory(cfg.stages["segmenter"].params)
        _STAGES["primitives"] = cfg.stages["primitives"].plugin.spec.factory(cfg.stages["primitives"].params)
    return _STAGES["segmenter"], _STAGES["primitives"]


def template_samples(job: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pairs of one template's ``variants`` meshed, segmented and fitted variants."""
    from gbc_framework.meshio import object_from_mesh
    from gbc_framework.parts import parts_from_segmentation
    from gbc_framework.stages import RunContext

    t, ti, variants, seed, min_area_fraction = job
    segmenter, fitter = default_stages()
    rng = np.random.default_rng([seed, ti])
    feats, labels = [], []
    for v in range(variants):
        placed = place_parts(t, rng)
        obj = object_from_mesh(
            placed_mesh(placed, 40, 64), source=f"{t.name}-{v}", bodies="all"
        )  # parts are labelled per face
        seg = segmenter.segment(obj, RunContext(seed, np.random.default_rng([seed, ti, v]), "segmenter"))
        parts = parts_from_segmentation(obj, seg)
        prims = fitter.fit(obj, parts, RunContext(seed, np.random.default_rng([seed, ti, v, 1]), "primitives"))
        owner = face_parts(obj.mesh, placed)
        total = sum(p.area for p in parts)
        keep = [p for p in parts if p.area >= min_area_fraction * total]
        by_label = {p.part_label: p for p in prims}
        grasp = []
        for p in keep:
            counts = np.bincount(owner[p.face_ids], weights=obj.mesh.area_faces[p.face_ids], minlength=len(placed))
            grasp.append(placed[int(np.argmax(counts))].part.name in t.grasp)
        if not any(grasp) or all(grasp):
            continue
        desc = [part_description(p, by_label.get(p.label)) for p in keep]
        cent = np.array([p.centroid for p in keep])
        params = np.array([fitted_parameters(by_label.get(p.label)) for p in keep])
        g = np.array(grasp)
        i, j = np.nonzero(g[:, None] != g[None, :])  # every ordered (grasp, other) and (other, grasp) pair
        kinds, sizes = np.array([d[0] for d in desc]), np.array([d[1] for d in desc])
        pos = position_features(cent[i], params[i], cent[j], params[j])
        feats.append(pair_features(kinds[i], sizes[i], kinds[j], sizes[j], *pos))
        labels.append(g[i].astype(float))
    x = np.concatenate(feats) if feats else np.zeros((0, PAIR_FEATURES))
    y = np.concatenate(labels) if labels else np.zeros(0)
    return x, y, np.full(len(y), ti)
