"""Superquadric geometry: superellipsoid inside-outside function with Barr's global deformations.

A model is 15 numbers (:data:`PARAM_NAMES`): semi-axes a1 a2 a3, squareness ε1 (profile along z)
and ε2 (cross-section in xy), tapering Kx Ky along z, circular bending of curvature k (1/m) in the
plane at angle α about z, and a pose (translation t, rotation vector r). Forward, a canonical point
is tapered, then bent, then posed; to evaluate F at a world point it is un-posed, un-bent, then
un-tapered. The bending angle of a point at height z is γ = k·z (arc length z along the bent axis).

Every function broadcasts over leading batch dimensions of the parameters, so a fit can evaluate
all finite-difference perturbations of a model in one call.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import trimesh

PARAM_NAMES = ("a1", "a2", "a3", "e1", "e2", "kx", "ky", "k", "alpha", "tx", "ty", "tz", "rx", "ry", "rz")
A, E1, E2, KX, KY, K, ALPHA, T, R = slice(0, 3), 3, 4, 5, 6, 7, 8, slice(9, 12), slice(12, 15)
TINY_BEND = 1e-9


def rotation_matrices(rotvec: np.ndarray) -> np.ndarray:
    """Rodrigues: rotation vectors (..., 3) → matrices (..., 3, 3)."""
    r = np.asarray(rotvec, dtype=float)
    theta = np.sqrt(np.einsum("...i,...i->...", r, r))
    small = theta < 1e-8
    safe = np.where(small, 1.0, theta)
    s = np.where(small, 1.0 - theta**2 / 6.0, np.sin(safe) / safe)  # sin θ / θ
    c = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)  # (1 - cos θ) / θ²
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    out = np.empty(r.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1.0 - c * (y * y + z * z)
    out[..., 1, 1] = 1.0 - c * (x * x + z * z)
    out[..., 2, 2] = 1.0 - c * (x * x + y * y)
    out[..., 0, 1] = c * x * y - s * z
    out[..., 1, 0] = c * x * y + s * z
    out[..., 0, 2] = c * x * z + s * y
    out[..., 2, 0] = c * x * z - s * y
    out[..., 1, 2] = c * y * z - s * x
    out[..., 2, 1] = c * y * z + s * x
    return out


def model_parameters(sizes, epsilon, taper, bend, pose) -> np.ndarray:
    """Pack record fields (semi-axes, (ε1, ε2), (Kx, Ky), (k, α), pose 4×4) into the 15-vector."""
    p = np.zeros(15)
    p[A] = sizes
    p[E1], p[E2] = epsilon
    p[KX], p[KY] = taper
    p[K], p[ALPHA] = bend
    pose = np.asarray(pose, dtype=float)
    p[T] = pose[:3, 3]
    p[R] = rotation_vector(pose[:3, :3])
    return p


def rotation_vector(matrix: np.ndarray) -> np.ndarray:
    """Inverse of :func:`rotation_matrices` for one matrix. Poses repeat (the catalogue's parts are
    attached with five rotations, and converting them took half of a training draw's time), so
    conversions are remembered by the matrix's bytes."""
    return np.array(_rotation_vector(np.ascontiguousarray(matrix, dtype=float).tobytes()))


@lru_cache(maxsize=256)
def _rotation_vector(matrix: bytes) -> tuple[float, float, float]:
    from scipy.spatial.transform import Rotation

    return tuple(Rotation.from_matrix(np.frombuffer(matrix).reshape(3, 3)).as_rotvec())


def _pb(p: np.ndarray, i) -> np.ndarray:
    """Parameter i of a batch (..., 15) shaped to broadcast against points (..., N)."""
    return p[..., i][..., None]


def taper(points: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Barr tapering along z: x·(Kx z/a3 + 1), y·(Ky z/a3 + 1)."""
    x, y, z = points[..., 0], points[..., 1], points[..., 2]
    a3 = _pb(p, 2)
    return np.stack([x * (_pb(p, KX) * z / a3 + 1.0), y * (_pb(p, KY) * z / a3 + 1.0), z], axis=-1)


def untaper(points: np.ndarray, p: np.ndarray) -> np.ndarray:
    x, y, z = points[..., 0], points[..., 1], points[..., 2]
    a3 = _pb(p, 2)
    fx = _pb(p, KX) * z / a3 + 1.0
    fy = _pb(p, KY) * z / a3 + 1.0
    return np.stack([x / _nonzero(fx), y / _nonzero(fy), z], axis=-1)


def bend(points: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Circular bending of the z axis toward direction (cos α, sin α): γ = k·z, radius 1/k."""
    x, y, z = points[..., 0], points[..., 1], points[..., 2]
    k = np.maximum(_pb(p, K), TINY_BEND)
    ca, sa = np.cos(_pb(p, ALPHA)), np.sin(_pb(p, ALPHA))
    r = x * ca + y * sa  # coordinate along the bending direction
    gamma = k * z
    one_minus = 1.0 - r * k  # (1/k - r)·k
    shift = one_minus * 2.0 * np.sin(gamma / 2.0) ** 2 / k  # u - r = (1/k - r)(1 - cos γ)
    zz = one_minus * np.sin(gamma) / k  # (1/k - r) sin γ
    return np.stack([x + ca * shift, y + sa * shift, zz], axis=-1)


def unbend(points: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Inverse of :func:`bend` (numerically stable for small k)."""
    x, y, zb = points[..., 0], points[..., 1], points[..., 2]
    k = np.maximum(_pb(p, K), TINY_BEND)
    ca, sa = np.cos(_pb(p, ALPHA)), np.sin(_pb(p, ALPHA))
    u = x * ca + y * sa
    c = 1.0 / k - u  # distance from the centre of curvature along the bending direction
    rho = np.hypot(zb, c)
    # the fold: on the bending line beyond the centre of curvature (zb = 0, c ≤ 0) a point has two
    # preimages, half a turn up and down the axis; NaN there, which callers read as no answer
    near = rho + c
    fold = near <= 0.0
    r = np.where(fold, np.nan, u - zb**2 / np.where(fold, 1.0, near))  # = 1/k - rho, without cancellation
    gamma = np.arctan2(zb * k, 1.0 - u * k)
    z = gamma / k
    back = u - r
    return np.stack([x - ca * back, y - sa * back, z], axis=-1)


def to_canonical(points: np.ndarray, p: np.ndarray, bent: bool = True, tapered: bool = True) -> np.ndarray:
    """World points (N, 3) → canonical superellipsoid frame for each model in the batch (..., N, 3).

    ``bent=False`` / ``tapered=False`` skip a deformation known to be zero (rigid fits)."""
    rot = rotation_matrices(p[..., R])  # (..., 3, 3)
    local = (points - p[..., None, T]) @ rot  # row-vector form of Rᵀ(x - t)
    if bent:
        local = unbend(local, p)
    if tapered:
        local = untaper(local, p)
    return local


def from_canonical(points: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Canonical points → world, for one model ``p`` (15,)."""
    rot = rotation_matrices(p[R])
    return bend(taper(points, p), p) @ rot.T + p[T]


def log_inside_outside(canonical: np.ndarray, p: np.ndarray) -> np.ndarray:
    """log F of the superellipsoid at canonical points (stable for any ε, no overflow)."""
    a = p[..., A][..., None, :]
    lq = np.log(np.abs(canonical / a) + 1e-300)
    e1, e2 = _pb(p, E1), _pb(p, E2)
    lxy = np.logaddexp(lq[..., 0] * (2.0 / e2), lq[..., 1] * (2.0 / e2)) * (
        e2 / e1
    )  # log (x^(2/e2) + y^(2/e2))^(e2/e1)
    return np.logaddexp(lxy, lq[..., 2] * (2.0 / e1))


def inside_outside(canonical: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Superellipsoid F at canonical points: < 1 inside, 1 on the surface, > 1 outside."""
    return np.exp(np.minimum(log_inside_outside(canonical, p), 700.0))


def _nonzero(v: np.ndarray) -> np.ndarray:
    return np.where(np.abs(v) < 1e-9, np.where(v < 0, -1e-9, 1e-9), v)


def _spow(v: np.ndarray, e: float) -> np.ndarray:
    return np.sign(v) * np.abs(v) ** e


def _arc_uniform(e: float, sx: float, sy: float, lo: float, hi: float, n: int, closed: bool) -> np.ndarray:
    """Angles θ in [lo, hi] at which the superellipse (sx·C(θ)^e, sy·S(θ)^e) is sampled evenly in arc length.

    The arc is measured on a dense grid even in the direction t of the point (tan θ = |tan t|^(1/e)
    per quadrant), not in θ: for a boxy profile (small e) S(θ)^e leaps from 0 to ~0.5 within the
    first θ step, and a θ grid left the middle of a long flat side without samples."""
    t = np.linspace(lo, hi, 4097)
    dense = np.arctan2(_spow(np.sin(t), 1.0 / e), _spow(np.cos(t), 1.0 / e))
    dense = dense + 2.0 * np.pi * np.round((t - dense) / (2.0 * np.pi))  # the same turn as t
    curve = np.stack([sx * _spow(np.cos(dense), e), sy * _spow(np.sin(dense), e)], axis=1)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(curve, axis=0), axis=1))])
    targets = np.linspace(0.0, arc[-1], n + 1 if closed else n)
    theta = np.interp(targets, arc, dense)
    return theta[:-1] if closed else theta


def canonical_surface(p: np.ndarray, n_eta: int = 60, n_omega: int = 96) -> tuple[np.ndarray, np.ndarray]:
    """Grid of canonical surface points (vertices, faces) of the undeformed superellipsoid, spaced
    evenly in arc length along both parameter directions (so flat faces and sharp edges are both
    covered densely, whatever ε)."""
    a1, a2, a3 = float(p[0]), float(p[1]), float(p[2])
    eta = _arc_uniform(float(p[E1]), 0.5 * (a1 + a2), a3, -np.pi / 2, np.pi / 2, n_eta, closed=False)
    omega = _arc_uniform(float(p[E2]), a1, a2, -np.pi, np.pi, n_omega, closed=True)
    eta = eta[1:-1]  # the poles are added as single vertices below
    et, om = np.meshgrid(eta, omega, indexing="ij")
    ce, se = _spow(np.cos(et), p[E1]), _spow(np.sin(et), p[E1])
    co, so = _spow(np.cos(om), p[E2]), _spow(np.sin(om), p[E2])
    rings = np.stack([a1 * ce * co, a2 * ce * so, a3 * se], axis=-1).reshape(-1, 3)
    verts = np.vstack([rings, [[0.0, 0.0, -a3], [0.0, 0.0, a3]]])
    n_rings = len(eta)
    south, north = len(rings), len(rings) + 1
    i, j = np.meshgrid(np.arange(n_rings - 1), np.arange(n_omega), indexing="ij")
    a = i * n_omega + j
    b = i * n_omega + (j + 1) % n_omega
    c = (i + 1) * n_omega + (j + 1) % n_omega
    d = (i + 1) * n_omega + j
    j = np.arange(n_omega)
    fan_s = np.stack([np.full(n_omega, south), (j + 1) % n_omega, j], -1)
    top = (n_rings - 1) * n_omega
    fan_n = np.stack([np.full(n_omega, north), top + j, top + (j + 1) % n_omega], -1)
    faces = np.concatenate(
        [np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3), fan_s, fan_n]
    )
    return verts, faces


def superquadric_mesh(p: np.ndarray, n_eta: int = 60, n_omega: int = 96) -> trimesh.Trimesh:
    """A closed triangle mesh of the (deformed, posed) model, for pictures and surface sampling."""
    verts, faces = canonical_surface(p, n_eta, n_omega)
    mesh = trimesh.Trimesh(from_canonical(verts, p), faces, process=False)
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def sample_model_surface(p: np.ndarray, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``count`` area-uniform points on the model's surface and their outward normals."""
    mesh = superquadric_mesh(p)
    pts, faces = trimesh.sample.sample_surface(mesh, count, seed=int(rng.integers(2**31)))
    return np.asarray(pts), mesh.face_normals[faces]
