"""Plugin registry: built-ins, real entry points through package metadata, isolation, duplicates."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from conftest import REPO

from gbc_framework import StagePlugin, hookimpl
from gbc_framework.errors import PluginError
from gbc_framework.manager import PluginManager, autoload_disabled
from gbc_framework.stages import STAGES

EXAMPLE_PLUGIN = REPO / "examples" / "gbc-example-plugin"


def make_distribution(root: Path, name: str, version: str, entry_points: dict[str, str]) -> None:
    """Write a real ``.dist-info`` (METADATA + entry_points.txt), as pip would for an installed package."""
    info = root / f"{name.replace('-', '_')}-{version}.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
    lines = "".join(f"{k} = {v}\n" for k, v in entry_points.items())
    (info / "entry_points.txt").write_text(f"[gbc]\n{lines}")


@pytest.fixture
def site(tmp_path, monkeypatch):
    """A fresh site directory on sys.path for fake-installed packages."""
    root = tmp_path / "site"
    root.mkdir()
    monkeypatch.syspath_prepend(str(root))
    return root


def test_builtins_cover_all_six_stages(manager):
    for stage in STAGES:
        assert manager.stage_plugins(stage), stage
    assert manager.get("segmenter", "components").provider == "gbc-grasping"


def test_unknown_names_list_the_choices(manager):
    with pytest.raises(
        PluginError, match=r"unknown segmenter 'x'; choose one of: components, curvature, spectral, whole"
    ):
        manager.get("segmenter", "x")
    with pytest.raises(PluginError, match="unknown stage"):
        manager.stage_plugins("grasper")
    with pytest.raises(
        PluginError, match="unknown hand 'shadow'; choose one of: (allegro, )?barrett, dlr, parallel_jaw, rutgers"
    ):
        manager.hand("shadow")


def test_autoload_env_variable(monkeypatch):
    monkeypatch.setenv("GBC_DISABLE_PLUGIN_AUTOLOAD", "1")
    assert autoload_disabled()
    monkeypatch.setenv("GBC_DISABLE_PLUGIN_AUTOLOAD", "0")
    assert not autoload_disabled()


def test_example_package_is_found_through_its_entry_point(site, monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLE_PLUGIN))
    make_distribution(site, "gbc-example-plugin", "0.1.0", {"slabs": "gbc_example_plugin"})
    pm = PluginManager(autoload=True)
    slabs = pm.get("segmenter", "slabs")
    assert (slabs.provider, slabs.version) == ("gbc-example-plugin", "0.1.0")
    pm_off = PluginManager(autoload=False)
    assert "slabs" not in pm_off.stage_plugins("segmenter")


def test_broken_packages_are_reported_not_fatal(site):
    make_distribution(site, "gbc-missing", "1.0", {"missing": "gbc_no_such_module_xyz"})
    (site / "gbc_raising_plugin.py").write_text(
        textwrap.dedent(
            """
            from gbc_framework import hookimpl
            @hookimpl
            def gbc_selectors():
                raise RuntimeError("selector table is corrupt")
            """
        )
    )
    make_distribution(site, "gbc-raising", "2.0", {"raising": "gbc_raising_plugin"})
    (site / "gbc_typo_plugin.py").write_text(
        "from gbc_framework import hookimpl\n@hookimpl\ndef gbc_segmentors():\n    return []\n"
    )
    make_distribution(site, "gbc-typo", "0.1", {"typo": "gbc_typo_plugin"})
    pm = PluginManager(autoload=True)
    assert pm.get("selector", "largest")  # built-ins still work
    errors = {e.provider.split()[0]: e.error for e in pm.errors}
    assert "ModuleNotFoundError" in errors["gbc-missing"]
    assert "selector table is corrupt" in errors["gbc-raising"]
    assert "gbc_segmentors" in errors["gbc-typo"]
    assert len(pm.describe()["errors"]) == 3


def test_strict_mode_makes_a_broken_package_fatal(site):
    make_distribution(site, "gbc-missing", "1.0", {"missing": "gbc_no_such_module_xyz"})
    with pytest.raises(PluginError, match="gbc-missing"):
        PluginManager(autoload=True, strict=True)


class _Dup:
    gbc_provider = "dup-package"
    gbc_version = "9.9"

    @hookimpl
    def gbc_segmenters(self):
        yield StagePlugin("whole", lambda p: None, description="impostor")


def test_a_third_party_name_clash_with_a_built_in_is_a_warning_and_the_built_in_stays():
    pm = PluginManager(autoload=False, plugins=[_Dup()])
    assert pm.get("segmenter", "whole").provider == "gbc-grasping"
    assert pm.get("segmenter", "curvature")  # nothing else breaks
    (err,) = pm.errors
    assert err.provider == "dup-package 9.9" and err.entry_point == "segmenter 'whole'" and "built-in" in err.error
    with pytest.raises(PluginError, match="dup-package"):
        PluginManager(autoload=False, strict=True, plugins=[_Dup()]).stage_plugins("segmenter")


class _Slabs:
    def __init__(self, provider: str):
        self.gbc_provider, self.gbc_version = provider, "1.0"

    @hookimpl
    def gbc_segmenters(self):
        yield StagePlugin("slabs", lambda p: None, description=f"slabs of {self.gbc_provider}")


def test_two_packages_claiming_one_name_make_it_ambiguous_and_nothing_else():
    pm = PluginManager(autoload=False, plugins=[_Slabs("pkg-a"), _Slabs("pkg-b")])
    assert "slabs" not in pm.stage_plugins("segmenter") and pm.get("segmenter", "curvature")
    with pytest.raises(PluginError, match="'slabs' is ambiguous: provided by pkg-. 1.0 and by pkg-. 1.0"):
        pm.get("segmenter", "slabs")
    assert len(pm.errors) == 1 and "pkg-a" in pm.errors[0].error + pm.errors[0].provider


class _BadRecord:
    gbc_provider = "bad-records"

    @hookimpl
    def gbc_closures(self):
        yield {"name": "dict-instead-of-record"}


def test_bad_registration_record_is_isolated():
    pm = PluginManager(autoload=False, plugins=[_BadRecord()])
    assert "sampling" in pm.stage_plugins("closure")
    assert any("expected StagePlugin" in e.error for e in pm.errors)


def _cli(
    *args: str, env_extra: dict[str, str] | None = None, pythonpath: list[Path] = ()
) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.update(env_extra or {})
    env["PYTHONPATH"] = os.pathsep.join([str(p) for p in pythonpath] + [env.get("PYTHONPATH", "")])
    return subprocess.run(
        [sys.executable, "-m", "gbc_framework.cli", *args], capture_output=True, text=True, env=env, timeout=300
    )


def test_cli_lists_and_uses_the_example_plugin(site, tmp_path, mug_path):
    make_distribution(site, "gbc-example-plugin", "0.1.0", {"slabs": "gbc_example_plugin"})
    make_distribution(site, "gbc-missing", "1.0", {"missing": "gbc_no_such_module_xyz"})
    env = {"GBC_DISABLE_PLUGIN_AUTOLOAD": "0"}
    path = [site, EXAMPLE_PLUGIN]
    listed = _cli("plugins", "--json", env_extra=env, pythonpath=path)
    assert listed.returncode == 0, listed.stderr
    info = json.loads(listed.stdout)
    names = {p["name"]: p for p in info["stages"]["segmenter"]}
    assert names["slabs"]["provider"] == "gbc-example-plugin"
    assert info["errors"][0]["provider"].startswith("gbc-missing")
    pipeline = tmp_path / "slabs.yaml"
    pipeline.write_text(
        "version: 1\nstages:\n  segmenter: {plugin: slabs, params: {count: 3}}\n  closure: {plugin: sampling, "
        "params: {max_seconds: 5}}\n"
    )
    out = tmp_path / "out"
    run = _cli("grasp", str(mug_path), "-p", str(pipeline), "-o", str(out), env_extra=env, pythonpath=path)
    assert run.returncode == 0, run.stderr
    result = json.loads((out / "grasp.json").read_text())
    assert result["segmentation"]["method"] == "slabs" and result["segmentation"]["parts"] == 3
    plugins = {p["stage"]: p for p in result["provenance"]["plugins"]}
    assert plugins["segmenter"]["provider"] == "gbc-example-plugin"
    assert result["provenance"]["plugin_errors"][0]["provider"].startswith("gbc-missing")
    strict = _cli("--strict-plugins", "plugins", env_extra=env, pythonpath=path)
    assert strict.returncode == 2 and strict.stderr.count("\n") == 1 and "gbc-missing" in strict.stderr
