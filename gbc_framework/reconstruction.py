"""A surface through a point cloud: normals estimated where the file has none (Open3D, oriented towards
the sensor when the file states where it was and that lies outside the points, else by propagation
over a tangent-plane graph), then Open3D's screened Poisson reconstruction, which closes the surface
(behind a partial view too)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from .errors import MeshError
from .pointcloud import PointCloud

NORMAL_NEIGHBOURS = 30
"""Points whose plane gives a point's normal, and the neighbours its orientation propagates to."""
POISSON_DEPTH = 8
"""Octree depth of the Poisson solve: 256 cells across the object (a few mm on a mug)."""
UNSEEN_SPACING = 3.0
"""A face is unseen when no input point lies within this many point spacings of its centre."""
PARTIAL_FRACTION = 0.1
"""A cloud is a partial view when more than this fraction of the reconstructed surface is unseen."""
INSTALL_ADVICE = "pip install 'gbc-grasping[pointcloud]' (Open3D; on Linux it also needs the system's libusb-1.0)"


@dataclass(frozen=True, eq=False)
class Surface:
    """A reconstructed surface (in the cloud's coordinates) and how it was made."""

    mesh: trimesh.Trimesh
    normals: str
    method: str


def sensor_outside(cloud: PointCloud) -> bool:
    """Whether the file's viewpoint can be where the sensor was: outside the points' bounding box (a
    PCD file always states one, 0 0 0 by default, which for a fused cloud may lie inside the object)."""
    if cloud.viewpoint is None:
        return False
    low, high = np.min(cloud.points, axis=0), np.max(cloud.points, axis=0)
    return bool(((cloud.viewpoint < low) | (cloud.viewpoint > high)).any())


def reconstruct_surface(cloud: PointCloud, source: Path) -> Surface:
    """Poisson surface through the cloud's points (normals estimated when missing)."""
    try:
        import open3d as o3d
    except Exception as exc:  # a missing package, or a missing system library behind it
        raise MeshError(
            source, f"point-cloud input needs Open3D, which failed to import ({exc}): {INSTALL_ADVICE}"
        ) from None
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.array(cloud.points, dtype=float)))
    if cloud.normals is not None:
        pcd.normals = o3d.utility.Vector3dVector(np.array(cloud.normals, dtype=float))
        normals = "from the file"
    else:
        pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(NORMAL_NEIGHBOURS))
        if sensor_outside(cloud):
            pcd.orient_normals_towards_camera_location(np.array(cloud.viewpoint, dtype=float))
            normals = f"estimated ({NORMAL_NEIGHBOURS} neighbours), oriented towards the file's viewpoint"
        else:
            pcd.orient_normals_consistent_tangent_plane(NORMAL_NEIGHBOURS)
            normals = f"estimated ({NORMAL_NEIGHBOURS} neighbours), oriented by propagation"
    # one thread: with more, the vertices come out in another order on every run
    made, _ = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pcd, depth=POISSON_DEPTH, n_threads=1)
    mesh = trimesh.Trimesh(np.asarray(made.vertices), np.asarray(made.triangles), process=False)
    if len(mesh.faces) == 0:
        raise MeshError(source, f"no surface could be reconstructed through the {len(cloud.points)} points")
    return Surface(mesh, normals, f"Open3D screened Poisson, depth {POISSON_DEPTH}")
