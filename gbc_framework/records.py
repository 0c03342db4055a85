"""Frozen records passed between the stages. Units: metres, radians, seconds; arrays are read-only.

Data flows one way: ObjectModel -> Segmentation -> Part/Primitive -> Selection -> ClosureResult
-> HandGrasp -> ApproachPath -> GraspCheck, all collected in a PipelineResult. The hand's records are defined in
:mod:`.hand_records` and importable from here too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import trimesh

from .arrays import frozen_array
from .hand_records import ApproachPath, FingerContact, GraspCheck, GraspPlan, HandGrasp  # noqa: F401  (re-exported)

PRIMITIVE_KINDS: tuple[str, ...] = (
    "box",
    "cylinder",
    "sphere",
    "bent_box",
    "bent_cylinder",
    "tapered_box",
    "tapered_cylinder",
)
"""The paper's 7 superquadric classes; a failed fit has kind ``"unknown"``."""


@dataclass(frozen=True, eq=False)
class CloudInput:
    """How a point cloud became an object's mesh (a surface reconstructed through its points)."""

    points: np.ndarray
    """(N, 3) the input points used, in metres, in file order (points with NaN left out)."""
    point_faces: np.ndarray
    """(N,) the object's face under each input point; -1 for a point on a body left out."""
    face_points: np.ndarray
    """(F,) the input point nearest each face of the object's mesh."""
    unseen_faces: np.ndarray
    """(F,) bool: faces no input point is near (the back of a partial view), never touched by a contact."""
    normals: str
    """Where the points' normals came from: the file, or how they were estimated and oriented."""
    method: str
    """The surface reconstruction, with its settings."""
    partial: bool
    """The cloud does not close around the object (one camera's view): much of the surface is unseen."""
    unseen_fraction: float = 0.0
    """The unseen faces' share of the surface area."""
    dropped: int = 0
    """Points left out because a coordinate was NaN or infinite."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", frozen_array(self.points, shape_tail=(3,), name="points"))
        object.__setattr__(self, "point_faces", frozen_array(self.point_faces, dtype=np.int64, name="point_faces"))
        object.__setattr__(self, "face_points", frozen_array(self.face_points, dtype=np.int64, name="face_points"))
        object.__setattr__(self, "unseen_faces", frozen_array(self.unseen_faces, dtype=bool, name="unseen_faces"))


@dataclass(frozen=True, eq=False)
class ObjectModel:
    """A loaded object: merged-vertex mesh whose faces are the input file's faces, in input order.

    ``mesh.faces[i]`` is input face ``input_faces[i]`` (all of them, ``i`` itself, unless a file
    holds separate bodies and only one is grasped), vertices merged for connectivity only, so every
    per-face label maps back to the file. ``center_of_mass`` is the volume centroid of a watertight
    mesh, the area centroid otherwise; ``torque_scale`` is the largest distance from it to the surface.
    """

    source: Path
    mesh: trimesh.Trimesh
    center_of_mass: np.ndarray
    torque_scale: float
    watertight: bool
    warnings: tuple[str, ...] = ()
    input_faces: np.ndarray | None = None
    input_face_count: int | None = None
    units: str = "m"
    """The unit the input's coordinates were in (``mesh`` is always in metres)."""
    cloud: CloudInput | None = None
    """For a point-cloud input: how its points relate to the reconstructed ``mesh``."""

    def labels_for_input(self, labels: np.ndarray, fill: int = -1) -> np.ndarray:
        """Per-face labels of this mesh in the input file's face order (``fill`` on faces not used)."""
        labels = np.asarray(labels)
        if self.cloud is not None:  # one label per input point: the label of the face under it
            faces = self.cloud.point_faces
            return np.where(faces >= 0, labels[np.maximum(faces, 0)], fill).astype(labels.dtype)
        if self.input_faces is None:
            return labels
        out = np.full(int(self.input_face_count or 0), fill, dtype=labels.dtype)
        out[self.input_faces] = labels
        return out

    def labels_from_input(self, labels: np.ndarray) -> np.ndarray:
        """Per-input-face labels restricted to this mesh's faces (the inverse of labels_for_input)."""
        labels = np.asarray(labels)
        if self.cloud is not None and len(labels) == len(self.cloud.point_faces):
            return labels[self.cloud.face_points]  # each face takes the label of its nearest input point
        if self.input_faces is None or len(labels) != self.input_face_count:
            return labels
        return labels[self.input_faces]

    def seen_faces(self, faces: np.ndarray) -> np.ndarray:
        """Those of ``faces`` near an input point: all, except on the unseen back of a partial point cloud."""
        if self.cloud is None:
            return faces
        return faces[~self.cloud.unseen_faces[faces]]

    @property
    def name(self) -> str:
        return self.source.stem

    @property
    def face_count(self) -> int:
        return int(len(self.mesh.faces))

    @property
    def vertex_count(self) -> int:
        return int(len(self.mesh.vertices))

    @property
    def diagonal(self) -> float:
        """Length of the axis-aligned bounding-box diagonal (m): the object's size scale."""
        return float(np.linalg.norm(self.mesh.extents))


