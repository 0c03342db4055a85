"""Vectorized Proposition 1 (Sahbani & El-Khoury 2009): wrench bases of n−1 contacts and the test of
n-th contacts against them.

If B is a 6×6 basis of primitive wrenches of the first n−1 contacts and γ is a primitive wrench of
an n-th contact with β = B⁻¹γ < 0 (every component strictly), then γ + Σ (−βᵢ) bᵢ = 0 is a strictly
positive combination of 7 vectors spanning R⁶ that sums to zero, so the grasp is force closure. The
test is sufficient, not necessary. Soundness only needs *some* non-negative combination g of the
n-th contact's cone edges with B⁻¹g < 0, and any basis of the n−1 contacts' wrenches, so this
module goes beyond a single edge and a single basis:

* ``pairs``: besides each edge, the best point of every segment between two edges of the n-th cone
  is tested (an explicit non-negative combination, so the verdict stays sound);
* several bases per (n−1)-set: greedy maximum-volume bases started from different wrenches;
* :func:`certify_grasps`: each finger of a given grasp plays the n-th role in turn.

All functions work on stacks of arrays (no Python loop per candidate).
"""

from __future__ import annotations

import numpy as np

from gbc_framework.wrench import may_be_force_closure, separated_from_origin

BETA_TOLERANCE = 1e-9
"""β components must be below −BETA_TOLERANCE (relative to |γ|) to count as strictly negative."""

MIN_BASIS_VOLUME = 1e-12


