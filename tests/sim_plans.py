"""Plans that the simulation and render tests share: each planned once per test session."""

from __future__ import annotations

from functools import lru_cache

import twohands
from twohands.plan import Plan
from twohands.planner import plan_task
from twohands.scene import Scene

from test_plan_suite import TASKS


@lru_cache(maxsize=None)
def _planned(name: str, robot: twohands.Robot, reach_map: twohands.ReachabilityMap) -> Plan:
    scene = Scene.default() if name == "default" else TASKS[name].scene()
    return plan_task(scene, robot=robot, reach_map=reach_map)


def planned(name: str, robot: twohands.Robot, reach_map: twohands.ReachabilityMap) -> Plan:
    """The default scene's plan ("default") or a plan-suite task's (tests/test_plan_suite.py)."""
    return _planned(name, robot, reach_map)
