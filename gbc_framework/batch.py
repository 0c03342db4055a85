"""Grasping a list of mesh files: one output folder per object, one failure never stops the others,
and ``batch.json`` records every object as soon as it is done."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from .destinations import atomic_write_text, check_folder
from .errors import GBCError, MeshError
from .meshio import load_object
from .output import RESULT_FILES, write_result
from .pipeline import Pipeline
from .records import PipelineResult
from .timelimit import TimeLimitExceeded, time_limit

BATCH_SCHEMA = "gbc.batch/1"


@dataclass(frozen=True)
class ObjectRun:
    """One object of a batch: where its results went, and its result or its error."""

    mesh: str
    outdir: Path
    result: PipelineResult | None = None
    files: tuple[Path, ...] = ()
    error: GBCError | None = None

    @property
    def exit_code(self) -> int:
        """0 grasped; 1 no grasp or a failed run; 2 bad input (the mesh)."""
        if self.error is not None:
            return 2 if isinstance(self.error, MeshError) else 1
        return 0 if self.result is not None and self.result.success else 1

    def row(self) -> dict[str, Any]:
        """The object's entry in ``batch.json``."""
        row: dict[str, Any] = {"mesh": self.mesh, "outdir": str(self.outdir)}
        if self.error is not None:
            return {**row, "ok": False, "error": str(self.error), "error_type": type(self.error).__name__}
        assert self.result is not None
        best = self.result.closure.best
        return {
            **row,
            "ok": self.result.success,
            "grasp": str(self.files[0]),
            "force_closure": self.result.closure.found,
            "epsilon": best.epsilon if best else None,
        }


def output_folders(meshes: Sequence[str | Path], outdir: str | Path) -> list[Path]:
    """Each mesh's output folder: ``outdir`` itself for one mesh, else ``outdir/<file stem>`` (a stem
    seen before gets ``_`` appended)."""
    out = Path(outdir)
    if len(meshes) == 1:
        return [out]
    used: set[str] = set()
    folders = []
    for mesh in meshes:
        name = Path(mesh).stem
        while name in used:
            name += "_"
        used.add(name)
        folders.append(out / name)
    return folders


def check_outputs(meshes: Sequence[str | Path], outdir: str | Path) -> Path:
    """Check before any work that the output folder can take the results (one-line error if not)."""
    return check_folder(outdir, ("batch.json",) if len(meshes) > 1 else RESULT_FILES)


def grasp_file(
    pipeline: Pipeline,
    mesh: str | Path,
    outdir: Path,
    bodies: str = "largest",
    max_seconds: float | None = None,
    units: str | None = None,
) -> ObjectRun:
    """Run the pipeline on one mesh file and write its results; any failure is returned, not raised."""
    try:
        check_folder(outdir, RESULT_FILES)  # a blocked output fails this object alone, before its run
        with time_limit(max_seconds, what=f"{mesh}: the run"):
            result = pipeline.run(load_object(mesh, bodies=bodies, units=units))
        files = write_result(result, outdir)
    except GBCError as exc:
        return ObjectRun(str(mesh), outdir, error=exc)
    except TimeLimitExceeded as exc:
        return ObjectRun(str(mesh), outdir, error=GBCError(f"{exc} (--max-seconds)"))
    except OSError as exc:  # a write that failed (disk full, permissions): this object's failure
        return ObjectRun(
            str(mesh), outdir, error=GBCError(f"{outdir}: cannot write the results: {exc.strerror or exc}")
        )
    return ObjectRun(str(mesh), outdir, result, tuple(files))


def write_batch(outdir: str | Path, runs: Sequence[ObjectRun]) -> Path:
    """``outdir/batch.json``: every object run so far (written after each, so a killed batch keeps them)."""
    text = json.dumps({"schema": BATCH_SCHEMA, "objects": [r.row() for r in runs]}, indent=1) + "\n"
    return atomic_write_text(Path(outdir) / "batch.json", text)
