"""The paper's Table I on real objects (issue 6): segment → fit → select through the full chain,
scored against human grasp labels, for the MLP selector and the baselines.

    .venv/bin/python benchmarks/selection.py ../shared/data/objects/labels.json [--write]

Scoring (as in the labels' README): a labelled part is chosen when most of its labelled faces (of at
least one member, for grouped parts) carry the selected segment's label and no other labelled part
is covered that way. AO: the agreed part chosen; CO most-people: the part with the most votes;
CO at-least-one: any part with a vote.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections import Counter  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from gbc_framework.ablation.jobs import chosen_parts, selection_verdict  # noqa: E402
from gbc_framework.config import build_config, read_yaml  # noqa: E402
from gbc_framework.manager import PluginManager  # noqa: E402
from gbc_framework.meshio import load_object  # noqa: E402
from gbc_framework.parts import parts_from_segmentation  # noqa: E402
from gbc_framework.pipeline import Pipeline  # noqa: E402
from gbc_framework.stages import RunContext  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results_file import publish  # noqa: E402
from segmentation import NO_FIT_CHECK_PIPELINE  # noqa: E402  (the ablation both benchmarks run)

HERE = Path(__file__).resolve().parent
SELECTORS = (
    "mlp",
    "mlp-fitted-class",
    "mlp-round-robin",
    "mlp-all-parts",
    "largest",
    "smallest",
    "most-elongated",
    "random",
)
VARIANTS = {
    "mlp-fitted-class": {"plugin": "mlp", "params": {"class_uncertainty": False}},
    "mlp-round-robin": {"plugin": "mlp", "params": {"aggregate": "round-robin"}},
    "mlp-all-parts": {"plugin": "mlp", "params": {"min_exposure": 0.0}},
}
"""Selector variants measured besides the registered plugins with their defaults."""
TRAINING_SEEDS = (1, 2)
"""The shipped weights are trained with seed 0; the same training with these seeds shows how much
Table I owes to the draw of synthetic pairs and initial weights."""


def measured_selectors(trained: dict[str, dict] | None = None) -> dict[str, dict]:
    """Name → selector config of everything measured: SELECTORS (plugins and VARIANTS), then ``trained``."""
    return {name: VARIANTS.get(name, {"plugin": name}) for name in SELECTORS} | (trained or {})


def train_with_seeds(directory: Path, seeds: tuple[int, ...] = TRAINING_SEEDS) -> dict[str, dict]:
    """``gbc train-selector --seed N -o directory/...`` (the documented command, its defaults) for each
    seed; the mlp configs using those weights."""
    from gbc_framework.cli import main as gbc

    out = {}
    for seed in seeds:
        path = directory / f"mlp_seed{seed}.npz"
        if gbc(["train-selector", "--seed", str(seed), "-o", str(path)]) != 0:
            raise RuntimeError(f"gbc train-selector --seed {seed} failed")
        out[f"mlp-trained-{seed}"] = {"plugin": "mlp", "params": {"weights": str(path)}}
    return out


def _selectors(pm: PluginManager, configs: dict[str, dict]) -> dict:
    """Every measured selector, built once through the config like a pipeline would."""
    out = {}
    for name, config in configs.items():
        choice = build_config({"stages": {"selector": config}}, pm).stages["selector"]
        out[name] = choice.plugin.spec.factory(choice.params)
    return out


def score(entry: dict, covered: list[str]) -> dict[str, bool]:
    """The package's Table I verdict (gbc_framework.ablation.jobs), as booleans."""
    v = selection_verdict(entry, covered)
    return {"AO": bool(v["selection_ao"]), "MP": bool(v["selection_mp"]), "ALO": bool(v["selection_alo"])}


