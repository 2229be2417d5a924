"""The reference engine (Pinocchio and coal, any robot and law), the stop rules, and the recorded run.

* :func:`simulate`: fixed-step RK4 of the reduced dynamics with any controller.
* :class:`StopCriteria` and the stop rules (:mod:`.stop`), shared with the compiled engine.
* :class:`SimulationResult`: what both engines return.
"""

from .reference import Controller, Engine, PinocchioEngine, rk4_step, simulate
from .result import SimulationResult
from .stop import StopCriteria

__all__ = ["Controller", "Engine", "PinocchioEngine", "SimulationResult", "StopCriteria", "rk4_step", "simulate"]
