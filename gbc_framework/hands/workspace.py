"""Reachable workspaces of a hand's fingers, approximated by spheres (the RLG approximation), and the
hand's aperture, both from batched forward kinematics of random configurations."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Workspaces:
    """Per finger: the sphere (palm frame) holding most of the pad centre's reachable positions."""

    fingers: tuple[str, ...]
    centres: np.ndarray  # (F, 3)
    radii: np.ndarray  # (F,)
    aperture: float  # widest object (m) that fits between two pads
    pad_radius: float  # smallest pad radius

    def sphere(self, finger: str) -> tuple[np.ndarray, float]:
        i = self.fingers.index(finger)
        return self.centres[i], float(self.radii[i])


def finger_workspaces(hand, samples: int = 4096, coverage: float = 95.0, seed: int = 0) -> Workspaces:
    """Sample ``samples`` configurations within the limits; each finger's sphere is centred on the mean
    pad position with the ``coverage`` percentile of distances as radius."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(hand.lower, hand.upper, (samples, hand.dofs))
    centres, normals = hand.pad_frames(q)  # (S, F, 3)
    mean = centres.mean(axis=0)
    radii = np.percentile(np.linalg.norm(centres - mean, axis=2), coverage, axis=0)
    pads = np.array([f.pad_radius for f in hand.fingers])
    widest = 0.0
    pick = rng.choice(samples, size=min(samples, 512), replace=False)
    sub, nsub = centres[pick], normals[pick]
    for i in range(len(hand.fingers)):
        for j in range(i + 1, len(hand.fingers)):
            d = sub[None, :, j] - sub[:, None, i]  # (a, b, 3) from pad i to pad j
            length = np.linalg.norm(d, axis=2)
            u = d / np.maximum(length, 1e-12)[..., None]
            facing = (np.einsum("ak,abk->ab", nsub[:, i], u) > 0.2) & (np.einsum("bk,abk->ab", nsub[:, j], -u) > 0.2)
            if facing.any():  # the widest object two pads that face each other can hold
                widest = max(widest, float(length[facing].max() - pads[i] - pads[j]))
    return Workspaces(tuple(f.name for f in hand.fingers), mean, radii, widest, float(pads.min()))


CUBE_SIDE = 3
"""Pad directions are binned on a cube map: 6 faces × 3 × 3 cells = 54 bins, one bit each in a uint64."""


def _direction_bins(d: np.ndarray) -> np.ndarray:
    """Cube-map bin (0..53) of each unit direction (T, 3)."""
    a = np.abs(d)
    major = np.argmax(a, axis=1)
    rows = np.arange(len(d))
    face = 2 * major + (d[rows, major] < 0)
    other = np.array([[1, 2], [0, 2], [0, 1]])[major]  # the two minor axes
    uv = d[rows[:, None], other] / np.maximum(a[rows, major], 1e-12)[:, None]  # in [-1, 1]
    cell = np.clip(np.floor((uv + 1.0) * 0.5 * CUBE_SIDE), 0, CUBE_SIDE - 1).astype(np.int64)
    return face * CUBE_SIDE * CUBE_SIDE + cell[:, 0] * CUBE_SIDE + cell[:, 1]


def _bin_centres() -> tuple[np.ndarray, float]:
    """Unit centre direction of every bin and the largest angle from a bin's centre to its corners."""
    centres, spread = [], 0.0
    edges = np.linspace(-1.0, 1.0, CUBE_SIDE + 1)
    for face in range(6):
        major, sign = face // 2, (-1.0 if face % 2 else 1.0)
        minor = [a for a in range(3) if a != major]
        for i in range(CUBE_SIDE):
            for j in range(CUBE_SIDE):

                def unit(u, v, major=major, minor=minor, sign=sign):
                    x = np.zeros(3)
                    x[major], x[minor[0]], x[minor[1]] = sign, u, v
                    return x / np.linalg.norm(x)

                c = unit((edges[i] + edges[i + 1]) / 2, (edges[j] + edges[j + 1]) / 2)
                corners = [unit(edges[i + a], edges[j + b]) for a in (0, 1) for b in (0, 1)]
                spread = max(spread, max(np.arccos(np.clip(c @ k, -1, 1)) for k in corners))
                centres.append(c)
    return np.array(centres), float(spread)