def evaluate(
    labels_path: Path,
    seeds: tuple[int, ...] = (0, 1, 2),
    configs: dict[str, dict] | None = None,
    pipeline: dict | None = None,
) -> list[str]:
    """Table I over pipeline seeds: each seed's segmenter, fitter and selectors get the contexts a
    ``gbc run --seed N`` gives them (the fitter's random subsets differ, so do borderline choices).
    ``pipeline``: a pipeline file's settings for the segmenter and fitter (default: the defaults)."""
    root = labels_path.parent
    entries = [e for e in json.loads(labels_path.read_text()) if e.get("usable", True)]
    pm = PluginManager(autoload=False)
    selectors = _selectors(pm, configs or measured_selectors())
    names = tuple(selectors)
    pipelines = [Pipeline(build_config({**(pipeline or {}), "seed": seed}, pm), pm) for seed in seeds]
    rows = ["| object | class | parts | " + " | ".join(names) + " |", "|---|---|---:|" + "---|" * len(names)]
    tally = {s: [Counter() for _ in seeds] for s in names}
    counts = Counter()
    for e in entries:
        obj = load_object(root / e["file"], bodies="all")
        counts[e["class"]] += 1
        marks: dict[str, list[str]] = {name: [] for name in names}
        covers: dict[str, Counter] = {name: Counter() for name in names}
        n_parts = []
        for k, pipeline in enumerate(pipelines):
            seg = pipeline.segment(obj)
            parts = parts_from_segmentation(obj, seg)
            n_parts.append(len(parts))
            prims = pipeline.plugins["primitives"].fit(obj, parts, pipeline.context("primitives"))
            for name, sel in selectors.items():
                choice = sel.select(obj, parts, prims, pipeline.context("selector"))
                covered = chosen_parts(e, seg.face_labels, choice.part_label)
                s = score(e, covered)
                if e["class"] == "AO":
                    tally[name][k]["AO"] += s["AO"]
                else:
                    tally[name][k]["MP"] += s["MP"]
                    tally[name][k]["ALO"] += s["ALO"]
                marks[name].append("✓" if (s["AO"] if e["class"] == "AO" else s["MP"]) else ("~" if s["ALO"] else "✗"))
                covers[name]["+".join(covered) or "(none)"] += 1
        parts_cell = str(n_parts[0]) if len(set(n_parts)) == 1 else "/".join(map(str, n_parts))
        cells = [f"{''.join(marks[name])} {', '.join(c for c, _ in covers[name].most_common())}" for name in names]
        rows.append(f"| {e['name']} | {e['class']} | {parts_cell} | " + " | ".join(cells) + " |")
    ao, co = counts["AO"], counts["CO"]
    n = len(seeds)

    def rate(name: str, key: str, of: int) -> str:
        per = [t[key] for t in tally[name]]
        return f"{sum(per) / max(of * n, 1):.0%} ({sum(per)}/{of * n}; {'/'.join(map(str, per))})"

    summary = [
        f"Pipeline seeds {', '.join(map(str, seeds))} (each object run once per seed; in brackets: total, then per "
        "seed).",
        "",
        "| selector | AO success | CO most people | CO at least one |",
        "|---|---:|---:|---:|",
    ]
    for name in names:
        summary.append(f"| `{name}` | {rate(name, 'AO', ao)} | {rate(name, 'MP', co)} | {rate(name, 'ALO', co)} |")
    trained = ["mlp"] + [name for name in names if name.startswith("mlp-trained-")]
    if len(trained) > 1:  # the shipped training over its seeds: one figure per training seed, then their mean

        def over_training(key: str, of: int) -> str:
            per = [sum(t[key] for t in tally[name]) for name in trained]
            return f"{sum(per) / max(of * n * len(per), 1):.0%} ({'/'.join(map(str, per))} of {of * n})"

        summary.append(
            f"| {', '.join(f'`{name}`' for name in trained)} together | "
            f"{over_training('AO', ao)} | {over_training('MP', co)} | {over_training('ALO', co)} |"
        )
    summary.append("| paper (its own 54 objects) | 81% | 55% | 85% |")
    return (
        summary
        + [
            "",
            "Per object, one mark per seed (✓ success, ~ a part someone grasps, ✗ wrong), then the labelled part(s) "
            "the chosen segment covers (most frequent first):",
            "",
        ]
        + rows
    )


def held_out_chain(variants: int = 2, seed: int = 1000, configs: dict[str, dict] | None = None) -> list[str]:
    """The whole chain on catalogue objects drawn with a seed training never used (meshed, segmented,
    fitted, selected): right when the chosen segment lies mostly on a part people grasp."""
    from gbc_framework.meshio import object_from_mesh
    from gbc_plugins.selectors.catalogue import CATALOGUE
    from gbc_plugins.selectors.catalogue_objects import place_parts, placed_mesh
    from gbc_plugins.selectors.realistic import face_parts

    pm = PluginManager(autoload=False)
    pipeline = Pipeline(build_config({}, pm), pm)
    selectors = _selectors(pm, configs or measured_selectors())
    names = tuple(selectors)
    rng = np.random.default_rng(seed)
    right, total = Counter(), 0
    missed: dict[str, list[str]] = {name: [] for name in names}
    for t in CATALOGUE:
        for v in range(variants):
            placed = place_parts(t, rng)
            obj = object_from_mesh(placed_mesh(placed, 40, 64), source=f"{t.name}-{v}")
            seg = pipeline.plugins["segmenter"].segment(
                obj, RunContext(seed, np.random.default_rng([seed, v]), "segmenter")
            )
            parts = parts_from_segmentation(obj, seg)
            prims = pipeline.plugins["primitives"].fit(
                obj, parts, RunContext(seed, np.random.default_rng([seed, v, 1]), "primitives")
            )
            owner = face_parts(obj.mesh, placed)
            total += 1
            for name, sel in selectors.items():
                chosen = sel.select(
                    obj, parts, prims, RunContext(seed, np.random.default_rng(seed), "selector")
                ).part_label
                faces = next(p.face_ids for p in parts if p.label == chosen)
                counts = np.bincount(owner[faces], weights=obj.mesh.area_faces[faces], minlength=len(placed))
                ok = placed[int(np.argmax(counts))].part.name in t.grasp
                right[name] += ok
                if not ok and f"{t.name}" not in missed[name]:
                    missed[name].append(t.name)
    rows = [
        f"Whole chain on {total} held-out catalogue objects ({variants} per template, seed {seed}; training used "
        "seed 0): "
        "right when the chosen segment lies mostly on a part people grasp (`mlp-trained-N`: the same training as the "
        "shipped "
        "weights with seed N).",
        "",
        "| selector | right | templates missed |",
        "|---|---:|---|",
    ]
    for name in names:
        rows.append(
            f"| `{name}` | {right[name] / max(total, 1):.0%} ({right[name]}/{total}) | "
            f"{', '.join(missed[name]) or '—'} |"
        )
    return rows


