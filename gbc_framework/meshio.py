"""Mesh input: read OBJ/STL/PLY/OFF/GLB with trimesh, validate, and build an :class:`ObjectModel`;
a point cloud (PLY without faces, XYZ, PCD, NPY) becomes one through a reconstructed surface.

Faces keep the file's order (vertices are merged for connectivity only), so labels written per face
always match the input. Unusable input raises :class:`MeshError` with a one-line reason; usable but
imperfect input (open surface, non-manifold edges, degenerate faces) is accepted with warnings.
"""

from __future__ import annotations

import io
from dataclasses import replace
from pathlib import Path
from typing import Literal

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from .errors import MeshError
from .parts import principal_frame
from .pointcloud import POINT_SUFFIXES, PointCloud, read_point_cloud
from .reconstruction import PARTIAL_FRACTION, UNSEEN_SPACING, reconstruct_surface
from .records import CloudInput, ObjectModel
from .surface import duplicate_face_count, row_ids
from .units import Units, metres_per_unit

Bodies = Literal["largest", "all"]
SUPPORTED_SUFFIXES = (".obj", ".stl", ".ply", ".off", ".glb", ".gltf")
DEFAULT_MAX_FACES = 5_000_000
LARGE_EXTENT_M = 10.0


def load_object(
    path: str | Path, *, max_faces: int = DEFAULT_MAX_FACES, bodies: Bodies = "largest", units: Units | None = None
) -> ObjectModel:
    """Read and validate a mesh file, scaled to metres (``units``, or the unit the file declares);
    ``bodies``: see :func:`object_from_mesh`."""
    p = Path(path)
    if not p.exists():
        raise MeshError(p, "file not found")
    if not p.is_file():
        raise MeshError(p, "not a file")
    suffix = p.suffix.lower()
    if suffix not in SUPPORTED_SUFFIXES + POINT_SUFFIXES:
        raise MeshError(
            p,
            f"unsupported format {suffix or '(none)'!r}; meshes: {', '.join(SUPPORTED_SUFFIXES)}; point clouds: "
            f"{', '.join(POINT_SUFFIXES)} and .ply without faces",
        )
    if p.stat().st_size == 0:
        raise MeshError(p, "empty file")
    if suffix in POINT_SUFFIXES:
        return object_from_cloud(read_point_cloud(p), p, max_faces=max_faces, bodies=bodies, units=units)
    source, notes = _text_as_utf8(p) if suffix in TEXT_SUFFIXES else (str(p), ())
    try:
        loaded = trimesh.load(source, file_type=suffix[1:], process=False)
    except Exception as exc:  # trimesh raises many types for malformed files
        raise MeshError(p, f"cannot read as {suffix[1:].upper()}: {type(exc).__name__}: {exc}") from None
    if suffix == ".ply" and isinstance(loaded, trimesh.PointCloud):
        return object_from_cloud(read_point_cloud(p, loaded), p, max_faces=max_faces, bodies=bodies, units=units)
    mesh = _as_single_mesh(loaded, p)
    declared = getattr(loaded, "units", None) or getattr(mesh, "units", None)
    obj = object_from_mesh(mesh, p, max_faces=max_faces, bodies=bodies, units=units, declared_units=declared)
    return replace(obj, warnings=tuple(notes) + obj.warnings) if notes else obj


TEXT_SUFFIXES = (".obj", ".off")
"""Formats that are always text: read here, so bytes that are not UTF-8 (a Latin-1 comment) are
decoded leniently instead of sending trimesh to guess the encoding."""


def _text_as_utf8(path: Path) -> tuple[object, tuple[str, ...]]:
    """The file itself when it is UTF-8; else its text decoded as Latin-1, as a UTF-8 stream."""
    data = path.read_bytes()
    try:
        data.decode("utf-8")
        return str(path), ()
    except UnicodeDecodeError:
        text = data.decode("latin-1")
        return io.BytesIO(text.encode("utf-8")), (
            "the file is not UTF-8: read as Latin-1 (comments and names may look odd)",
        )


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


