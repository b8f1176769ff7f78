"""Writing frames: GIF (imageio), MP4 (the ffmpeg program, where it is installed), PNG keyframes."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

VIDEO_SUFFIXES = (".gif", ".mp4")


class FfmpegMissing(ValueError):
    """An MP4 was asked for where the ffmpeg program is missing (a ValueError: the command line
    prints it in one line, as other unusable input)."""


def check_output(path: Path) -> None:
    """Refuses, before any rendering, an output that cannot be written."""
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ValueError(f"output: expected a .gif or .mp4 file, got {str(path)!r}")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise FfmpegMissing(f"output: writing {path.name} (MP4) needs the ffmpeg program, which is not on PATH; install ffmpeg (apt-get install ffmpeg) or write a .gif")


def write_animation(frames: Sequence[NDArray[np.uint8]], path: Path, fps: float) -> Path:
    """A GIF (looping) or an MP4 (H.264) of RGB frames."""
    import imageio.v3 as iio

    check_output(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".gif":
        iio.imwrite(path, np.stack(frames), extension=".gif", duration=1000.0 / fps, loop=0)
        return path
    height, width = frames[0].shape[:2]
    command = ["ffmpeg", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}", "-r", f"{fps:g}", "-i", "-"]
    # yuv420p (what players expect) needs even sides.
    command += ["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", "-vcodec", "libx264", str(path)]
    result = subprocess.run(command, input=b"".join(np.ascontiguousarray(f).tobytes() for f in frames), capture_output=True)
    if result.returncode != 0:
        raise RuntimeError(f"ffmpeg failed writing {path}: {result.stderr.decode(errors='replace').strip()}")
    return path


def slug(name: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-")


def write_keyframes(frames: Sequence[NDArray[np.uint8]], names: Sequence[str], folder: Path) -> list[Path]:
    """One PNG per frame, ``NN-name.png``, in ``folder``."""
    import imageio.v3 as iio

    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for index, (frame, name) in enumerate(zip(frames, names)):
        path = folder / f"{index:02d}-{slug(name)}.png"
        iio.imwrite(path, frame)
        paths.append(path)
    return paths
