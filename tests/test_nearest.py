"""The contact check's nearest surface points (gbc_framework.nearest) against a brute-force search."""

from __future__ import annotations

import numpy as np
import trimesh

from gbc_framework.nearest import nearest_within


def test_nearest_within_finds_the_closest_of_all_triangles_and_refuses_far_points():
    mesh = trimesh.creation.capsule(0.1, 0.03, count=[24, 24])
    rng = np.random.default_rng(0)
    near = mesh.sample(50, seed=1) + rng.normal(scale=0.002, size=(50, 3))
    points = np.vstack([near, [[0.0, 0.0, 1.0]]])  # the last one is 0.9 m from the capsule
    closest, distance, faces = nearest_within(mesh, points, 0.01)
    brute = np.array(
        [
            np.linalg.norm(
                trimesh.triangles.closest_point(mesh.triangles, np.repeat(p[None], len(mesh.faces), 0)) - p, axis=1
            ).min()
            for p in near
        ]
    )
    np.testing.assert_allclose(distance[:50], brute, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(closest[:50] - near, axis=1), brute, atol=1e-12)
    on_face = trimesh.triangles.closest_point(mesh.triangles[faces[:50]], near)
    np.testing.assert_allclose(np.linalg.norm(on_face - near, axis=1), brute, atol=1e-12)
    assert distance[50] == np.inf and faces[50] == -1
