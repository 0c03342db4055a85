"""Variants of the ``ranker`` that were tried and not shipped (issue 21), under the grouped
cross-validation of ``selection_cv.py``: more catalogue templates, extra features, more members,
bagging, other training seeds. The log of what did not work, reproducible.

    .venv/bin/python benchmarks/selection_tried.py ../shared/data/objects/labels.json \
        ../shared/data/objects2/labels.json [--write]

The segments are selection_cv.py's (cached in build/selection-cv/); the extra templates below are
segmented like the catalogue and cached there too. Each variant is trained with training seeds 0
and 1 (the members' random starts): the spread between them is the noise a variant must beat.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import dataclasses  # noqa: E402
import itertools  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections import Counter  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Callable  # noqa: E402

import numpy as np  # noqa: E402

from gbc_framework.surface import edge_adjacency  # noqa: E402
from gbc_plugins.selectors.labelled import SegmentedObject, read_labels, segment_catalogue_all  # noqa: E402
from gbc_plugins.selectors.part_features import (  # noqa: E402
    ATTACHMENT_NAMES,
    FINGER_GRIP,
    HAND_WIDTH,
    NAMES,
    attachment,
    attachment_columns,
)
from gbc_plugins.selectors.ranker_model import RankerWeights, fit_ranker, load_weights  # noqa: E402
from gbc_plugins.selectors.ranker_training import (  # noqa: E402
    FIT_VIEWS,
    SHIPPED,
    Featurised,
    TrainingSettings,
    featurise,
    train_from_featurised,
    training_set,
)

sys.path.insert(0, str(Path(__file__).resolve().parent))
from extra_templates import EXTRA_TEMPLATES, NAMED_FAMILIES  # noqa: E402
from results_file import publish  # noqa: E402
from selection_cv import (  # noqa: E402
    BASELINES,
    SCHEMES,
    SEEDS,
    baseline_choices,
    cached,
    catalogue_key,
    choices_of,
    cross_validate,
    labelled_command,
    labelled_objects_arguments,
    pct,
    run_time_features,
    segmented,
    source_key,
    tally,
)

TRAINING_SEEDS = (0, 1)


COLUMN = {n: k for k, n in enumerate(NAMES)}
Transform = Callable[[np.ndarray], np.ndarray]


def _sigmoid(z: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-z))


def _window(x: np.ndarray, lo: float, hi: float, width: float = 0.15) -> np.ndarray:
    """≈ 1 for lo < x < hi, ≈ 0 outside (smooth in log x)."""
    return _sigmoid((np.log(x) - np.log(lo)) / width) * _sigmoid((np.log(hi) - np.log(x)) / width)


def relative_sizes(x: np.ndarray) -> np.ndarray:
    """Each part's log length, width and thickness against the object's largest (0 for the largest)."""
    cols = [COLUMN[c] for c in ("log_width", "log_thickness", "log_length")]
    return x[:, cols] - x[:, cols].max(axis=0)


def power_grasp_fit(x: np.ndarray) -> np.ndarray:
    """≈ 1 when a hand could wrap the part: cross-section 1.5–7 cm by 1–7 cm, at least 6 cm long."""
    length = HAND_WIDTH * np.exp(x[:, COLUMN["log_length"]])
    width = 2 * FINGER_GRIP * np.exp(x[:, COLUMN["log_width"]])
    thickness = 2 * FINGER_GRIP * np.exp(x[:, COLUMN["log_thickness"]])
    fit = _window(width, 0.015, 0.07) * _window(thickness, 0.01, 0.07) * _sigmoid(np.log(length / 0.06) / 0.15)
    return fit[:, None]


def thickness_grip_distance(x: np.ndarray) -> np.ndarray:
    """How far the part's thickness is from a comfortable grip (FINGER_GRIP), either way, as the
    shipped ``grip_distance`` measures its width."""
    return np.abs(x[:, [COLUMN["log_thickness"]]])


THIN_ROD = 0.004
"""Half-width (m) under which a part can only be pinched, as a screwdriver's shaft."""


def thin_rod(x: np.ndarray) -> np.ndarray:
    """log(half-width / THIN_ROD) for parts thinner than that, else 0."""
    width = FINGER_GRIP * np.exp(x[:, COLUMN["log_width"]])
    return np.minimum(0.0, np.log(width / THIN_ROD))[:, None]


