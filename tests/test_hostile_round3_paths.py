"""Issue 31 class 4, paths: a scenario path over PATH_MAX or with a name over
NAME_MAX, an output name or path the file system cannot hold (a 305-character
--summary: the write's own error handler raised again), and control
characters in a printed path (printed raw, ESC included). Each is one `error:`
line before the run, or a path printed with its control characters escaped."""

import subprocess
import sys

import pytest

from impact_drake import output_paths
from impact_drake.cli import main
from impact_drake.output_directory import LOCK_NAME, STAGING_NAME
from impact_drake.paths import DIAGRAMS_DIR, REPO_ROOT

SCENARIO = str(DIAGRAMS_DIR / "reference_impact.yaml")
Q = "0,0.1,0,-1.8,0,3.471,0.785"


def _one_error_line(capsys, code, *fragments):
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    for fragment in fragments:
        assert fragment in lines[0]
    return lines[0]


def _deep(tmp_path, name="x.yaml"):
    """A path of about 4200 characters: over PATH_MAX (4096)."""
    return str(tmp_path / ("a/" * 2100) / name)


@pytest.mark.parametrize("argv", [
    ["simulate", "SCENARIO", "--out", "OUT"],
    ["diagram", "SCENARIO", "--out", "OUT/d.dot"],
    ["predict", "--scenario", "SCENARIO", "--q", Q, "--velocity", "0.05,0,0"],
], ids=["simulate", "diagram", "predict"])
@pytest.mark.parametrize("too_long", ["path", "name"])
def test_paths_a_scenario_path_the_system_cannot_hold(capsys, tmp_path, argv, too_long):
    scenario = _deep(tmp_path) if too_long == "path" else str(tmp_path / ("s" * 300 + ".yaml"))
    argv = [scenario if a == "SCENARIO" else a.replace("OUT", str(tmp_path / "out"))
            for a in argv]
    line = _one_error_line(capsys, main(argv), "scenario file", "File name too long")
    assert len(line) < 400  # the path's two ends, not its 4200 characters
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("argv, flag", [
    (["simulate", SCENARIO, "--out", "OUT", "--summary", "OUT/" + "s" * 305 + ".json"],
     "--summary"),
    (["simulate", SCENARIO, "--out", "OUT", "--record", "OUT/" + "r" * 260 + ".html"],
     "--record"),
    (["diagram", SCENARIO, "--out", "OUT/" + "d" * 300 + ".dot"], "--out"),
], ids=["summary_305", "record_260", "diagram_300"])
def test_paths_an_output_name_over_name_max_is_refused_before_the_run(capsys, tmp_path, argv,
                                                                      flag):
    argv = [a.replace("OUT", str(tmp_path / "out")) for a in argv]
    _one_error_line(capsys, main(argv), flag, "bytes, more than the file system's 255")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("argv", [["simulate", SCENARIO, "--out", "OUT"],
                                  ["diagram", SCENARIO, "--out", "OUT/d.dot"]],
                         ids=["simulate", "diagram"])
def test_paths_an_output_path_over_path_max_is_refused_before_the_run(capsys, tmp_path, argv):
    out = str(tmp_path / ("a/" * 2100))
    argv = [a.replace("OUT", out) for a in argv]
    _one_error_line(capsys, main(argv), "--out", "with the run's staging directory")
    assert not (tmp_path / "a").exists()


def test_paths_the_writes_own_handler_does_not_raise_again(capsys, monkeypatch, tmp_path):
    """Without the check before the run, the write itself meets ENAMETOOLONG:
    its handler's clean-up of the staged file meets it again and must not
    raise, so the run still ends with one error line and leaves nothing."""
    monkeypatch.setattr(output_paths, "check_name_lengths", lambda flag, path: None)
    out = tmp_path / "out"
    code = main(["diagram", SCENARIO, "--out", str(out / ("d" * 300 + ".dot"))])
    _one_error_line(capsys, code, "--out", "cannot write (File name too long)")
    assert not (out / LOCK_NAME).exists() and not (out / STAGING_NAME).exists()


@pytest.mark.parametrize("name", ["c\x1b[31mred", "bell\x07and\x7fdel", "c1\x9bcsi"])
def test_paths_control_characters_print_escaped(tmp_path, name):
    """A real process (the escaping is the standard streams'): the report line
    and an error line each show the control characters as escapes."""
    out = tmp_path / name / "d.dot"
    program = "import sys; from impact_drake.cli import main; sys.exit(main(sys.argv[1:]))"
    result = subprocess.run([sys.executable, "-c", program, "diagram", SCENARIO, "--out",
                             str(out)], cwd=REPO_ROOT, capture_output=True, timeout=300)
    assert result.returncode == 0, result.stderr
    escaped = name.encode("unicode_escape").decode()  # \x1b, \x07, ...
    assert result.stdout.decode() == f"Diagram: {tmp_path}/{escaped}/d.dot\n"
    assert not any(0x00 <= b < 0x20 and b != 0x0A for b in result.stdout)
    assert out.is_file()
    refused = subprocess.run([sys.executable, "-c", program, "simulate",
                              str(tmp_path / name / "missing.yaml")], cwd=REPO_ROOT,
                             capture_output=True, timeout=300)
    assert refused.returncode == 2
    assert refused.stderr.decode().count("\n") == 1 and escaped in refused.stderr.decode()


@pytest.mark.parametrize("name", ["new\nline", "tab\tand\rreturn"])
def test_paths_an_error_line_stays_one_line(capsys, tmp_path, name):
    line = _one_error_line(capsys, main(["simulate", str(tmp_path / name / "s.yaml")]),
                           "not found")
    assert name.encode("unicode_escape").decode() in line


def test_paths_a_short_path_is_shown_whole():
    assert output_paths.shown_long_path("/tmp/x.yaml") == "/tmp/x.yaml"
    long = "/" + "b" * 500
    shown = output_paths.shown_long_path(long)
    assert shown.startswith(long[:80]) and shown.endswith("(501 characters)")
    assert len(shown) < 200
