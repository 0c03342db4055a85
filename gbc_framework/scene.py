"""The 3-D scene of a grasp result, in layers (parts, primitives, contacts, hand, path, check), built from a
``grasp.json`` and the files it names; the PNG renderer, the GLB export and the HTML viewer all draw
this one scene, so they always show the same thing."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from .documents import read_document
from .errors import GBCError
from .units import UNIT_SCALES

LAYERS = ("parts", "primitives", "contacts", "hand", "path", "check")
HIGHLIGHT = (255, 140, 0)
"""The chosen part's colour (no other part gets it)."""
PALETTE = (
    (31, 119, 180),
    (44, 160, 44),
    (148, 103, 189),
    (23, 190, 207),
    (140, 86, 75),
    (127, 127, 127),
    (188, 189, 34),
    (227, 119, 194),
    (57, 59, 121),
    (82, 84, 163),
    (107, 110, 207),
    (99, 121, 57),
)
"""Colours of the other parts (blues, greens, purples, greys: far from the highlight and the contact red)."""
CONTACT = (214, 39, 40)
CONE = (255, 152, 150)
HAND = (190, 190, 200)
PATH = (0, 0, 0)
PRIMITIVE = (60, 60, 60)
HELD, DROPPED = (60, 180, 75), (230, 25, 75)
"""The object where the physics check left it in the hand: held, or not."""


class SceneError(GBCError):
    """A grasp result cannot be drawn (a file it names is missing or unreadable)."""


@dataclass
class SceneMesh:
    """A triangle mesh with one RGB colour per face, drawn with ``opacity`` (1 opaque); ``wire``
    meshes are drawn as edges."""

    name: str
    mesh: trimesh.Trimesh
    face_colors: np.ndarray  # (F, 3) uint8
    opacity: float = 1.0
    wire: bool = False


@dataclass
class SceneLines:
    """Line segments (K, 2, 3) in one colour."""

    name: str
    segments: np.ndarray
    color: tuple[int, int, int]


@dataclass
class Scene:
    """Everything drawn for one grasp result, by layer; ``title`` names the object and the outcome."""

    title: str
    layers: dict[str, list] = field(default_factory=lambda: {name: [] for name in LAYERS})
    notes: list[str] = field(default_factory=list)

    def bounds(self) -> np.ndarray:
        pts = [m.mesh.vertices for items in self.layers.values() for m in items if isinstance(m, SceneMesh)]
        pts += [s.segments.reshape(-1, 3) for items in self.layers.values() for s in items if isinstance(s, SceneLines)]
        allp = np.concatenate(pts) if pts else np.zeros((1, 3))
        return np.array([allp.min(axis=0), allp.max(axis=0)])


def _find(path_text: str, base: Path, what: str, grasp_path: Path) -> Path:
    p = Path(path_text)
    for cand in [p] if p.is_absolute() else [p, base / p, base / p.name, base.parent / p]:
        if cand.is_file():
            return cand
    raise SceneError(
        f"{grasp_path}: {what} {path_text!r} not found (looked in the current directory and next to the result)"
    )


def _cone(apex: np.ndarray, axis: np.ndarray, height: float, half_angle: float, sections: int = 16) -> trimesh.Trimesh:
    cone = trimesh.creation.cone(radius=height * np.tan(half_angle), height=height, sections=sections)
    cone.apply_translation([0, 0, -height])  # apex at the origin, opening along −z
    flip = trimesh.geometry.align_vectors([0, 0, -1], axis)
    cone.apply_transform(flip)
    cone.apply_translation(apex)
    return cone


def _colored(name: str, mesh: trimesh.Trimesh, rgb, opacity: float = 1.0, wire: bool = False) -> SceneMesh:
    return SceneMesh(name, mesh, np.tile(np.asarray(rgb, dtype=np.uint8), (len(mesh.faces), 1)), opacity, wire)