@dataclass(frozen=True)
class ReachGrid:
    """A voxel grid over one finger's sampled reach: per cell, a bit per pad-direction bin, set when a
    sample in that cell or a neighbouring one has a pad normal within the pad angle of some direction
    of the bin. An optimistic O(1) test for ranking many palm poses at once (it never rejects a target
    that :meth:`ReachMap.feasible` accepts); the k-d tree test decides."""

    origin: np.ndarray  # (3,) corner of cell (0, 0, 0)
    cell: float
    shape: tuple[int, int, int]
    bits: np.ndarray  # (X*Y*Z,) uint64
    max_angle: float  # the pad half-angle it was built for (rad)

    @classmethod
    def build(cls, positions: np.ndarray, normals: np.ndarray, max_angle: float, cell: float = 0.003) -> "ReachGrid":
        centres, spread = _bin_centres()
        near = normals @ centres.T >= np.cos(min(np.pi, max_angle + spread))  # (S, bins)
        words = np.bitwise_or.reduce(near.astype(np.uint64) << np.arange(len(centres), dtype=np.uint64)[None], axis=1)
        origin = positions.min(axis=0) - 2 * cell
        shape = tuple(int(v) for v in np.ceil((positions.max(axis=0) + 2 * cell - origin) / cell) + 1)
        base = np.floor((positions - origin) / cell).astype(np.int64)
        offsets = np.stack(np.meshgrid(*[[-1, 0, 1]] * 3, indexing="ij"), axis=-1).reshape(
            -1, 3
        )  # a sample covers its neighbours' cells
        flat = np.ravel_multi_index((base[None] + offsets[:, None]).reshape(-1, 3).T, shape)
        order = np.argsort(flat, kind="stable")
        flat, spread_words = flat[order], np.tile(words, len(offsets))[order]
        starts = np.flatnonzero(np.r_[True, flat[1:] != flat[:-1]])
        bits = np.zeros(int(np.prod(shape)), dtype=np.uint64)
        bits[flat[starts]] = np.bitwise_or.reduceat(spread_words, starts)
        return cls(origin, cell, shape, bits, float(max_angle))

    def reachable(self, targets: np.ndarray, directions: np.ndarray) -> np.ndarray:
        """(T,) whether target pad centres with desired pad directions (palm frame) may be reachable."""
        cells = np.floor((targets - self.origin) / self.cell).astype(np.int64)
        inside = ((cells >= 0) & (cells < np.array(self.shape))).all(axis=1)
        flat = np.ravel_multi_index(np.where(inside[:, None], cells, 0).T, self.shape)
        bins = _direction_bins(directions).astype(np.uint64)
        return inside & ((self.bits[flat] >> bins) & np.uint64(1)).astype(bool)


@dataclass(frozen=True)
class ReachMap:
    """Sampled reachable pad centres of one finger (palm frame) with the pad normal and the hand's DOF
    vector of each sample: a finer reachability test than the sphere, and IK starting points."""

    finger: str
    positions: np.ndarray  # (S, 3)
    normals: np.ndarray  # (S, 3)
    q: np.ndarray  # (S, dofs)
    tree: object
    grid: ReachGrid | None = None

    def feasible(
        self, targets: np.ndarray, directions: np.ndarray, tolerance: float, max_angle: float, k: int = 8
    ) -> tuple[np.ndarray, np.ndarray]:
        """For targets/desired pad directions (T, 3) in the palm frame: (T,) reachable within ``tolerance``
        with a pad normal within ``max_angle`` (rad), and the best sample's index (−1 if none)."""
        k = min(k, len(self.positions))
        if self.grid is not None and tolerance <= self.grid.cell and max_angle <= self.grid.max_angle + 1e-12:
            maybe = np.flatnonzero(self.grid.reachable(targets, directions))  # the grid never drops a reachable target
            ok, best = np.zeros(len(targets), dtype=bool), np.full(len(targets), -1)
            if len(maybe):
                ok[maybe], best[maybe] = self._feasible(targets[maybe], directions[maybe], tolerance, max_angle, k)
            return ok, best
        return self._feasible(targets, directions, tolerance, max_angle, k)

    def _feasible(self, targets, directions, tolerance, max_angle, k):
        dist, idx = self.tree.query(targets, k=k, distance_upper_bound=tolerance)
        dist, idx = dist.reshape(len(targets), k), idx.reshape(len(targets), k)
        found = np.isfinite(dist)
        safe = np.where(found, idx, 0)
        cosines = np.einsum("tkj,tj->tk", self.normals[safe], directions)
        cosines = np.where(found, cosines, -2.0)
        best = np.argmax(cosines, axis=1)
        ok = cosines[np.arange(len(targets)), best] >= np.cos(max_angle)
        return ok, np.where(ok, safe[np.arange(len(targets)), best], -1)


def reach_maps(hand, samples: int = 50000, seed: int = 1) -> dict[str, ReachMap]:
    """One :class:`ReachMap` per finger from ``samples`` random configurations within the limits."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    q = rng.uniform(hand.lower, hand.upper, (samples, hand.dofs))
    centres, normals = [], []
    for s in range(0, samples, 4096):
        c, n = hand.pad_frames(q[s : s + 4096])
        centres.append(c)
        normals.append(n)
    centres, normals = np.concatenate(centres), np.concatenate(normals)
    maps = {}
    for i, f in enumerate(hand.fingers):
        # one sample per 1 mm cell and 5° of pad direction: a finger with few DOFs repeats itself
        key = np.concatenate([np.round(centres[:, i] / 0.001), np.round(normals[:, i] / 0.09)], axis=1)
        _, keep = np.unique(key, axis=0, return_index=True)
        keep = np.sort(keep)
        grid = ReachGrid.build(centres[keep, i], normals[keep, i], np.radians(f.pad_angle))
        maps[f.name] = ReachMap(f.name, centres[keep, i], normals[keep, i], q[keep], cKDTree(centres[keep, i]), grid)
    return maps


def meeting_point(maps: dict[str, ReachMap], fingers: list[str], samples: int = 3000, seed: int = 2) -> np.ndarray:
    """The point (palm frame) nearest to the reach of every finger at once (min over points of the
    largest distance to a finger's reachable pad centres): where the fingertips can close on a small part."""
    rng = np.random.default_rng(seed)
    pool = np.concatenate(
        [maps[f].positions[rng.choice(len(maps[f].positions), size=samples // len(fingers))] for f in fingers]
    )
    worst = np.max([maps[f].tree.query(pool)[0] for f in fingers], axis=0)
    return pool[int(np.argmin(worst))]
