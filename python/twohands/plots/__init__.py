"""PNG pictures (matplotlib, the ``viz`` extra): the reachability map and the sphere model."""

from .reach import write_reach_plots
from .spheres import write_sphere_model_plot

__all__ = ["write_reach_plots", "write_sphere_model_plot"]