def load_scene(grasp_path: str | Path, mesh_path: str | Path | None = None, manager=None) -> Scene:
    """Build the scene of ``grasp.json`` (its object mesh and segmentation.seg are found from it)."""
    from .meshio import load_object
    from .output import read_seg

    grasp_path = Path(grasp_path)
    data = read_document(grasp_path, "grasp result", SceneError, json_format=True)
    if not isinstance(data, dict) or data.get("schema") != "gbc.grasp/1":
        raise SceneError(
            f"{grasp_path}: not a gbc.grasp/1 result (schema "
            f"{data.get('schema') if isinstance(data, dict) else None!r})"
        )
    base = grasp_path.parent
    source = Path(mesh_path) if mesh_path else _find(str(data["object"]["source"]), base, "object mesh", grasp_path)
    given = data["object"].get("units")  # a unit the file declares is read again from it
    obj = load_object(source, units=given if given in UNIT_SCALES else None)
    mesh = obj.mesh
    seg_file = base / "segmentation.seg"
    labels = (
        obj.labels_from_input(read_seg(seg_file)) if seg_file.is_file() else np.zeros(len(mesh.faces), dtype=np.int64)
    )
    if len(labels) != len(mesh.faces):
        raise SceneError(f"{seg_file}: {len(labels)} labels for {len(mesh.faces)} faces of {source}")
    selection = data.get("selection") or {}
    chosen = selection.get("grasped_part", selection.get("part"))  # the part the grasp is on
    ok = "force closure" if (data.get("grasp") or {}).get("force_closure") else "no force closure"
    if (data.get("hand") or {}).get("hand"):
        ok += f", hand {data['hand']['hand']} {'placed' if data['hand'].get('success') else 'not placed'}"
    scene = Scene(f"{Path(str(data['object']['source'])).name}: part {chosen} chosen, {ok}")
    # parts: one colour per segment label, the chosen part highlighted
    colors = np.zeros((len(mesh.faces), 3), dtype=np.uint8)
    others = [int(v) for v in np.unique(labels) if v != chosen]
    for i, label in enumerate(others):
        colors[labels == label] = PALETTE[i % len(PALETTE)]
    if chosen is not None:
        colors[labels == chosen] = HIGHLIGHT
    scene.layers["parts"].append(SceneMesh("object", mesh, colors))
    diag = float(np.linalg.norm(mesh.extents))
    # primitives: the fitted superquadrics, as wireframes
    from .records import Primitive

    for p in data.get("primitives") or []:
        if p.get("kind") in (None, "unknown"):
            continue
        try:
            prim = Primitive(
                part_label=p["part_label"],
                kind=p["kind"],
                sizes=np.array(p["sizes"]),
                pose=np.array(p["pose"]),
                epsilon=tuple(p["epsilon"]),
                taper=tuple(p["taper"]),
                bend=tuple(p["bend"]),
            )
            scene.layers["primitives"].append(
                _colored(
                    f"primitive {p['part_label']} ({p['kind']})",
                    prim.to_mesh(),
                    HIGHLIGHT if p["part_label"] == chosen else PRIMITIVE,
                    0.35,
                    wire=True,
                )
            )
        except (KeyError, ValueError, TypeError) as exc:
            scene.notes.append(f"primitive of part {p.get('part_label')} not drawn: {exc}")
    # contacts: points, normals, friction cones
    grasp = data.get("grasp")
    hand = data.get("hand")
    if hand and hand.get("success"):
        points = np.array([c["point"] for c in hand["contacts"]])
        normals = np.array([c["normal"] for c in hand["contacts"]])
        mu = (grasp or {}).get("mu", 0.5)
    elif grasp and grasp.get("contacts"):
        points = np.array([c["point"] for c in grasp["contacts"]])
        normals = np.array([c["normal"] for c in grasp["contacts"]])
        mu = grasp["mu"]
    else:
        points = normals = np.zeros((0, 3))
        mu = 0.5
    size = 0.06 * diag
    for i, (pt, n) in enumerate(zip(points, normals)):
        ball = trimesh.creation.icosphere(subdivisions=1, radius=0.02 * diag)
        ball.apply_translation(pt)
        scene.layers["contacts"].append(_colored(f"contact {i}", ball, CONTACT))
        scene.layers["contacts"].append(_colored(f"cone {i}", _cone(pt, n, size, float(np.arctan(mu))), CONE, 0.45))
    if len(points):
        scene.layers["contacts"].append(
            SceneLines("normals", np.stack([points, points + 1.6 * size * normals], axis=1), CONTACT)
        )
    # hand at the grasp pose, and its approach path
    if hand and hand.get("success") and hand.get("dofs"):
        try:
            scene.layers["hand"].extend(hand_meshes(hand, manager))
        except GBCError as exc:
            scene.notes.append(f"hand not drawn: {exc}")
    approach = data.get("approach")
    if approach and approach.get("found") and approach.get("waypoints"):
        way = np.array(approach["waypoints"])[:, :3, 3]
        scene.layers["path"].append(SceneLines("approach", np.stack([way[:-1], way[1:]], axis=1), PATH))
        start = trimesh.creation.icosphere(subdivisions=1, radius=0.01 * diag)
        start.apply_translation(way[0])
        scene.layers["path"].append(_colored("pre-grasp", start, PATH))
    check = data.get("check")
    measured = isinstance(check, dict) and isinstance(check.get("slip"), (int, float)) and np.isfinite(check["slip"])
    if measured and hand and check.get("final_object_pose") and check.get("final_wrist_pose"):
        try:  # the object's end pose relative to the hand, drawn with the hand where it grasped
            wrist, final_wrist, final_object = (
                np.array(m, dtype=float)
                for m in (hand["wrist_pose"], check["final_wrist_pose"], check["final_object_pose"])
            )
            ghost = mesh.copy()
            ghost.apply_transform(wrist @ np.linalg.inv(final_wrist) @ final_object)
            held = bool(check.get("success"))
            label = "after the lift and shake: " + ("held" if held else "not held")
            scene.layers["check"].append(_colored(label, ghost, HELD if held else DROPPED, 0.3))
        except (ValueError, TypeError, np.linalg.LinAlgError) as exc:
            scene.notes.append(f"check's final pose not drawn: {exc}")
    return scene


def hand_meshes(hand: dict[str, Any], manager=None) -> list[SceneMesh]:
    """The hand's collision shapes at the grasp (wrist pose and DOFs of a ``hand`` result)."""
    from gbc_framework.hands.loading import resolve_hand

    if manager is None:
        from .manager import PluginManager

        manager = PluginManager()
    model = resolve_hand(hand["hand"], manager)
    poses = model.shape_poses(np.array(hand["dofs"], dtype=float), np.array(hand["wrist_pose"], dtype=float))
    out = []
    for shape, pose in zip(model.shapes, poses):
        g = shape.geometry
        if shape.kind == "box":
            m = trimesh.creation.box(extents=2.0 * np.asarray(g.halfSide))
        elif shape.kind == "cylinder":
            m = trimesh.creation.cylinder(radius=g.radius, height=2.0 * g.halfLength, sections=16)
        elif shape.kind == "sphere":
            m = trimesh.creation.icosphere(subdivisions=1, radius=g.radius)
        else:
            continue
        m.apply_transform(pose)
        out.append(_colored(shape.link, m, HAND, 0.45))
    return out
