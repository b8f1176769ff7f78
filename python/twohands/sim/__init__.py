"""Plans executed in MuJoCo: the MJCF model of a plan's world, the run, and its outcome (docs/simulation.md).

Needs the ``sim`` extra (mujoco); it is imported when a model is built, so importing this package is cheap.
"""

from .model import SimModel, build_sim_model
from .outcome import ContactEvent, Event, Recording, SimResult
from .run import run, simulate
from .settings import ActuatorSettings, ContactSettings, ConvexSettings, ObjectSettings, SimSettings, VerdictSettings

__all__ = [
    "ActuatorSettings",
    "ContactEvent",
    "ContactSettings",
    "ConvexSettings",
    "Event",
    "ObjectSettings",
    "Recording",
    "SimModel",
    "SimResult",
    "SimSettings",
    "VerdictSettings",
    "build_sim_model",
    "run",
    "simulate",
]
