"""Forward kinematics of a URDF joint tree in numpy: the pose of every link in the root link's frame
for a batch of joint vectors. Torch-free, so a hand stage does not pay torch's import; tests check
it against pytorch-kinematics on every built-in hand.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from scipy.spatial.transform import Rotation

FIXED, REVOLUTE, PRISMATIC = 0, 1, 2
JOINT_KINDS = {"fixed": FIXED, "revolute": REVOLUTE, "continuous": REVOLUTE, "prismatic": PRISMATIC}


class KinematicsError(ValueError):
    """A URDF whose joints do not form one tree of supported joints."""


def origin_matrix(el: ET.Element | None) -> np.ndarray:
    """The 4×4 pose of a URDF ``<origin xyz= rpy=>`` element (identity when there is none)."""
    m = np.eye(4)
    if el is None:
        return m
    xyz = [float(v) for v in el.get("xyz", "0 0 0").split()]
    rpy = [float(v) for v in el.get("rpy", "0 0 0").split()]
    m[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()
    m[:3, 3] = xyz
    return m


def joint_axis(el: ET.Element) -> np.ndarray:
    """A joint's ``<axis xyz=>`` (the URDF default, x, when absent), not normalised."""
    axis_el = el.find("axis")
    return np.array([float(v) for v in (axis_el.get("xyz", "1 0 0") if axis_el is not None else "1 0 0").split()])


@dataclass(frozen=True)
class KinematicTree:
    """Links in depth-first order from the root (a parent always before its children), each with its
    parent, the joint origin that places it, its joint's unit axis and kind, and its column in the
    joint vector (-1 for a fixed joint). Joint columns follow the same depth-first order."""

    links: tuple[str, ...]
    parent: tuple[int, ...]
    origin: np.ndarray  # (L, 4, 4)
    axis: np.ndarray  # (L, 3)
    kind: tuple[int, ...]
    column: tuple[int, ...]
    joint_names: tuple[str, ...]
    _plans: dict = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def from_urdf(cls, root: ET.Element) -> "KinematicTree":
        """The tree of a parsed ``<robot>`` element; raises KinematicsError naming the joint at fault."""
        children: dict[str, list[ET.Element]] = {}
        child_links = set()
        for el in root.findall("joint"):
            name, kind = el.get("name"), el.get("type")
            if kind not in JOINT_KINDS:
                raise KinematicsError(f"<joint name={name!r}>: unsupported type {kind!r}")
            child = el.find("child").get("link")
            if child in child_links:
                raise KinematicsError(f"<joint name={name!r}>: link {child!r} has two parent joints")
            child_links.add(child)
            children.setdefault(el.find("parent").get("link"), []).append(el)
        link_names = [el.get("name") for el in root.findall("link")]
        # the root is the parent of the first joint that is nobody's child, as pytorch-kinematics has it
        roots = [el.find("parent").get("link") for el in root.findall("joint")]
        roots = [n for n in roots if n not in child_links] or [n for n in link_names if n not in child_links]
        if not roots:
            raise KinematicsError("the joints form a loop: no root link")
        links, parent, origin, axis, kind, column, joint_names = (
            [roots[0]],
            [-1],
            [np.eye(4)],
            [np.zeros(3)],
            [0],
            [-1],
            [],
        )

        def visit(link: str, index: int, depth: int) -> None:
            if depth > len(link_names):
                raise KinematicsError("the joints form a loop")
            for el in children.get(link, ()):
                k = JOINT_KINDS[el.get("type")]
                a = joint_axis(el)
                if k != FIXED and not np.linalg.norm(a) > 0:
                    raise KinematicsError(f"<joint name={el.get('name')!r}>: zero <axis>")
                links.append(el.find("child").get("link"))
                parent.append(index)
                origin.append(origin_matrix(el.find("origin")))
                axis.append(a / np.linalg.norm(a) if k != FIXED else np.zeros(3))
                kind.append(k)
                column.append(len(joint_names) if k != FIXED else -1)
                if k != FIXED:
                    joint_names.append(el.get("name"))
                visit(links[-1], len(links) - 1, depth + 1)

        visit(roots[0], 0, 0)
        return cls(
            tuple(links),
            tuple(parent),
            np.array(origin),
            np.array(axis),
            tuple(kind),
            tuple(column),
            tuple(joint_names),
        )

    def forward(self, joints: np.ndarray, wanted: Sequence[str] | None = None) -> dict[str, np.ndarray]:
        """Poses (B, 4, 4) in the root frame of the ``wanted`` links (all by default) for joint
        vectors (B, J) in :attr:`joint_names` order."""
        q = np.atleast_2d(np.asarray(joints, dtype=float))
        if q.shape[1] != len(self.joint_names):
            raise ValueError(f"{len(self.joint_names)} joint values expected, got {q.shape[1]}")
        wanted = self.links if wanted is None else tuple(wanted)
        plan = self._plan(wanted)
        b = len(q)
        local = np.broadcast_to(self.origin[plan.links], (b, len(plan.links), 4, 4)).copy()
        if len(plan.revolute):  # Rodrigues for every revolute joint at once: R = I + sin θ K + (1 − cos θ) K²
            theta = q[:, plan.revolute_columns][..., None, None]
            rot = np.eye(3) + np.sin(theta) * plan.skew + (1.0 - np.cos(theta)) * plan.skew2
            local[:, plan.revolute, :3, :3] = plan.revolute_origin @ rot
        if len(plan.prismatic):
            shift = q[:, plan.prismatic_columns][..., None] * plan.prismatic_axis
            translation = local[:, :, :3, 3]  # a view: one advanced index keeps the axes in place
            translation[:, plan.prismatic] += np.einsum("pij,bpj->bpi", plan.prismatic_origin, shift)
        poses = np.empty_like(local)
        for level, parents in plan.levels:  # a level's parents are all in the levels before it
            poses[:, level] = local[:, level] if parents is None else poses[:, parents] @ local[:, level]
        return {name: poses[:, plan.position[name]].copy() for name in wanted}

    def _plan(self, wanted: tuple[str, ...]) -> "_ForwardPlan":
        plan = self._plans.get(wanted)
        if plan is None:
            plan = self._plans[wanted] = _ForwardPlan.of(self, wanted)
        return plan


