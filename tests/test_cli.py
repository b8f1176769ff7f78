"""The command line, run as a user would."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import yaml
from typer.testing import CliRunner

import twohands
from twohands.cli import app

runner = CliRunner()


def test_help_lists_commands() -> None:
    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0
    for command in ("robot", "plan", "demo", "simulate", "render"):
        assert command in result.output


def test_robot_summary_default() -> None:
    result = runner.invoke(app, ["robot"], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    assert "left_arm_1_joint" in result.output and "right_arm_7_joint" in result.output
    assert "reach" in result.output and "+3.120" in result.output


def test_robot_summary_baxter(baxter_urdf: Path, baxter_config_path: Path) -> None:
    result = runner.invoke(app, ["robot", "--urdf", str(baxter_urdf), "--config", str(baxter_config_path)], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    assert "left_s0" in result.output and "right_w2" in result.output


def test_demo_plans_the_fig1_task_and_writes_the_plan(tmp_path: Path) -> None:
    output = tmp_path / "fig1.json"
    result = runner.invoke(app, ["demo", "-o", str(output)], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    assert "handover_left_to_right" in result.output
    assert "handover candidates" in result.output and "planning time" in result.output and "grasps" in result.output
    # It ends by executing the plan in MuJoCo and saying whether the bottle arrived.
    assert "simulation" in result.output and "arrived: " in result.output and "position error to the goal" in result.output
    plan = twohands.Plan.load(output)
    assert plan.strategy == "handover_left_to_right" and plan.trajectory is not None and len(plan.holds) == 2


def test_plan_command_writes_an_infeasible_plan_with_exit_status_1(tmp_path: Path) -> None:
    data = twohands.Scene.default().model_dump(mode="json", exclude_none=True)
    data["goal"]["position"] = [2.5, 0.0, 0.74]
    scene = tmp_path / "far.yaml"
    scene.write_text(yaml.safe_dump(data))
    output = tmp_path / "far.json"
    result = runner.invoke(app, ["plan", str(scene), "-o", str(output)], env={"COLUMNS": "200"})
    assert result.exit_code == 1, result.output
    assert "infeasible" in result.output and twohands.Plan.load(output).strategy == "infeasible"


def test_reach_build_summarises() -> None:
    result = runner.invoke(app, ["reach", "build", "--samples", "40000", "--resolution", "0.06", "--seed", "3"], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    for fragment in ("voxels reachable by left", "voxels reachable by both", "build time", "convergence (right)", "cached at"):
        assert fragment in result.output


def test_reach_show_writes_pictures(tmp_path: Path) -> None:
    result = runner.invoke(app, ["reach", "show", "-o", str(tmp_path), "--samples", "40000", "--resolution", "0.06"])
    assert result.exit_code == 0, result.output
    for name in ("slices_horizontal.png", "slices_vertical.png", "projections.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000


def test_task_json() -> None:
    result = runner.invoke(app, ["task", "--start", "0.55,0.5,0.86", "--goal", "0.15,-0.7,0.74,0,0,0.7071068,0.7071068", "--json"])
    assert result.exit_code == 0, result.output
    evaluation = json.loads(result.output)
    assert evaluation["strategy"] == "handover_left_to_right"
    assert evaluation["handover_candidates"] and "reason" in evaluation
    far = runner.invoke(app, ["task", "--start", "0.55,0.5,0.86", "--goal", "3,0,0", "--json"])
    assert json.loads(far.output)["strategy"] == "infeasible"


def test_task_rejects_bad_poses() -> None:
    result = runner.invoke(app, ["task", "--start", "1,2", "--goal", "0,0,0"])
    assert result.exit_code != 0
    assert "--start" in result.output


def test_console_script_reports_errors_cleanly(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("urdf: missing.urdf\narms: {}\n")
    process = subprocess.run([sys.executable, "-m", "twohands.cli", "robot", "--config", str(bad)], capture_output=True, text=True)
    assert process.returncode == 2
    assert "missing.urdf" in process.stdout + process.stderr
    assert "Traceback" not in process.stdout + process.stderr


def test_collision_report_and_picture(tmp_path: Path) -> None:
    result = runner.invoke(app, ["collision", "-o", str(tmp_path)], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    assert "left_gripper_palm" in result.output and "pairs never checked" in result.output
    assert "home configuration: collision-free" in result.output
    assert (tmp_path / "spheres.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
