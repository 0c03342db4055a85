"""Training of the ``mlp`` selector's pair model (torch, backpropagation) on the synthetic catalogue;
inference lives in :mod:`.pair_model`. Several members are trained from different draws and
initialisations and averaged.

Training data: variants of every catalogue template; each pair of parts where exactly one is a
grasp part gives two samples (both orders). To make the model robust to real segmentations and
fits, part descriptions are perturbed: sizes jittered, and with some probability the class is
swapped for one a fit commonly confuses it with, or dropped (``unknown``); and some long parts
people do not grasp are cut into pieces, as real segmentations cut them (:mod:`.fragments`).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .catalogue import CATALOGUE, Template
from .catalogue_objects import place_parts
from .features import FEATURE_VERSION, PAIR_FEATURES, pair_features, position_features
from .fragments import FRAGMENT_RATE, fragment_parts
from .pair_model import MLPWeights, tournament
from .realistic import combine_samples, realistic_jobs, template_samples
from .training_pool import call_task, worker_pool

CONFUSIONS: dict[str, dict[str, float]] = {
    "box": {"cylinder": 1, "tapered_box": 1, "bent_box": 1},
    # a real round handle has rounded ends (an ellipsoid to the fitter) or a fluted, faceted or
    # flattened grip (a box) far more often than a taper or a bend
    "cylinder": {"sphere": 0.4, "box": 0.4, "tapered_cylinder": 0.1, "bent_cylinder": 0.1},
    "sphere": {"cylinder": 1, "box": 1},
    "bent_box": {"box": 1, "bent_cylinder": 1, "cylinder": 1},
    "bent_cylinder": {"cylinder": 1, "box": 1, "bent_box": 1},
    "tapered_box": {"box": 1, "tapered_cylinder": 1},
    "tapered_cylinder": {"cylinder": 1, "tapered_box": 1, "sphere": 1},
}
"""Class → the classes a fit of it is taken for, with their relative shares."""
_CONFUSION_DRAW = {
    k: (list(v), np.array(list(v.values()), dtype=float) / sum(v.values())) for k, v in CONFUSIONS.items()
}


UNKNOWN_RATE = 0.03
"""Share of descriptions whose class is dropped (``unknown``: a failed fit)."""
DEFAULT_CONFUSION_RATE = 0.15
CONFUSION_RATE = {"bent_box": 0.5, "bent_cylinder": 0.5, "cylinder": 0.3, "tapered_cylinder": 0.3}
"""Share of a class's descriptions swapped for a confused class (others: DEFAULT_CONFUSION_RATE). Real handles are
often fitted as plain boxes or cylinders (benchmarks/RESULTS.md, primitives on real parts), so bent
classes are swapped most; round parts (a screwdriver's or a flashlight's grip, a stem) are fitted
as ellipsoids or boxes when their ends are rounded or their cross-section is not, which the exact
catalogue cylinders never are."""


def cpu_model() -> str:
    """The CPU's vendor, family and model (Linux's /proc/cpuinfo; empty elsewhere): with the same
    versions, training on the same model rounds the same, bit for bit."""
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        return ""
    fields = {}
    for line in lines:
        key, _, value = line.partition(":")
        if not line.strip():
            break  # the first processor's block
        fields.setdefault(key.strip(), value.strip())
    return " / ".join(fields.get(k, "") for k in ("vendor_id", "cpu family", "model", "model name"))


def plain_fit_sizes(params: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Semi-axes a straight (plain) model takes when fitted to a bent part: it spans the arc's chord,
    the arc's depth or more (a box or ellipsoid whose side passes along the C, as real fits of mug
    handles do: 53 × 55 × 15 mm for a 61 × 30 × 15 mm handle), and the cross-section across the bend."""
    a1, a2, a3, k, alpha = (float(params[i]) for i in (0, 1, 2, 7, 8))
    if k <= 0:
        return np.array([a1, a2, a3])
    rho, theta = 1.0 / k, min(k * a3, np.pi)
    w_in = np.hypot(a1 * np.cos(alpha), a2 * np.sin(alpha))
    w_out = np.hypot(a1 * np.sin(alpha), a2 * np.cos(alpha))
    half_chord = (rho + w_in) * np.sin(min(theta, np.pi / 2))
    half_depth = 0.5 * ((rho + w_in) - (rho - w_in) * np.cos(theta))
    return np.array([half_chord, rng.uniform(half_depth, max(half_depth, half_chord)), w_out])


PLAIN_FIT_SHARE = 0.5
"""Share of a bent part's confusions with a plain class that also take the plain fit's sizes."""


