"""Dynamics: the robot model on Pinocchio (wheels as bodies), URDF reading, the named robots, the rolling constraint.

* :class:`MobileManipulator`: a differential-drive mobile manipulator from a URDF or the paper's parameters.
* :class:`DifferentialDrive`: A(q), S(q) and its rate (eqs. 1-3); :class:`ReducedDynamics` (eq. 7) and
  :class:`TaskSpaceDynamics` (eq. 8).
* :mod:`.robots`: the named robots (``load("tiago")``); :mod:`.packages`: where their packages live.
* :mod:`.urdf`: URDF reading and checks; :mod:`.description`: the paper robot's xacro.
* :mod:`.kernels`: the E-projection kernels, written once for both engines (the linear algebra they use is
  :mod:`mobman_pin.numerics`).
"""

from .model import MobileManipulator
from .nonholonomic import DifferentialDrive, ReducedDynamics, TaskSpaceDynamics
from .packages import package_search_dirs
from .params import PaperParams
from .robots import ROBOTS, RobotSpec, home, load

__all__ = ["DifferentialDrive", "MobileManipulator", "PaperParams", "ROBOTS", "ReducedDynamics", "RobotSpec", "TaskSpaceDynamics", "home", "load", "package_search_dirs"]