@dataclass(frozen=True, eq=False)
class Segmentation:
    """One part label per input face (labels 0..k-1, every label used), from one segmenter."""

    face_labels: np.ndarray
    method: str
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        labels = frozen_array(self.face_labels, dtype=np.int64, name="face_labels")
        if labels.ndim != 1:
            raise ValueError(f"face_labels must be 1-D, got shape {labels.shape}")
        object.__setattr__(self, "face_labels", labels)

    @property
    def part_count(self) -> int:
        return int(len(np.unique(self.face_labels)))


@dataclass(frozen=True, eq=False)
class Part:
    """One segment of the object: its input faces and size figures."""

    label: int
    face_ids: np.ndarray
    area: float
    centroid: np.ndarray
    extents: np.ndarray
    """Side lengths (m) of the part's oriented bounding box, largest first."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "face_ids", frozen_array(self.face_ids, dtype=np.int64, name="face_ids"))
        object.__setattr__(self, "centroid", frozen_array(self.centroid, shape_tail=(3,), name="centroid"))
        object.__setattr__(self, "extents", frozen_array(self.extents, shape_tail=(3,), name="extents"))

    def submesh(self, obj: ObjectModel) -> trimesh.Trimesh:
        """The part's faces as a mesh of their own (vertices re-indexed)."""
        return obj.mesh.submesh([self.face_ids], append=True, repair=False)