@dataclass(frozen=True)
class _ForwardPlan:
    """What :meth:`KinematicTree.forward` needs for one set of wanted links: the links on their paths
    to the root, grouped by depth, and the joints' constant factors."""

    links: np.ndarray  # tree indices of the needed links
    position: dict[str, int]  # a wanted link's position in ``links``
    levels: tuple[tuple[np.ndarray, np.ndarray | None], ...]  # (positions, their parents' positions) by depth
    revolute: np.ndarray
    revolute_columns: np.ndarray
    revolute_origin: np.ndarray  # (r, 3, 3)
    skew: np.ndarray  # (r, 3, 3): the cross-product matrix K of each revolute axis
    skew2: np.ndarray  # K²
    prismatic: np.ndarray
    prismatic_columns: np.ndarray
    prismatic_origin: np.ndarray
    prismatic_axis: np.ndarray

    @classmethod
    def of(cls, tree: KinematicTree, wanted: tuple[str, ...]) -> "_ForwardPlan":
        index = {n: i for i, n in enumerate(tree.links)}
        needed: set[int] = set()
        for name in wanted:
            i = index[name]
            while i >= 0 and i not in needed:
                needed.add(i)
                i = tree.parent[i]
        links = np.array(sorted(needed), dtype=np.int64)
        at = {int(i): k for k, i in enumerate(links)}
        depth = {}
        for i in links.tolist():  # depth-first order: a parent comes before its children
            depth[i] = 0 if tree.parent[i] < 0 else depth[tree.parent[i]] + 1
        levels = []
        for d in range(max(depth.values()) + 1):
            members = [i for i in links.tolist() if depth[i] == d]
            positions = np.array([at[i] for i in members], dtype=np.int64)
            parents = None if d == 0 else np.array([at[tree.parent[i]] for i in members], dtype=np.int64)
            levels.append((positions, parents))
        rev = [i for i in links.tolist() if tree.kind[i] == REVOLUTE]
        pri = [i for i in links.tolist() if tree.kind[i] == PRISMATIC]
        skew = np.array([_cross_matrix(tree.axis[i]) for i in rev]).reshape(-1, 3, 3)
        return cls(
            links,
            {name: at[index[name]] for name in wanted},
            tuple(levels),
            np.array([at[i] for i in rev], dtype=np.int64),
            np.array([tree.column[i] for i in rev], dtype=np.int64),
            tree.origin[rev, :3, :3].reshape(-1, 3, 3),
            skew,
            skew @ skew,
            np.array([at[i] for i in pri], dtype=np.int64),
            np.array([tree.column[i] for i in pri], dtype=np.int64),
            tree.origin[pri, :3, :3].reshape(-1, 3, 3),
            tree.axis[pri].reshape(-1, 3),
        )


def _cross_matrix(axis: np.ndarray) -> np.ndarray:
    x, y, z = axis
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
