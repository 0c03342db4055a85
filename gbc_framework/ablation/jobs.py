"""One ablation job: a variant's pipeline on one object with one seed, as one flat result row.

Runs in a worker process (local or on a Dask worker); pipelines are built once per process and
variant. Any failure becomes a row with its error class and message: a job never ends the run.
"""

from __future__ import annotations

import os
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

from ..timelimit import TimeLimitExceeded, time_limit

_PIPELINES: dict[str, Any] = {}


class JobTimeout(TimeLimitExceeded):
    """The job ran past the ablation's per-job time limit."""


def job_id(variant: str, item: str, seed: int) -> str:
    return f"{variant}|{item}|{seed}"


def _pipeline(variant_name: str, pipeline: dict, seed: int):
    from ..config import build_config
    from ..manager import PluginManager
    from ..overrides import apply_overrides
    from ..pipeline import Pipeline

    key = f"{variant_name}|{seed}"
    if key not in _PIPELINES:
        pm = PluginManager()
        source = f"variant {variant_name}"
        _PIPELINES[key] = Pipeline(build_config(apply_overrides(pipeline, pm, source, seed=seed), pm, source), pm)
    return _PIPELINES[key]


def chosen_parts(labels: dict, face_labels: np.ndarray, selected: int) -> list[str]:
    """Labelled parts the selected segment covers: most of a part's labelled faces (of at least one
    member, for grouped parts) carry the selected label."""
    covered = []
    for part in labels["parts"]:
        ids = part.get("face_ids", [])
        for group in part.get("groups") or [list(range(len(ids)))]:
            member = [ids[i] for i in group if i < len(ids) and ids[i] < len(face_labels)]
            if member and 2 * int((face_labels[member] == selected).sum()) > len(member):
                covered.append(part["part"])
                break
    return covered


def selection_verdict(labels: dict, covered: list[str]) -> dict[str, Any]:
    """AO / CO scoring of the paper's Table I (a choice counts when it covers exactly one part)."""
    votes = {p["part"]: p["votes"] for p in labels["parts"]}
    name = covered[0] if len(covered) == 1 else None
    return {
        "label_class": labels.get("class"),
        "chosen_label": name or ("+".join(covered) if covered else None),
        "selection_ao": (name is not None and votes[name] == 7) if labels.get("class") == "AO" else None,
        "selection_mp": (name == labels.get("most_people")) if labels.get("class") == "CO" else None,
        "selection_alo": (name is not None and votes[name] > 0) if labels.get("class") == "CO" else None,
    }


def start_row(job: dict, worker_pid: int | None) -> dict[str, Any]:
    """The keys every row of a job begins with, whether it ran or its worker died."""
    row: dict[str, Any] = {
        "job": job["id"],
        "variant": job["variant"],
        "object": job["item"]["id"],
        "seed": job["seed"],
        "mesh": job["item"]["mesh"],
        "ok": False,
        "error_class": None,
        "error": None,
        "worker_pid": worker_pid,
        "settings": job.get("settings"),
    }
    row.update({f"choice_{k}": v for k, v in job["choices"].items()})
    return row


def run_job(job: dict) -> dict[str, Any]:
    """Execute one job description; always returns a row."""
    from ..meshio import load_object

    start = time.perf_counter()
    row = start_row(job, os.getpid())
    try:
        with time_limit(job["timeout"], JobTimeout, "job"):
            pipeline = _pipeline(job["variant"], job["pipeline"], job["seed"])
            obj = load_object(job["item"]["mesh"])
            row.update(faces=obj.face_count, vertices=obj.vertex_count)
            result = pipeline.run(obj)
        if job.get("outdir"):
            from ..output import write_result

            json_path, _ = write_result(result, Path(job["outdir"]))
            row["result"] = str(json_path)
        best = result.closure.best
        row.update(
            ok=True,
            success=result.success,
            parts=len(result.parts),
            chosen_part=result.selection.part_label,
            chosen_kind=next((p.kind for p in result.primitives if p.part_label == result.selection.part_label), None),
            force_closure=result.closure.found,
            epsilon=float(best.epsilon) if best is not None else None,
            hand_success=None if result.hand is None else bool(result.hand.success),
            path_found=None if result.approach is None else bool(result.approach.found),
        )
        row.update({f"time_{k}": float(v) for k, v in result.timings.items()})
        labels = job["item"].get("labels")
        if labels:
            face_labels = obj.labels_for_input(result.segmentation.face_labels)  # labels.json counts the file's faces
            row.update(selection_verdict(labels, chosen_parts(labels, face_labels, result.selection.part_label)))
        segs = job["item"].get("segmentations")
        if segs:
            from ..evaluation import MeshGeometry, score_against_humans
            from ..output import read_seg

            scores = score_against_humans(
                result.segmentation.face_labels,
                [obj.labels_from_input(read_seg(s)) for s in segs],
                MeshGeometry.of(obj.mesh),
            )
            row.update({f"seg_{k}": v for k, v in scores.items()})
    except BaseException as exc:  # a failing job is a row, never the end of the run
        if isinstance(exc, KeyboardInterrupt):
            raise
        row.update(error_class=type(exc).__name__, error=str(exc) or type(exc).__name__)
        row["traceback"] = traceback.format_exc(limit=4)
    row["seconds"] = time.perf_counter() - start
    return row
