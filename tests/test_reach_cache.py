"""The reach-map cache gives exactly the maps sampling gives, and never fails a run."""

from __future__ import annotations

import numpy as np

from gbc_framework.hands import reach_cache
from gbc_framework.hands.loading import resolve_hand
from gbc_framework.hands.workspace import finger_workspaces, meeting_point, reach_maps


def _same(a, b):
    assert list(a) == list(b)
    for name in a:
        for field in ("positions", "normals", "q"):
            assert np.array_equal(getattr(a[name], field), getattr(b[name], field))
        assert np.array_equal(a[name].grid.bits, b[name].grid.bits) and a[name].grid.shape == b[name].grid.shape
        assert np.array_equal(a[name].grid.origin, b[name].grid.origin)


def test_a_cached_map_is_the_sampled_map_bit_for_bit(manager, tmp_path, monkeypatch):
    monkeypatch.setenv("GBC_CACHE_DIR", str(tmp_path))
    hand = resolve_hand("parallel_jaw", manager)
    fresh = reach_maps(hand, 3000, 1)
    first = reach_cache.cached_reach_maps(hand, 3000, 1)  # computed, then stored
    (stored,) = tmp_path.glob("reach-parallel_jaw-*.npz")
    second = reach_cache.cached_reach_maps(hand, 3000, 1)  # read back
    _same(fresh, first)
    _same(fresh, second)
    targets = second["left"].positions[:5] + 1e-4
    assert np.array_equal(
        fresh["left"].feasible(targets, -second["left"].normals[:5], 0.002, 0.5)[1],
        second["left"].feasible(targets, -second["left"].normals[:5], 0.002, 0.5)[1],
    )
    assert reach_cache.cache_key(hand, 3000, 1) != reach_cache.cache_key(hand, 3000, 2)


def test_a_corrupt_cache_file_is_computed_again(manager, tmp_path, monkeypatch):
    monkeypatch.setenv("GBC_CACHE_DIR", str(tmp_path))
    hand = resolve_hand("parallel_jaw", manager)
    reach_cache.cached_reach_maps(hand, 2000, 1)
    (stored,) = tmp_path.glob("*.npz")
    stored.write_bytes(b"not a numpy file")
    _same(reach_cache.cached_reach_maps(hand, 2000, 1), reach_maps(hand, 2000, 1))
    assert stored.read_bytes()[:2] == b"PK"  # replaced by a good file


def test_a_cache_folder_that_cannot_be_written_is_not_used(manager, tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("a file where the cache folder would go")
    monkeypatch.setenv("GBC_CACHE_DIR", str(blocker / "cache"))
    hand = resolve_hand("parallel_jaw", manager)
    _same(reach_cache.cached_reach_maps(hand, 2000, 1), reach_maps(hand, 2000, 1))


def test_cached_workspaces_and_meeting_points_are_the_computed_ones(manager, tmp_path, monkeypatch):
    monkeypatch.setenv("GBC_CACHE_DIR", str(tmp_path))
    hand = resolve_hand("barrett", manager)
    orders = [["finger1", "finger2", "thumb"], ["finger1", "thumb"]]
    first = reach_cache.cached_hand_reach(hand, orders, 2000, 1)  # computed, then stored
    (stored,) = tmp_path.glob("derived-barrett-*.json")
    second = reach_cache.cached_hand_reach(hand, orders, 2000, 1)  # read back
    fresh_ws, fresh_maps = finger_workspaces(hand), reach_maps(hand, 2000, 1)
    for reach in (first, second):
        assert reach.workspaces.fingers == fresh_ws.fingers and reach.workspaces.aperture == fresh_ws.aperture
        assert np.array_equal(reach.workspaces.centres, fresh_ws.centres)
        assert np.array_equal(reach.workspaces.radii, fresh_ws.radii)
        for order in orders:
            assert np.array_equal(reach.meeting[tuple(order)], meeting_point(fresh_maps, order))
    stored.write_text("{not json")
    again = reach_cache.cached_hand_reach(hand, orders[:1], 2000, 1)
    assert np.array_equal(again.workspaces.centres, fresh_ws.centres) and list(again.meeting) == [tuple(orders[0])]
    assert stored.read_text().startswith("{")