def held_out_templates(folds: int = 5, members: int = 5) -> list[str]:
    """Generalisation to object types never seen in training: the catalogue split into ``folds``
    groups of templates; a model trained (``members`` MLPs, exact descriptions, seed 0) on the
    others is scored on each group's variants, as the shipped model is on all templates."""
    from gbc_plugins.selectors.catalogue import CATALOGUE
    from gbc_plugins.selectors.mlp_training import train, validate

    rows = [
        "Each fold's templates are left out of training (exact catalogue descriptions, `--realistic 0`, "
        f"{members} members, seed 0) and scored on 40 variants each: the tournament's object accuracy, and pair "
        "accuracy "
        "on clean and perturbed descriptions. 'Seen' is the same model on its own training templates' new variants.",
        "",
        "| fold | unseen templates | object accuracy (unseen) | pair accuracy clean / perturbed (unseen) | object "
        "accuracy (seen) | missed (share of variants) |",
        "|---:|---|---:|---:|---:|---|",
    ]
    hits = total = 0
    for f in range(folds):
        unseen = tuple(t for i, t in enumerate(CATALOGUE) if i % folds == f)
        seen = tuple(t for i, t in enumerate(CATALOGUE) if i % folds != f)
        w, _ = train(seed=0, realistic=0, members=members, templates=seen, log=lambda *a: None)
        out = validate(w, 0, unseen)
        per = {t.name: validate(w, 0, (t,), objects=40)["object_accuracy"] for t in unseen}
        missed = ", ".join(f"{n} ({1 - a:.0%})" for n, a in per.items() if a < 0.5) or "—"
        hits += out["object_accuracy"] * len(unseen)
        total += len(unseen)
        rows.append(
            f"| {f + 1} | {', '.join(t.name for t in unseen)} | {out['object_accuracy']:.0%} | "
            f"{out['pair_accuracy']:.0%} / {out['pair_accuracy_perturbed']:.0%} | "
            f"{validate(w, 0, seen, objects=10)['object_accuracy']:.0%} | {missed} |"
        )
    rows += [
        "",
        f"Mean object accuracy on unseen templates: **{hits / max(total, 1):.0%}** (templates missed in at least "
        "half their variants are listed).",
    ]
    return rows


SPREAD_FIGURES = {
    "epsilon": ("e1", "e2"),
    "gain": ("taper_gain", "bend_gain"),
    "taper": ("taper",),
    "bend": ("bend_angle",),
}
"""The fitter's decision quantities, grouped as :class:`FitSpread` holds their spreads."""
SPREAD_WINDOW = {
    "e1": (0.0, 2.0),
    "e2": (0.0, 2.0),
    "taper_gain": (-0.25, 0.75),
    "bend_gain": (-0.25, 0.75),
    "taper": (0.0, 0.6),
    "bend_angle": (0.0, 1.0),
}
"""Values are clipped to these windows around the fitter's cuts (gains 0.25, |K| 0.2, bend 0.3 rad)
before their spread is taken: only the spread near a cut matters, and a gain far below it can be
any negative number (a near-perfect rigid fit), a ring's bend angle anything up to π."""


