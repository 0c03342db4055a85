"""The check stage's ``mujoco`` plugin: real DLR hand grasps lifted and shaken in MuJoCo, with the
controls the issue asks for (the wrist 5 cm away, the fingers left open), determinism, the convex
pieces' cache, ``gbc check`` on a recorded (and edited) grasp.json, and a plugin whose module is missing."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
import trimesh

pytest.importorskip("mujoco")
pytest.importorskip("coacd")

from gbc_framework import NoParams, StagePlugin, hookimpl  # noqa: E402
from gbc_framework.api import grasp, load_pipeline  # noqa: E402
from gbc_framework.cli import main  # noqa: E402
from gbc_framework.config import build_config  # noqa: E402
from gbc_framework.errors import ConfigError  # noqa: E402
from gbc_framework.manager import PluginManager  # noqa: E402
from gbc_framework.meshio import load_object  # noqa: E402
from gbc_framework.recheck import recheck_file  # noqa: E402
from gbc_framework.records import GraspPlan  # noqa: E402
from gbc_plugins.check.pieces import convex_pieces, object_body, pieces_key  # noqa: E402


@pytest.fixture(scope="module")
def bottle_path(tmp_path_factory):
    """A 5 cm-wide, 16 cm-tall cylinder: a bottle the DLR hand closes around."""
    path = tmp_path_factory.mktemp("objects") / "bottle.ply"
    trimesh.creation.cylinder(radius=0.025, height=0.16, sections=48).export(path)
    return path


@pytest.fixture(scope="module")
def checked(bottle_path, tmp_path_factory):
    """One pipeline run with the DLR hand and the mujoco check, written as grasp.json."""
    pipeline = load_pipeline(hand="dlr", grasps=3, check="mujoco")
    result = grasp(bottle_path, pipeline)
    out = tmp_path_factory.mktemp("run")
    (out / "grasp.json").write_text(json.dumps(result.to_json()))
    return pipeline, result.result, out / "grasp.json"


def test_every_hand_grasp_is_checked_and_ranked_by_the_outcome(checked):
    _, result, _ = checked
    plans = result.hand_grasps
    assert plans and all(p.check is not None for p in plans)
    held = [p.check.success for p in plans]
    assert held[0], [p.check.reason for p in plans]
    assert held == sorted(held, reverse=True)  # those that hold come first
    check = result.check
    assert check is plans[0].check and result.success
    assert 0.0 <= check.slip < 0.02 and check.lift > 0.05  # the object went up with the hand
    assert sum(check.finger_forces.values()) > 0.5 * check.stats["mass_kg"] * 9.81  # the fingers carry its weight
    assert check.stats["simulated_seconds"] > 4.0


def test_the_same_grasp_gets_the_same_verdict(checked, bottle_path):
    pipeline, result, _ = checked
    checker = pipeline.plugins["check"]
    obj = load_object(bottle_path)
    again = checker.check(obj, result.hand_grasps[0], result.closure.best.mu, pipeline.context("check"))
    assert again.success == result.check.success
    assert again.slip == pytest.approx(result.check.slip, abs=1e-9)


def test_fingers_left_open_do_not_hold(checked, bottle_path):
    pipeline, result, _ = checked
    plan = result.hand_grasps[0]
    hand = pipeline.plugins["check"]  # the checker, bound to the registry
    from gbc_framework.hands.loading import resolve_hand

    model = resolve_hand(plan.hand.hand, pipeline.manager)
    open_hand = replace(plan.hand, dofs=tuple(float(v) for v in model.open_q))
    verdict = hand.check(load_object(bottle_path), GraspPlan(open_hand, None), 0.5, pipeline.context("check"))
    assert not verdict.success and "no finger touches" in verdict.reason


def test_gbc_check_reruns_a_recorded_grasp_and_fails_with_the_wrist_5_cm_away(checked, tmp_path, capsys):
    _, result, path = checked
    assert main(["check", str(path), "-o", str(tmp_path / "same.json")]) == 0
    out = capsys.readouterr().out
    assert out.startswith("grasp 1: holds")
    again = json.loads((tmp_path / "same.json").read_text())
    assert again["check"]["slip"] == pytest.approx(result.check.slip, abs=1e-9)

    doc = json.loads(path.read_text())
    for h in doc["hand_grasps"]:  # the user edits the file: every wrist 5 cm back along its approach direction
        wrist = np.array(h["wrist_pose"])
        wrist[:3, 3] -= 0.05 * wrist[:3, :3] @ np.array(h["approach_direction"])
        h["wrist_pose"] = wrist.tolist()
    away = tmp_path / "away.json"
    away.write_text(json.dumps(doc))
    assert main(["check", str(away)]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert lines and all("fails" in line for line in lines)
    verdicts = recheck_file(away).checks
    assert not any(c.success for c in verdicts)


def test_gbc_check_errors_are_one_line(tmp_path, capsys):
    bad = tmp_path / "grasp.json"
    bad.write_text(json.dumps({"schema": "gbc.grasp/1", "hand_grasps": []}))
    assert main(["check", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no hand grasps to check" in err


def test_low_friction_lets_the_object_slip(checked, bottle_path):
    """Physics, not bookkeeping: the same grasp with μ = 0.02 cannot carry the bottle's weight."""
    pipeline, result, _ = checked
    checker = pipeline.plugins["check"]
    verdict = checker.check(load_object(bottle_path), result.hand_grasps[0], 0.02, pipeline.context("check"))
    assert not verdict.success
    assert "slipped" in verdict.reason or "fell" in verdict.reason


