"""The selection benchmarks' cache: a result is computed once per key, written whole, and the files
older code left are pruned so that repeated runs do not fill the disk."""

import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"
sys.path.insert(0, str(BENCHMARKS))
import selection_cv  # noqa: E402


def test_a_cached_result_is_made_once_and_only_the_newest_keys_are_kept(tmp_path, monkeypatch):
    monkeypatch.setattr(selection_cv, "CACHE", tmp_path)
    calls = []

    def make(value):
        def run():
            calls.append(value)
            return value

        return run

    assert selection_cv.cached("real", "code 1", make(1)) == 1
    assert selection_cv.cached("real", "code 1", make(99)) == 1  # read back, not made again
    assert selection_cv.cached("real-like", "code 1", make(5)) == 5  # another name: never pruned by "real"
    for version in (2, 3):
        assert selection_cv.cached("real", f"code {version}", make(version)) == version
    assert calls == [1, 5, 2, 3]
    names = sorted(p.name for p in tmp_path.iterdir())
    assert len([n for n in names if n.startswith("real-") and not n.startswith("real-like")]) == selection_cv.CACHE_KEEP
    assert selection_cv.cached("real", "code 3", make(0)) == 3 and selection_cv.cached("real", "code 2", make(0)) == 2
    assert selection_cv.cached("real", "code 1", make(7)) == 7  # pruned: made again
    assert not list(tmp_path.glob("*.partial"))


def test_other_pipeline_seeds_are_cached_apart_and_never_written(tmp_path, monkeypatch):
    """``--seeds`` is a fresh draw of every fit: its segmentations get their own cache key, and its
    tables cannot replace the headline's, which were made (and chosen on) seeds 0-2."""
    monkeypatch.setattr(selection_cv, "CACHE", tmp_path)
    made = []
    monkeypatch.setattr(selection_cv, "segment_all", lambda items, seeds, workers, views: made.append(seeds) or [])
    monkeypatch.setattr(selection_cv, "segment_catalogue_all", lambda workers, views: [])
    for seeds in (selection_cv.SEEDS, (3, 4, 5), selection_cv.SEEDS):
        selection_cv.segmented([], 1, seeds)
    assert made == [selection_cv.SEEDS, (3, 4, 5)]  # the headline's seeds were read back, not made again
    args = selection_cv.labelled_objects_arguments("", ["labels.json", "--seeds", "3,4,5"], seeds=True)
    assert args.seeds == (3, 4, 5) and not args.write
    with pytest.raises(SystemExit) as stop:
        selection_cv.labelled_objects_arguments("", ["labels.json", "--seeds", "3,4,5", "--write"], seeds=True)
    assert stop.value.code == 2
