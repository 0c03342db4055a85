"""Pipeline files: two-pass validation with full key paths, safe YAML, defaults, schema."""

from __future__ import annotations

import json

import pytest

from gbc_framework.config import build_config, parse_yaml, pipeline_json_schema
from gbc_framework.errors import ConfigError
from gbc_framework.overrides import load_config
from gbc_framework.stages import STAGES


def _problems(data, manager, **kw):
    with pytest.raises(ConfigError) as info:
        build_config(data, manager, "p.yaml", **kw)
    return info.value.problems


def test_empty_file_gives_the_default_pipeline(manager):
    cfg = build_config(None, manager, "p.yaml")
    assert set(cfg.stages) == set(STAGES)
    assert cfg.stages["closure"].plugin.name == "prop1"
    assert cfg.stages["closure"].params.fingers == 4


def test_omitted_stages_use_defaults_and_given_ones_validate(manager):
    cfg = build_config(
        {
            "seed": 3,
            "stages": {"segmenter": {"plugin": "whole"}, "closure": {"plugin": "sampling", "params": {"mu": 0.8}}},
        },
        manager,
    )
    assert cfg.seed == 3
    assert cfg.stages["segmenter"].plugin.name == "whole"
    assert cfg.stages["closure"].params.mu == 0.8
    assert cfg.stages["selector"].plugin.name == "ranker"


def test_unknown_top_level_key_names_it(manager):
    assert _problems({"stagez": {}}, manager) == ["stagez: unknown key"]


def test_unknown_stage_names_its_path(manager):
    assert _problems({"stages": {"grasper": {"plugin": "x"}}}, manager) == ["stages.grasper: unknown key"]


def test_unknown_plugin_lists_the_choices(manager):
    (p,) = _problems({"stages": {"segmenter": {"plugin": "nope"}}}, manager)
    assert (
        p == "stages.segmenter.plugin: unknown segmenter 'nope'; choose one of: components, curvature, spectral, whole"
    )


def test_unknown_param_key_has_full_path(manager):
    (p,) = _problems({"stages": {"closure": {"plugin": "sampling", "params": {"muu": 1}}}}, manager)
    assert p == "stages.closure.params.muu: unknown key"


def test_out_of_range_param_names_key_and_range(manager):
    (p,) = _problems({"stages": {"closure": {"plugin": "sampling", "params": {"mu": -1}}}}, manager)
    assert p.startswith("stages.closure.params.mu: ") and "greater than 0" in p


def test_several_problems_are_all_reported(manager):
    probs = _problems({"version": 2, "stages": {"segmenter": {"plugin": "whole", "extra": 1}}}, manager)
    assert "version: Input should be 1" in probs
    assert "stages.segmenter.extra: unknown key" in probs


def test_params_of_a_plugin_without_params_are_rejected(manager):
    (p,) = _problems({"stages": {"segmenter": {"plugin": "whole", "params": {"k": 1}}}}, manager)
    assert p == "stages.segmenter.params.k: unknown key"


def test_top_level_must_be_a_mapping(manager):
    (p,) = _problems(["a", "b"], manager)
    assert "expected a mapping" in p


def test_yaml_syntax_error_has_line_number(tmp_path, manager):
    path = tmp_path / "bad.yaml"
    path.write_text("version: 1\nstages:\n  segmenter: {plugin: whole\n")
    with pytest.raises(ConfigError) as info:
        load_config(path, manager)
    assert str(path) in str(info.value) and "line " in str(info.value)


def test_yaml_cannot_execute_code():
    with pytest.raises(ConfigError):
        parse_yaml("!!python/object/apply:os.system ['echo hacked']", "evil.yaml")


def test_missing_file(tmp_path, manager):
    with pytest.raises(ConfigError, match="file not found"):
        load_config(tmp_path / "none.yaml", manager)


def test_fingers_and_seed_overrides(manager):
    cfg = load_config(None, manager, seed=9, fingers=3)
    assert cfg.seed == 9 and cfg.stages["closure"].params.fingers == 3
    with pytest.raises(ConfigError, match="fingers"):
        load_config(None, manager, fingers=1)


def test_as_dict_round_trips(manager):
    cfg = build_config(
        {"seed": 5, "stages": {"segmenter": {"plugin": "components", "params": {"min_area_fraction": 0.1}}}}, manager
    )
    again = build_config(cfg.as_dict(), manager)
    assert again.as_dict() == cfg.as_dict()


def test_schema_describes_every_plugin_and_its_params(manager):
    schema = pipeline_json_schema(manager)
    text = json.dumps(schema)
    for stage in STAGES:
        assert stage in schema["$defs"]["Stages"]["properties"]
    assert "min_area_fraction" in text and "cone_edges" in text
    import jsonschema

    jsonschema.validate({"version": 1, "stages": {"closure": {"plugin": "sampling", "params": {"mu": 0.3}}}}, schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(
            {"version": 1, "stages": {"closure": {"plugin": "sampling", "params": {"muu": 0.3}}}}, schema
        )
