"""Tests of `impact-drake diagram` (impact_drake/commands/diagram.py)."""

import shutil

import pytest

from impact_drake.cli import main
from impact_drake.paths import DIAGRAMS_DIR

SCENARIO = DIAGRAMS_DIR / "reference_impact.yaml"
needs_dot = pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz's dot not on PATH")


def run(capsys, *argv):
    code = main(["diagram", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


def assert_bad_input(code, err, *words):
    assert code == 2
    assert len(err.splitlines()) == 1 and err.startswith("error: ")
    for word in words:
        assert word in err


def test_diagram_dot_written_to_the_default_path(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, SCENARIO)
    assert code == 0, err
    dot = tmp_path / "out" / "reference_impact.dot"
    assert out.strip() == f"Diagram: {dot.relative_to(tmp_path)}"
    text = dot.read_text()
    assert text.startswith("digraph") and "controller" in text and "impact_detector" in text


def test_diagram_dot_written(capsys, tmp_path):
    code, _, err = run(capsys, SCENARIO, "--out", tmp_path / "sub" / "d.dot", "--max-depth", 0)
    assert code == 0, err
    assert (tmp_path / "sub" / "d.dot").read_text().startswith("digraph")


def test_diagram_set_changes_the_drawing(capsys, tmp_path):
    qp, reference = tmp_path / "qp.dot", tmp_path / "reference.dot"
    assert run(capsys, SCENARIO, "--out", reference)[0] == 0
    assert run(capsys, SCENARIO, "--out", qp, "--set", "controller=!ImpactAwareQpConfig {}")[0] == 0
    assert "chosen_impulse" in qp.read_text() and "chosen_impulse" not in reference.read_text()


@needs_dot
@pytest.mark.parametrize("suffix, magic", [(".svg", b"<?xml"), (".png", b"\x89PNG")])
def test_diagram_svg_and_png_rendered_by_dot(capsys, tmp_path, suffix, magic):
    out = tmp_path / f"d{suffix}"
    code, _, err = run(capsys, SCENARIO, "--out", out)
    assert code == 0, err
    assert out.read_bytes().startswith(magic)


@pytest.mark.parametrize("suffix", [".svg", ".png"])
def test_diagram_svg_needs_dot(capsys, tmp_path, monkeypatch, suffix):
    monkeypatch.setenv("PATH", str(tmp_path))  # no `dot` there
    out = tmp_path / f"d{suffix}"
    assert_bad_input(*run(capsys, SCENARIO, "--out", out)[::2], "--out", "dot", "graphviz")
    assert not out.exists()


@pytest.mark.parametrize("name", ["d.txt", "d", "d.dot.yaml"])
def test_diagram_other_extension_exits_2(capsys, tmp_path, name):
    assert_bad_input(*run(capsys, SCENARIO, "--out", tmp_path / name)[::2], "--out", name)
    assert list(tmp_path.iterdir()) == []


def test_diagram_never_overwrites_the_scenario(capsys, tmp_path):
    scenario = tmp_path / "scenario.dot"
    scenario.write_text("duration: 0.5\n")
    assert_bad_input(*run(capsys, scenario, "--out", scenario)[::2], "is an input")
    assert scenario.read_text() == "duration: 0.5\n"


def test_diagram_out_that_is_a_directory_exits_2(capsys, tmp_path):
    (tmp_path / "d.dot").mkdir()
    assert_bad_input(*run(capsys, SCENARIO, "--out", tmp_path / "d.dot")[::2], "directory")


def test_diagram_negative_max_depth_exits_2(capsys, tmp_path):
    assert_bad_input(*run(capsys, SCENARIO, "--out", tmp_path / "d.dot", "--max-depth", -1)[::2],
                     "--max-depth", "-1")


def test_diagram_bad_scenario_exits_2_before_writing(capsys, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("durationn: 1\n")
    assert_bad_input(*run(capsys, bad, "--out", tmp_path / "d.dot")[::2], "durationn")
    assert not (tmp_path / "d.dot").exists()
