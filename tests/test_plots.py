"""Kinematic plots (matplotlib, Agg): the article's Fig. 4 panels B-D and the joint path."""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest

from prehension.errors import InvalidInputError
from prehension.movement import Trajectory
from prehension.plots import kinematic_figure, kinematic_plots
from prehension.render import record_from_trajectory
from prehension.scene import compose, default_scene_spec


@pytest.fixture(scope="module")
def trajectory() -> Trajectory:
    scene = compose(default_scene_spec())
    start = scene.start
    goal = start + np.radians([-25.0, -45.0, 25.0, 10.0, 10.0, 10.0, 10.0, -10.0, -10.0])
    via = start + np.radians([0.0, 0.0, 20.0, 10.0, 25.0, 30.0, 30.0, -10.0, -10.0])
    return Trajectory(start, goal, via)


def test_plots_of_a_record_are_a_valid_png(trajectory: Trajectory, tmp_path: Path) -> None:
    scene = compose(default_scene_spec())
    record = record_from_trajectory(scene, trajectory, sample_rate=100.0)
    path = kinematic_plots(record, tmp_path / "plots" / "kin.png", size=(8.0, 6.0), dpi=50)
    image = imageio.imread(str(path))
    assert image.shape[:2] == (300, 400)
    assert image[..., :3].std() > 10.0
    assert [p.name for p in path.parent.iterdir()] == ["kin.png"]


def test_figure_holds_the_four_panels_with_the_data(trajectory: Trajectory) -> None:
    fig = kinematic_figure(trajectory)
    axes = fig.get_axes()
    titles = [a.get_title() for a in axes]
    assert titles[:4] == [
        "B  proximal joints",
        "C  transport and grip",
        "D  digits",
        "shoulder-elbow path",
    ]
    # Panel B's shoulder curve is the trajectory's own velocity [deg/s] over normalised time.
    u, vel = axes[0].get_lines()[0].get_data()
    expected = np.degrees(trajectory.velocity(np.asarray(u) * trajectory.duration))[:, 0]
    np.testing.assert_allclose(vel, expected, atol=1e-9)
    # The joint path starts at the start posture and ends at the goal [deg].
    s, e = axes[3].get_lines()[0].get_data()
    np.testing.assert_allclose([s[0], e[0]], np.degrees(trajectory.start[:2]), atol=1e-9)
    np.testing.assert_allclose([s[-1], e[-1]], np.degrees(trajectory.goal[:2]), atol=1e-9)


def test_bad_input_names_the_field(trajectory: Trajectory, tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="^path"):
        kinematic_plots(trajectory, tmp_path / "kin.jpg")
    with pytest.raises(InvalidInputError, match="^record_or_trajectory"):
        kinematic_plots("nope", tmp_path / "kin.png")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="^dpi"):
        kinematic_plots(trajectory, tmp_path / "kin.png", dpi=5)
