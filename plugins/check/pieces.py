"""The object as convex pieces for the simulator: CoACD's approximate convex decomposition, cached on
disk per mesh (its vertices and faces, the settings and CoACD's version), and the object's mass and
inertia at a stated density.

CoACD and Open3D must not be imported in that order in one process (Open3D then fails with
``std::bad_cast``), so Open3D is imported first whenever it is installed.
"""

from __future__ import annotations

import hashlib
import importlib.util
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from gbc_framework.destinations import atomic_write
from gbc_framework.errors import GBCError
from gbc_framework.hands.reach_cache import cache_dir
from gbc_framework.version import installed_versions

CACHE_FORMAT = 2
DECIMATED_FACES = 3000
"""Faces CoACD works on (a larger mesh is decimated to this many first)."""
SEARCH = {"mcts_iterations": 50, "mcts_max_depth": 2}
"""CoACD's cut search, smaller than its defaults (150, 3): less than half the time on the scans measured."""


@dataclass(frozen=True)
class ObjectBody:
    """The object's convex pieces (object frame), mass (kg), centre of mass and inertia about it."""

    pieces: tuple[tuple[np.ndarray, np.ndarray], ...]
    mass: float
    center_of_mass: np.ndarray
    inertia: np.ndarray
    """(3, 3) about the centre of mass, object axes (kg m²)."""


def _coacd():
    if importlib.util.find_spec("open3d") is not None:
        import open3d  # noqa: F401  (before coacd: see the module docstring)
    import coacd

    coacd.set_log_level("error")
    return coacd


def pieces_key(mesh: trimesh.Trimesh, threshold: float, max_pieces: int, seed: int) -> str:
    """A hash of the mesh and the decomposition's settings."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    versions = installed_versions(("coacd", "fast-simplification"))
    h.update(repr((CACHE_FORMAT, threshold, max_pieces, seed, DECIMATED_FACES, SEARCH, versions)).encode())
    return h.hexdigest()[:24]


def _load(path: Path) -> list[tuple[np.ndarray, np.ndarray]] | None:
    try:
        with np.load(path) as data:
            count = int(data["count"])
            return [(data[f"v{k}"], data[f"f{k}"]) for k in range(count)]
    except (OSError, KeyError, ValueError):
        return None


def _save(path: Path, pieces: list[tuple[np.ndarray, np.ndarray]]) -> None:
    arrays = {"count": np.array(len(pieces))}
    for k, (v, f) in enumerate(pieces):
        arrays[f"v{k}"], arrays[f"f{k}"] = v, f
    try:
        atomic_write(path, lambda tmp: np.savez_compressed(tmp, **arrays))
    except (OSError, GBCError):
        pass  # a cache that cannot be written is not used


def convex_pieces(
    mesh: trimesh.Trimesh, threshold: float, max_pieces: int, seed: int, use_cache: bool = True, key: str = ""
) -> tuple[list[tuple[np.ndarray, np.ndarray]], bool]:
    """Convex pieces (vertices, faces) covering the mesh, and whether they came from the cache. A mesh
    of more than :data:`DECIMATED_FACES` faces is decimated first: CoACD's time grows with the faces
    (85 s on a 16k-face scan, 8 s on its 3k-face decimation), and its pieces are coarser than that.
    ``key``: :func:`pieces_key` of these arguments, when the caller has it already."""
    path = cache_dir() / "coacd" / f"{key or pieces_key(mesh, threshold, max_pieces, seed)}.npz"
    if use_cache and path.is_file():
        cached = _load(path)
        if cached:
            return cached, True
    coacd = _coacd()
    source = mesh
    if len(mesh.faces) > DECIMATED_FACES:
        source = mesh.simplify_quadric_decimation(face_count=DECIMATED_FACES)
    parts = coacd.run_coacd(
        coacd.Mesh(np.asarray(source.vertices, float), np.asarray(source.faces, np.int64)),
        threshold=threshold,
        max_convex_hull=max_pieces,
        preprocess_mode="auto",
        seed=seed,
        **SEARCH,
    )
    pieces = [(np.asarray(v, float), np.asarray(f, np.int64)) for v, f in parts if len(v) >= 4]
    if not pieces:  # a degenerate decomposition: the convex hull is still a body
        hull = mesh.convex_hull
        pieces = [(np.asarray(hull.vertices, float), np.asarray(hull.faces, np.int64))]
    if use_cache:
        _save(path, pieces)
    return pieces, False


def object_body(mesh: trimesh.Trimesh, pieces: list[tuple[np.ndarray, np.ndarray]], density: float) -> ObjectBody:
    """Mass and inertia at ``density`` (kg/m³): from the mesh itself when it is watertight, else from
    the convex pieces (an open scan has no volume of its own)."""
    if mesh.is_watertight and mesh.volume > 0:
        body = mesh.copy()
    else:
        body = trimesh.util.concatenate([trimesh.Trimesh(v, f).convex_hull for v, f in pieces])
    body.density = density
    props = body.mass_properties
    mass = float(abs(props["mass"]))
    inertia = np.asarray(props["inertia"], float) * np.sign(props["mass"])
    return ObjectBody(tuple(pieces), mass, np.asarray(props["center_mass"], float), inertia)
