"""mobman_pin: dynamics, motion planning and simulation of wheeled mobile manipulators.

Built on Pinocchio, from Guo & Hu, "Modeling and motion planning for a
three-link mobile manipulator" (Control Theory & Applications, 2005).

Conventions (see the README): ``q = [x, y, phi, th1, th2, th3]`` [m, rad] with
(x, y) the axle midpoint P in the world frame; ``qdot`` its world-frame time
derivative (6,); ``v = [w_r, w_l, th1', th2', th3']`` (5,) the reduced
velocities, ``qdot = S(q) v``; ``tau = [tau_r, tau_l, tau_1, tau_2, tau_3]`` [N m].
"""

from .closed_form import ClosedFormModel
from .control.controller import (
    ControllerSettings,
    ControlOutput,
    DampedInverse,
    PotentialFieldController,
)
from .control.potentials import Attractive, Firas
from .dynamics.model import MobileManipulator
from .dynamics.nonholonomic import DifferentialDrive, ReducedDynamics, TaskSpaceDynamics
from .dynamics.params import PaperParams
from .exceptions import (
    CollisionError,
    DependencyError,
    DescriptionError,
    DescriptionWarning,
    DivergenceError,
    InputError,
    LocalMinimumError,
    MobmanError,
    OutputError,
    ParameterError,
    RunInterrupted,
    ScenarioError,
    SimulationError,
    SweepError,
    SweepWarning,
    UnreachableError,
)
from .geometry.obstacles import Box, Cylinder, Obstacle, ScannedObstacle, Sphere
from .geometry.shapes import Polytope, register_shape
from .pipeline import Run, build_controller, run_scenario
from .planner.guide import Guide
from .scenario import Scenario, load_scenario, paper_scenario
from .sim.reference import simulate
from .sim.result import SimulationResult
from .sim.stop import StopCriteria

__version__ = "0.1.0"

__all__ = [
    "Attractive",
    "Box",
    "ClosedFormModel",
    "ControlOutput",
    "Cylinder",
    "ControllerSettings",
    "DampedInverse",
    "Firas",
    "Obstacle",
    "Polytope",
    "PotentialFieldController",
    "Run",
    "Scenario",
    "ScannedObstacle",
    "SimulationResult",
    "Sphere",
    "StopCriteria",
    "build_controller",
    "load_scenario",
    "paper_scenario",
    "register_shape",
    "run_scenario",
    "simulate",
    "CollisionError",
    "DependencyError",
    "DescriptionError",
    "DescriptionWarning",
    "DifferentialDrive",
    "DivergenceError",
    "InputError",
    "LocalMinimumError",
    "OutputError",
    "RunInterrupted",
    "MobileManipulator",
    "MobmanError",
    "PaperParams",
    "ParameterError",
    "ReducedDynamics",
    "ScenarioError",
    "SimulationError",
    "SweepError",
    "SweepWarning",
    "TaskSpaceDynamics",
    "UnreachableError",
    "Guide",
]
