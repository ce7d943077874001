"""The live view (`simulate --meshcat`, `make live`): a fixed, changeable port,
and a run that waits for a browser (a real websocket client here), for Enter
at a terminal, or for --meshcat-wait seconds, and never when nobody can
answer (stdin not a terminal)."""

import argparse
import asyncio
import os
import threading

import pytest
from pydrake.geometry import Meshcat, MeshcatParams

from impact_drake.cli import build_parser, main
from impact_drake.commands import common, simulate
from conftest import assert_bad_input


def _meshcat():
    return Meshcat(MeshcatParams(port=0))


class _Terminal:
    """A stdin that is a terminal whose reads come from a pipe."""

    def __init__(self):
        self._read, self._write = os.pipe()
        self._file = os.fdopen(self._read)
        self.closed = False

    def isatty(self):
        return True

    def fileno(self):
        return self._read

    def readline(self):
        return self._file.readline()

    def press_enter(self):
        os.write(self._write, b"\n")


class _Pipe:
    """A stdin that is not a terminal (a script, CI)."""
    closed = False

    def isatty(self):
        return False


def _connect_browser(ws_url, connected: threading.Event, done: threading.Event):
    """A websocket client on a Meshcat's `ws_url` (what a browser tab opens),
    held open until `done` (Meshcat itself may be called on its thread only)."""
    from tornado.websocket import websocket_connect

    async def hold():
        client = await websocket_connect(ws_url)
        connected.set()
        while not done.is_set():
            await asyncio.sleep(0.02)
        client.close()

    asyncio.run(hold())


def test_no_browser_waits_for_the_timeout_then_starts(capsys):
    assert simulate.WaitForBrowser(_meshcat(), 0.2, stdin=_Pipe()) == "timeout"
    out = capsys.readouterr().out
    assert "Waiting for a browser at http://" in out and "at most 0.2 s" in out
    assert "No browser within 0.2 s; starting the run." in out


def test_a_connected_browser_starts_the_run():
    meshcat = _meshcat()
    connected, done = threading.Event(), threading.Event()
    client = threading.Thread(target=_connect_browser, args=(meshcat.ws_url(), connected, done))
    client.start()
    try:
        assert connected.wait(10.0)
        assert simulate.WaitForBrowser(meshcat, 10.0, stdin=_Pipe()) == "browser"
    finally:
        done.set()
        client.join(10.0)


def test_enter_at_a_terminal_starts_the_run(capsys):
    terminal = _Terminal()
    terminal.press_enter()
    assert simulate.WaitForBrowser(_meshcat(), 10.0, stdin=terminal) == "key"
    assert "(or press Enter)" in capsys.readouterr().out


def _live_args(**flags):
    return argparse.Namespace(**({"meshcat": True, "meshcat_wait": None} | flags))


def test_without_a_terminal_the_default_is_not_to_wait(capsys, monkeypatch):
    monkeypatch.setattr("sys.stdin", _Pipe())
    assert simulate.WaitBeforeLiveRun(_live_args(), _meshcat()) is None
    assert "Not waiting for a browser: stdin is not a terminal" in capsys.readouterr().out
    # --meshcat-wait waits even so; 0 does not wait at all.
    assert simulate.WaitBeforeLiveRun(_live_args(meshcat_wait=0.1), _meshcat()) == "timeout"
    assert simulate.WaitBeforeLiveRun(_live_args(meshcat_wait=0.0), _meshcat()) is None
    assert simulate.WaitBeforeLiveRun(_live_args(meshcat=False), None) is None


def test_the_live_view_listens_on_the_port_asked_for():
    probe = _meshcat()
    port = probe.port()   # a free port, known to Meshcat's rule (>= 1024)
    del probe
    meshcat = common.MakeMeshcat(port=port)
    assert meshcat.port() == port and meshcat.web_url().endswith(f":{port}")
    # A port in use is refused, naming it.
    with pytest.raises(common.UsageError, match=f"--meshcat-port {port}: .*in use"):
        common.MakeMeshcat(port=port)


def test_the_default_port_is_fixed():
    args = build_parser().parse_args(["simulate", "diagrams/experiment1.yaml", "--meshcat"])
    assert args.meshcat_port == simulate.MESHCAT_PORT == 7000
    assert args.meshcat_wait is None


@pytest.mark.parametrize("flags, message", [
    (["--meshcat-port", "80"], "--meshcat-port 80 must be 0 (a free port) or 1024 to 65535"),
    (["--meshcat-port", "70000"], "--meshcat-port 70000 must be 0"),
    (["--meshcat-wait", "-1"], "--meshcat-wait -1 must be a number of seconds >= 0"),
    (["--meshcat-wait", "nan"], "--meshcat-wait nan must be"),
])
def test_bad_live_view_flags_exit_2_before_any_meshcat(capsys, tmp_path, no_meshcat, flags,
                                                       message):
    code = main(["simulate", "diagrams/reference_impact.yaml", "--meshcat", "--out",
                 str(tmp_path / "out"), *flags])
    assert_bad_input(code, capsys.readouterr().err, message)
    assert not (tmp_path / "out").exists()


def test_the_scene_hides_meshcats_axes_and_shows_the_wall_through(monkeypatch, experiment):
    """Meshcat's world axes are hidden (they looked like stray lines at the
    robot's base) and the wall is see-through, so that the polyhedron and the
    impulse, drawn into the wall, stay visible from the robot's side."""
    from pydrake.systems.framework import DiagramBuilder

    from impact_drake.diagram_parts import AddMeshcatVisualization
    from impact_drake.scene import MakeScene

    calls = []
    real = Meshcat.SetProperty

    def record(self, path, prop, value, *rest):
        calls.append((path, prop, value))
        return real(self, path, prop, value, *rest)

    monkeypatch.setattr(Meshcat, "SetProperty", record)
    builder = DiagramBuilder()
    scene = MakeScene(experiment, builder)
    AddMeshcatVisualization(builder, scene, _meshcat(), experiment.visualization)
    assert ("/Axes", "visible", False) in calls
    inspector = scene.scene_graph.model_inspector()
    wall = scene.plant.GetModelInstanceByName(experiment.wall_model)
    alphas = [inspector.GetIllustrationProperties(g).GetProperty("phong", "diffuse").a()
              for body in scene.plant.GetBodyIndices(wall)
              for g in scene.plant.GetVisualGeometriesForBody(scene.plant.get_body(body))
              if inspector.GetIllustrationProperties(g) is not None]
    assert alphas and all(a <= 0.5 for a in alphas), alphas


def test_live_view_flags_without_meshcat_warn(capsys):
    args = build_parser().parse_args(["simulate", "s.yaml", "--meshcat-wait", "5"])
    simulate.check_meshcat_flags(args)
    assert "warning: --meshcat-port and --meshcat-wait act only with --meshcat" in \
        capsys.readouterr().err
    simulate.check_meshcat_flags(build_parser().parse_args(["simulate", "s.yaml"]))
    assert capsys.readouterr().err == ""