def test_convex_pieces_are_cached_per_mesh_and_settings(tmp_path, monkeypatch):
    monkeypatch.setenv("GBC_CACHE_DIR", str(tmp_path))
    mesh = trimesh.creation.annulus(r_min=0.02, r_max=0.04, height=0.03)
    pieces, cached = convex_pieces(mesh, 0.05, 16, 0)
    assert not cached and len(pieces) > 1  # a ring is not convex
    again, cached = convex_pieces(mesh, 0.05, 16, 0)
    assert cached and all(np.array_equal(a[0], b[0]) for a, b in zip(pieces, again))
    assert pieces_key(mesh, 0.05, 16, 0) != pieces_key(mesh, 0.1, 16, 0)
    (cache,) = (tmp_path / "coacd").iterdir()
    cache.write_bytes(b"not an npz")  # a damaged file is recomputed
    third, cached = convex_pieces(mesh, 0.05, 16, 0)
    assert not cached and len(third) == len(pieces)
    body = object_body(mesh, pieces, 500.0)
    assert body.mass == pytest.approx(500.0 * mesh.volume, rel=1e-6)  # watertight: from the mesh itself


class NeedsMissingModule:
    @hookimpl
    def gbc_grasp_checkers(self):
        class Never:
            def __init__(self, params):
                pass

            def check(self, obj, plan, mu, ctx):
                return None

        yield StagePlugin(
            "needs-missing", Never, NoParams, "a checker", requires=("gbc_no_such_module",), install="pip install x"
        )


def test_a_plugin_whose_module_is_missing_is_marked_and_refused(capsys):
    pm = PluginManager(autoload=False, plugins=[NeedsMissingModule()])
    entry = next(p for p in pm.describe()["stages"]["check"] if p["name"] == "needs-missing")
    assert entry["missing"] == ["gbc_no_such_module"]
    with pytest.raises(ConfigError, match="needs gbc_no_such_module, not installed: pip install x"):
        build_config({"stages": {"check": {"plugin": "needs-missing"}}}, pm)


def test_a_gripper_with_sliding_fingers_holds_the_bottle(bottle_path):
    """Prismatic joints get drives in metres: the parallel-jaw gripper squeezes and lifts the bottle."""
    hand = {"plugin": "rlg", "params": {"hand": "parallel_jaw", "torsion": 0.005, "grasps": 1}}
    pipeline = load_pipeline(hand=hand, approach="ompl", check="mujoco")
    check = grasp(bottle_path, pipeline).result.check
    assert check is not None and check.success, check and check.reason
    assert set(check.finger_forces) >= {"left", "right"}
    assert max(check.stats["joint_limits"].values()) == pytest.approx(70.0)  # N: the gripper's stated force


class Crashing:
    @hookimpl
    def gbc_grasp_checkers(self):
        class Boom:
            def __init__(self, params):
                pass

            def check(self, obj, plan, mu, ctx):
                raise ZeroDivisionError("boom")

        yield StagePlugin("boom", Boom, NoParams, "crashes")


def test_a_crashing_checker_is_one_error_naming_the_file_grasp_and_plugin(checked, bottle_path, tmp_path):
    from gbc_framework.errors import GBCError

    _, _, path = checked
    pipeline = tmp_path / "boom.yaml"
    pipeline.write_text("stages:\n  check: {plugin: boom}\n")
    pm = PluginManager(autoload=False, plugins=[Crashing()])
    with pytest.raises(
        GBCError, match=r"grasp.json: hand grasp 1: check plugin 'boom' failed: ZeroDivisionError: boom"
    ):
        recheck_file(path, mesh=bottle_path, pipeline=pipeline, manager=pm)
