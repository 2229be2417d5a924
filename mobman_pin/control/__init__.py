"""Control: the torque law of the artificial potential field, and its parts.

* :class:`PotentialFieldController`: tasks + attraction + repulsion + limits -> tau (eqs. 9-12, corrected).
* :mod:`.tasks`: the task list (end-effector position and orientation, base point).
* :mod:`.potentials`: the attractive field and FIRAS; :mod:`.limits`: joint holds and the torque QP;
  :mod:`.escape`: the detour and the circulation escapes from local minima.
"""

from .controller import (
    ControllerSettings,
    ControlOutput,
    DampedInverse,
    Posture,
    PotentialFieldController,
)
from .escape import Circulation, Detour
from .limits import Limits
from .potentials import Attractive, Firas, GoalScaling
from .tasks import PAPER_TASKS, ResolvedTasks, Task

__all__ = ["Attractive", "Circulation", "ControlOutput", "ControllerSettings", "DampedInverse", "Detour", "Firas", "GoalScaling", "Limits", "PAPER_TASKS", "Posture", "PotentialFieldController", "ResolvedTasks", "Task"]
