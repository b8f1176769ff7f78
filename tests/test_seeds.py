"""Every random process of a run takes its seed from one place: the scene's ``planner.seed``,
overridden by ``--seed``. The collision model's ACM sampling is a setting of the cached model,
not of the run (docs/scene-format.md), so it keeps its own seed whatever the run's."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

import twohands
from twohands.cli import app
from twohands.collision import CollisionChecker
from twohands.reach import ReachabilityMap, ReachSettings
from twohands.robot import Arm

runner = CliRunner()


@pytest.fixture
def seeds(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> dict[str, list[int]]:
    """The seeds each random process was given, by process, while a command runs (in a
    temporary folder: the demo writes its plan.json there)."""
    monkeypatch.chdir(tmp_path)
    seen: dict[str, list[int]] = {"map": [], "configurations": [], "acm": []}
    for_robot = ReachabilityMap.for_robot
    random_configurations = Arm.random_configurations
    checker_init = CollisionChecker.__init__

    def map_for_robot(robot, settings=ReachSettings(), progress=True, log=print):
        seen["map"].append(settings.seed)
        # A small map of the same seed keeps the command quick.
        return for_robot(robot, ReachSettings(0.06, 40_000, settings.seed), progress=False, log=log)

    def configurations(arm, count, seed):
        seen["configurations"].append(seed)
        return random_configurations(arm, count, seed)

    def checker(self, robot, scene=None, *args, **kwargs):
        seen["acm"].append(kwargs.get("acm_seed", 0))
        checker_init(self, robot, scene, *args, **kwargs)

    monkeypatch.setattr(ReachabilityMap, "for_robot", map_for_robot)
    monkeypatch.setattr(Arm, "random_configurations", configurations)
    monkeypatch.setattr(CollisionChecker, "__init__", checker)
    return seen


def scene_with_seed(folder: Path, seed: int) -> Path:
    data = yaml.safe_load((Path(twohands.__file__).parent / "scenes" / "fig1_bottle_to_cart.yaml").read_text())
    data["planner"]["seed"] = seed
    path = folder / "seeded.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def run(*arguments: str) -> None:
    result = runner.invoke(app, list(arguments), env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output


def test_demo_seed_reaches_every_random_process(seeds: dict[str, list[int]]) -> None:
    run("demo", "--seed", "7")
    assert seeds["map"] == [7]
    assert seeds["configurations"] and set(seeds["configurations"]) == {7}
    assert set(seeds["acm"]) == {0}, "the ACM seed is the cached model's, not the run's"


def test_scene_seed_is_the_default_and_seed_overrides_it(seeds: dict[str, list[int]], tmp_path: Path) -> None:
    scene = str(scene_with_seed(tmp_path, 5))
    run("demo", "--scene", scene)
    assert seeds["map"] == [5] and set(seeds["configurations"]) == {5}
    run("task", "--scene", scene, "--json")
    run("reach", "show", "--scene", scene, "-o", str(tmp_path / "plots"))
    assert seeds["map"] == [5, 5, 5]
    run("task", "--scene", scene, "--seed", "9", "--json")
    assert seeds["map"][-1] == 9


def test_default_scene_seed_is_zero(seeds: dict[str, list[int]]) -> None:
    assert twohands.Scene.default().planner.seed == 0
    run("demo")
    assert seeds["map"] == [0] and set(seeds["configurations"]) == {0}


def test_negative_seed_is_refused() -> None:
    result = runner.invoke(app, ["demo", "--seed", "-1"])
    assert result.exit_code != 0 and "--seed" in result.output