@dataclass(frozen=True, eq=False)
class Primitive:
    """A shape primitive fitted to one part: a (possibly tapered or bent) superquadric.

    ``sizes`` are the semi-axes a1, a2, a3 (m) along the primitive frame's x, y, z; ``pose`` maps
    primitive-frame points to object coordinates. ``epsilon`` = (ε1, ε2); ``taper`` = (Kx, Ky);
    ``bend`` = (curvature k in 1/m, bending-plane angle α in rad). ``kind`` is one of
    PRIMITIVE_KINDS or ``"unknown"`` when the fit failed (``reason`` says why).
    """

    part_label: int
    kind: str
    sizes: np.ndarray
    pose: np.ndarray
    epsilon: tuple[float, float] = (1.0, 1.0)
    taper: tuple[float, float] = (0.0, 0.0)
    bend: tuple[float, float] = (0.0, 0.0)
    residual: float = float("nan")
    chamfer_rel: float = float("nan")
    fit_seconds: float = 0.0
    margins: Mapping[str, float] = field(default_factory=dict)
    reason: str = ""
    method: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "sizes", frozen_array(self.sizes, shape_tail=(3,), name="sizes"))
        object.__setattr__(self, "pose", frozen_array(self.pose, shape_tail=(4, 4), name="pose"))
        if self.kind not in PRIMITIVE_KINDS + ("unknown",):
            raise ValueError(f"primitive kind {self.kind!r} is not one of {', '.join(PRIMITIVE_KINDS)} or 'unknown'")

    def parameters(self) -> np.ndarray:
        """The 15 superquadric parameters (see :mod:`gbc_framework.superquadric`)."""
        from .superquadric import model_parameters

        return model_parameters(self.sizes, self.epsilon, self.taper, self.bend, self.pose)

    def sample_surface(self, count: int, rng: np.random.Generator | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``count`` area-uniform points on the fitted surface, with outward normals (object frame)."""
        from .superquadric import sample_model_surface

        if self.kind == "unknown":
            raise ValueError(f"part {self.part_label} has no fitted primitive ({self.reason})")
        return sample_model_surface(self.parameters(), count, rng or np.random.default_rng(0))

    def to_mesh(self) -> trimesh.Trimesh:
        """A triangle mesh of the fitted surface, for pictures."""
        from .superquadric import superquadric_mesh

        if self.kind == "unknown":
            raise ValueError(f"part {self.part_label} has no fitted primitive ({self.reason})")
        return superquadric_mesh(self.parameters())


@dataclass(frozen=True, eq=False)
class Selection:
    """The part chosen for grasping, with the score each part got (higher = more graspable).

    ``ranking`` lists the parts to try, best first (``part_label`` first), and may end with parts the
    selector scored 0 but that can still be grasped; a selector that gives none leaves it empty and
    :meth:`ranked` orders the scored parts by score."""

    part_label: int
    scores: Mapping[int, float]
    method: str
    info: Mapping[str, Any] = field(default_factory=dict)
    ranking: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "ranking", tuple(int(k) for k in self.ranking))
        if self.ranking and self.ranking[0] != self.part_label:
            raise ValueError(f"ranking starts with part {self.ranking[0]}, not the chosen part {self.part_label}")
        if len(set(self.ranking)) != len(self.ranking):
            raise ValueError("ranking names a part twice")

    def ranked(self) -> tuple[int, ...]:
        """The parts to try, best first: ``ranking``, else the chosen part then the others with a
        positive score, by decreasing score."""
        if self.ranking:
            return self.ranking
        others = sorted(
            (k for k, v in self.scores.items() if k != self.part_label and v > 0), key=lambda k: -self.scores[k]
        )
        return (self.part_label, *others)


@dataclass(frozen=True, eq=False)
class ContactGrasp:
    """n point contacts with friction on the chosen part and their exact force-closure verdict.

    ``normals`` point out of the object; ``cone_edges`` (n, m, 3) are the linearized friction-cone
    force directions (pointing into the object, unit normal component). ``force_closure`` and
    ``epsilon`` (Ferrari–Canny L1, torques scaled by ``torque_scale``) come from the exact test in
    :mod:`gbc_framework.wrench`, whatever method proposed the contacts.
    """

    points: np.ndarray
    normals: np.ndarray
    mu: float
    cone_edges: np.ndarray
    force_closure: bool
    epsilon: float
    quality: Mapping[str, float] = field(default_factory=dict)
    method: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", frozen_array(self.points, shape_tail=(3,), name="points"))
        object.__setattr__(self, "normals", frozen_array(self.normals, shape_tail=(3,), name="normals"))
        object.__setattr__(self, "cone_edges", frozen_array(self.cone_edges, name="cone_edges"))
        if len(self.points) != len(self.normals):
            raise ValueError("points and normals must have the same length")

    @property
    def fingers(self) -> int:
        return int(len(self.points))

    @property
    def cone_edge_count(self) -> int:
        return int(self.cone_edges.shape[1]) if self.cone_edges.ndim == 3 else 0


@dataclass(frozen=True, eq=False)
class ClosureResult:
    """What the closure stage found: grasps ranked best first (maybe none) and, if none, why."""

    grasps: tuple[ContactGrasp, ...]
    method: str
    reason: str = ""
    stats: Mapping[str, Any] = field(default_factory=dict)

    @property
    def best(self) -> ContactGrasp | None:
        return self.grasps[0] if self.grasps else None

    @property
    def found(self) -> bool:
        return bool(self.grasps) and self.grasps[0].force_closure


@dataclass(frozen=True, eq=False)
class PluginInfo:
    """Which plugin ran a stage, who provides it and with what parameters."""

    stage: str
    name: str
    provider: str
    version: str
    params: Mapping[str, Any]


@dataclass(frozen=True, eq=False)
class Provenance:
    """Enough to reproduce a run: versions, the validated config, the seed, plugin load failures."""

    gbc_version: str
    python: str
    platform: str
    seed: int
    config: Mapping[str, Any]
    plugins: tuple[PluginInfo, ...]
    plugin_errors: tuple[Mapping[str, str], ...] = ()
    packages: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class PipelineResult:
    """Everything one pipeline run produced for one object, with per-stage wall times (s)."""

    object: ObjectModel
    segmentation: Segmentation
    parts: tuple[Part, ...]
    primitives: tuple[Primitive, ...]
    selection: Selection
    closure: ClosureResult
    hand: HandGrasp | None
    approach: ApproachPath | None
    timings: Mapping[str, float]
    provenance: Provenance
    warnings: tuple[str, ...] = ()
    grasped_part: int | None = None
    """The part the grasp is on: the selector's choice, or the next ranked part that worked."""
    passed_over: tuple[Mapping[str, Any], ...] = ()
    """Ranked parts tried before (or, when none worked, besides) it: ``{"part", "reason"}``."""
    hand_grasps: tuple[GraspPlan, ...] = ()
    """The hand grasps on that part, ranked, each with its approach and check: :attr:`hand`,
    :attr:`approach` and :attr:`check` are the first one's (empty without a hand stage, or when it found none)."""
    check: GraspCheck | None = None
    """The physics check of :attr:`hand` (``None`` without a check stage)."""

    @property
    def selected_part(self) -> Part:
        """The part the grasp is on (:attr:`grasped_part`, by default the selector's choice)."""
        label = self.selection.part_label if self.grasped_part is None else self.grasped_part
        return next(p for p in self.parts if p.label == label)

    @property
    def success(self) -> bool:
        """A force-closure grasp was found (and, when a hand, approach or check stage ran, it succeeded too)."""
        ok = self.closure.found
        if self.hand is not None:
            ok = ok and self.hand.success
        if self.approach is not None:
            ok = ok and self.approach.found
        if self.check is not None:
            ok = ok and self.check.success
        return ok
