"""Mesh input: read OBJ/STL/PLY/OFF/GLB with trimesh, validate, and build an :class:`ObjectModel`.

Faces keep the file's order (vertices are merged for connectivity only), so labels written per face
always match the input. Unusable input raises :class:`MeshError` with a one-line reason; usable but
imperfect input (open surface, non-manifold edges, degenerate faces) is accepted with warnings.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from .errors import MeshError
from .records import ObjectModel
from .surface import duplicate_face_count

SUPPORTED_SUFFIXES = (".obj", ".stl", ".ply", ".off", ".glb", ".gltf")
DEFAULT_MAX_FACES = 5_000_000
LARGE_EXTENT_M = 10.0


def load_object(path: str | Path, *, max_faces: int = DEFAULT_MAX_FACES) -> ObjectModel:
    """Read and validate a mesh file (units: metres)."""
    p = Path(path)
    if not p.exists():
        raise MeshError(p, "file not found")
    if not p.is_file():
        raise MeshError(p, "not a file")
    suffix = p.suffix.lower()
    if suffix not in SUPPORTED_SUFFIXES:
        raise MeshError(p, f"unsupported mesh format {suffix or '(none)'!r}; use one of {', '.join(SUPPORTED_SUFFIXES)}")
    if p.stat().st_size == 0:
        raise MeshError(p, "empty file")
    try:
        loaded = trimesh.load(str(p), process=False)
    except Exception as exc:  # trimesh raises many types for malformed files
        raise MeshError(p, f"cannot read as {suffix[1:].upper()}: {type(exc).__name__}: {exc}") from None
    mesh = _as_single_mesh(loaded, p)
    return object_from_mesh(mesh, p, max_faces=max_faces)


def _as_single_mesh(loaded: object, path: Path) -> trimesh.Trimesh:
    if isinstance(loaded, trimesh.Scene):
        meshes = [g for g in loaded.dump(concatenate=False) if isinstance(g, trimesh.Trimesh)]
        if not meshes:
            raise MeshError(path, "scene contains no triangle meshes")
        if len(meshes) == 1:
            return meshes[0]
        vertices, faces, offset = [], [], 0
        for m in meshes:
            vertices.append(np.asarray(m.vertices, dtype=float))
            faces.append(np.asarray(m.faces, dtype=np.int64) + offset)
            offset += len(m.vertices)
        return trimesh.Trimesh(np.concatenate(vertices), np.concatenate(faces), process=False)
    if isinstance(loaded, trimesh.Trimesh):
        return loaded
    raise MeshError(path, f"contains no faces (read as {type(loaded).__name__})")


def object_from_mesh(mesh: trimesh.Trimesh, source: str | Path = "<mesh>", *, max_faces: int = DEFAULT_MAX_FACES) -> ObjectModel:
    """Validate a triangle mesh and derive the object figures (centre of mass, torque scale)."""
    p = Path(source)
    vertices = np.asarray(mesh.vertices, dtype=float)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if len(vertices) == 0:
        raise MeshError(p, "empty mesh: no vertices")
    if faces.size == 0 or len(faces) == 0:
        raise MeshError(p, "mesh has no faces")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise MeshError(p, f"faces must be triangles, got shape {faces.shape}")
    if len(faces) > max_faces:
        raise MeshError(p, f"mesh too large: {len(faces):,} faces > limit {max_faces:,}")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshError(p, "face refers to a vertex that does not exist")
    finite = np.isfinite(vertices).all(axis=1)
    if not finite.all():
        raise MeshError(p, f"{int((~finite).sum())} vertices have NaN or infinite coordinates")
    warnings: list[str] = []

    merged = trimesh.Trimesh(vertices, faces, process=False)
    merged.merge_vertices(merge_tex=True, merge_norm=True)
    merged.remove_unreferenced_vertices()
    extent = float(np.linalg.norm(merged.extents))
    if not extent > 0.0:
        raise MeshError(p, "all vertices coincide (zero size)")
    areas = merged.area_faces
    degenerate = areas <= (extent * 1e-9) ** 2
    if degenerate.all():
        raise MeshError(p, "every face is degenerate (zero area)")
    if degenerate.any():
        warnings.append(f"{int(degenerate.sum())} degenerate (zero-area) faces")
    if extent > LARGE_EXTENT_M:
        warnings.append(f"object is {extent:.3g} m across: GBC expects metres (is the file in millimetres?)")

    repeated = duplicate_face_count(merged)
    if repeated:
        warnings.append(f"{repeated} faces repeat another face (a double-sided or duplicated surface): segmented once")
    _, edge_counts = np.unique(merged.edges_sorted, axis=0, return_counts=True)
    non_manifold = int((edge_counts > 2).sum())
    if non_manifold:
        warnings.append(f"{non_manifold} non-manifold edges (shared by more than two faces)")
    watertight = bool(merged.is_watertight and merged.is_winding_consistent)
    if watertight and merged.volume < 0:
        merged.invert()  # outward normals: every wrench computation depends on them
    if watertight and merged.volume > 0:
        com = np.asarray(merged.center_mass, dtype=float)
    else:
        if not watertight:
            warnings.append("surface is not watertight: outward normals and centre of mass are approximated")
        com = (merged.triangles_center * areas[:, None]).sum(axis=0) / areas.sum()
    torque_scale = float(np.linalg.norm(merged.vertices - com, axis=1).max())
    com.setflags(write=False)
    return ObjectModel(source=p, mesh=merged, center_of_mass=com, torque_scale=torque_scale, watertight=watertight, warnings=tuple(warnings))