def _orient_consistently(mesh: trimesh.Trimesh) -> int:
    """Flip faces wound against their neighbours (trimesh's traversal, in place, face order kept);
    returns how many faces were flipped. A contact normal depends on every face's winding."""
    if mesh.is_winding_consistent:
        return 0
    before = _cyclic_start(mesh.faces)
    trimesh.repair.fix_winding(mesh)
    return int((_cyclic_start(mesh.faces) != before).any(axis=1).sum())


def _cyclic_start(faces: np.ndarray) -> np.ndarray:
    """Each face's vertex cycle started at its smallest index: equal rows mean equal winding."""
    f = np.asarray(faces)
    shift = np.argmin(f, axis=1)
    rows = np.arange(len(f))[:, None]
    return f[rows, (shift[:, None] + np.arange(3)) % 3]


def object_from_mesh(
    mesh: trimesh.Trimesh,
    source: str | Path = "<mesh>",
    *,
    max_faces: int = DEFAULT_MAX_FACES,
    bodies: Bodies = "largest",
    units: Units | None = None,
    declared_units: str | None = None,
) -> ObjectModel:
    """Validate a triangle mesh and derive the object figures (centre of mass, torque scale).

    A mesh of separate bodies (pieces that do not touch: two objects in one file) is one object
    only with ``bodies="all"``; by default the largest body is the object and the others are left
    out, with a warning that says so (their faces get label -1 in written segmentations). Coordinates
    are scaled to metres by ``units`` or ``declared_units`` (:func:`.units.metres_per_unit`)."""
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
    try:
        scale, unit, warnings = metres_per_unit(units, declared_units, float(np.linalg.norm(np.ptp(vertices, axis=0))))
    except ValueError as exc:
        raise MeshError(p, str(exc)) from None
    merged = trimesh.Trimesh(vertices * scale, faces, process=False)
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
    edge_counts = np.bincount(row_ids(merged.edges_sorted, len(merged.vertices))[2])
    non_manifold = int((edge_counts > 2).sum())
    if non_manifold:
        warnings.append(f"{non_manifold} non-manifold edges (shared by more than two faces)")
    input_faces = None
    groups = separate_bodies(merged)
    if len(groups) > 1:
        sizes = [int(len(g)) for g in groups]
        if bodies == "all":
            warnings.append(
                f"{len(groups)} separate bodies (pieces that do not touch) treated as one object: "
                "its centre of mass may lie between them"
            )
        else:
            keep = np.sort(groups[int(np.argmax([merged.area_faces[g].sum() for g in groups]))])
            warnings.append(
                f"{len(groups)} separate bodies (pieces that do not touch: {' and '.join(f'{n:,}' for n in sizes)} "
                "faces): "
                f"the largest ({len(keep):,} faces) is the object; the other faces are left out (label -1 in "
                "segmentation.seg)"
            )
            input_faces = keep
            merged = trimesh.Trimesh(merged.vertices, merged.faces[keep], process=False)
            merged.remove_unreferenced_vertices()
            areas = merged.area_faces
    flipped = _orient_consistently(merged)
    watertight = bool(merged.is_watertight and merged.is_winding_consistent)
    if watertight and merged.volume < 0:
        merged.invert()  # outward normals: every wrench computation depends on them
        flipped = len(merged.faces) - flipped
    if flipped:
        warnings.append(
            f"{flipped} of {len(merged.faces)} faces were wound against their neighbours"
            f"{' or inward' if watertight else ''}: flipped{' outward' if watertight else ' to match them'} (winding "
            "repaired)"
        )
    if watertight and merged.volume > 0:
        com = np.asarray(merged.center_mass, dtype=float)
    else:
        if not watertight:
            warnings.append("surface is not watertight: outward normals and centre of mass are approximated")
        com = (merged.triangles_center * areas[:, None]).sum(axis=0) / areas.sum()
    torque_scale = float(np.linalg.norm(merged.vertices - com, axis=1).max())
    com.setflags(write=False)
    if input_faces is not None:
        input_faces.setflags(write=False)
    return ObjectModel(
        source=p,
        mesh=merged,
        center_of_mass=com,
        torque_scale=torque_scale,
        watertight=watertight,
        warnings=tuple(warnings),
        input_faces=input_faces,
        input_face_count=len(faces) if input_faces is not None else None,
        units=unit,
    )


BODY_GAP = 0.01
"""Pieces closer than this fraction of the mesh's diagonal touch: they are one body (a CAD handle
modelled apart from the cup it sits on)."""


