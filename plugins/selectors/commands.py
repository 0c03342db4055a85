"""The selectors' own ``gbc`` subcommands: ``train-selector`` (the ``mlp`` pair model),
``train-ranker`` (the ``ranker``) and ``example`` (catalogue objects, and the core's examples)."""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
import trimesh

from gbc_framework import CommandContext, Subcommand, hookimpl
from gbc_framework.destinations import atomic_write, check_file
from gbc_framework.errors import GBCError
from gbc_framework.examples import EXAMPLES, make_example

from . import pair_model, ranker_model
from .catalogue import TEMPLATES, catalogue_table
from .catalogue_objects import object_mesh
from .fragments import FRAGMENT_RATE

MESH_SUFFIXES = (".ply", ".obj", ".stl", ".off", ".glb")
CLOUD_SUFFIXES = (".xyz", ".npy", ".ply")
DEFAULT_WORKERS = min(os.cpu_count() or 1, 8)


def train_selector_arguments(tr: argparse.ArgumentParser) -> None:
    tr.add_argument("--seed", type=int, default=0, metavar="N", help="random seed (the shipped weights use 0)")
    tr.add_argument(
        "-o", "--output", metavar="WEIGHTS", help="weights file to write (default: the package's own weights file)"
    )
    tr.add_argument("--variants", type=int, default=400, metavar="N", help="variants of each catalogue object")
    tr.add_argument("--epochs", type=int, default=60, metavar="N")
    tr.add_argument(
        "--members",
        type=int,
        default=5,
        metavar="N",
        help="MLPs trained (own draws and initialisations) whose mean decides (default 5)",
    )
    tr.add_argument(
        "--workers",
        type=int,
        default=DEFAULT_WORKERS,
        metavar="N",
        help="processes sharing the work (default: one per CPU); the weights do not depend on it",
    )
    tr.add_argument(
        "--realistic",
        type=int,
        default=3,
        metavar="N",
        help="also train on N segmented and fitted variants of every catalogue object (default 3; 0: exact "
        "descriptions only)",
    )
    tr.add_argument(
        "--fragments",
        type=float,
        default=FRAGMENT_RATE,
        metavar="P",
        help="probability that a long part people do not grasp (shaft, blade) is cut into 2-4 pieces in a variant, "
        f"as real segmentations cut them (default {FRAGMENT_RATE:g}; 0: whole parts only)",
    )


def run_train_selector(args: argparse.Namespace, ctx: CommandContext) -> int:
    out = check_file(Path(args.output) if args.output else pair_model.default_weights_path())
    if args.members < 1:
        raise GBCError(f"train-selector: --members must be at least 1 (got {args.members})")
    if args.workers < 1:
        raise GBCError(f"train-selector: --workers must be at least 1 (got {args.workers})")
    if not 0.0 <= args.fragments <= 1.0:
        raise GBCError(f"train-selector: --fragments must be a probability between 0 and 1 (got {args.fragments})")
    options = ("seed", "variants", "epochs", "realistic", "members", "workers", "fragments")
    from .mlp_training import train  # the training modules load only for their commands

    weights, figures = train(**{name: getattr(args, name) for name in options})
    atomic_write(out, weights.save)
    print(
        f"trained {weights.members} MLP{'s' if weights.members > 1 else ''} on {weights.meta['samples']:,} pairs in "
        f"{figures['train_seconds']:.1f} s (seed {args.seed})"
    )
    print(
        f"held-back variants: pair accuracy {figures['pair_accuracy']:.1%} (clean), "
        f"{figures['pair_accuracy_perturbed']:.1%} (perturbed); "
        f"object accuracy {figures['object_accuracy']:.1%}"
    )
    print(f"-> {out}")
    return 0


def train_ranker_arguments(rk: argparse.ArgumentParser) -> None:
    rk.add_argument(
        "labels", nargs="+", metavar="LABELS.json", help="labels.json files of real objects (their meshes beside them)"
    )
    rk.add_argument(
        "-o", "--output", metavar="WEIGHTS", help="weights file to write (default: the package's own weights file)"
    )
    rk.add_argument(
        "--workers",
        type=int,
        default=DEFAULT_WORKERS,
        metavar="N",
        help="processes segmenting and fitting the objects (default: one per CPU); the weights do not depend on it",
    )
    rk.add_argument(
        "--catalogue-variants",
        type=int,
        default=3,
        metavar="N",
        help="segmented variants of every catalogue object also trained on (default 3; 0: none)",
    )


