"""Scene files: validation with clear errors."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest
import yaml

import twohands
from twohands.scene import Scene, SceneError

BASE = {
    "object": {"shape": {"type": "cylinder", "radius": 0.03, "length": 0.2}},
    "start": {"position": [0.5, 0.5, 0.8]},
    "goal": {"position": [0.2, -0.7, 0.7]},
}


def test_default_scene_loads() -> None:
    scene = Scene.default()
    assert [o.name for o in scene.obstacles] == ["table", "cart"]
    assert scene.object.name == "bottle"
    assert scene.load_robot().name == "dual_lwa4d"


@pytest.mark.parametrize(
    "change, fragment",
    [
        ({"colour": "red"}, "colour: Extra inputs are not permitted"),
        ({"start": {"position": [0.5, 0.5]}}, "start.position"),
        ({"object": {"shape": {"type": "box", "size": [0.1, -0.1, 0.1]}}}, "object.shape.box.size.1"),
        ({"object": {"shape": {"type": "cone", "radius": 1}}}, "object.shape"),
        ({"obstacles": [{"name": "a", "shape": {"type": "sphere", "radius": 0.1}, "pose": {"position": [0, 0, 0]}}] * 2}, "unique"),
        ({"goal": {"position": [0, 0, 0], "orientation": [0, 0, 0, 2]}}, "goal.orientation: quaternion [0.0, 0.0, 0.0, 2.0] has norm 2,"),
        ({"start": {"position": [0, float("nan"), 0]}}, "start.position: must be finite, got [0.0, nan, 0.0]\n"),
        ({"robot": {"urdf": "x.urdf"}}, "either 'shipped'"),
    ],
)
def test_invalid_scenes_name_the_field(change: dict, fragment: str) -> None:
    with pytest.raises(SceneError) as error:
        Scene.from_dict({**BASE, **change})
    assert fragment in str(error.value) + "\n", str(error.value)
    assert isinstance(error.value, ValueError)


def test_nearly_unit_quaternion_is_normalised_with_a_warning() -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scene = Scene.from_dict({**BASE, "goal": {"position": [0, 0, 0], "orientation": [0, 0, 0, 1.001]}})
    assert scene.goal.orientation == (0.0, 0.0, 0.0, 1.0)
    assert [str(w.message) for w in caught] == ["<dict>: goal.orientation: quaternion [0.0, 0.0, 0.0, 1.001] has norm 1.001; normalised"]


def test_normalisation_warnings_name_the_file_and_the_pose(tmp_path: Path) -> None:
    obstacle = {"name": "shelf", "shape": {"type": "sphere", "radius": 0.1}, "pose": {"position": [1, 0, 0], "orientation": [0, 0, 0.999, 0]}}
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump({**BASE, "obstacles": [{**obstacle, "name": "post", "pose": {"position": [0, 1, 0]}}, obstacle]}))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scene = Scene.from_yaml(path)
    assert scene.obstacles[1].pose.orientation == (0.0, 0.0, 1.0, 0.0)
    assert [str(w.message) for w in caught] == [f"{path}: obstacles.1.pose.orientation: quaternion [0.0, 0.0, 0.999, 0.0] has norm 0.999; normalised"]


def test_scene_file_errors(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("object: [unclosed")
    with pytest.raises(SceneError, match="not valid YAML"):
        Scene.from_yaml(bad)
    good = tmp_path / "good.yaml"
    good.write_text(yaml.safe_dump(BASE))
    assert Scene.from_yaml(good).start.position == (0.5, 0.5, 0.8)
    assert isinstance(Scene.from_yaml(good).load_robot(), twohands.Robot)
