"""Pictures and 3-D export of a :class:`~gbc_framework.scene.Scene`: a multi-view PNG drawn with
matplotlib (headless, no GPU) and a GLB file (one node per layer item) for any glTF viewer."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from .destinations import atomic_write, atomic_write_bytes
from .scene import LAYERS, Scene, SceneLines, SceneMesh

VIEWS = (("iso", 25, -60), ("front", 0, -90), ("side", 0, 0), ("top", 90, -90))
"""(name, elevation, azimuth) in degrees."""


def _faces(item: SceneMesh, budget: int, rng: np.random.Generator) -> np.ndarray:
    """Face indices to draw: all of them, or an area-weighted subset when above ``budget`` (speed)."""
    n = len(item.mesh.faces)
    if n <= budget:
        return np.arange(n)
    weights = item.mesh.area_faces / item.mesh.area_faces.sum()
    return np.unique(rng.choice(n, size=budget, replace=False, p=weights))


def render_png(
    scene: Scene,
    path: str | Path,
    size: tuple[int, int] = (1200, 900),
    views=VIEWS,
    layers: tuple[str, ...] = LAYERS,
    face_budget: int = 12000,
) -> Path:
    """Write a 2×2 (or 1×1 for one view) picture of the scene from ``views``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    rng = np.random.default_rng(0)
    lo, hi = scene.bounds()
    centre, half = (lo + hi) / 2.0, max(float((hi - lo).max()) / 2.0, 1e-6)
    cols = 2 if len(views) > 1 else 1
    rows = int(np.ceil(len(views) / cols))
    fig = plt.figure(figsize=(size[0] / 100, size[1] / 100), dpi=100)
    light = np.array([0.4, -0.5, 0.8]) / np.linalg.norm([0.4, -0.5, 0.8])
    for k, (name, elev, azim) in enumerate(views):
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        ax.view_init(elev=elev, azim=azim)
        for layer in layers:
            for item in scene.layers.get(layer, []):
                if isinstance(item, SceneMesh):
                    idx = _faces(item, face_budget, rng)
                    tri = item.mesh.triangles[idx]
                    if item.wire:
                        edges = tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2, 3)[:: max(1, len(tri) // 1500)]
                        ax.add_collection3d(
                            Line3DCollection(
                                edges, colors=item.face_colors[0] / 255.0, linewidths=0.3, alpha=max(item.opacity, 0.5)
                            )
                        )
                        continue
                    shade = 0.55 + 0.45 * np.abs(item.mesh.face_normals[idx] @ light)
                    rgba = np.concatenate(
                        [item.face_colors[idx] / 255.0 * shade[:, None], np.full((len(idx), 1), item.opacity)], axis=1
                    )
                    ax.add_collection3d(Poly3DCollection(tri, facecolors=np.clip(rgba, 0, 1), edgecolors="none"))
                elif isinstance(item, SceneLines):
                    ax.add_collection3d(
                        Line3DCollection(item.segments, colors=np.array(item.color) / 255.0, linewidths=1.5)
                    )
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
        ax.set_box_aspect((1, 1, 1))
        ax.set_axis_off()
        ax.set_title(name, fontsize=9)
    fig.suptitle(scene.title, fontsize=10)
    fig.tight_layout()
    try:
        return atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=100))
    finally:
        plt.close(fig)


def render_thumbnail(scene: Scene, path: str | Path) -> Path:
    """A small single-view picture (for reports)."""
    return render_png(scene, path, size=(320, 240), views=(VIEWS[0],), face_budget=4000)


def export_glb(scene: Scene, path: str | Path) -> Path:
    """The whole scene as binary glTF: node names ``<layer>/<item>``, face colours kept."""
    out = trimesh.Scene()
    for layer in LAYERS:
        for i, item in enumerate(scene.layers[layer]):
            name = f"{layer}/{item.name}" if item.name else f"{layer}/{i}"
            if isinstance(item, SceneMesh):
                m = item.mesh.copy()
                alpha = np.full((len(m.faces), 1), int(round(255 * item.opacity)), dtype=np.uint8)
                m.visual = trimesh.visual.ColorVisuals(m, face_colors=np.concatenate([item.face_colors, alpha], axis=1))
                out.add_geometry(m, node_name=name, geom_name=name)
            else:
                segs = item.segments
                path3d = trimesh.load_path(segs)
                path3d.colors = np.tile(np.array([*item.color, 255], dtype=np.uint8), (len(path3d.entities), 1))
                out.add_geometry(path3d, node_name=name, geom_name=name)
    return atomic_write_bytes(path, out.export(file_type="glb"))
