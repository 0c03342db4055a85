"""The Python API: ``load_pipeline`` builds a pipeline once (reuse it for many objects), ``grasp``
runs it on a mesh file or a mesh in memory and returns a :class:`GraspResult`."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import trimesh

from .errors import ConfigError
from .manager import PluginManager
from .meshio import Bodies, load_object, object_from_cloud, object_from_mesh
from .output import result_dict
from .overrides import load_config
from .pipeline import Pipeline
from .pointcloud import checked_cloud
from .records import ContactGrasp, GraspCheck, HandGrasp, ObjectModel, PipelineResult
from .units import Units

MeshInput = str | Path | trimesh.Trimesh | tuple[np.ndarray, np.ndarray] | np.ndarray | trimesh.PointCloud | ObjectModel
"""A mesh or point-cloud file's path, a trimesh mesh, (vertices (V, 3), faces (F, 3)), a point cloud
(an (N, 3) or (N, 6) array of points [and normals], or a trimesh point cloud), or a loaded object."""


@dataclass(frozen=True)
class GraspResult:
    """What :func:`grasp` found: ``success``, the best contact ``grasp``, the ``hand_grasps`` (best
    first; empty without a hand stage), their ``checks`` and the complete pipeline ``result``."""

    result: PipelineResult

    @property
    def success(self) -> bool:
        return self.result.success

    @property
    def grasp(self) -> ContactGrasp | None:
        return self.result.closure.best

    @property
    def hand_grasps(self) -> tuple[HandGrasp, ...]:
        return tuple(plan.hand for plan in self.result.hand_grasps)

    @property
    def checks(self) -> tuple[GraspCheck | None, ...]:
        """The check stage's verdict on each of :attr:`hand_grasps` (``None`` without a check stage)."""
        return tuple(plan.check for plan in self.result.hand_grasps)

    def to_json(self) -> dict[str, Any]:
        """The result as ``grasp.json`` holds it (plain JSON data)."""
        return result_dict(self.result)


def load_pipeline(
    path: str | Path | None = None,
    *,
    seed: int | None = None,
    fingers: int | None = None,
    hand: str | Mapping[str, Any] | None = None,
    grasps: int | None = None,
    manager: PluginManager | None = None,
    **stages: Any,
) -> Pipeline:
    """A pipeline from a pipeline file (``None``: the default pipeline), with the command line's
    overrides (``seed``, ``fingers``, ``hand``, ``grasps``) and stage choices (``selector="ranker"``,
    ``closure={"plugin": "prop1", "params": {"mu": 0.3}}``). ``hand`` is a hand's name, as ``--hand``
    takes, or the hand stage's entry (``{"plugin": "rlg", "params": {...}}``). Plugins are built once:
    call ``pipeline.run(obj)`` for every object."""
    if isinstance(hand, Mapping):
        stages, hand = {**stages, "hand": dict(hand)}, None
    manager = manager or PluginManager()
    return Pipeline(
        load_config(path, manager, seed=seed, fingers=fingers, hand=hand, grasps=grasps, stages=stages), manager
    )


def as_object(mesh: MeshInput, bodies: Bodies = "largest", units: Units | None = None) -> ObjectModel:
    """The object model of any :data:`MeshInput`, in metres (``units``: the input's unit)."""
    if isinstance(mesh, ObjectModel):
        return mesh
    if isinstance(mesh, (str, Path)):
        return load_object(mesh, bodies=bodies, units=units)
    if isinstance(mesh, (np.ndarray, trimesh.PointCloud)):  # points (and normals) of a depth camera
        columns = np.asarray(mesh.vertices if isinstance(mesh, trimesh.PointCloud) else mesh, dtype=float)
        cloud = checked_cloud(Path("<points>"), columns)
        return object_from_cloud(cloud, "<points>", bodies=bodies, units=units)
    if isinstance(mesh, tuple):
        vertices, faces = mesh
        mesh = trimesh.Trimesh(np.asarray(vertices, dtype=float), np.asarray(faces, dtype=np.int64), process=False)
    return object_from_mesh(mesh, "<mesh>", bodies=bodies, units=units, declared_units=getattr(mesh, "units", None))


def grasp(
    mesh: MeshInput,
    pipeline: Pipeline | str | Path | None = None,
    *,
    hand: str | Mapping[str, Any] | None = None,
    grasps: int | None = None,
    seed: int | None = None,
    bodies: Bodies = "largest",
    units: Units | None = None,
    **stages: Any,
) -> GraspResult:
    """Where to grasp ``mesh``: run a pipeline (a built :class:`Pipeline`, a pipeline file, or the
    default) with ``hand`` placed on the contacts when given (``grasps``: how many hand grasps, ranked).
    Building a pipeline loads its plugins (and a hand); to grasp many objects, build it once with
    :func:`load_pipeline` and pass it in."""
    if not isinstance(pipeline, Pipeline):
        pipeline = load_pipeline(pipeline, seed=seed, hand=hand, grasps=grasps, **stages)
    elif hand is not None or grasps is not None or seed is not None or stages:
        raise ConfigError(
            "grasp()", ["hand, grasps, seed and stage choices go to load_pipeline() when a built pipeline is given"]
        )
    return GraspResult(pipeline.run(as_object(mesh, bodies, units)))
