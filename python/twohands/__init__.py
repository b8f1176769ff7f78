"""twohands: bimanual handover planning for fixed dual-arm robots."""

from ._core import RobotConfigError, TwohandsError, UrdfError
from ._core import __version__ as __version__
from .robot import Arm, Robot

__all__ = ["Arm", "Robot", "RobotConfigError", "TwohandsError", "UrdfError", "__version__"]