CREASE = np.radians(20.0)
"""A boundary edge is a crease when its faces meet at a concave angle of at least this."""


def boundary_crease(seg: SegmentedObject, feats: Featurised) -> np.ndarray:
    """Per competing part, the share of its boundary (by length) that is a concave crease: a part
    cut from a smooth surface (a fragment, a band of a grip) has little; 0 without a boundary."""
    mesh = seg.obj.mesh
    labels = np.asarray(seg.face_labels)
    adj, edges = edge_adjacency(mesh.faces)
    cut = labels[adj[:, 0]] != labels[adj[:, 1]]
    adj, edges = adj[cut], edges[cut]
    normals = mesh.face_normals
    angle = np.arccos(np.clip(np.einsum("ij,ij->i", normals[adj[:, 0]], normals[adj[:, 1]]), -1.0, 1.0))
    offset = mesh.triangles_center[adj[:, 1]] - mesh.triangles_center[adj[:, 0]]
    crease = (np.einsum("ij,ij->i", offset, normals[adj[:, 0]]) > 0) & (angle >= CREASE)
    length = np.linalg.norm(mesh.vertices[edges[:, 0]] - mesh.vertices[edges[:, 1]], axis=1)
    out = np.zeros((len(feats.labels), 1))
    for row, label in enumerate(feats.labels):
        mine = (labels[adj[:, 0]] == label) | (labels[adj[:, 1]] == label)
        if length[mine].sum() > 0:
            out[row, 0] = np.average(crease[mine], weights=length[mine])
    return out


ATTACHMENT_COLUMNS = [NAMES.index(n) for n in ATTACHMENT_NAMES]


def edge_attachment_columns(seg: SegmentedObject, feats: Featurised) -> np.ndarray:
    """The attachment columns from shared edges alone, as before contacts between separate surfaces
    counted (shipped until session 30)."""
    return attachment_columns(attachment(seg.obj, seg.face_labels, list(feats.labels)))


def with_columns(
    feats: list[Featurised],
    extra: Transform | None,
    segs: list[SegmentedObject] | None = None,
    part_extra=None,
    drop: tuple[str, ...] = (),
    attachment=None,
) -> list[Featurised]:
    """The features without the ``drop`` columns and with the variant's extra columns: ``extra`` of
    the features, ``part_extra`` of the segmented object (``segs``, in the same order); ``attachment``
    of the segmented object replaces the attachment columns first."""
    out = feats
    if attachment is not None:
        out = [_each_fit(f, lambda x, s=s, f=f: _replaced(x, attachment(s, f))) for s, f in zip(segs, out)]
    if drop:
        keep = [k for k, name in enumerate(NAMES) if name not in drop]
        out = [_each_fit(f, lambda x: x[:, keep]) for f in out]
    if extra is not None:
        out = [_each_fit(f, lambda x: np.column_stack([x, extra(x)])) for f in out]
    if part_extra is not None:
        out = [_each_fit(f, lambda x, s=s, f=f: np.column_stack([x, part_extra(s, f)])) for s, f in zip(segs, out)]
    return out


def _replaced(x: np.ndarray, columns: np.ndarray) -> np.ndarray:
    out = x.copy()
    out[:, ATTACHMENT_COLUMNS] = columns
    return out


def _each_fit(f: Featurised, change: Callable[[np.ndarray], np.ndarray]) -> Featurised:
    """``f`` with ``change`` applied to its features under every fit (its views too)."""
    return dataclasses.replace(f, features=change(f.features), views=tuple(change(v) for v in f.views))


