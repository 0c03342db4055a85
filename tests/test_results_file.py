"""The benchmarks' --write replaces its own section of RESULTS.md and nothing else."""

import importlib.util
import re
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"
_spec = importlib.util.spec_from_file_location("results_file", BENCHMARKS / "results_file.py")
results_file = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(results_file)


def test_a_section_is_replaced_and_the_text_around_it_kept(tmp_path):
    path = tmp_path / "RESULTS.md"
    path.write_text("# R\n\nbefore\n<!-- a:begin -->\nold\n<!-- a:end -->\nafter\n")
    results_file.write_section(path, "a", "new")
    a, b = results_file.digest("new"), results_file.digest("more")
    assert path.read_text() == f"# R\n\nbefore\n<!-- a:begin -->\nnew\n<!-- a:written {a} -->\n<!-- a:end -->\nafter\n"
    results_file.write_section(path, "b", "more")
    assert path.read_text().endswith(f"after\n\n<!-- b:begin -->\nmore\n<!-- b:written {b} -->\n<!-- b:end -->\n")


def test_a_section_holding_another_is_not_overwritten(tmp_path):
    """Text written inside another script's markers would be deleted by that script's next --write."""
    path = tmp_path / "RESULTS.md"
    text = "<!-- a:begin -->\nold\n<!-- b:begin -->\nb's\n<!-- b:end -->\nnotes\n<!-- a:end -->\n"
    path.write_text(text)
    with pytest.raises(SystemExit, match="section 'a' holds another section"):
        results_file.write_section(path, "a", "new")
    assert path.read_text() == text


def test_no_section_of_the_shipped_results_holds_another():
    text = results_file.RESULTS.read_text()
    keys = re.findall(r"<!-- ([\w-]+):begin -->", text)
    assert len(keys) == len(set(keys)) >= 10
    for key in keys:
        begin = f"<!-- {key}:begin -->"
        assert ":begin -->" not in text[text.index(begin) + len(begin) : text.index(f"<!-- {key}:end -->")], key


def test_a_section_edited_by_hand_since_its_write_is_not_overwritten(tmp_path):
    """Hand-written notes inside a script's markers would be lost at its next --write."""
    path = tmp_path / "RESULTS.md"
    results_file.write_section(path, "a", "table\n")
    results_file.write_section(path, "a", "new table\n")  # untouched since written: replaced
    assert "new table" in path.read_text() and "\ntable" not in path.read_text().replace("new table", "")
    edited = path.read_text().replace("new table\n", "new table\n\nA note on the table.\n")
    path.write_text(edited)
    with pytest.raises(SystemExit, match="section 'a' was edited by hand"):
        results_file.write_section(path, "a", "newer table\n")
    assert path.read_text() == edited


def test_every_written_section_of_the_shipped_results_is_as_its_script_wrote_it():
    text = results_file.RESULTS.read_text()
    for key in re.findall(r"<!-- ([\w-]+):begin -->", text):
        begin = f"<!-- {key}:begin -->"
        old = text[text.index(begin) + len(begin) : text.index(f"<!-- {key}:end -->")]
        assert results_file.section_problem(key, old) == "", key