def greedy_bases(wrenches: np.ndarray, first: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Greedy maximum-volume choice of 6 wrenches from each group (pivoted Gram–Schmidt).

    ``wrenches`` (G, K, 6); ``first`` (G,) forces the first pivot (to get different bases from one
    group). Returns the chosen indices (G, 6) and |det B| (G,), the volume of the parallelotope they
    span: the paper's basis-volume quality.
    """
    w = np.asarray(wrenches, dtype=float)
    g = w.shape[0]
    residual = w.copy()
    old = np.seterr(
        invalid="ignore", over="ignore", divide="ignore"
    )  # a rank-deficient group ends with volume 0 or NaN
    norms = np.einsum("gkd,gkd->gk", w, w)
    rows = np.arange(g)
    chosen = np.empty((g, 6), dtype=np.int64)
    volume = np.ones(g)
    for step in range(6):
        j = first if (step == 0 and first is not None) else np.argmax(norms, axis=1)
        chosen[:, step] = j
        length = np.sqrt(np.maximum(norms[rows, j], 0.0))
        volume *= length
        norms[rows, j] = -np.inf
        if step == 5:
            break
        unit = residual[rows, j] / np.maximum(length, 1e-300)[:, None]
        proj = np.matmul(residual, unit[:, :, None])[..., 0]  # (G, K)
        residual -= proj[:, :, None] * unit[:, None, :]
        norms -= proj * proj
    np.seterr(**old)
    return chosen, np.nan_to_num(volume, nan=0.0, posinf=0.0)


def basis_inverses(wrenches: np.ndarray, n_bases: int) -> tuple[np.ndarray, np.ndarray]:
    """Up to ``n_bases`` well-spread bases per group and their inverses.

    ``wrenches`` (G, K, 6) → inverses (G, n_bases, 6, 6) and volumes (G, n_bases). Basis b starts
    its greedy choice from wrench ``b·K / n_bases`` (b = 0 uses the unconstrained greedy start), so
    the bases cover different parts of the cone of the n−1 contacts' wrenches. Degenerate bases get
    volume 0 and an all-zero inverse (which accepts nothing).
    """
    w = np.asarray(wrenches, dtype=float)
    g, k, _ = w.shape
    inverses = np.zeros((g, n_bases, 6, 6))
    volumes = np.zeros((g, n_bases))
    for b in range(n_bases):
        first = None if b == 0 else np.full(g, (b * k) // n_bases)
        idx, vol = greedy_bases(w, first)
        basis = np.take_along_axis(w, idx[:, :, None], axis=1).transpose(0, 2, 1)  # (G, 6, 6) columns
        ok = np.isfinite(vol) & (vol > MIN_BASIS_VOLUME)
        if ok.any():
            ok[ok] = np.abs(np.linalg.det(basis[ok])) > MIN_BASIS_VOLUME  # |det B| itself, not the greedy estimate
        if ok.any():
            inverses[ok, b] = np.linalg.inv(basis[ok])
        volumes[:, b] = np.where(ok, vol, 0.0)
    return inverses, volumes


_PAIRS: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _pairs(m: int) -> tuple[np.ndarray, np.ndarray]:
    if m not in _PAIRS:
        _PAIRS[m] = np.triu_indices(m, 1)
    return _PAIRS[m]


def cone_margins(beta: np.ndarray, pairs: bool) -> np.ndarray:
    """Largest certified margin per candidate cone: max over tested combinations g of min_i(−β_i(g)).

    ``beta`` (..., m, 6) holds B⁻¹ applied to each of the cone's m edges (normalised edges). A
    margin > BETA_TOLERANCE certifies force closure. With ``pairs``, every segment between two
    edges is tested at the middle of its feasible interval {t ∈ [0, 1] : t·β_j + (1−t)·β_k < 0}
    (an explicit non-negative combination of edges, so the certificate stays sound).
    """
    single = (-beta).min(axis=-1).max(axis=-1)
    if not pairs:
        return single
    j, k = _pairs(beta.shape[-2])
    ck = beta[..., k, :]
    d = beta[..., j, :] - ck  # combination t·β_j + (1−t)·β_k = β_k + t·d
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = ck / -d
    lo = np.where(d < 0, bound, 0.0).max(axis=-1)  # ≥ 0
    hi = np.where(d > 0, bound, 1.0).min(axis=-1)  # ≤ 1
    t = np.where(lo < hi, 0.5 * (lo + hi), 0.5)  # always in [0, 1]
    ck += t[..., None] * d
    pair = (-ck).min(axis=-1).max(axis=-1)
    return np.maximum(single, pair)


def _chunks(total: int, first: int, largest: int):
    """Slices of growing size (first, 2·first, … up to largest): cheap early exits, big later batches."""
    start, size = 0, first
    while start < total:
        yield slice(start, min(start + size, total))
        start += size
        size = min(2 * size, largest)


def scan_candidates(
    inverses: np.ndarray,
    unit_edges: np.ndarray,
    pairs: bool,
    order: np.ndarray,
    need: int,
    first_chunk: int = 256,
    chunk: int = 4096,
    single: bool = True,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Test candidates as the n-th contact against the bases of one (n−1)-set, stopping early.

    ``inverses`` (Kb, 6, 6); ``unit_edges`` (N, m, 6) unit-normalised edge wrenches; candidates are
    visited in ``order``. Phase 1 applies the single-edge test (the paper's) to growing chunks until
    ``need`` candidates are certified; phase 2 (``pairs``) tests edge pairs on the candidates phase
    1 did not certify, again until ``need``; ``single=False`` skips phase 1 (a caller that already
    ran it). Returns certified indices, their margins and the number of candidate tests made.
    """
    hits: list[np.ndarray] = []
    margins: list[np.ndarray] = []
    found = tested = 0
    rejected: list[np.ndarray] = [] if single else [order]
    for sl in _chunks(len(order), first_chunk, chunk) if single else ():
        idx = order[sl]
        tested += len(idx)
        beta = np.einsum("bij,nmj->bnmi", inverses, unit_edges[idx])  # (Kb, c, m, 6)
        margin = cone_margins(beta, False).max(axis=0)
        ok = margin > BETA_TOLERANCE
        hits.append(idx[ok])
        margins.append(margin[ok])
        rejected.append(idx[~ok])
        found += int(ok.sum())
        if found >= need:
            break
    if pairs and found < need:
        rest = np.concatenate(rejected)
        for sl in _chunks(len(rest), first_chunk, chunk):
            idx = rest[sl]
            tested += len(idx)
            beta = np.einsum("bij,nmj->bnmi", inverses, unit_edges[idx])
            margin = cone_margins(beta, True).max(axis=0)
            ok = margin > BETA_TOLERANCE
            hits.append(idx[ok])
            margins.append(margin[ok])
            found += int(ok.sum())
            if found >= need:
                break
    if not hits:
        return np.zeros(0, dtype=np.int64), np.zeros(0), tested
    return np.concatenate(hits), np.concatenate(margins), tested


def single_basis_throughput_test(inverse: np.ndarray, edge_wrenches_t: np.ndarray, m: int) -> np.ndarray:
    """The paper's test at full speed: ``edge_wrenches_t`` (6, N·m) → (N,) accepted (any edge with β < 0).

    Used by the benchmark of candidates per second; same verdict as ``cone_margins(..., pairs=False)``
    with the tolerance applied to unnormalised edges.
    """
    beta = inverse @ edge_wrenches_t  # (6, N*m)
    neg = (beta < -BETA_TOLERANCE).all(axis=0)
    return neg.reshape(-1, m).any(axis=1)


def certify_grasps(
    edge_wrenches: np.ndarray, n_bases: int, pairs: bool, all_roles: bool, chunk: int = 256
) -> np.ndarray:
    """Sufficient force-closure certificate for whole grasps.

    ``edge_wrenches`` (G, n, m, 6). For each grasp, the fingers other than the n-th give bases and the
    n-th finger's cone is tested; with ``all_roles`` each finger takes the n-th role in turn (only
    grasps not yet certified go on to the next role). Returns (G,) True where force closure is
    certified (never True for a grasp that is not force closure). Works in cache-sized chunks.
    """
    w = np.asarray(edge_wrenches, dtype=float)
    g, n, m, _ = w.shape
    ok = np.zeros(g, dtype=bool)
    roles = list(range(n)) if all_roles else [n - 1]
    others_of = [np.array([f for f in range(n) if f != r]) for r in roles]
    for s in range(0, g, chunk):
        block = w[s : s + chunk]
        unit = block / np.linalg.norm(block, axis=-1, keepdims=True)
        flat = unit.reshape(len(block), n * m, 6)
        # necessary conditions (±e_i, then a separating direction from Frank–Wolfe): most
        # non-closure grasps stop here, before any basis is built
        todo = may_be_force_closure(flat, check_rank=False)
        todo[todo] = ~separated_from_origin(flat[todo])
        todo = np.flatnonzero(todo)
        done = np.zeros(len(block), dtype=bool)
        for r, others in zip(roles, others_of):
            if len(todo) == 0:
                break
            inverses, _ = basis_inverses(block[todo][:, others].reshape(len(todo), (n - 1) * m, 6), n_bases)
            beta = np.einsum("gbij,gmj->gbmi", inverses, unit[todo, r])  # (T, Kb, m, 6)
            margin = cone_margins(beta, False).max(axis=1)
            hit = margin > BETA_TOLERANCE
            if pairs and not hit.all():
                miss = np.flatnonzero(~hit)
                hit[miss] = cone_margins(beta[miss], True).max(axis=1) > BETA_TOLERANCE
            done[todo[hit]] = True
            todo = todo[~hit]
        ok[s : s + chunk] = done
    return ok