def bagged(data: list[Featurised], settings: TrainingSettings, members: int) -> RankerWeights:
    """Members trained on bootstrap resamples of the real families and of the templates: each draw
    reweights the shipped training's loss (the standardisation is the same for every member)."""
    t = training_set(data, settings)
    rng = np.random.default_rng(settings.seed)
    layers, first = [], None
    for m in range(members):
        counts = np.zeros(len(t.families))
        for part in (~t.synthetic, t.synthetic):
            names = sorted({f for f, p in zip(t.families, part) if p})
            drawn = Counter(rng.choice(names, len(names)))
            counts[part] = [drawn[f] for f, p in zip(t.families, part) if p]
        weights = t.weights * counts
        for part in (~t.synthetic, t.synthetic):  # each part keeps its total weight
            weights[part] *= t.weights[part].sum() / max(weights[part].sum(), 1e-12)
        model = fit_ranker(t.groups, t.targets, settings.hidden, settings.l2, 1, settings.seed * 1000 + m, weights)
        first = first or model
        layers.extend(model.layers)
    return RankerWeights(first.mean, first.scale, tuple(layers), {})


@dataclasses.dataclass(frozen=True)
class Variant:
    name: str
    extra_templates: tuple[str, ...] = ()
    columns: Transform | None = None
    part_columns: Callable[[SegmentedObject, Featurised], np.ndarray] | None = None
    attachment: Callable[[SegmentedObject, Featurised], np.ndarray] | None = None
    """Replaces the attachment columns (ATTACHMENT_COLUMNS, in that order)."""
    drop: tuple[str, ...] = ()
    settings: TrainingSettings = SHIPPED
    bagged_members: int = 0


VARIANTS = (
    Variant("shipped settings"),
    Variant("+ all 14 extra templates (48 in all)", extra_templates=tuple(t.name for t in EXTRA_TEMPLATES)),
    Variant("+ 5 templates of the families issue 21 names", extra_templates=NAMED_FAMILIES),
    Variant("+ the knob template only", extra_templates=("knob",)),
    Variant("+ sizes relative to the object's largest part", columns=relative_sizes),
    Variant("+ a power-grasp fit of the part's size", columns=power_grasp_fit),
    Variant("without the width's distance from a comfortable grip (shipped until session 21)", drop=("grip_distance",)),
    Variant("+ the thickness's distance from a comfortable grip", columns=thickness_grip_distance),
    Variant("+ a rod too thin to wrap (under 4 mm half-width)", columns=thin_rod),
    Variant("+ the share of the boundary that is a concave crease", part_columns=boundary_crease),
    Variant(
        "without attachment by proximity: contacts with separate surfaces (CAD pieces) not counted (shipped until "
        "session 30)",
        attachment=edge_attachment_columns,
    ),
    Variant("3 members (shipped in sessions 16 to 18)", settings=dataclasses.replace(SHIPPED, members=3)),
    Variant("10 members, L2 3", settings=dataclasses.replace(SHIPPED, members=10, l2=3.0)),
    Variant("bagged: 10 members on bootstrap resamples of the families", bagged_members=10),
)


def trainer(variant: Variant):
    """``train(data, settings)`` for the variant (cross_validate's hook)."""
    if variant.bagged_members:
        return lambda data, settings: bagged(data, settings, variant.bagged_members)
    return train_from_featurised


def unseen_templates_table(extra, extra_feats: list[Featurised]) -> list[str]:
    """The shipped ranker and the baselines on the extra templates' objects (which none of them saw):
    per template, the variants on which the chosen part is one the template says people grasp
    (``extra_feats``: under their fits and the selector's second fits)."""
    picked = {"`ranker` (shipped)": choices_of(load_weights(), extra_feats)}
    picked.update({f"`{name}`": baseline_choices(extra, name) for name in BASELINES})
    lines = [
        "",
        "The shipped ranker and the baselines on the extra templates' objects (3 variants each, none of them trained "
        "on these templates): variants on which the chosen segment lies mostly on the part people grasp.",
        "",
        "| template | " + " | ".join(picked) + " |",
        "|---|" + "---:|" * len(picked),
    ]
    right = {
        name: [s.votes[[p.label for p in s.parts].index(label)] > 0 for s, label in zip(extra, labels)]
        for name, labels in picked.items()
    }
    for template in EXTRA_TEMPLATES:
        rows = [k for k, s in enumerate(extra) if s.item.family == template.name]
        lines.append(
            f"| {template.name} | "
            + " | ".join(f"{sum(ok[k] for k in rows)}/{len(rows)}" for ok in right.values())
            + " |"
        )
    lines.append("| all | " + " | ".join(f"{sum(ok)}/{len(ok)}" for ok in right.values()) + " |")
    return lines


