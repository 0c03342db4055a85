"""Point-cloud input: PLY with vertices only, XYZ text, PCD and NPY files read into a :class:`PointCloud`
(points, normals when the file has them, the sensor's viewpoint when the file states it)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from .arrays import frozen_array
from .errors import MeshError

POINT_SUFFIXES = (".xyz", ".pcd", ".npy")
"""Formats that always hold a point cloud (a PLY without faces is one too)."""
MIN_POINTS = 100
"""Fewest points a surface is reconstructed from."""
PCD_TYPES = {("F", 4): "<f4", ("F", 8): "<f8", ("I", 1): "<i1", ("I", 2): "<i2", ("I", 4): "<i4", ("I", 8): "<i8"}
PCD_TYPES |= {("U", 1): "<u1", ("U", 2): "<u2", ("U", 4): "<u4", ("U", 8): "<u8"}


@dataclass(frozen=True, eq=False)
class PointCloud:
    """Points (N, 3) of one object as the file gives them, with normals (N, 3) or ``None``;
    ``viewpoint``: the sensor's position in the same frame, when the file states it."""

    points: np.ndarray
    normals: np.ndarray | None = None
    viewpoint: np.ndarray | None = None
    dropped: int = 0
    """Points left out because a coordinate (or normal) was NaN or infinite: depth cameras write them."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", frozen_array(self.points, shape_tail=(3,), name="points"))
        if self.normals is not None:
            object.__setattr__(self, "normals", frozen_array(self.normals, shape_tail=(3,), name="normals"))


def read_point_cloud(path: Path, loaded: object | None = None) -> PointCloud:
    """The point cloud of a file (``loaded``: what trimesh already read of a PLY without faces)."""
    suffix = path.suffix.lower()
    if suffix == ".npy":
        columns, viewpoint = _npy(path), None
    elif suffix == ".xyz":
        columns, viewpoint = _xyz(path), None
    elif suffix == ".pcd":
        columns, viewpoint = _pcd(path)
    else:
        columns, viewpoint = _ply(path, loaded), None
    return checked_cloud(path, columns, viewpoint)


def checked_cloud(path: Path, columns: np.ndarray, viewpoint: np.ndarray | None = None) -> PointCloud:
    """A cloud from N×3 (points) or N×6 (points, normals) values: non-finite rows dropped, too few
    points or zero normals a one-line error."""
    if columns.ndim != 2 or columns.shape[1] not in (3, 6):
        raise MeshError(path, f"a point cloud needs N×3 or N×6 values (x y z [nx ny nz]), got shape {columns.shape}")
    finite = np.isfinite(columns).all(axis=1)
    columns = columns[finite]
    if len(columns) < MIN_POINTS:
        raise MeshError(path, f"{len(columns)} usable points: a surface needs at least {MIN_POINTS}")
    normals = None
    if columns.shape[1] == 6:
        length = np.linalg.norm(columns[:, 3:], axis=1)
        if (length < 1e-9).any():
            raise MeshError(path, f"{int((length < 1e-9).sum())} normals have zero length")
        normals = columns[:, 3:] / length[:, None]
    return PointCloud(columns[:, :3], normals, viewpoint, int((~finite).sum()))


def _npy(path: Path) -> np.ndarray:
    try:
        values = np.load(path, allow_pickle=False)
    except Exception as exc:
        raise MeshError(path, f"cannot read as NPY: {type(exc).__name__}: {exc}") from None
    if values.dtype.kind not in "fiu":
        raise MeshError(path, f"an NPY point cloud holds numbers, got dtype {values.dtype}")
    return np.asarray(values, dtype=float)


def _xyz(path: Path) -> np.ndarray:
    try:
        values = np.loadtxt(path, comments="#", ndmin=2, delimiter=None, dtype=float)
    except Exception as exc:
        raise MeshError(path, f"cannot read as XYZ text (x y z [nx ny nz] per line): {type(exc).__name__}") from None
    return values


def _ply(path: Path, loaded: object | None) -> np.ndarray:
    if loaded is None:
        loaded = trimesh.load(str(path), file_type="ply", process=False)
    vertex = (getattr(loaded, "metadata", {}) or {}).get("_ply_raw", {}).get("vertex", {})
    data = vertex.get("data")
    names = tuple(vertex.get("properties", {}))
    points = np.asarray(loaded.vertices, dtype=float)
    if data is not None and {"nx", "ny", "nz"} <= set(names):
        normals = np.column_stack([np.asarray(data[k], dtype=float).reshape(-1) for k in ("nx", "ny", "nz")])
        if len(normals) == len(points):
            return np.hstack([points, normals])
    return points


def _pcd(path: Path) -> tuple[np.ndarray, np.ndarray | None]:
    """A PCD file (PCL's format, version 0.7): ASCII or binary data; binary_compressed is refused."""
    raw = path.read_bytes()
    header: dict[str, list[str]] = {}
    offset = 0
    while True:
        end = raw.find(b"\n", offset)
        if end < 0:
            raise MeshError(path, "PCD header has no DATA line")
        line = raw[offset:end].decode("ascii", errors="replace").strip()
        offset = end + 1
        if not line or line.startswith("#"):
            continue
        key, *values = line.split()
        header[key.upper()] = values
        if key.upper() == "DATA":
            break
    try:
        fields = header["FIELDS"]
        sizes = [int(v) for v in header["SIZE"]]
        types = header["TYPE"]
        counts = [int(v) for v in header.get("COUNT", ["1"] * len(fields))]
        points = int(header["POINTS"][0]) if "POINTS" in header else int(header["WIDTH"][0]) * int(header["HEIGHT"][0])
        mode = header["DATA"][0].lower()
    except (KeyError, ValueError, IndexError) as exc:
        raise MeshError(path, f"PCD header is incomplete or malformed ({type(exc).__name__}: {exc})") from None
    if not {"x", "y", "z"} <= set(fields):
        raise MeshError(path, f"PCD fields {' '.join(fields)} have no x y z")
    if mode == "ascii":
        try:
            table = np.loadtxt(raw[offset:].decode("ascii").splitlines(), ndmin=2, dtype=float)
        except Exception as exc:
            raise MeshError(path, f"PCD ascii data unreadable ({type(exc).__name__})") from None
        columns = np.cumsum([0] + counts)
        by_name = {f: table[:, columns[i]] for i, f in enumerate(fields) if counts[i] == 1}
    elif mode == "binary":
        try:
            dtype = np.dtype([(f, PCD_TYPES[(t, s)], (c,)) for f, t, s, c in zip(fields, types, sizes, counts)])
            record = np.frombuffer(raw, dtype=dtype, count=points, offset=offset)
        except (KeyError, ValueError) as exc:
            raise MeshError(path, f"PCD binary data does not match its header ({type(exc).__name__})") from None
        by_name = {f: record[f][:, 0].astype(float) for f in fields}
    else:
        raise MeshError(
            path, f"PCD data '{mode}' is not supported (save it as ascii or binary, e.g. pcl_convert_pcd_ascii_binary)"
        )
    names = ["x", "y", "z"] + (
        ["normal_x", "normal_y", "normal_z"] if {"normal_x", "normal_y", "normal_z"} <= set(by_name) else []
    )
    viewpoint = None
    if "VIEWPOINT" in header and len(header["VIEWPOINT"]) >= 3:
        viewpoint = np.array([float(v) for v in header["VIEWPOINT"][:3]])
    return np.column_stack([by_name[n] for n in names]), viewpoint
