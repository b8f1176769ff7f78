"""The interactive viewer (viser): ``twohands view plan.json`` or ``twohands view SCENE.yaml``
(docs/viewer.md). viser, trimesh and matplotlib come with the ``viz`` extra."""

from .viewer import ViewedTask, Viewer, ViewerSettings, start_viewer

__all__ = ["ViewedTask", "Viewer", "ViewerSettings", "start_viewer"]
