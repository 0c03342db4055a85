"""Fitting a superquadric to a point set and classifying it into the paper's 7 classes.

The points are centred and scaled to unit bounding-box diagonal; every fit runs there and the result
is scaled back. Steps:

1. rigid fits (11 parameters) from the PCA frame with each principal axis tried as the shape axis z;
2. from the best rigid fit, a tapered fit (Kx, Ky free; taper initialised from slice widths) and a
   bent fit (k, α free; initialised from the curvature of slice centroids along z), also started
   with the fit's longest semi-axis as z when that is not z (bend starts screened on a short budget,
   the best refined, and tried bent the other way too: thick parts fall into the mirror image's
   minimum); a deformed fit worse than the rigid one is replaced by the rigid fit (K = 0, k = 0),
   so a deformation's gain is never negative;
3. model choice: a deformation is kept when it lowers the mean radial distance by more than
   ``deformation_gain`` and is significant (|K| ≥ ``min_taper``, bend angle k·a3 ≥ ``min_bend``);
   then a tube along a circular arc (:mod:`.sq_arc`, on the unsmoothed points) replaces the chosen
   model when it is nearer the points both ways by more than ``deformation_gain`` and no farther
   from them one way: the radial distance prefers a disc through a C-shaped handle to the tube;
4. class: square cross-section (ε2 < 0.6) → box; else flat profile (ε1 < 0.6) → cylinder; else
   sphere; a kept deformation makes it a tapered/bent box or cylinder.

The cost is Solina–Bajcsy's √(a1a2a3)(F^ε1 − 1) (or the radial distance), minimised by scipy's
``least_squares`` with bounds and a robust loss; the Jacobian is a finite difference computed for
all parameters in one vectorized evaluation.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial import cKDTree

from gbc_framework.superquadric import (
    E1,
    E2,
    KX,
    KY,
    K,
    R,
    T,
    canonical_surface,
    from_canonical,
    inside_outside,
    rotation_matrices,
    rotation_vector,
    to_canonical,
)

from .sq_arc import arc_tube_start, surface_distances
from .sq_cost import residuals
from .sq_noise import denoise_subset, estimate_noise
from .sq_record import SQFit
from .sq_starts import (
    BEND_STARTS,
    BENT,
    BENT_A3,
    MAX_BEND,
    MIRROR_BELOW,
    RIGID,
    TAPERED,
    axis_as_z,
    bend_start,
    mirrored_bend,
    rigid_start,
    start_frames,
    taper_start,
)

EPS_RANGE = (0.1, 1.0)


@dataclass(frozen=True)
class FitOptions:
    """Knobs of the fit; documented in the plugin's params model."""

    deformable: bool = True
    cost: Literal["solina", "radial"] = "solina"
    loss: str = "soft_l1"
    f_scale: float = 0.05
    fit_points: int = 300
    max_evaluations: int = 40
    deformation_gain: float = 0.25
    min_taper: float = 0.2
    min_bend: float = 0.3
    denoise_above: float = 0.006
    denoise_min_points: int = 0
    tolerance: float = 1e-5
    arc_tubes: bool = True
    overreach_weight: float = 0.0


