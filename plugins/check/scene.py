"""A MuJoCo model of one hand grasp: the hand's links, joints and collision shapes as its URDF gives
them, welded to a wrist target the check moves, and the object as a free body made of convex pieces,
held in place by a weld to the world (its support) until the check releases it.

The hand's bodies are gravity-compensated (an arm holds them); only the object feels gravity. Hand
shapes collide with the object only (never with each other or the wrist target). URDF mimic joints
become joint equality constraints, and each actuated DOF gets a position actuator whose force (or
torque) is capped at the hand's stated limit.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from gbc_framework.hands.kinematics import origin_matrix

from .pieces import ObjectBody

HAND_DENSITY = 1000.0
"""kg/m³ of the hand's collision shapes: their inertia only matters against the actuators' stiffness
(an arm carries the hand's weight)."""
HAND_GROUP, OBJECT_GROUP = 1, 2  # contype/conaffinity bits: hand shapes touch the object only


@dataclass(frozen=True)
class GraspScene:
    """The compiled model and the names the simulation needs."""

    model: mujoco.MjModel
    dof_joints: tuple[str, ...]
    """Leader joints in the hand's DOF order; actuator ``i`` drives ``dof_joints[i]``."""
    finger_of_geom: dict[int, str]
    """Hand geom id -> finger name (``"palm"`` for shapes not on a finger)."""
    object_body: int
    palm_body: int
    wrist_mocap: int
    support: int
    """The weld holding the object where it is while the fingers close (a table would): released after."""


def _quat(rotation: np.ndarray) -> list[float]:
    x, y, z, w = Rotation.from_matrix(rotation).as_quat()
    return [float(w), float(x), float(y), float(z)]


def _origin(el: ET.Element | None) -> tuple[list[float], list[float]]:
    m = origin_matrix(el)
    return m[:3, 3].tolist(), _quat(m[:3, :3])


def _hand_geoms(spec: mujoco.MjSpec, body, link: str, hand, mu: float) -> None:
    """The link's collision shapes, as the hand model (and so coal) has them."""
    for shape in (s for s in hand.shapes if s.link == link):
        geom = body.add_geom(
            pos=shape.local[:3, 3].tolist(),
            quat=_quat(shape.local[:3, :3]),
            contype=HAND_GROUP,
            conaffinity=OBJECT_GROUP,
            density=HAND_DENSITY,
        )
        geom.friction = [mu, 0.005, 0.0001]
        g = shape.geometry
        if shape.kind == "box":
            geom.type = mujoco.mjtGeom.mjGEOM_BOX
            geom.size = np.asarray(g.halfSide, float).tolist()
        elif shape.kind == "sphere":
            geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
            geom.size = [float(g.radius), 0.0, 0.0]
        elif shape.kind == "cylinder":
            geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
            geom.size = [float(g.radius), float(g.halfLength), 0.0]
        else:  # a mesh: the convex hull coal uses too
            name = f"hand_mesh_{len(spec.meshes)}"
            spec.add_mesh(name=name, uservert=np.asarray(g.vertices(), dtype=float).ravel().tolist())
            geom.type = mujoco.mjtGeom.mjGEOM_MESH
            geom.meshname = name


def _add_link_body(parent, name: str, pos, quat):
    return parent.add_body(name=name, pos=pos, quat=quat, gravcomp=1.0)


def build_scene(
    hand, obj: ObjectBody, wrist_pose: np.ndarray, mu: float, timestep: float, torsion: float = 0.0
) -> GraspScene:
    """Compile the grasp's model (drives set by :func:`set_drives`); ``torsion`` > 0 gives the object's
    contacts torsional friction (m)."""
    spec = mujoco.MjSpec()
    spec.modelname = f"gbc_check_{hand.name}"
    spec.option.timestep = timestep
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.gravity = [0.0, 0.0, -9.81]
    spec.compiler.degree = False  # joint ranges in radians, as in URDF
    spec.compiler.boundmass = 0.005  # links without shapes (a finger's base) still need some inertia
    spec.compiler.boundinertia = 1e-7
    world = spec.worldbody
    children: dict[str, list[ET.Element]] = {}
    for j in hand.joint_elements.values():
        children.setdefault(j.find("parent").get("link"), []).append(j)

    target = world.add_body(name="wrist_target", mocap=True, pos=wrist_pose[:3, 3].tolist())
    target.quat = _quat(wrist_pose[:3, :3])
    palm = _add_link_body(world, hand.desc.palm_link, wrist_pose[:3, 3].tolist(), _quat(wrist_pose[:3, :3]))
    palm.add_freejoint(name="wrist_free")
    _hand_geoms(spec, palm, hand.desc.palm_link, hand, mu)
    weld = spec.add_equality(type=mujoco.mjtEq.mjEQ_WELD, name1="wrist_target", name2=hand.desc.palm_link)
    weld.objtype = mujoco.mjtObj.mjOBJ_BODY
    weld.solref = [0.004, 1.0]
    weld.data[0:10] = [0.0] * 6 + [1.0, 0.0, 0.0, 0.0]  # anchor at the origin, relative pose identity
    weld.data[10] = 1.0  # torque scale

    stack = [(hand.desc.palm_link, palm)]
    while stack:
        parent_name, parent_body = stack.pop()
        for j in children.get(parent_name, []):
            child = j.find("child").get("link")
            pos, quat = _origin(j.find("origin"))
            body = _add_link_body(parent_body, child, pos, quat)
            kind = j.get("type")
            if kind in ("revolute", "continuous", "prismatic"):
                axis_el = j.find("axis")
                axis = [float(v) for v in (axis_el.get("xyz") if axis_el is not None else "1 0 0").split()]
                joint = body.add_joint(name=j.get("name"), axis=axis, damping=0.05, armature=0.001)
                joint.type = mujoco.mjtJoint.mjJNT_SLIDE if kind == "prismatic" else mujoco.mjtJoint.mjJNT_HINGE
                limit = j.find("limit")
                if kind != "continuous" and limit is not None:
                    joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
                    joint.range = [float(limit.get("lower")), float(limit.get("upper"))]
            _hand_geoms(spec, body, child, hand, mu)
            stack.append((child, body))

    for r, name in enumerate(hand.joint_names):  # couplings: follower = offset + ratio * leader
        if name in hand.dof_joints:
            continue
        d = int(np.flatnonzero(hand.ratio[r])[0])
        eq = spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name1=name, name2=hand.dof_joints[d])
        eq.objtype = mujoco.mjtObj.mjOBJ_JOINT
        eq.data[:5] = [float(hand.offset[r]), float(hand.ratio[r, d]), 0.0, 0.0, 0.0]
        eq.solref = [0.004, 1.0]
    for name in hand.dof_joints:
        act = spec.add_actuator(name=f"drive_{name}", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=1.0, kv=0.0)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-1.0, 1.0]

    body = world.add_body(name="object")
    body.add_freejoint(name="object_free")
    body.explicitinertial = True
    body.mass = float(obj.mass)
    body.ipos = obj.center_of_mass.tolist()
    values, axes = np.linalg.eigh(obj.inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 0] = -axes[:, 0]
    body.inertia = np.maximum(values, 1e-9).tolist()
    body.iquat = _quat(axes)
    for k, (vertices, _faces) in enumerate(obj.pieces):  # MuJoCo takes the hull of each piece's vertices
        spec.add_mesh(name=f"piece_{k}", uservert=np.asarray(vertices, float).ravel().tolist())
        geom = body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"piece_{k}", contype=OBJECT_GROUP, conaffinity=HAND_GROUP
        )
        geom.friction = [mu, torsion, 0.0001]
        geom.condim = 4 if torsion > 0 else 3
        geom.priority = 1  # the object's friction and contact dimension decide its contacts
    hold = spec.add_equality(type=mujoco.mjtEq.mjEQ_WELD, name1="object", name="support")
    hold.objtype = mujoco.mjtObj.mjOBJ_BODY
    hold.data[0:10] = [0.0] * 6 + [1.0, 0.0, 0.0, 0.0]
    hold.data[10] = 1.0
    model = spec.compile()

    finger_links = {link: f for f, chain in hand.finger_links.items() for link in chain}
    finger_of_geom = {}
    for g in range(model.ngeom):
        owner = model.body(model.geom_bodyid[g]).name
        if owner != "object":
            finger_of_geom[g] = finger_links.get(owner, "palm")
    return GraspScene(
        model=model,
        dof_joints=tuple(hand.dof_joints),
        finger_of_geom=finger_of_geom,
        object_body=model.body("object").id,
        palm_body=model.body(hand.desc.palm_link).id,
        wrist_mocap=int(model.body_mocapid[model.body("wrist_target").id]),
        support=model.equality("support").id,
    )


