"""Loading a robot against reading and hashing its collision meshes (the robot hash covers them).

Run: uv run --extra dev python benches/bench_robot_hash.py [--repeats N]
"""

from __future__ import annotations

import argparse
import hashlib
import sys
import tempfile
from pathlib import Path

import yaml

import twohands

from timing import best_of

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from test_mirrored_meshes import TALOS_CONFIG  # noqa: E402

from conftest import BAXTER_CONFIG, example_robot_data_dir  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--quick", action="store_true", help="two repeats: checks that the bench runs (CI)")
    args = parser.parse_args()
    repeats = 2 if args.quick else args.repeats
    data = example_robot_data_dir()
    robots = (("baxter", data / "baxter_description/urdf/baxter.urdf", BAXTER_CONFIG), ("talos", data / "talos_data/robots/talos_reduced.urdf", TALOS_CONFIG))
    print("| robot | collision meshes | `Robot.from_urdf` | reading + SHA-256 of the meshes |\n|---|---|---:|---:|")
    with tempfile.TemporaryDirectory() as folder:
        for name, urdf, config in robots:
            config_path = Path(folder) / f"{name}.yaml"
            config_path.write_text(yaml.safe_dump(config))
            load = lambda: twohands.Robot.from_urdf(urdf, config_path, package_dirs=[data.parent.parent])  # noqa: E731
            robot = load()
            paths = sorted({str(g.path) for link in robot.link_names for g in robot.link_geometry(link) if g.type == "mesh"})
            size = sum(Path(p).stat().st_size for p in paths)
            loading = best_of(repeats, load)
            hashing = best_of(repeats, lambda: [hashlib.sha256(Path(p).read_bytes()).digest() for p in paths])
            print(f"| {name} | {len(paths)} files, {size / 1e6:.2f} MB | {loading * 1e3:.1f} ms | {hashing * 1e3:.2f} ms |")


if __name__ == "__main__":
    main()
