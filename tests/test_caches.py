"""Caches notice what changed: a mesh file grown in place, or another SRDF, voids the cached
collision model and the cached reachability map. Each step runs in a child process, as a user's
next run would, against one cache folder."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np

from mesh_robots import box_mesh, mesh_geometry, two_arm_urdf, write_mesh

TESTS = Path(__file__).parent

STEP = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    sys.path.insert(0, {tests!r})
    import twohands
    from mesh_robots import write_robot
    from test_solid_meshes import obstacle, link_pose
    folder = {folder!r}
    robot = twohands.Robot.from_urdf(folder + "/grow.urdf", folder + "/grow.yaml")
    q = np.array({q})
    ball = obstacle("ball", {{"type": "sphere", "radius": 0.02}}, link_pose(robot, q, "right_link3") @ np.array({ball}))
    out = {{"hash": robot.hash}}
    for cached in (True, False):
        checker = twohands.CollisionChecker(robot, acm_samples=500, use_cache=cached, max_error=0.03, gripper_max_error=0.03)
        checker.set_obstacles([ball])
        for mode in ("fast", "exact"):
            out[f"{{'cached' if cached else 'fresh'}}-{{mode}}"] = checker.in_collision(q, mode)
    # The map: built (and cached) on the first run only; the second must not find it.
    settings = twohands.ReachSettings(resolution=0.1, samples=4000)
    path = twohands.ReachabilityMap.cache_path(robot, settings)
    out["map-path"] = str(path)
    out["map-cached-before"] = path.exists()
    if {build_map}:
        twohands.ReachabilityMap.for_robot(robot, settings, progress=False, log=lambda message: None)
    else:
        try:
            twohands.ReachabilityMap.load({old_map!r}, robot=robot, settings=settings)
            out["old-map-accepted"] = True
        except twohands.reach.StaleMapError:
            out["old-map-accepted"] = False
    print(json.dumps(out))
    """
)


def run_step(folder: Path, cache: Path, q: list, ball: list, old_map: str = "") -> dict:
    # A 30 mm sphere budget: a 0.6 m mesh hand at the default 6 mm takes minutes to cover.
    script = STEP.format(tests=str(TESTS), folder=str(folder), q=q, ball=ball, build_map=not old_map, old_map=old_map)
    env = dict(os.environ, TWOHANDS_CACHE_DIR=str(cache))
    result = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    return json.loads(result.stdout.strip().splitlines()[-1])


def test_mesh_grown_in_place_voids_both_caches(tmp_path: Path) -> None:
    """The right hand's STL grows from a 0.1 m box to a 0.6 m box between two runs: the second
    run reports the contact with a ball 0.2 m from the hand's centre, cached or not, in both modes,
    and does not take the map cached by the first."""
    import yaml

    hand = write_mesh(tmp_path / "hand.stl", *box_mesh((0.1, 0.1, 0.1)))
    urdf = two_arm_urdf('<box size="0.3 0.6 0.5"/>', '<box size="0.3 0.04 0.04"/>', '<box size="0.3 0.04 0.04"/>', right_hand=f'<origin xyz="0.25 0 0"/><geometry>{mesh_geometry(hand)}</geometry>')
    (tmp_path / "grow.urdf").write_text(urdf)
    (tmp_path / "grow.yaml").write_text(yaml.safe_dump({"arms": {side: {"base_link": f"{side}_base", "tcp_link": f"{side}_tcp"} for side in ("left", "right")}}))
    cache = tmp_path / "cache"
    # Arms out to the sides, the right hand well clear of everything; the ball 0.2 m beside it.
    q = [1.2, 0.0, 0.0, -1.2, 0.0, 0.0]
    ball = np.array([[1, 0, 0, 0.25], [0, 1, 0, 0.2], [0, 0, 1, 0], [0, 0, 0, 1.0]]).tolist()

    before = run_step(tmp_path, cache, q, ball)
    assert not any(before[key] for key in ("cached-fast", "cached-exact", "fresh-fast", "fresh-exact")), before
    write_mesh(hand, *box_mesh((0.6, 0.6, 0.6)))
    assert Path(before["map-path"]).exists()
    after = run_step(tmp_path, cache, q, ball, old_map=before["map-path"])
    assert after["hash"] != before["hash"]
    assert all(after[key] for key in ("cached-fast", "cached-exact", "fresh-fast", "fresh-exact")), after
    # The map cached before the mesh grew is neither found under the new key nor accepted if named.
    assert after["map-path"] != before["map-path"] and not after["map-cached-before"]
    assert after["old-map-accepted"] is False


def test_srdf_joins_the_collision_cache_key(tmp_path: Path) -> None:
    """Two SRDFs for one robot get two cached models: the second's disabled pair is disabled."""
    import twohands

    from mesh_robots import write_robot

    robot = write_robot(tmp_path, two_arm_urdf('<box size="0.3 0.6 0.5"/>', '<box size="0.3 0.04 0.04"/>', '<box size="0.3 0.04 0.04"/>'))
    srdf = tmp_path / "robot.srdf"
    srdf.write_text('<robot name="mesh_arms"></robot>')
    first = twohands.CollisionChecker(robot, acm_samples=500, srdf=srdf)
    assert ("left_link3", "right_link3") not in first.allowed_pairs()
    srdf.write_text('<robot name="mesh_arms"><disable_collisions link1="left_link3" link2="right_link3" reason="User"/></robot>')
    second = twohands.CollisionChecker(robot, acm_samples=500, srdf=srdf)
    assert ("left_link3", "right_link3") in second.allowed_pairs()
