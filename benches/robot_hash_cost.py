"""Robot loading against reading and hashing its collision meshes (the robot hash covers them).

Run from tests/: ../.venv/bin/python ../benches/robot_hash_cost.py"""
import hashlib
import sys
import time

import yaml

sys.path.insert(0, ".")
from test_mirrored_meshes import TALOS_CONFIG

import twohands

from conftest import BAXTER_CONFIG, example_robot_data_dir

D = example_robot_data_dir()
open("/tmp/baxter.yaml","w").write(yaml.safe_dump(BAXTER_CONFIG)); open("/tmp/talos.yaml","w").write(yaml.safe_dump(TALOS_CONFIG))
for name, urdf, cfg in (("baxter", D/"baxter_description/urdf/baxter.urdf", "/tmp/baxter.yaml"), ("talos", D/"talos_data/robots/talos_reduced.urdf", "/tmp/talos.yaml")):
    r = twohands.Robot.from_urdf(urdf, cfg, package_dirs=[D.parent.parent])
    times = []
    for _ in range(20):
        t = time.perf_counter(); twohands.Robot.from_urdf(urdf, cfg, package_dirs=[D.parent.parent]); times.append(time.perf_counter() - t)
    paths = {str(g["path"]) for l in r.link_names for g in r.link_geometry(l) if g["type"] == "mesh"}
    size = sum(open(p, "rb").seek(0, 2) for p in paths)
    ht = []
    for _ in range(20):
        t = time.perf_counter()
        for p in paths: hashlib.sha256(open(p, "rb").read()).digest()
        ht.append(time.perf_counter() - t)
    print(f"{name}: load {min(times)*1e3:.2f} ms (median {sorted(times)[10]*1e3:.2f}); {len(paths)} collision meshes, {size/1e6:.2f} MB; reading+SHA-256 them in Python {min(ht)*1e3:.2f} ms")
