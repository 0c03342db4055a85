"""Does the default pipeline's choice depend on how the mesh is written? (issue 21)

    .venv/bin/python benchmarks/input_form.py ../shared/data/objects/labels.json \
        ../shared/data/objects2/labels.json [--write]

Every real labelled object is run through the default pipeline (`gbc_framework.api.grasp`, seed 0)
three times: as given; with its faces in a random order; and as STL, which writes every face's
vertices again, so that they are merged on reading and come out in another order. A user's file can
come either way. Each run's choice is scored as in Table I on the object's own labels (written in
build/input-form/). The shipped weights were trained on these objects, so the verdicts are
training-set figures: what this measures is whether the three forms agree.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import sys  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import trimesh  # noqa: E402

from gbc_framework import api  # noqa: E402
from gbc_framework.ablation.jobs import chosen_parts  # noqa: E402
from gbc_plugins.selectors.labelled import LabelledObject, read_labels  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results_file import publish  # noqa: E402
from selection import score  # noqa: E402
from selection_cv import labelled_command, labelled_objects_arguments  # noqa: E402

MESHES = Path(__file__).resolve().parent.parent / "build" / "input-form"
FORMS = ("as given", "faces shuffled", "STL")


def written_forms(item: LabelledObject) -> list[tuple[Path, np.ndarray | None]]:
    """The object's file in each of FORMS, with the face order of the shuffled one (else None)."""
    mesh = trimesh.load(item.path, force="mesh", process=False)
    order = np.random.default_rng(0).permutation(len(mesh.faces))
    MESHES.mkdir(parents=True, exist_ok=True)
    shuffled, stl = MESHES / f"{item.name}-shuffled.ply", MESHES / f"{item.name}.stl"
    trimesh.Trimesh(mesh.vertices, mesh.faces[order], process=False).export(shuffled)
    mesh.export(stl)
    return [(item.path, None), (shuffled, order), (stl, None)]


def verdicts(item: LabelledObject) -> list[tuple[int, dict[str, bool]]]:
    """(parts, Table I verdict) of the default pipeline's choice on each of the object's FORMS."""
    out = []
    for path, order in written_forms(item):
        result = api.grasp(path, seed=0).result
        labels = result.object.labels_for_input(result.segmentation.face_labels)
        if order is not None:  # back to the file's own face order, which the labels refer to
            labels = labels[np.argsort(order)]
        covered = chosen_parts(item.entry, labels, result.selection.part_label)
        out.append((len(result.parts), score(item.entry, covered)))
    return out


def main(argv=None) -> int:
    args = labelled_objects_arguments(__doc__, argv)
    start = time.perf_counter()
    items = read_labels(args.labels)
    with ProcessPoolExecutor(args.workers) as pool:
        runs = list(pool.map(verdicts, items, chunksize=1))
    lines = [
        f"{len(items)} real objects, default pipeline, seed 0. AO / CO most people / CO at least one, in "
        "objects (training-set figures: the shipped weights saw these objects).",
        "",
        "| form of the file | parts (mean) | AO | CO most people | CO at least one |",
        "|---|---:|---:|---:|---:|",
    ]
    for k, form in enumerate(FORMS):
        ao = sum(r[k][1]["AO"] for i, r in zip(items, runs) if i.entry["class"] == "AO")
        mp = sum(r[k][1]["MP"] for i, r in zip(items, runs) if i.entry["class"] != "AO")
        alo = sum(r[k][1]["ALO"] for i, r in zip(items, runs) if i.entry["class"] != "AO")
        parts = np.mean([r[k][0] for r in runs])
        lines.append(f"| {form} | {parts:.1f} | {ao} | {mp} | {alo} |")
    key = {i.name: "AO" if i.entry["class"] == "AO" else "MP" for i in items}
    differ = [
        f"{i.name} ("
        + ", ".join(f"{f}: " + ("right" if r[k][1][key[i.name]] else "wrong") for k, f in enumerate(FORMS))
        + ")"
        for i, r in zip(items, runs)
        if len({r[k][1][key[i.name]] for k in range(len(FORMS))}) > 1
    ]
    lines += ["", "Objects whose verdict depends on the form: " + ("; ".join(differ) if differ else "none") + "."]
    lines += ["", f"({time.perf_counter() - start:.0f} s)"]
    command = labelled_command("input_form.py", args.labels)
    publish("input-form", "\n".join(lines) + "\n", args.write, command)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