def drive_limits(scene: GraspScene, hand, q: np.ndarray, fingertip_force: float | None) -> np.ndarray:
    """Each DOF's force limit (N·m, or N for a slide): ``fingertip_force`` times the largest distance
    from the joint's axis to a pad it moves, at posture ``q``; without a force, the URDF's ``effort``."""
    if fingertip_force is None:
        limits = [hand.joint_elements[n].find("limit") for n in hand.dof_joints]
        return np.array([float(el.get("effort", 10.0)) if el is not None else 10.0 for el in limits])
    model = scene.model
    data = mujoco.MjData(model)
    for name, value in zip(hand.joint_names, hand.joint_vector(q)[0]):
        data.qpos[model.joint(name).qposadr[0]] = value
    mujoco.mj_kinematics(model, data)
    pads = {}
    for f in hand.fingers:
        tip = model.body(f.tip_link).id
        pads[f.name] = data.xmat[tip].reshape(3, 3) @ f.pad_center + data.xpos[tip]
    limits = np.zeros(hand.dofs)
    for i, name in enumerate(hand.dof_joints):
        j = model.joint(name).id
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE:
            limits[i] = fingertip_force
            continue
        axis, anchor = data.xaxis[j], data.xanchor[j]
        lever = 0.0
        for f in hand.fingers:
            if i in hand.finger_dofs(f.name):
                r = pads[f.name] - anchor
                lever = max(lever, float(np.linalg.norm(r - (r @ axis) * axis)))
        limits[i] = fingertip_force * max(lever, 0.01)
    return limits