STABILITY_SEEDS = (0, 1, 2, 3)


def stability_table(real, real_feats, catalogue_feats, test_feats) -> list[str]:
    """How much the cross-validated choices depend on the training seed, with 3 members and with the
    shipped 10: AO per seed, and the share of object-seeds two seeds choose differently (mean, max)."""
    lines = [
        "",
        f"Dependence on the training seed (seeds {', '.join(map(str, STABILITY_SEEDS))}): AO per seed, and the "
        "share of object-seeds on which two seeds' models choose differently (mean and largest over the pairs).",
        "",
        "| members | scheme | AO per seed | choices that differ between two seeds |",
        "|---:|---|---|---:|",
    ]
    for members in (3, SHIPPED.members):
        for scheme in ("family-5fold", "leave-one-source-out"):
            runs = [
                cross_validate(
                    real,
                    real_feats,
                    catalogue_feats,
                    dataclasses.replace(SHIPPED, members=members, seed=s),
                    scheme,
                    test_feats=test_feats,
                )
                for s in STABILITY_SEEDS
            ]
            differ = [np.mean([x != y for x, y in zip(a, b)]) for a, b in itertools.combinations(runs, 2)]
            lines.append(
                f"| {members} | {scheme} | {', '.join(str(tally(real, ch)['AO'][0]) for ch in runs)} | "
                f"{100 * np.mean(differ):.1f} % (largest {100 * max(differ):.1f} %) |"
            )
            print(lines[-1], flush=True)
    return lines


def main(argv=None) -> int:
    args = labelled_objects_arguments(__doc__, argv)
    start = time.perf_counter()
    items = read_labels(args.labels)
    real, catalogue = segmented(items, args.workers)
    extra = cached(
        "extra-templates",
        source_key() + catalogue_key() + (Path(__file__).parent / "extra_templates.py").read_text(),
        lambda: segment_catalogue_all(args.workers, templates=EXTRA_TEMPLATES, views=FIT_VIEWS),
    )
    real_base, catalogue_base, extra_base = (featurise(s, SHIPPED) for s in (real, catalogue, extra))
    real_test = run_time_features(real, args.workers)  # what the selector sees: its own fits too
    lines = [
        f"{len(items)} real objects × pipeline seeds {', '.join(map(str, SEEDS))}, as in the headline table; "
        f"each cell is AO / CO most people / CO at least one in object-seeds (of 147 / 30 / 30), for training seeds "
        f"{' and '.join(map(str, TRAINING_SEEDS))}.",
        "",
        "| variant | " + " | ".join(SCHEMES) + " |",
        "|---|" + "---:|" * len(SCHEMES),
    ]
    headline = None  # the first cell: the shipped settings, family-5fold, training seed 0
    for variant in VARIANTS:
        r = with_columns(real_base, variant.columns, real, variant.part_columns, variant.drop, variant.attachment)
        chosen_extra = [k for k, f in enumerate(extra_base) if f.family in variant.extra_templates]
        c = with_columns(
            catalogue_base + [extra_base[k] for k in chosen_extra],
            variant.columns,
            catalogue + [extra[k] for k in chosen_extra],
            variant.part_columns,
            variant.drop,
            variant.attachment,
        )
        test = with_columns(real_test, variant.columns, real, variant.part_columns, variant.drop, variant.attachment)
        cells = []
        for scheme in SCHEMES:
            runs = []
            for seed in TRAINING_SEEDS:
                settings = dataclasses.replace(variant.settings, seed=seed)
                t = tally(real, cross_validate(real, r, c, settings, scheme, trainer(variant), test_feats=test))
                headline = headline or t
                runs.append(f"{t['AO'][0]}/{t['MP'][0]}/{t['ALO'][0]}")
            cells.append(", ".join(runs))
        lines.append(f"| {variant.name} | " + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    lines += stability_table(real, real_base, catalogue_base, real_test)
    lines += unseen_templates_table(extra, run_time_features(extra, args.workers))
    lines += ["", f"The shipped settings' headline: AO {pct(headline['AO'])}. ({time.perf_counter() - start:.0f} s)"]
    command = labelled_command("selection_tried.py", args.labels)
    publish("selection-tried", "\n".join(lines) + "\n", args.write, command)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
