"""Grouped cross-validation of the grasp-part selectors on real labelled objects (issue 21).

    .venv/bin/python benchmarks/selection_cv.py ../shared/data/objects/labels.json \
        ../shared/data/objects2/labels.json [--write | --seeds 3,4,5]

Every object is segmented and fitted by the default stages with pipeline seeds 0-2 (cached in
build/selection-cv/); ``--seeds`` draws every fit afresh with other seeds (printed, not written: the
settings were chosen on seeds 0-2, so only other seeds measure them without that choice). A
trained selector is scored on an object only by a model that never saw that object's family (all
mugs, cups, tankards, kettles and pitchers are one family; :mod:`labelled`'s FAMILIES) nor, in the
second scheme, its source data set: grouped 5-fold by family (the headline), leave-one-family-out
and leave-one-source-out. The segmented catalogue is training data in every fold. Baselines run on
the same segments and fits. AO / CO-MP / CO-ALO as in Table I, counted over objects × seeds, per
family under every scheme, and for four training seeds (the spread a difference between two
settings must exceed).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import hashlib  # noqa: E402
import pickle  # noqa: E402
import re  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections import Counter  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from gbc_framework.config import build_config  # noqa: E402
from gbc_framework.manager import PluginManager  # noqa: E402
from gbc_framework.stages import RunContext  # noqa: E402
from gbc_plugins.selectors.labelled import read_labels, segment_all, segment_catalogue_all  # noqa: E402
from gbc_plugins.selectors.ranker import RankerParams, RankerSelector  # noqa: E402
from gbc_plugins.selectors.ranker_model import (  # noqa: E402
    WEIGHTS_FILE,
    load_weights,
)
from gbc_plugins.selectors.ranker_training import (  # noqa: E402
    FIT_VIEWS,
    SHIPPED,
    TrainingSettings,
    family_folds,
    featurise,
    ranked_scores,
    train_calibrated,
    train_from_featurised,
)

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cv_scores import best_part, pct, right, tally, wrong_choice_lines  # noqa: E402
from results_file import publish  # noqa: E402
from selection_calibration import calibration_lines  # noqa: E402

HERE = Path(__file__).resolve().parent
CACHE = HERE.parent / "build" / "selection-cv"
SEEDS = (0, 1, 2)
TRAINING_SEEDS = (0, 1, 2, 3)
"""Training seeds of the spread table (the shipped weights are seed 0's: the headline)."""
CACHE_KEEP = 2
"""Cached results kept per name: the current code's and the last one before it (a cache is 0.1–0.6 GB)."""
SCHEMES = ("family-5fold", "leave-one-family-out", "leave-one-source-out")
BASELINES = ("mlp", "largest", "most-elongated", "random")


def cached(name: str, key: str, make):
    """``make()``, pickled under build/selection-cv/NAME-KEY.pkl (written whole or not at all); of
    NAME's files for other keys (older code), only the newest CACHE_KEEP − 1 are kept."""
    CACHE.mkdir(parents=True, exist_ok=True)
    path = CACHE / f"{name}-{hashlib.sha1(key.encode()).hexdigest()[:12]}.pkl"
    if path.exists():
        return pickle.loads(path.read_bytes())
    value = make()
    partial = path.with_suffix(".partial")
    partial.write_bytes(pickle.dumps(value))
    partial.replace(path)
    same_name = re.compile(rf"{re.escape(name)}-[0-9a-f]{{12}}\.pkl")
    older = sorted(
        (p for p in CACHE.iterdir() if same_name.fullmatch(p.name) and p != path),
        key=lambda p: p.stat().st_mtime,
        reverse=True,
    )
    for stale in older[CACHE_KEEP - 1 :]:
        stale.unlink(missing_ok=True)
    return value


def baseline_choices(segs, name: str) -> list[int]:
    pm = PluginManager(autoload=False)
    choice = build_config({"stages": {"selector": {"plugin": name}}}, pm).stages["selector"]
    selector = choice.plugin.spec.factory(choice.params)
    return [
        selector.select(
            s.obj, s.parts, s.primitives, RunContext(s.seed, np.random.default_rng([s.seed, 2]), "selector")
        ).part_label
        for s in segs
    ]


def folds(segs, scheme: str) -> list[np.ndarray]:
    """Boolean test masks over ``segs`` (every seed of an object in the same fold)."""
    if scheme == "family-5fold":
        return family_folds([s.item.family for s in segs], 5)
    key = {"leave-one-family-out": lambda s: s.item.family, "leave-one-source-out": lambda s: s.item.source}[scheme]
    return [np.array([key(s) == g for s in segs]) for g in sorted({key(s) for s in segs})]


def fold_models(
    real, real_feats, extra_feats, settings: TrainingSettings, scheme: str, train=train_from_featurised
) -> list[tuple[np.ndarray, object]]:
    """(test mask, model trained without that fold) per fold; ``train(data, settings)`` fits the model
    (the shipped training by default)."""
    return [
        (test, train([f for f, t in zip(real_feats, test) if not t] + list(extra_feats), settings))
        for test in folds(real, scheme)
    ]


def fold_choices(test_feats, models: list[tuple[np.ndarray, object]], settings: TrainingSettings) -> list[int]:
    """Each real object's choice by the model of its fold (``fold_models``), from its features under
    the fits the selector would see (``test_feats``)."""
    choices = [None] * len(test_feats)
    for test, model in models:
        for k in np.flatnonzero(test):
            choices[k] = test_feats[k].labels[int(np.argmax(ranked_scores(model, test_feats[k], settings)))]
    return choices


def cross_validate(
    real, real_feats, extra_feats, settings: TrainingSettings, scheme: str, train=train_from_featurised, test_feats=None
) -> list[int]:
    """Each real object's choice by a model trained without its fold (scored on ``test_feats``, by
    default the training features)."""
    models = fold_models(real, real_feats, extra_feats, settings, scheme, train)
    return fold_choices(real_feats if test_feats is None else test_feats, models, settings)


TRIED = (
    ("linear, real objects only", TrainingSettings(catalogue_weight=0.0)),
    ("linear, catalogue weight 0.25", TrainingSettings(catalogue_weight=0.25)),
    ("linear, catalogue weight 1", TrainingSettings(catalogue_weight=1.0)),
    ("linear, catalogue weight 1, L2 10", TrainingSettings(catalogue_weight=1.0, l2=10.0)),
    ("linear, families not balanced", TrainingSettings(catalogue_weight=1.0, balance_families=False)),
    ("4 tanh units × 3 members, catalogue weight 1", TrainingSettings(hidden=4, members=3, catalogue_weight=1.0)),
    (
        "4 tanh units × 10 members, catalogue weight 1, default fits only (shipped until session 22)",
        dataclasses.replace(SHIPPED, fit_views=False),
    ),
    ("4 tanh units × 10 members, catalogue weight 1, fits within their points too", SHIPPED),
    (
        "8 tanh units × 3 members, L2 3, catalogue weight 1",
        TrainingSettings(hidden=8, members=3, l2=3.0, catalogue_weight=1.0),
    ),
)
"""Training settings compared (grouped 5-fold by family); the shipped ones are SHIPPED."""


def source_key() -> str:
    """What segmentations and fits depend on: the mesh reader, the segmenter, fitter, surface and
    superquadric geometry code."""
    root = HERE.parent
    files = sorted(
        [
            *(root / "plugins" / "segmenters").glob("*.py"),
            *(root / "plugins" / "primitives").glob("*.py"),
            root / "gbc_framework" / "surface.py",
            root / "gbc_framework" / "superquadric.py",
            root / "gbc_framework" / "parts.py",
            root / "gbc_framework" / "meshio.py",
            root / "plugins" / "selectors" / "labelled.py",
            root / "plugins" / "selectors" / "fit_views.py",
        ]
    )
    return hashlib.sha1(b"".join(f.read_bytes() for f in files) + repr(FIT_VIEWS).encode()).hexdigest()


def catalogue_key() -> str:
    """What the segmented catalogue depends on besides the stages: its templates and meshing."""
    selectors = HERE.parent / "plugins" / "selectors"
    return hashlib.sha1(
        b"".join((selectors / f).read_bytes() for f in ("catalogue.py", "catalogue_objects.py"))
    ).hexdigest()


def segmented(items, workers: int, seeds: tuple[int, ...] = SEEDS) -> tuple[list, list]:
    """The real objects (every pipeline seed) and the catalogue, segmented and fitted (cached)."""
    key = source_key() + "|".join(f"{i.name}:{i.path.stat().st_size}" for i in items) + f"|seeds {seeds}"
    real = cached("real", key, lambda: segment_all(items, seeds, workers, views=FIT_VIEWS))
    catalogue = cached(
        "catalogue", source_key() + catalogue_key(), lambda: segment_catalogue_all(workers, views=FIT_VIEWS)
    )
    return real, catalogue


def run_time_fits_of(seg) -> tuple:
    """The fits the shipped selector makes of one object's parts at run time besides the pipeline's
    (its own method): its second fits, and its redraws with theirs."""
    if "ranker" not in _SELECTOR:
        _SELECTOR["ranker"] = RankerSelector(RankerParams())
    ctx = RunContext(seg.seed, np.random.default_rng(0), "selector")
    return tuple(_SELECTOR["ranker"].fits(seg.obj, seg.parts, seg.primitives, ctx)[1:])


_SELECTOR: dict = {}
"""The shipped ranker, built once per process."""


def run_time_fits_key() -> str:
    """What the selector's own fits depend on besides the segmentations: its code and defaults."""
    selectors = HERE.parent / "plugins" / "selectors"
    return hashlib.sha1((selectors / "ranker.py").read_bytes() + repr(RankerParams()).encode()).hexdigest()


def run_time_fits_all(real, workers: int) -> list:
    """The fits the selector would make of every real object's parts (cached)."""
    key = source_key() + run_time_fits_key() + "".join(f"{s.item.name}:{s.seed}" for s in real)
    with ProcessPoolExecutor(workers) as pool:
        return cached("run-time-fits", key, lambda: list(pool.map(run_time_fits_of, real, chunksize=1)))


def run_time_features(real, workers: int) -> list:
    """The real objects' features under their fits and the fits the selector would add (cached)."""
    extra = run_time_fits_all(real, workers)
    return featurise([dataclasses.replace(s, views=v) for s, v in zip(real, extra)], SHIPPED, fragments=True)


def seed_spread_lines(real, real_feats, extra_feats, test_feats, seed_zero: dict[str, list[int]]) -> list[str]:
    """The ranker's cells under every scheme for each of TRAINING_SEEDS (``seed_zero``: seed 0's
    choices per scheme, already made): how much of a difference between two settings is chance."""
    cells = {scheme: [] for scheme in SCHEMES}
    for seed in TRAINING_SEEDS:
        settings = dataclasses.replace(SHIPPED, seed=seed)
        for scheme in SCHEMES:
            choices = seed_zero[f"`ranker` ({scheme})"] if seed == SHIPPED.seed else None
            choices = choices or cross_validate(real, real_feats, extra_feats, settings, scheme, test_feats=test_feats)
            t = tally(real, choices)
            cells[scheme].append(f"{t['AO'][0]} / {t['MP'][0]} / {t['ALO'][0]}")
    return [
        "",
        f"The `ranker` over training seeds {', '.join(map(str, TRAINING_SEEDS))} (seed {SHIPPED.seed} is the "
        "shipped weights' and the rows above): AO / CO most people / CO at least one, in object-seeds.",
        "",
        "| scheme | " + " | ".join(f"seed {s}" for s in TRAINING_SEEDS) + " |",
        "|---|" + "---:|" * len(TRAINING_SEEDS),
        *(f"| {scheme} | " + " | ".join(row) + " |" for scheme, row in cells.items()),
    ]


def choices_of(model, feats, settings: TrainingSettings = SHIPPED) -> list[int]:
    return [f.labels[int(np.argmax(ranked_scores(model, f, settings)))] for f in feats]


def labelled_command(script: str, labels) -> str:
    """The heading of a labelled-objects benchmark's section: the command that writes it."""
    return f"Command: `.venv/bin/python benchmarks/{script} {' '.join(map(str, labels))} --write`."


def labelled_objects_arguments(doc: str, argv=None, seeds: bool = False) -> argparse.Namespace:
    """The command line the selection benchmarks share: labels files, --workers, --write (and, with
    ``seeds``, --seeds: other pipeline seeds, a fresh draw of every fit, printed but never written)."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("labels", nargs="+", type=Path)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--write", action="store_true", help="write the tables into benchmarks/RESULTS.md")
    if seeds:
        ap.add_argument(
            "--seeds",
            type=lambda text: tuple(int(s) for s in text.split(",")),
            default=SEEDS,
            help=f"pipeline seeds, comma-separated (default {','.join(map(str, SEEDS))}, the headline's)",
        )
    args = ap.parse_args(argv)
    if seeds and args.write and args.seeds != SEEDS:
        ap.error(f"--write is for the headline's pipeline seeds {','.join(map(str, SEEDS))}; print other seeds' tables")
    return args


def main(argv=None) -> int:
    args = labelled_objects_arguments(__doc__, argv, seeds=True)
    start = time.perf_counter()
    items = read_labels(args.labels)
    real, catalogue = segmented(items, args.workers, args.seeds)
    real_feats, extra_feats = featurise(real, SHIPPED), featurise(catalogue, SHIPPED)
    test_feats = run_time_features(real, args.workers)  # what the selector sees: its own fits too
    families = Counter(i.family for i in items)
    head = [
        f"{len(items)} real objects ({len(families)} families: "
        + ", ".join(f"{f} {n}" for f, n in families.most_common())
        + f") × pipeline seeds {', '.join(map(str, args.seeds))}; "
        f"{len(catalogue)} segmented catalogue objects in every training fold. A part some segmentation lets be "
        "chosen exists on "
        f"{sum(s.answerable for s in real)} of {len(real)} object-seeds (the oracle row).",
        "",
    ]

    rows = {"oracle (the best part of these segments)": tally(real, [best_part(s) for s in real])}
    for name in BASELINES:
        rows[f"`{name}`" + (" (the paper's pair MLP, trained on the catalogue only)" if name == "mlp" else "")] = tally(
            real, baseline_choices(real, name)
        )
    headline, by_family = None, {"`mlp`": baseline_choices(real, "mlp")}
    five = fold_models(real, real_feats, extra_feats, SHIPPED, "family-5fold")  # the headline, and calibration's
    for scheme in SCHEMES:
        choices = (
            fold_choices(test_feats, five, SHIPPED)
            if scheme == "family-5fold"
            else cross_validate(real, real_feats, extra_feats, SHIPPED, scheme, test_feats=test_feats)
        )
        rows[f"**`ranker`, {scheme}**"] = tally(real, choices)
        headline = headline or rows[f"**`ranker`, {scheme}**"]
        by_family[f"`ranker` ({scheme})"] = choices
    model = train_calibrated(list(real_feats) + list(extra_feats), SHIPPED)
    rows["`ranker`, training set (every real object: not evidence)"] = tally(real, choices_of(model, test_feats))
    lines = head + ["| selector | AO | CO most people | CO at least one |", "|---|---:|---:|---:|"]
    lines += [f"| {name} | {pct(r['AO'])} | {pct(r['MP'])} | {pct(r['ALO'])} |" for name, r in rows.items()]

    lines += [
        "",
        "Per family (AO objects; CO: most people), objects × seeds:",
        "",
        "| family | " + " | ".join(by_family) + " | oracle |",
        "|---|" + "---:|" * (len(by_family) + 1),
    ]
    for family, _ in families.most_common():
        members = [k for k, s in enumerate(real) if s.item.family == family]
        cells = []
        for choices in by_family.values():
            ok = sum(right(real[k], choices[k]) for k in members)
            cells.append(f"{ok}/{len(members)}")
        cells.append(
            f"{sum(real[k].votes.max() == max(p['votes'] for p in real[k].item.entry['parts']) for k in members)}"
            f"/{len(members)}"
        )
        lines.append(f"| {family} | " + " | ".join(cells) + " |")
    lines += wrong_choice_lines(real, {name: c for name, c in by_family.items() if name != "`mlp`"})
    lines += seed_spread_lines(real, real_feats, extra_feats, test_feats, by_family)
    lines += calibration_lines(real, real_feats, extra_feats, test_feats, five)
    lines += [
        "",
        "Training settings tried (grouped 5-fold by family; AO, MP, ALO):",
        "",
        "| settings | AO | CO most people | CO at least one |",
        "|---|---:|---:|---:|",
    ]
    for name, settings in TRIED:
        r = tally(real, cross_validate(real, real_feats, extra_feats, settings, "family-5fold", test_feats=test_feats))
        lines.append(
            f"| {name}{' (shipped)' if settings == SHIPPED else ''} | {pct(r['AO'])} | {pct(r['MP'])} | "
            f"{pct(r['ALO'])} |"
        )

    shipped = load_weights()
    same = (
        len(shipped.layers) == len(model.layers)
        and all(np.array_equal(a, b) for la, lb in zip(shipped.layers, model.layers) for a, b in zip(la, lb))
        and np.array_equal(shipped.mean, model.mean)
        and shipped.temperature == model.temperature
    )
    lines += [
        "",
        f"Shipped weights (`gbc_plugins/selectors/data/{WEIGHTS_FILE}`) equal these training-set weights bit for "
        f"bit: {'yes' if same else 'no'}.",
        f"({time.perf_counter() - start:.0f} s)",
    ]
    command = labelled_command("selection_cv.py", args.labels)
    publish("selection-cv", "\n".join(lines) + "\n", args.write, command)
    return 0 if headline else 1


if __name__ == "__main__":
    raise SystemExit(main())
