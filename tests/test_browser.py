"""A real browser renders the recorded Meshcat replay.

Headless Chromium screenshots the replay HTML of a short run and an empty
Meshcat scene; the scene is judged by pixel statistics against the empty one:
many pixels differ, the robot's white links and the blue tool are there.
"""

import dataclasses
import shutil
import subprocess
import tempfile

import numpy as np
import pytest
from matplotlib.image import imread
from pydrake.geometry import Meshcat, MeshcatParams

from impact_drake.simulation import RunSimulation

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="Chromium is not installed (.ci/run installs Debian's chromium)")


def screenshot(html_path, png_path):
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [CHROMIUM, "--headless", "--no-sandbox", "--use-gl=swiftshader",
             "--enable-unsafe-swiftshader", "--disable-gpu", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", f"--user-data-dir={profile}",
             "--window-size=800,600", "--virtual-time-budget=20000",
             f"--screenshot={png_path}", f"file://{html_path}"],
            check=True, capture_output=True, timeout=180)
    return imread(png_path)[..., :3]


def test_replay_shows_robot_and_wall(tmp_path, reference_scenario):
    meshcat = Meshcat(MeshcatParams(port=0))
    scenario = dataclasses.replace(reference_scenario, duration=0.3)
    RunSimulation(scenario, meshcat=meshcat, progress=False, record=True)
    scene_html = tmp_path / "scene.html"
    scene_html.write_text(meshcat.StaticHtml())
    empty_html = tmp_path / "empty.html"
    empty_html.write_text(Meshcat(MeshcatParams(port=0)).StaticHtml())

    scene = screenshot(scene_html, tmp_path / "scene.png")
    empty = screenshot(empty_html, tmp_path / "empty.png")
    assert scene.shape == empty.shape
    changed = np.abs(scene - empty).max(axis=2) > 0.1
    white = np.all(scene > 0.85, axis=2) & ~np.all(empty > 0.85, axis=2)
    blue = (scene[..., 2] > 0.5) & (scene[..., 0] < 0.3)
    print(f"changed {changed.mean():.3%}, white {white.mean():.3%}, blue {blue.sum()} px")
    assert changed.mean() > 0.01        # the scene is not the empty page
    assert white.mean() > 0.002         # the Panda's white links
    assert blue.sum() > 20              # the blue impact tool