def fit_spread(seeds: int = 5, noise: float = 3e-4, variants: int = 1) -> tuple[list[str], dict[str, float]]:
    """Seed-to-seed spread of the fitter's decision quantities (ε1, ε2, taper and bend gains and
    sizes) on catalogue meshes with scan-like noise (σ = ``noise`` m along the normals): each part
    is fitted with ``seeds`` pipeline seeds; the pooled standard deviation over parts (the root
    mean of each part's variance) is what :mod:`class_uncertainty` softens the class cuts by."""
    import trimesh

    from gbc_framework.meshio import object_from_mesh
    from gbc_plugins.selectors.catalogue import CATALOGUE
    from gbc_plugins.selectors.catalogue_objects import place_parts, placed_mesh
    from gbc_plugins.selectors.class_uncertainty import SPREAD

    pm = PluginManager(autoload=False)
    pipelines = [Pipeline(build_config({"seed": seed}, pm), pm) for seed in range(seeds)]
    variances: dict[str, list[float]] = {k: [] for group in SPREAD_FIGURES.values() for k in group}
    for ti, t in enumerate(CATALOGUE):
        rng = np.random.default_rng([7, ti])
        for _ in range(variants):
            mesh = placed_mesh(place_parts(t, rng), 40, 64)
            mesh = trimesh.Trimesh(
                mesh.vertices + mesh.vertex_normals * rng.normal(0.0, noise, (len(mesh.vertices), 1)), mesh.faces
            )
            obj = object_from_mesh(mesh, source=t.name)
            seg = pipelines[0].segment(obj)
            parts = parts_from_segmentation(obj, seg)
            fits = [pipe.plugins["primitives"].fit(obj, parts, pipe.context("primitives")) for pipe in pipelines]
            for k in range(len(parts)):
                runs = [f[k] for f in fits]
                if any(r.kind == "unknown" for r in runs):
                    continue
                values = {"e1": [r.epsilon[0] for r in runs], "e2": [r.epsilon[1] for r in runs]}
                values.update(
                    {q: [r.margins[q] for r in runs] for q in ("taper_gain", "bend_gain", "taper", "bend_angle")}
                )
                for q, v in values.items():
                    lo, hi = SPREAD_WINDOW[q]
                    variances[q].append(float(np.var(np.clip(v, lo, hi), ddof=1)))
    measured = {
        name: float(np.sqrt(np.mean([x for q in group for x in variances[q]])))
        for name, group in SPREAD_FIGURES.items()
    }
    rows = [
        f"Catalogue meshes ({len(CATALOGUE)} templates × {variants}, normal noise σ = {noise * 1000:.1f} mm), "
        f"{len(variances['e1'])} parts, each fitted with pipeline seeds 0–{seeds - 1}; pooled standard deviation "
        "(values clipped to a window around each cut):",
        "",
        "| quantity | measured spread | used (`class_uncertainty.SPREAD`) |",
        "|---|---:|---:|",
    ]
    rows += [
        f"| {name} ({', '.join(SPREAD_FIGURES[name])}) | {measured[name]:.3f} | {getattr(SPREAD, name):.3f} |"
        for name in SPREAD_FIGURES
    ]
    return rows, measured


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "labels", type=Path, nargs="?", default=HERE.parent.parent / "shared" / "data" / "objects" / "labels.json"
    )
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2], help="pipeline seeds for Table I")
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args()
    if not args.labels.exists():
        print(f"{args.labels}: not found")
        return 2
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        configs = measured_selectors(train_with_seeds(Path(tmp)))
        table = evaluate(args.labels, tuple(args.seeds), configs)
        trained = {name: config for name, config in configs.items() if name == "mlp" or name.startswith("mlp-trained-")}
        no_fit_check = evaluate(args.labels, tuple(args.seeds), trained, read_yaml(NO_FIT_CHECK_PIPELINE))
        held_out = held_out_chain(configs=configs)
    body = "\n".join(
        [
            "Command: `.venv/bin/python benchmarks/selection.py ../shared/data/objects/labels.json --write`. "
            "Chain: default segmenter (`curvature`) → `superquadric` → selector. `mlp-trained-N`: the shipped training "
            "(`gbc train-selector --seed N`, its defaults) with another seed; the shipped weights use seed 0.",
            "",
        ]
        + table
        + [
            "",
            "### Without the segmenter's fit check (`examples/pipelines/no-fit-check.yaml`)",
            "",
            "The same objects, seeds and selectors through `gbc grasp -p examples/pipelines/no-fit-check.yaml` "
            "(`fit_merge: 0`: parts cut at concavities only; the selectors were trained with the default segmenter, "
            "fit check on):",
            "",
        ]
        + no_fit_check
        + ["", "### Held-out synthetic objects", ""]
        + held_out
        + ["", "### Unseen templates (leave templates out)", ""]
        + held_out_templates()
        + ["", "### The fitter's seed-to-seed spread (the `mlp` selector's class uncertainty)", ""]
        + fit_spread()[0]
        + ["", f"Total benchmark time: {time.perf_counter() - started:.0f} s.", ""]
    )
    heading = "## Selection (the paper's Table I on the 21 development objects: features were tuned on them)"
    publish("selection", body, args.write, heading)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
