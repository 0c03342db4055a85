"""A hand loaded from URDF text and its description: DOFs (couplings from ``<mimic>``), batched
forward kinematics of every link (:mod:`.kinematics`, numpy), and the collision shapes of each link
(from ``<collision>``) as coal geometry.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .description import FingerDescription, HandDescription, HandDescriptionError
from .kinematics import FIXED, REVOLUTE, KinematicsError, KinematicTree, origin_matrix


@dataclass(frozen=True)
class CollisionShape:
    """One collision primitive of a link: coal geometry, its pose in the link frame, its centre and a
    bounding radius (for containment and quick rejection)."""

    link: str
    geometry: object
    local: np.ndarray
    radius: float
    kind: str
    centre: np.ndarray = field(default_factory=lambda: np.zeros(3))


class UrdfHand:
    """Kinematics and collision geometry of one hand."""

    def __init__(self, desc: HandDescription):
        self.desc = desc
        self.name = desc.name
        where = desc.source
        try:
            root = ET.fromstring(desc.urdf)
        except ET.ParseError as exc:
            raise HandDescriptionError(f"{where}: URDF is not valid XML: {exc}") from exc
        if root.tag != "robot":
            raise HandDescriptionError(f"{where}: URDF root element is <{root.tag}>, expected <robot>")
        self.links = {el.get("name"): el for el in root.findall("link")}
        joints = {}
        for el in root.findall("joint"):
            name = el.get("name")
            parent, child = el.find("parent"), el.find("child")
            if not name or parent is None or child is None:
                raise HandDescriptionError(f"{where}: <joint name={name!r}>: needs a name, <parent> and <child>")
            for end in (parent.get("link"), child.get("link")):
                if end not in self.links:
                    raise HandDescriptionError(f"{where}: <joint name={name!r}>: link {end!r} is not defined")
            joints[name] = el
        for link in [desc.palm_link] + [f.tip_link for f in desc.fingers]:
            if link not in self.links:
                raise HandDescriptionError(f"{where}: link {link!r} named in the hand description is not in the URDF")
        self.shapes = self._collision_shapes(where)
        try:
            self.kinematics = KinematicTree.from_urdf(root)
        except KinematicsError as exc:
            raise HandDescriptionError(f"{where}: URDF: {exc}") from exc
        unreachable = sorted(
            ({desc.palm_link} | {f.tip_link for f in desc.fingers} | {s.link for s in self.shapes})
            - set(self.kinematics.links)
        )
        if unreachable:
            raise HandDescriptionError(
                f"{where}: link {unreachable[0]!r} is not joined to the URDF's root link {self.kinematics.links[0]!r}"
            )
        self.joint_names: list[str] = list(self.kinematics.joint_names)
        self.joint_elements: dict[str, ET.Element] = joints
        """Every URDF ``<joint>`` element by name (fixed ones too), for tools that rebuild the tree."""
        self._child_to_joint = {el.find("child").get("link"): el for el in joints.values()}
        tree = self.kinematics
        self.joint_info = {  # child link -> (link, row in joint_names, unit axis in the child frame, revolute?)
            link: (link, tree.column[i], tree.axis[i], tree.kind[i] == REVOLUTE)
            for i, link in enumerate(tree.links)
            if tree.kind[i] != FIXED
        }
        self._set_dofs(joints, where)
        self.finger_links = {f.name: self._path_to_palm(f.tip_link, where) for f in desc.fingers}
        self.fingers: tuple[FingerDescription, ...] = desc.fingers
        self._frame_names = sorted(
            {s.link for s in self.shapes} | {f.tip_link for f in desc.fingers} | {desc.palm_link}
        )

    # ------------------------------------------------------------------ set-up

    def _set_dofs(self, joints: dict, where: str) -> None:
        leaders: list[str] = []
        lead_of: dict[str, tuple[str, float, float]] = {}
        for name in self.joint_names:
            el = joints[name]
            mimic = el.find("mimic")
            if mimic is None:
                leaders.append(name)
                continue
            target = mimic.get("joint")
            if target not in joints:
                raise HandDescriptionError(f"{where}: <joint name={name!r}>: <mimic joint={target!r}> names no joint")
            lead_of[name] = (target, float(mimic.get("multiplier", 1.0)), float(mimic.get("offset", 0.0)))
        self.dof_joints = leaders
        self.dofs = len(leaders)
        self.ratio = np.zeros((len(self.joint_names), self.dofs))
        self.offset = np.zeros(len(self.joint_names))
        index = {n: i for i, n in enumerate(self.joint_names)}
        for name in self.joint_names:
            mult, off, j = 1.0, 0.0, name
            for _ in range(len(joints) + 1):  # follow mimic chains to their leader
                if j not in lead_of:
                    break
                target, m, o = lead_of[j]
                mult, off, j = mult * m, off * m + o, target
            else:
                raise HandDescriptionError(f"{where}: <joint name={name!r}>: <mimic> chain loops")
            if j not in leaders:
                raise HandDescriptionError(
                    f"{where}: <joint name={name!r}>: mimics {j!r}, which is not an actuated joint"
                )
            self.ratio[index[name], leaders.index(j)] = mult
            self.offset[index[name]] = off
        lower, upper = np.full(self.dofs, -np.pi), np.full(self.dofs, np.pi)
        for i, name in enumerate(leaders):
            el = joints[name]
            limit = el.find("limit")
            if el.get("type") != "continuous":
                if limit is None or limit.get("lower") is None or limit.get("upper") is None:
                    raise HandDescriptionError(f"{where}: <joint name={name!r}>: needs <limit lower= upper=>")
                lower[i], upper[i] = float(limit.get("lower")), float(limit.get("upper"))
                if not lower[i] <= upper[i]:
                    raise HandDescriptionError(f"{where}: <joint name={name!r}>: limit lower > upper")
        # a DOF's range is also bounded by the joints that mimic it
        for r, name in enumerate(self.joint_names):
            el = joints[name]
            limit = el.find("limit")
            if name in leaders or limit is None or limit.get("lower") is None:
                continue
            d = int(np.flatnonzero(self.ratio[r])[0])
            m, o = self.ratio[r, d], self.offset[r]
            lo, hi = sorted(((float(limit.get("lower")) - o) / m, (float(limit.get("upper")) - o) / m))
            lower[d], upper[d] = max(lower[d], lo), min(upper[d], hi)
        self.lower, self.upper = lower, upper
        open_q = np.clip(np.zeros(self.dofs), lower, upper)
        for name, value in self.desc.open_joints.items():
            if name not in leaders:
                raise HandDescriptionError(
                    f"{where}: open_joints: {name!r} is not an actuated, non-mimic joint of the URDF"
                )
            open_q[leaders.index(name)] = np.clip(value, lower[leaders.index(name)], upper[leaders.index(name)])
        self.open_q = open_q

    def _mesh_geometry(self, el: ET.Element, where: str, link: str):
        import coal
        import trimesh

        filename = el.get("filename", "")
        rel = filename.split("://", 1)[-1]
        candidates = [
            Path(self.desc.mesh_dir) / rel,
            Path(self.desc.mesh_dir) / rel.split("/", 1)[-1],
            Path(self.desc.mesh_dir) / Path(rel).name,
        ]
        path = next((p for p in candidates if p.is_file()), None)
        if path is None:
            raise HandDescriptionError(
                f"{where}: <link name={link!r}> collision mesh {filename!r} not found under {self.desc.mesh_dir}"
            )
        mesh = trimesh.load(path, force="mesh")
        scale = [float(v) for v in el.get("scale", "1 1 1").split()]
        hull = trimesh.Trimesh(mesh.vertices * scale, mesh.faces).convex_hull
        bvh = coal.BVHModelOBBRSS()
        bvh.beginModel(len(hull.faces), len(hull.vertices))
        bvh.addVertices(np.asarray(hull.vertices, dtype=np.float64))
        bvh.addTriangles(np.asarray(hull.faces, dtype=np.int32))
        bvh.endModel()
        centre = hull.bounds.mean(axis=0)
        return bvh, centre, float(np.linalg.norm(hull.extents) / 2.0)

    def _collision_shapes(self, where: str) -> list[CollisionShape]:
        import coal

        shapes = []
        for name, link in self.links.items():
            elements = link.findall("collision") or link.findall("visual")
            for c in elements:
                geo = c.find("geometry")
                if geo is None or len(geo) == 0:
                    raise HandDescriptionError(f"{where}: <link name={name!r}>: <{c.tag}> without <geometry>")
                g = geo[0]
                local = origin_matrix(c.find("origin"))
                try:
                    if g.tag == "box":
                        size = np.array([float(v) for v in g.get("size").split()])
                        shapes.append(
                            CollisionShape(name, coal.Box(*size), local, float(np.linalg.norm(size) / 2), "box")
                        )
                    elif g.tag == "cylinder":
                        r, length = float(g.get("radius")), float(g.get("length"))
                        shapes.append(
                            CollisionShape(
                                name, coal.Cylinder(r, length), local, float(np.hypot(r, length / 2)), "cylinder"
                            )
                        )
                    elif g.tag == "sphere":
                        r = float(g.get("radius"))
                        shapes.append(CollisionShape(name, coal.Sphere(r), local, r, "sphere"))
                    elif g.tag == "mesh":
                        bvh, centre, radius = self._mesh_geometry(g, where, name)
                        shapes.append(CollisionShape(name, bvh, local, radius, "mesh", centre))
                    else:
                        raise HandDescriptionError(f"{where}: <link name={name!r}>: unsupported geometry <{g.tag}>")
                except (TypeError, ValueError, AttributeError) as exc:
                    raise HandDescriptionError(
                        f"{where}: <link name={name!r}>: bad <{g.tag}> attributes: {exc}"
                    ) from exc
        return shapes

    def _path_to_palm(self, link: str, where: str) -> tuple[str, ...]:
        path = [link]
        while path[-1] != self.desc.palm_link:
            joint = self._child_to_joint.get(path[-1])
            if joint is None:
                raise HandDescriptionError(
                    f"{where}: finger link {link!r} is not below the palm link {self.desc.palm_link!r}"
                )
            path.append(joint.find("parent").get("link"))
        return tuple(path[:-1])  # tip first, palm excluded

    # ------------------------------------------------------------------ kinematics

    def joint_vector(self, q: np.ndarray) -> np.ndarray:
        """URDF joint values (B, J) in :attr:`joint_names` order from DOF vectors (B, dofs)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        if q.shape[1] != self.dofs:
            raise ValueError(f"{self.name} hand has {self.dofs} DOF, got {q.shape[1]}")
        return q @ self.ratio.T + self.offset

    def joint_values(self, q: np.ndarray) -> dict[str, float]:
        """Every URDF joint's value by name (couplings included) for one DOF vector."""
        return {n: float(v) for n, v in zip(self.joint_names, self.joint_vector(q)[0])}

    def link_poses(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Poses (B, 4, 4) in the palm frame of the palm, fingertip and collision links."""
        return self.frames(q, self._frame_names)

    def frames(self, q: np.ndarray, links) -> dict[str, np.ndarray]:
        """Poses (B, 4, 4) in the palm frame of these links for DOF vectors (B, dofs)."""
        out = self.kinematics.forward(self.joint_vector(q), sorted(set(links) | {self.desc.palm_link}))
        palm = out[self.desc.palm_link]
        if self.kinematics.links[0] != self.desc.palm_link and not np.allclose(palm, np.eye(4)):  # the root is at I
            inv = np.linalg.inv(palm)
            out = {n: inv @ m for n, m in out.items()}
        return out

    def pad_frames(self, q: np.ndarray, poses: dict[str, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Pad-sphere centres (B, F, 3) and pad normals (B, F, 3) in the palm frame."""
        poses = poses if poses is not None else self.link_poses(q)
        centres, normals = [], []
        for f in self.fingers:
            m = poses[f.tip_link]
            centres.append(m[:, :3, :3] @ f.pad_center + m[:, :3, 3])
            normals.append(m[:, :3, :3] @ f.pad_normal)
        return np.stack(centres, axis=1), np.stack(normals, axis=1)

    def finger_dofs(self, finger: str) -> np.ndarray:
        """Indices of the DOFs that move a finger's links."""
        rows = [
            self.joint_names.index(self._child_to_joint[link].get("name"))
            for link in self.finger_links[finger]
            if self._child_to_joint[link].get("name") in self.joint_names
        ]
        return np.flatnonzero(np.abs(self.ratio[rows]).sum(axis=0) > 0)

    def shape_poses(self, q: np.ndarray, wrist: np.ndarray) -> np.ndarray:
        """World poses (S, 4, 4) of every collision shape for one DOF vector and wrist pose."""
        poses = self.link_poses(q)
        return np.stack([wrist @ poses[s.link][0] @ s.local for s in self.shapes])