def set_drives(scene: GraspScene, limits: np.ndarray, saturation: np.ndarray, damping_time: float) -> None:
    """Position drives that reach their force limit ``limits[i]`` at a position error ``saturation[i]``."""
    model = scene.model
    for i in range(model.nu):
        kp = float(limits[i] / saturation[i])
        model.actuator_gainprm[i, 0] = kp
        model.actuator_biasprm[i, 1] = -kp
        model.actuator_biasprm[i, 2] = -kp * damping_time
        model.actuator_forcerange[i] = [-float(limits[i]), float(limits[i])]


def sliding_dofs(scene: GraspScene, hand) -> np.ndarray:
    """Which of the hand's DOFs slide (metres) rather than turn (radians)."""
    model = scene.model
    return np.array([model.jnt_type[model.joint(n).id] == mujoco.mjtJoint.mjJNT_SLIDE for n in hand.dof_joints])


def pressing_direction(scene: GraspScene, hand, q: np.ndarray, contacts: dict[str, np.ndarray]) -> np.ndarray:
    """The DOF motion (per finger, its largest component 1) that pushes each fingertip pad into the
    object at posture ``q``: the pad's Jacobian transposed, applied to the inward surface normal of the
    finger's contact (``contacts``: finger -> outward normal, object frame), else to the pad's normal."""
    model = scene.model
    data = mujoco.MjData(model)
    for name, value in zip(hand.joint_names, hand.joint_vector(q)[0]):
        data.qpos[model.joint(name).qposadr[0]] = value
    mujoco.mj_forward(model, data)
    columns = np.array([model.jnt_dofadr[model.joint(n).id] for n in hand.joint_names])
    out = np.zeros(hand.dofs)
    jac = np.zeros((3, model.nv))
    for f in hand.fingers:
        tip = model.body(f.tip_link).id
        rotation = data.xmat[tip].reshape(3, 3)
        pad = rotation @ f.pad_center + data.xpos[tip]
        push = -contacts[f.name] if f.name in contacts else rotation @ f.pad_normal
        mujoco.mj_jac(model, data, jac, None, pad, tip)
        motion = (jac[:, columns].T @ push) @ hand.ratio  # URDF joints -> DOFs through the couplings
        mine = np.zeros(hand.dofs)
        own = hand.finger_dofs(f.name)
        mine[own] = motion[own]
        largest = float(np.abs(mine).max())
        if largest > 1e-9:
            out += mine / largest
    return out
