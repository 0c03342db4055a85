"""Meshes of the paper's Table II sizes (about 629, 7,360 and 183,534 vertices): generated spoon,
bottle and mug, subdivided until they reach the vertex count.

    .venv/bin/python experiments/make_sized_meshes.py build/sized
"""

from __future__ import annotations

import sys
from pathlib import Path

import trimesh

from gbc_framework.examples import make_example

SIZES = {"spoon": 629, "bottle": 7360, "mug": 183534}


def sized(name: str, vertices: int) -> trimesh.Trimesh:
    """The generated object, subdivided until it has about ``vertices`` vertices."""
    mesh = make_example(name)
    edge = float(mesh.edges_unique_length.max())
    while len(mesh.vertices) < 0.9 * vertices:
        edge *= 0.85
        v, f = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, max_edge=edge)
        mesh = trimesh.Trimesh(v, f)
    return mesh


def main() -> int:
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "build/sized")
    out.mkdir(parents=True, exist_ok=True)
    for name, n in SIZES.items():
        m = sized(name, n)
        path = out / f"{name}_{len(m.vertices)}.ply"
        m.export(path)
        print(f"wrote {path} ({len(m.vertices):,} vertices)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