def perturb_description(
    kind: str, sizes: np.ndarray, rng: np.random.Generator, noise: float, params: np.ndarray | None = None
) -> tuple[str, np.ndarray]:
    sizes = sizes * np.exp(rng.normal(0.0, 0.15 * noise, 3))
    r = rng.random()
    if r < UNKNOWN_RATE * noise:
        return "unknown", sizes
    if r < (UNKNOWN_RATE + CONFUSION_RATE.get(kind, DEFAULT_CONFUSION_RATE)) * noise:
        options, shares = _CONFUSION_DRAW[kind]
        confused = str(rng.choice(options, p=shares))
        if (
            params is not None
            and kind.startswith("bent")
            and not confused.startswith("bent")
            and rng.random() < PLAIN_FIT_SHARE
        ):
            sizes = plain_fit_sizes(params, rng) * np.exp(rng.normal(0.0, 0.15 * noise, 3))
        return confused, sizes
    return kind, sizes


def make_pairs(
    templates: tuple[Template, ...],
    variants: int,
    rng: np.random.Generator,
    noise: float = 1.0,
    fragment_rate: float = FRAGMENT_RATE,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Features, labels (1: first part is grasped) and template index of training pairs."""
    ka, sa, kb, sb, y, tid, ca, cb, pa, pb = [], [], [], [], [], [], [], [], [], []
    for ti, t in enumerate(templates):
        for _ in range(variants):
            placed = fragment_parts(place_parts(t, rng), t.grasp, rng, fragment_rate)
            for i, a in enumerate(placed):
                for j, b in enumerate(placed):
                    if i == j or (a.part.name in t.grasp) == (b.part.name in t.grasp):
                        continue
                    k1, s1 = perturb_description(a.part.kind, a.part.sizes, rng, noise, a.params)
                    k2, s2 = perturb_description(b.part.kind, b.part.sizes, rng, noise, b.params)
                    ka.append(k1)
                    sa.append(s1)
                    kb.append(k2)
                    sb.append(s2)
                    ca.append(a.centroid)
                    cb.append(b.centroid)
                    pa.append(a.params)
                    pb.append(b.params)
                    y.append(1.0 if a.part.name in t.grasp else 0.0)
                    tid.append(ti)
    rel_ab, rel_ba, ax_ab, ax_ba = position_features(np.array(ca), np.array(pa), np.array(cb), np.array(pb))
    if noise > 0:  # fitted models and segment centroids are not exact
        rel_ab = rel_ab + rng.normal(0.0, 0.15 * noise, len(rel_ab))
        rel_ba = rel_ba + rng.normal(0.0, 0.15 * noise, len(rel_ba))
        ax_ab = np.clip(ax_ab + rng.normal(0.0, 0.1 * noise, len(ax_ab)), 0.0, 1.0)
        ax_ba = np.clip(ax_ba + rng.normal(0.0, 0.1 * noise, len(ax_ba)), 0.0, 1.0)
    x = pair_features(np.array(ka), np.array(sa), np.array(kb), np.array(sb), rel_ab, rel_ba, ax_ab, ax_ba)
    return x, np.array(y), np.array(tid)


def train(
    seed: int = 0,
    variants: int = 400,
    hidden: int = 24,
    epochs: int = 60,
    log=print,
    realistic: int = 0,
    realistic_weight: int = 20,
    members: int = 5,
    templates: tuple[Template, ...] = CATALOGUE,
    workers: int = 1,
    fragments: float = FRAGMENT_RATE,
) -> tuple[MLPWeights, dict]:
    """Train ``members`` pair MLPs by backpropagation (torch, one CPU thread), each on its own draw of
    synthetic pairs from its own initialisation; returns their weights and figures. ``realistic`` > 0
    adds pairs from that many segmented and fitted variants of every catalogue object
    (:mod:`.realistic`, shared by the members), repeated ``realistic_weight`` times. ``templates``:
    the catalogue entries to learn from (a subset measures generalisation to unseen templates).
    ``fragments``: probability that a long non-grasp part of a variant is cut into pieces.
    ``workers`` processes share the work (templates' meshes, members' draws and training); every
    piece has its own seed, so the weights do not depend on the worker count."""
    import torch

    torch.set_num_threads(1)
    start = time.perf_counter()

    with worker_pool(workers) as run:
        # the members' draws (the longest jobs) and the realistic templates share one map, so no
        # worker idles at the end of either
        tasks = [(_member_pairs, (templates, variants, seed, m, fragments)) for m in range(members)]
        if realistic > 0:
            tasks += [(template_samples, job) for job in realistic_jobs(templates, realistic, seed)]
        done = run(call_task, tasks)
        pairs = done[:members]
        xr, yr = np.zeros((0, PAIR_FEATURES)), np.zeros(0)
        if realistic > 0:
            xr, yr, _ = combine_samples(done[members:])
            xr = xr.reshape(-1, PAIR_FEATURES)
        draws = [
            (np.concatenate([x] + [xr] * realistic_weight), np.concatenate([y] + [yr] * realistic_weight))
            for x, y in pairs
        ]
        x_all = np.concatenate([d[0] for d in draws])
        mean, scale = x_all.mean(axis=0), x_all.std(axis=0) + 1e-6
        layers = run(
            _train_job, [((x - mean) / scale, y, hidden, epochs, seed * 1000 + m) for m, (x, y) in enumerate(draws)]
        )
    w = MLPWeights(
        *(np.stack([layer[i] for layer in layers]) for i in range(4)),
        mean,
        scale,
        {
            "feature_version": FEATURE_VERSION,
            "seed": seed,
            "variants": variants,
            "hidden": hidden,
            "epochs": epochs,
            "members": members,
            "samples": int(sum(len(d[0]) for d in draws)),
            "realistic": realistic,
            "fragments": fragments,
            "cpu_capability": torch.backends.cpu.get_cpu_capability(),  # float rounding differs between them
            "cpu_model": cpu_model(),  # ...and between CPUs of one capability
        },
    )
    figures = validate(w, seed, templates)
    figures["train_seconds"] = time.perf_counter() - start
    w.meta.update({k: round(v, 4) for k, v in figures.items()})
    return w, figures


def _member_pairs(job: tuple) -> tuple[np.ndarray, np.ndarray]:
    templates, variants, seed, member, fragments = job
    x, y, _ = make_pairs(templates, variants, np.random.default_rng([seed, member]), fragment_rate=fragments)
    return x, y


def _train_job(job: tuple) -> tuple[np.ndarray, ...]:
    return _train_member(*job)


def _train_member(x: np.ndarray, y: np.ndarray, hidden: int, epochs: int, seed: int) -> tuple[np.ndarray, ...]:
    """One tanh hidden layer and a logistic output, Adam on the cross-entropy; (w1, b1, w2, b2)."""
    import torch

    torch.manual_seed(seed)
    xt = torch.tensor(x, dtype=torch.float32)
    yt = torch.tensor(y, dtype=torch.float32)
    model = torch.nn.Sequential(torch.nn.Linear(x.shape[1], hidden), torch.nn.Tanh(), torch.nn.Linear(hidden, 1))
    opt = torch.optim.Adam(model.parameters(), lr=3e-3, weight_decay=1e-4)
    loss_fn = torch.nn.BCEWithLogitsLoss()
    gen = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        perm = torch.randperm(len(xt), generator=gen)
        for s in range(0, len(xt), 256):
            idx = perm[s : s + 256]
            opt.zero_grad()
            loss = loss_fn(model(xt[idx]).squeeze(1), yt[idx])
            loss.backward()
            opt.step()
    return (
        model[0].weight.detach().numpy().T.astype(np.float64),
        model[0].bias.detach().numpy().astype(np.float64),
        model[2].weight.detach().numpy().T[:, 0].astype(np.float64),
        float(model[2].bias.detach().numpy()[0]),
    )


def validate(w: MLPWeights, seed: int, templates: tuple[Template, ...] = CATALOGUE, objects: int = 40) -> dict:
    """Held-back variants of every template (new draws, another seed): pair accuracy with and
    without perturbation, and object accuracy of the tournament on clean descriptions."""
    rng = np.random.default_rng(seed + 10_000)
    x, y, _ = make_pairs(templates, 100, rng, noise=0.0)
    clean = float(((w.predict(x) > 0.5) == (y > 0.5)).mean())
    xn, yn, _ = make_pairs(templates, 100, rng, noise=1.0)
    noisy = float(((w.predict(xn) > 0.5) == (yn > 0.5)).mean())
    hits = total = 0
    for t in templates:
        for _ in range(objects):
            placed = place_parts(t, rng)
            winner, _ = tournament(
                [p.part.kind for p in placed],
                np.array([p.part.sizes for p in placed]),
                w,
                centroids=np.array([p.centroid for p in placed]),
                params=np.array([p.params for p in placed]),
            )
            hits += placed[winner].part.name in t.grasp
            total += 1
    return {"pair_accuracy": clean, "pair_accuracy_perturbed": noisy, "object_accuracy": hits / total}
