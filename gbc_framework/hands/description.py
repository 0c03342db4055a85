"""What a hand is to the placer and planner, beyond its URDF: which links are palm and fingertips,
where each fingertip pad is, and how the hand approaches an object.

A user's hand is a URDF plus a short YAML description (``load_description``); the built-in hands
produce the same record from their DH figures (``dh.describe``), so every hand goes through one
code path. Units: metres, degrees in YAML (radians nowhere in YAML).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from gbc_framework.documents import read_document
from gbc_framework.errors import GBCError


class HandDescriptionError(GBCError):
    """A hand description or its URDF is malformed (the message names the file and element)."""


@dataclass(frozen=True)
class FingerDescription:
    """One finger: the link carrying its pad, the pad's centre point and outward normal in that link's
    frame, the pad's radius (a spherical pad) and the half-angle of the pad around its normal."""

    name: str
    tip_link: str
    pad_point: np.ndarray
    pad_normal: np.ndarray
    pad_radius: float
    pad_angle: float = 60.0  # degrees

    @property
    def pad_center(self) -> np.ndarray:
        """Centre of the pad's sphere in the tip link's frame (what IK places)."""
        return self.pad_point - self.pad_radius * self.pad_normal


@dataclass(frozen=True)
class HandDescription:
    """A hand: URDF text, palm link, fingers, the approach point/direction in the palm frame, and an
    optional open posture (joint name → value) used before closing on the object."""

    name: str
    urdf: str
    palm_link: str
    fingers: tuple[FingerDescription, ...]
    approach_point: np.ndarray
    approach_direction: np.ndarray
    source: str = "built-in"
    description: str = ""
    open_joints: Mapping[str, float] = field(default_factory=dict)
    mesh_dir: str = ""  # where relative mesh filenames of the URDF are resolved
    fingertip_force: float | None = None
    """The force (N) a fingertip can press with: the physics check caps each joint's torque at this force
    times the joint's distance to the fingertip. ``None``: the URDF's ``<limit effort>``."""


_TOP_KEYS = {
    "name",
    "urdf",
    "palm_link",
    "fingers",
    "approach_point",
    "approach_direction",
    "description",
    "open_joints",
    "mesh_dir",
    "fingertip_force",
}
_FINGER_KEYS = {"name", "tip_link", "pad_point", "pad_normal", "pad_radius", "pad_angle"}


def _vector(value: Any, where: str, path: Path) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        v = np.zeros(0)
    if v.shape != (3,) or not np.isfinite(v).all():
        raise HandDescriptionError(f"{path}: {where}: expected 3 numbers, got {value!r}")
    return v


def _unit(value: Any, where: str, path: Path) -> np.ndarray:
    v = _vector(value, where, path)
    n = np.linalg.norm(v)
    if not n > 0:
        raise HandDescriptionError(f"{path}: {where}: must be a non-zero direction")
    return v / n


def resolve_package_path(ref: str, base: Path) -> Path:
    """``package://<dist>/<rest>`` → the file in an installed distribution (cmeel ``share/<dist>/`` or a
    top-level ``<dist>/`` folder); any other string is a path relative to ``base``."""
    if not ref.startswith("package://"):
        return (base / ref).resolve()
    import importlib.metadata as metadata

    dist, _, rest = ref[len("package://") :].partition("/")
    try:
        d = metadata.distribution(dist)
    except metadata.PackageNotFoundError:
        raise FileNotFoundError(f"{ref}: the Python package {dist!r} is not installed") from None
    for candidate in (f"cmeel.prefix/share/{dist}/{rest}", f"{dist}/{rest}", f"{dist.replace('-', '_')}/{rest}"):
        path = Path(str(d.locate_file(candidate)))
        if path.exists():
            return path
    raise FileNotFoundError(f"{ref}: not found in the installed package {dist!r}")


def load_description(path: str | Path) -> HandDescription:
    """Parse a hand description YAML (its URDF file is relative to the YAML) and check its fields; the
    URDF itself is checked when the hand is built (:func:`.loading.load_hand`)."""
    path = Path(path)
    data = read_document(path, "hand description", HandDescriptionError)
    if not isinstance(data, dict):
        raise HandDescriptionError(f"{path}: a hand description is a mapping with keys {sorted(_TOP_KEYS)}")
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise HandDescriptionError(f"{path}: unknown key(s) {sorted(unknown)}; allowed: {sorted(_TOP_KEYS)}")
    for key in ("name", "urdf", "palm_link", "fingers", "approach_direction"):
        if key not in data:
            raise HandDescriptionError(f"{path}: missing key {key!r}")
    try:
        urdf_path = resolve_package_path(str(data["urdf"]), path.parent)
        mesh_dir = resolve_package_path(str(data.get("mesh_dir", ".")), path.parent)
    except FileNotFoundError as exc:
        raise HandDescriptionError(f"{path}: urdf: {exc}") from exc
    try:
        urdf = urdf_path.read_text()
    except OSError as exc:
        raise HandDescriptionError(f"{path}: urdf: cannot read {data['urdf']}: {exc.strerror}") from exc
    if not isinstance(data["fingers"], list) or not data["fingers"]:
        raise HandDescriptionError(f"{path}: fingers: expected a non-empty list")
    fingers = []
    for i, f in enumerate(data["fingers"]):
        where = f"fingers[{i}]"
        if not isinstance(f, dict):
            raise HandDescriptionError(f"{path}: {where}: expected a mapping")
        bad = set(f) - _FINGER_KEYS
        if bad:
            raise HandDescriptionError(
                f"{path}: {where}: unknown key(s) {sorted(bad)}; allowed: {sorted(_FINGER_KEYS)}"
            )
        for key in ("name", "tip_link", "pad_normal"):
            if key not in f:
                raise HandDescriptionError(f"{path}: {where}: missing key {key!r}")
        radius = float(f.get("pad_radius", 0.008))
        angle = float(f.get("pad_angle", 60.0))
        if not (0 < radius < 0.1) or not (0 < angle <= 90):
            raise HandDescriptionError(
                f"{path}: {where}: pad_radius must be in (0, 0.1) m and pad_angle in (0, 90] degrees"
            )
        fingers.append(
            FingerDescription(
                str(f["name"]),
                str(f["tip_link"]),
                _vector(f.get("pad_point", [0, 0, 0]), f"{where}.pad_point", path),
                _unit(f["pad_normal"], f"{where}.pad_normal", path),
                radius,
                angle,
            )
        )
    open_joints = data.get("open_joints") or {}
    if not isinstance(open_joints, dict):
        raise HandDescriptionError(f"{path}: open_joints: expected a mapping joint name -> value")
    force = data.get("fingertip_force")
    if force is not None and not (isinstance(force, (int, float)) and 0 < float(force) <= 10_000):
        raise HandDescriptionError(f"{path}: fingertip_force: expected a force in (0, 10000] N, got {force!r}")
    desc = HandDescription(
        name=str(data["name"]),
        urdf=urdf,
        palm_link=str(data["palm_link"]),
        fingers=tuple(fingers),
        approach_point=_vector(data.get("approach_point", [0, 0, 0]), "approach_point", path),
        approach_direction=_unit(data["approach_direction"], "approach_direction", path),
        source=str(path),
        description=str(data.get("description", "")),
        open_joints={str(k): float(v) for k, v in open_joints.items()},
        mesh_dir=str(mesh_dir),
        fingertip_force=None if force is None else float(force),
    )
    return replace(desc, source=str(path))
