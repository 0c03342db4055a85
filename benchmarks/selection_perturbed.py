"""Selection on perturbed copies of the real labelled objects: noise, other meshes, other frames (issue 21).

    .venv/bin/python benchmarks/selection_perturbed.py ../shared/data/objects/labels.json \
        ../shared/data/objects2/labels.json [--write]

How much of the cross-validated figure survives inputs unlike the development objects. Each object's
vertices are moved by Gaussian noise (σ a fraction of its bounding-box diagonal), or its mesh is
decimated to a share of its faces (quadric decimation; each label's sample faces become the faces
nearest to their sample points), or it is cut into separate pieces, as CAD and PartNet models are
built: every segment of its default segmentation becomes a surface of its own, moved rigidly in a
random direction by a fraction of the diagonal, so that pieces meet with gaps and overlaps instead
of shared edges (the labels' faces stay where they are), or it is turned by a random rotation and
moved (a sensor's or a CAD file's own frame), or its faces are subdivided (a finer mesh of the same
shape). Every copy is segmented and fitted by the
default stages (pipeline seed 0, cached in build/selection-perturbed/) and scored by selection_cv.py's
family-5fold models, trained on the clean objects, beside the baselines and the oracle of the same
segments.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import dataclasses  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import zlib  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import trimesh  # noqa: E402

from gbc_plugins.selectors.labelled import LabelledObject, read_labels, segment_labelled  # noqa: E402
from gbc_plugins.selectors.ranker_training import SHIPPED, featurise, ranked_scores  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import selection_cv as cv  # noqa: E402
from results_file import publish  # noqa: E402

MESHES = Path(__file__).resolve().parent.parent / "build" / "selection-perturbed"
SEED = 0
PERTURBATIONS = (
    ("vertex noise σ = 0.02 % of the diagonal", "noise", 0.0002),
    ("vertex noise σ = 0.05 %", "noise", 0.0005),
    ("vertex noise σ = 0.1 %", "noise", 0.001),
    ("decimated to 50 % of the faces", "decimate", 0.5),
    ("decimated to 25 %", "decimate", 0.25),
    ("separate pieces (each segment moved by 0.1 % of the diagonal)", "pieces", 0.001),
    ("rotated at random and moved by its diagonal", "rotate", 1.0),
    ("subdivided (every face split in four)", "subdivide", 1.0),
)


def perturbed_item(
    item: LabelledObject, kind: str, amount: float, segments: np.ndarray | None = None
) -> LabelledObject:
    """``item`` with its mesh perturbed (written under build/selection-perturbed/) and its labels'
    sample faces moved to the perturbed mesh. The noise is seeded by the object's name."""
    mesh = trimesh.load(item.path, force="mesh", process=False)
    vertices, faces = np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces)
    entry = dict(item.entry)
    rng = np.random.default_rng([SEED, zlib.crc32(item.name.encode())])
    diagonal = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    if kind == "noise":
        out = trimesh.Trimesh(vertices + rng.normal(scale=amount * diagonal, size=vertices.shape), faces, process=False)
    elif kind == "pieces":
        out = separate_pieces(vertices, faces, segments, amount * diagonal, rng)
    elif kind == "rotate":  # the faces keep their order, so the labels' faces stay; their points turn
        rotation, shift = random_rotation(rng), amount * diagonal * rng.normal(size=3) / np.sqrt(3)
        out = trimesh.Trimesh(vertices @ rotation.T + shift, faces, process=False)
        entry["parts"] = [
            {**part, "face_points": (np.asarray(part["face_points"], dtype=float) @ rotation.T + shift).tolist()}
            for part in entry["parts"]
        ]
    else:
        if kind == "subdivide":
            out = trimesh.Trimesh(*trimesh.remesh.subdivide(vertices, faces), process=False)
        else:
            out = trimesh.Trimesh(vertices, faces, process=False).simplify_quadric_decimation(
                face_count=max(int(len(faces) * amount), 100)
            )
        parts = []
        for part in entry["parts"]:
            _, _, nearest = trimesh.proximity.closest_point(out, np.asarray(part["face_points"], dtype=float))
            parts.append({**part, "face_ids": [int(f) for f in nearest]})
        entry["parts"] = parts
    MESHES.mkdir(parents=True, exist_ok=True)
    path = MESHES / f"{item.name}-{kind}-{amount:g}.ply"
    out.export(path)
    return dataclasses.replace(item, path=path, entry=entry)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A rotation matrix drawn uniformly (QR of a Gaussian matrix, signs fixed, determinant +1)."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def separate_pieces(vertices: np.ndarray, faces: np.ndarray, labels: np.ndarray, shift: float, rng) -> trimesh.Trimesh:
    """The mesh with every segment (``labels``: per input face, the object segmented as it is) a
    surface of its own, moved rigidly by ``shift`` in a random direction; the faces keep their order."""
    owner = np.repeat(labels, 3)
    keys, copy = np.unique(np.stack([owner, faces.reshape(-1)], axis=1), axis=0, return_inverse=True)
    directions = rng.normal(size=(int(labels.max()) + 1, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    moved = vertices[keys[:, 1]] + shift * directions[keys[:, 0]]
    return trimesh.Trimesh(moved, copy.reshape(-1, 3), process=False)


def segmented_copy(job: tuple):
    """One perturbed object segmented and fitted as the pipeline would, with the ranker's own fits."""
    item, kind, amount, segments = job
    seg = segment_labelled(perturbed_item(item, kind, amount, segments), SEED)
    return dataclasses.replace(seg, views=cv.run_time_fits_of(seg))


def perturbed_segments(items, kind: str, amount: float, workers: int, segments: dict | None = None) -> list:
    """Every object's perturbed copy, segmented and fitted (cached; the seed is part of the key, since
    it draws the noise and seeds the pipeline); ``segments`` gives the "pieces" copies each object's
    own segmentation (per input face, by name)."""
    key = (
        cv.source_key()
        + cv.run_time_fits_key()
        + f"{kind}{amount}seed{SEED}"
        + "|".join(f"{i.name}:{i.path.stat().st_size}" for i in items)
    )

    def make() -> list:
        with ProcessPoolExecutor(workers) as pool:
            jobs = [(i, kind, amount, (segments or {}).get(i.name)) for i in items]
            return list(pool.map(segmented_copy, jobs, chunksize=1))

    return cv.cached(f"perturbed-{kind}-{amount:g}", key, make)


def ranker_choices(segs, models_by_family: dict) -> list[int]:
    feats = featurise(segs, SHIPPED, fragments=True)
    return [
        f.labels[int(np.argmax(ranked_scores(models_by_family[s.item.family], f, SHIPPED)))]
        for s, f in zip(segs, feats)
    ]


def cell(tally: dict) -> str:
    return f"{tally['AO'][0]} / {tally['MP'][0]} / {tally['ALO'][0]}"


def main(argv=None) -> int:
    args = cv.labelled_objects_arguments(__doc__, argv)
    start = time.perf_counter()
    items = read_labels(args.labels)
    real, catalogue = cv.segmented(items, args.workers)
    real_feats, extra_feats = featurise(real, SHIPPED), featurise(catalogue, SHIPPED)
    models_by_family = {}
    for test, model in cv.fold_models(real, real_feats, extra_feats, SHIPPED, "family-5fold"):
        models_by_family.update({real[k].item.family: model for k in np.flatnonzero(test)})
    clean = [
        dataclasses.replace(s, views=extra)
        for s, extra in zip(real, cv.run_time_fits_all(real, args.workers))
        if s.seed == SEED
    ]
    inputs = [("the objects as they are", clean)]
    segments = {s.item.name: s.obj.labels_for_input(s.face_labels) for s in clean}  # for "pieces"
    inputs += [
        (name, perturbed_segments(items, kind, amount, args.workers, segments)) for name, kind, amount in PERTURBATIONS
    ]
    names = ["oracle", "`ranker` (family-5fold)"] + [f"`{b}`" for b in cv.BASELINES]
    n_ao = sum(i.entry["class"] == "AO" for i in items)
    n_co = len(items) - n_ao
    lines = [
        f"{len(items)} real objects, pipeline seed {SEED}; each cell is AO / CO most people / CO at least one in "
        f"objects (of {n_ao} / {n_co} / {n_co}). The `ranker` models never saw the object's family.",
        "",
        "| input | parts (mean) | " + " | ".join(names) + " |",
        "|---|---:|" + "---:|" * len(names),
    ]
    for name, segs in inputs:
        choices = [[cv.best_part(s) for s in segs], ranker_choices(segs, models_by_family)]
        choices += [cv.baseline_choices(segs, b) for b in cv.BASELINES]
        parts = np.mean([len(s.parts) for s in segs])
        lines.append(f"| {name} | {parts:.1f} | " + " | ".join(cell(cv.tally(segs, c)) for c in choices) + " |")
    lines += ["", f"({time.perf_counter() - start:.0f} s)"]
    command = cv.labelled_command("selection_perturbed.py", args.labels)
    publish("selection-perturbed", "\n".join(lines) + "\n", args.write, command)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