def separate_bodies(mesh: trimesh.Trimesh) -> list[np.ndarray]:
    """Face indices of each separate body. Connected pieces form one body unless a gap of at least
    BODY_GAP splits them along one of the object's principal axes, recursively (two objects side by
    side in one file); a triangle soup of touching pieces stays one body. O(n log n) in the number
    of pieces."""
    count = len(mesh.faces)
    piece = trimesh.graph.connected_component_labels(mesh.face_adjacency, node_count=count)
    n = int(piece.max()) + 1 if count else 0
    if n <= 1:
        return [np.arange(count)]
    centred = np.asarray(mesh.vertices) - np.asarray(mesh.vertices).mean(axis=0)
    local = centred @ principal_frame(centred)  # gaps along the object's own axes, whatever the file's frame
    corners = local[mesh.faces]  # (F, 3, 3)
    lo = np.full((n, 3), np.inf)
    hi = np.full((n, 3), -np.inf)
    np.minimum.at(lo, piece, corners.min(axis=1))
    np.maximum.at(hi, piece, corners.max(axis=1))
    gap = BODY_GAP * float(np.linalg.norm(local.max(axis=0) - local.min(axis=0)))
    body = np.zeros(n, dtype=np.int64)
    pending, groups = [np.arange(n)], 0
    while pending:
        members = pending.pop()
        for axis in range(3):
            order = members[np.argsort(lo[members, axis], kind="stable")]
            reach = np.maximum.accumulate(hi[order, axis])
            cuts = np.flatnonzero(lo[order[1:], axis] > reach[:-1] + gap) + 1
            if len(cuts):
                pending.extend(np.split(order, cuts))
                break
        else:  # no axis separates them: one body
            body[members] = groups
            groups += 1
    return [np.flatnonzero(body[piece] == b) for b in range(groups)]


def object_from_cloud(
    cloud: PointCloud,
    source: str | Path = "<points>",
    *,
    max_faces: int = DEFAULT_MAX_FACES,
    bodies: Bodies = "largest",
    units: Units | None = None,
) -> ObjectModel:
    """The object of a point cloud: a surface reconstructed through its points (in metres), each
    input point tied to the face under it, and the faces no point is near marked unseen."""
    p = Path(source)
    try:
        scale, unit, notes = metres_per_unit(units, None, float(np.linalg.norm(np.ptp(cloud.points, axis=0))))
    except ValueError as exc:
        raise MeshError(p, str(exc)) from None
    points = np.asarray(cloud.points) * scale
    viewpoint = None if cloud.viewpoint is None else np.asarray(cloud.viewpoint) * scale
    surface = reconstruct_surface(PointCloud(points, cloud.normals, viewpoint), p)
    obj = object_from_mesh(surface.mesh, p, max_faces=max_faces, bodies=bodies, units="m")
    tree = cKDTree(points)
    reach = UNSEEN_SPACING * float(np.median(tree.query(points, k=2)[0][:, 1]))  # spacings: to the nearest point
    near, face_points = tree.query(obj.mesh.triangles_center)
    unseen = near > reach
    _, off_surface, point_faces = trimesh.proximity.closest_point(obj.mesh, points)
    point_faces = np.where(off_surface <= reach, point_faces, -1)
    area = obj.mesh.area_faces
    unseen_fraction = float(area[unseen].sum() / area.sum())
    partial = unseen_fraction > PARTIAL_FRACTION
    warnings = [
        f"point cloud of {len(points):,} points: surface reconstructed ({surface.method}), normals {surface.normals}",
        *notes,
        *([f"{cloud.dropped:,} points with NaN or infinite coordinates left out"] if cloud.dropped else []),
    ]
    if partial:
        warnings.append(
            f"the cloud does not close around the object ({unseen_fraction:.0%} of the reconstructed "
            "surface is unseen): a partial view; contacts go on the seen surface only, and the hand treats the "
            "reconstructed back as solid"
        )
    record = CloudInput(
        points,
        point_faces,
        face_points,
        unseen,
        surface.normals,
        surface.method,
        partial,
        unseen_fraction,
        cloud.dropped,
    )
    return replace(obj, units=unit, cloud=record, warnings=tuple(warnings) + obj.warnings)