def run_train_ranker(args: argparse.Namespace, ctx: CommandContext) -> int:
    if args.workers < 1:
        raise GBCError(f"train-ranker: --workers must be at least 1 (got {args.workers})")
    if args.catalogue_variants < 0:
        raise GBCError(f"train-ranker: --catalogue-variants must be 0 or more (got {args.catalogue_variants})")
    out = check_file(Path(args.output) if args.output else ranker_model.default_weights_path())
    start = time.perf_counter()
    from .ranker_training import train_ranker

    weights, meta = train_ranker(args.labels, catalogue_variants=args.catalogue_variants, workers=args.workers)
    atomic_write(out, weights.save)
    print(
        f"trained on {meta['real_objects']} real objects × {len(meta['pipeline_seeds'])} pipeline seeds and "
        f"{meta['catalogue_objects']} catalogue objects, {1 + len(meta['fit_views'])} fits of each, in "
        f"{time.perf_counter() - start:.0f} s"
    )
    print(
        f"training objects: best part chosen on {meta['training_right']}/{meta['training_answerable']} that have one "
        "(not a measure of generalisation: benchmarks/selection_cv.py cross-validates)"
    )
    print(f"softmax temperature {meta['temperature']:.3f} (fitted on families held out of the training)")
    print(f"-> {out}")
    return 0


def example_arguments(e: argparse.ArgumentParser) -> None:
    e.add_argument("name", nargs="?", metavar="NAME", help="example name (see --list)")
    e.add_argument("-o", "--output", metavar="MESH", help="output mesh file (.ply, .obj, .stl, .off, .glb)")
    e.add_argument("--list", action="store_true", help="list the examples")
    points_help = "write N points sampled on the surface instead (a point cloud: .xyz, .npy or .ply)"
    e.add_argument("--points", type=int, metavar="N", help=points_help)
    e.add_argument(
        "--catalogue",
        action="store_true",
        help="print the catalogue of synthetic objects (with the part people grasp) as a markdown table",
    )
    e.add_argument(
        "--seed",
        type=int,
        default=0,
        metavar="N",
        help="variant of a catalogue object (sizes are drawn from its ranges)",
    )


def run_example(args: argparse.Namespace, ctx: CommandContext) -> int:
    if args.catalogue:
        print(catalogue_table())
        return 0
    if args.list or not args.name:
        for t in TEMPLATES.values():
            print(f"  {t.name:<16} {', '.join(p.name for p in t.parts)} (people grasp the {' or '.join(t.grasp)})")
        for e in EXAMPLES.values():
            if e.name not in TEMPLATES:
                print(f"  {e.name:<16} {e.description}")
        return 0
    if not args.output:
        raise GBCError("example: give an output file with -o MESH")
    if args.name in TEMPLATES:  # the catalogue's generator, as the selector is trained on
        mesh = object_mesh(TEMPLATES[args.name], np.random.default_rng(args.seed))[0]
    elif args.name in EXAMPLES:
        mesh = make_example(args.name)
    else:
        names = list(TEMPLATES) + [e for e in EXAMPLES if e not in TEMPLATES]
        raise GBCError(f"unknown example {args.name!r}; choose one of: {', '.join(names)}")
    out = Path(args.output)
    suffix = out.suffix.lower()
    if args.points is not None:
        if args.points < 100 or suffix not in CLOUD_SUFFIXES:
            raise GBCError(f"example: --points needs N >= 100 and a {', '.join(CLOUD_SUFFIXES)} file")
        points, faces = trimesh.sample.sample_surface(mesh, args.points, seed=args.seed)
        atomic_write(out, lambda tmp: write_points(tmp, suffix, points))
        print(f"wrote {out}: {args.name}, {args.points} points sampled on its surface (no normals)")
        return 0
    if suffix not in MESH_SUFFIXES:
        raise GBCError(
            f"example: cannot write {out.suffix or 'a file without extension'}; use .ply, .obj, .stl, .off or .glb"
        )
    atomic_write(out, lambda tmp: mesh.export(tmp, file_type=suffix[1:]))
    print(f"wrote {out}: {args.name}, {len(mesh.faces)} faces, {len(mesh.vertices)} vertices")
    return 0


def write_points(path: Path, suffix: str, points: np.ndarray) -> None:
    """Points as an XYZ text file, an NPY array or a PLY of vertices only."""
    if suffix == ".xyz":
        np.savetxt(path, points, fmt="%.7g")
    elif suffix == ".npy":
        with open(path, "wb") as f:
            np.save(f, points)
    else:
        trimesh.PointCloud(points).export(path, file_type="ply")


@hookimpl
def gbc_subcommands():
    yield Subcommand("example", run_example, example_arguments, "write a procedurally generated example object")
    yield Subcommand(
        "train-selector",
        run_train_selector,
        train_selector_arguments,
        "train the MLP grasp-part selector on the synthetic catalogue",
    )
    yield Subcommand(
        "train-ranker",
        run_train_ranker,
        train_ranker_arguments,
        "train the ranker grasp-part selector on real labelled objects and the catalogue",
    )