def radial_distance(p: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Approximate Euclidean distance of points to the model surface (radial, canonical frame)."""
    can = to_canonical(pts, p)
    f = inside_outside(can, p)
    return np.abs(np.linalg.norm(can, axis=-1) * (1.0 - f ** (-p[E1] / 2.0)))


def _bounds(free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    lo = np.array([0.004] * 3 + [EPS_RANGE[0]] * 2 + [-0.95, -0.95, 0.0, -2 * np.pi] + [-1.0] * 3 + [-2 * np.pi] * 3)
    hi = np.array([0.6] * 3 + [EPS_RANGE[1]] * 2 + [0.95, 0.95, MAX_BEND, 2 * np.pi] + [1.0] * 3 + [2 * np.pi] * 3)
    if np.isin(K, free).any():
        hi[2] = BENT_A3
    return lo[free], hi[free]


def _solve(
    p0: np.ndarray, free: np.ndarray, pts: np.ndarray, opt: FitOptions, max_nfev: int | None = None
) -> tuple[np.ndarray, float]:
    lo, hi = _bounds(free)
    x0 = np.clip(p0[free], lo + 1e-9, hi - 1e-9)
    base = p0.copy()

    def full(x: np.ndarray) -> np.ndarray:
        p = np.broadcast_to(base, x.shape[:-1] + (15,)).copy()
        p[..., free] = x
        return p

    bent = bool(np.isin(K, free).any() or base[K] != 0)
    tapered = bool(np.isin([KX, KY], free).any() or base[KX] != 0 or base[KY] != 0)

    def fun(x):  # a step onto a bend's fold has no residual there: NaN, which the solver refuses as a step
        with np.errstate(invalid="ignore"):
            return residuals(full(x), pts, opt.cost, bent, tapered, opt.overreach_weight)

    def jac(x):
        h = 1e-6 * np.maximum(1.0, np.abs(x))
        xs = np.vstack([x, x + np.diag(h)])
        with np.errstate(invalid="ignore"):
            r = residuals(full(xs), pts, opt.cost, bent, tapered, opt.overreach_weight)
        slope = ((r[1:] - r[0]) / h[:, None]).T
        return np.where(np.isfinite(slope), slope, 0.0)  # a difference across the fold gives no slope

    with np.errstate(invalid="ignore"):
        start_residuals = fun(x0)
    if not np.isfinite(start_residuals).all():  # a point on a bent start's fold has no residual:
        return full(x0), float("inf")  # the start is unusable, not the part (least_squares refuses it)
    sol = least_squares(
        fun,
        x0,
        jac=jac,
        bounds=(lo, hi),
        method="trf",
        loss=opt.loss,
        f_scale=opt.f_scale,
        max_nfev=max_nfev or opt.max_evaluations,
        x_scale="jac",
        ftol=opt.tolerance,
        xtol=opt.tolerance,
        gtol=opt.tolerance,
    )
    p = full(sol.x)
    return p, float(np.mean(radial_distance(p, pts)))


ROUND = 0.6
"""Squareness above which a profile (ε1) or cross-section (ε2) counts as round. Noise, smoothing and
tessellation round off a fitted box's edges, so the cut sits above the midpoint of [0.1, 1]."""


def classify(e1: float, e2: float, deformation: str | None) -> tuple[str, dict[str, float]]:
    """Class from squareness and the kept deformation.

    Cross-section ε2 < ROUND: box family; else profile ε1 < ROUND: cylinder; else sphere. A kept
    deformation makes a box or a cylinder (by ε2) tapered or bent. The margins say how far ε1 and ε2
    are from the cuts (a small margin is a doubtful class).
    """
    margins = {"section_margin": abs(e2 - ROUND), "profile_margin": abs(e1 - ROUND)}
    if e2 < ROUND:
        base = "box"
    else:
        base = "cylinder" if (e1 < ROUND or deformation) else "sphere"
    if deformation is None:
        return base, margins
    return f"{deformation}_{base}", margins


def chamfer_relative(p: np.ndarray, pts: np.ndarray) -> float:
    """Mean distance from the points to the model surface (radial distance), / points' bbox diagonal.

    One-sided on purpose: on a partial view the unseen side of the model has no points to match.
    """
    diag = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
    return float(radial_distance(p, pts).mean() / diag)


def arc_chamfer_relative(p: np.ndarray, pts: np.ndarray) -> float:
    """:func:`chamfer_relative` of an arc tube: the points' distance to its surface grid, which the
    radial distance misjudges."""
    diag = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
    return surface_distances(p, pts)[0] / diag


def model_chamfer(p: np.ndarray, q: np.ndarray, count: int = 4000) -> float:
    """Symmetric model-to-model distance: mean radial distance of each model's surface samples to
    the other model (for benchmarks against a known ground truth), / q's bounding-box diagonal."""
    vp, _ = canonical_surface(p, 60, 96)
    vq, _ = canonical_surface(q, 60, 96)
    sp, sq = from_canonical(vp, p), from_canonical(vq, q)
    diag = float(np.linalg.norm(sq.max(axis=0) - sq.min(axis=0)))
    return float(0.5 * (radial_distance(q, sp).mean() + radial_distance(p, sq).mean()) / diag)


def arc_tube(sub: np.ndarray, opt: FitOptions, rival: float) -> tuple[np.ndarray, tuple[float, float]] | None:
    """The arc-tube model of ``sub`` (its torus-section start, or that refined by the solver, whichever
    is nearer both ways) and its :func:`.sq_arc.surface_distances`; None when the points follow no
    arc. A start no nearer both ways than ``rival`` (the chosen model's) is not refined: it cannot win."""
    start = arc_tube_start(sub)
    if start is None:
        return None
    first = (start, surface_distances(start, sub))
    if sum(first[1]) / 2.0 >= rival:
        return first
    refined, _ = _solve(start, BENT, sub, opt)
    return min(first, (refined, surface_distances(refined, sub)), key=lambda f: sum(f[1]))


def preferred_arc_tube(chosen: np.ndarray, raw: np.ndarray, opt: FitOptions) -> tuple[np.ndarray | None, dict]:
    """The arc tube that replaces ``chosen`` (None when it does not: its two-sided gain is at most
    ``deformation_gain``, it is farther from the points one way, or its bend is under ``min_bend``)
    and the figures of the decision; a kept tube's figures stand for the bend's, which the class's
    uncertainty reads."""
    chosen_to_model, chosen_to_points = surface_distances(chosen, raw)
    chosen_two = 0.5 * (chosen_to_model + chosen_to_points)
    arc = arc_tube(raw, opt, chosen_two)
    if arc is None:
        return None, {}
    tube, (tube_to_model, tube_to_points) = arc
    gain = 1.0 - 0.5 * (tube_to_model + tube_to_points) / max(chosen_two, 1e-12)
    # the tube must describe the points no worse than the chosen model does: a closed model of an
    # open surface (a cup's wall) also pays for its caps two-sidedly
    diag = float(np.linalg.norm(raw.max(axis=0) - raw.min(axis=0)))
    cover = (chosen_to_model - tube_to_model) / max(diag, 1e-12)
    angle = float(tube[K] * tube[2])
    figures = {"arc_gain": gain, "arc_gain_margin": gain - opt.deformation_gain, "arc_cover": cover}
    if not (gain > opt.deformation_gain and cover >= 0.0 and angle >= opt.min_bend):
        return None, figures
    figures.update(
        bend_gain=gain,
        bend_angle=angle,
        bend_gain_margin=gain - opt.deformation_gain,
        bend_margin=angle - opt.min_bend,
    )
    return tube, figures


def _probabilities(weights: np.ndarray | None, count: int) -> np.ndarray | None:
    """Sampling probabilities from point weights; None (uniform) when there are none or they are unusable."""
    if weights is None:
        return None
    w = np.asarray(weights, dtype=float)
    if w.shape != (count,) or not np.isfinite(w).all() or (w < 0).any() or np.count_nonzero(w) < count // 2:
        return None
    return w / w.sum()


def fit_superquadric(
    points: np.ndarray,
    opt: FitOptions,
    rng: np.random.Generator,
    weights: np.ndarray | None = None,
    frame: np.ndarray | None = None,
) -> SQFit:
    """Fit and classify; raises ValueError for point sets that cannot define a solid. ``weights``
    (the surface area each point stands for) make the solver's subset even over the surface. The fit
    is made in ``frame`` (a rotation, columns the axes: the object's :func:`~gbc_framework.parts.surface_frame`),
    by default the file's."""
    start = time.perf_counter()
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or not np.isfinite(pts).all():
        raise ValueError("points must be a finite (N, 3) array")
    if len(pts) < 10:
        raise ValueError(f"only {len(pts)} points (at least 10 needed)")
    centre = pts.mean(axis=0)
    frame = None if frame is None else np.asarray(frame, dtype=float)
    local = pts - centre if frame is None else (pts - centre) @ frame
    scale = float(np.linalg.norm(local.max(axis=0) - local.min(axis=0)))
    if not scale > 0:
        raise ValueError("all points coincide")
    q = local / scale
    sv = np.linalg.svd(q, compute_uv=False)
    if sv[2] < 1e-4 * sv[0]:
        raise ValueError("points are planar or collinear: no solid to fit")
    pick = (
        slice(None)
        if len(q) <= opt.fit_points
        else rng.choice(len(q), opt.fit_points, replace=False, p=_probabilities(weights, len(q)))
    )
    sub = raw = q[pick]
    noise, smoothed = 0.0, False
    if opt.denoise_above > 0 and len(q) >= max(opt.denoise_min_points, 50):
        tree = cKDTree(q)
        noise = estimate_noise(sub[:100], q, tree)
        if noise > opt.denoise_above:
            sub = denoise_subset(q, pick, tree)
            smoothed = True

    # each principal axis as z: a short fit for each, then the best one is refined
    rigid_fits = [
        _solve(rigid_start(sub, rot), RIGID, sub, opt, max(opt.max_evaluations // 3, 8)) for rot in start_frames(sub)
    ]
    best = min(range(3), key=lambda i: rigid_fits[i][1])
    rigid_fits[best] = _solve(rigid_fits[best][0], RIGID, sub, opt)
    rigid, rigid_err = rigid_fits[best]
    chosen, chosen_err, deformation, arc_chosen = rigid, rigid_err, None, False
    figures: dict[str, float] = {"rigid_distance": rigid_err, "noise": noise, "smoothed": float(smoothed)}
    if opt.deformable:
        # deformations act along z: start them from the rigid fit whose z is the longest principal
        # axis (the axis of a handle, a bent or a tapered part), and from the best rigid fit too
        # when the part is not clearly elongated
        longest = rigid_fits[0][0]
        elongated = longest[2] > 1.5 * max(longest[0], longest[1])
        starts = [longest] if (best == 0 or elongated) else [longest, rigid]
        # the solver may have made another semi-axis the longest (a bent box's chord along x):
        # then the best fit with that axis renamed z starts the deformations too
        if int(np.argmax(rigid[:3])) != 2:
            starts.append(axis_as_z(rigid, int(np.argmax(rigid[:3]))))
        tap, tap_err = min((_solve(taper_start(s, sub), TAPERED, sub, opt) for s in starts), key=lambda f: f[1])
        screen = max(opt.max_evaluations // 3, 8)  # bend starts are screened on a short budget
        bent, bent_err = min(
            (_solve(bend_start(s, sub, a), BENT, sub, opt, screen) for s in starts for a in BEND_STARTS),
            key=lambda f: f[1],
        )
        bent, bent_err = _solve(bent, BENT, sub, opt)
        if bent[K] * bent[2] >= opt.min_bend and bent_err > MIRROR_BELOW * rigid_err:  # bent, but fitting poorly
            bent, bent_err = min((bent, bent_err), _solve(mirrored_bend(bent), BENT, sub, opt), key=lambda f: f[1])
        # a deformed model contains the rigid one (K = 0, k = 0): a deformed fit worse than the
        # rigid fit is a local minimum of the solver, and the rigid fit is the better deformed fit
        if tap_err > rigid_err:
            tap, tap_err = rigid, rigid_err
        if bent_err > rigid_err:
            bent, bent_err = rigid, rigid_err
        tap_gain = 1.0 - tap_err / max(rigid_err, 1e-12)
        bend_gain = 1.0 - bent_err / max(rigid_err, 1e-12)
        taper_mag = float(max(abs(tap[KX]), abs(tap[KY])))
        bend_angle = float(bent[K] * bent[2])
        figures.update(
            taper_gain=tap_gain,
            bend_gain=bend_gain,
            taper=taper_mag,
            bend_angle=bend_angle,
            taper_gain_margin=tap_gain - opt.deformation_gain,
            taper_margin=taper_mag - opt.min_taper,
            bend_gain_margin=bend_gain - opt.deformation_gain,
            bend_margin=bend_angle - opt.min_bend,
        )
        options = []
        if tap_gain > opt.deformation_gain and taper_mag >= opt.min_taper:
            options.append((tap_gain, tap, tap_err, "tapered"))
        if bend_gain > opt.deformation_gain and bend_angle >= opt.min_bend:
            options.append((bend_gain, bent, bent_err, "bent"))
        if options:
            _, chosen, chosen_err, deformation = max(options, key=lambda o: o[0])
        if opt.arc_tubes:  # on the points as they are: the tube's fit is robust, smoothing thins it
            tube, tube_figures = preferred_arc_tube(chosen, raw, opt)
            figures.update(tube_figures)
            if tube is not None:
                chosen, deformation, arc_chosen = tube, "bent", True
    kind, margins = classify(float(chosen[E1]), float(chosen[E2]), deformation)
    margins.update(figures)

    world = chosen.copy()
    world[:3] *= scale
    world[K] /= scale
    if frame is None:
        world[T] = world[T] * scale + centre
    else:
        world[T] = frame @ (world[T] * scale) + centre
        world[R] = rotation_vector(frame @ rotation_matrices(chosen[R]))
    dist = radial_distance(chosen, q) * scale
    return SQFit(
        params=world,
        kind=kind,
        residual=float(np.sqrt(np.mean(dist**2))),
        chamfer_rel=arc_chamfer_relative(chosen, q) if arc_chosen else chamfer_relative(chosen, q),
        margins=margins,
        seconds=time.perf_counter() - start,
        diagonal=scale,
    )
