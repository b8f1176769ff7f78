"""The command line, run as a user would."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from typer.testing import CliRunner

from twohands.cli import app

runner = CliRunner()


def test_help_lists_commands() -> None:
    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0
    for command in ("robot", "demo"):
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


def test_demo_runs() -> None:
    result = runner.invoke(app, ["demo", "--samples", "2000"], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    assert "manipulability" in result.output


def test_console_script_reports_errors_cleanly(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("urdf: missing.urdf\narms: {}\n")
    process = subprocess.run([sys.executable, "-m", "twohands.cli", "robot", "--config", str(bad)], capture_output=True, text=True)
    assert process.returncode == 2
    assert "missing.urdf" in process.stdout + process.stderr
    assert "Traceback" not in process.stdout + process.stderr
