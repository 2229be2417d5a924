"""The package's exceptions: one root, a few leaves.

Every error raised on bad input is a :class:`MobmanError`, so that callers can
catch the package's failures without catching unrelated bugs. The messages
name the offending value and what was expected.
"""

from __future__ import annotations

from typing import Any


class MobmanError(Exception):
    """Root of every exception raised by mobman_pin."""


class ParameterError(MobmanError, ValueError):
    """An invalid or unknown physical parameter (see :class:`PaperParams`)."""


class InputError(MobmanError, ValueError):
    """An array argument of the wrong shape, or with NaN/inf entries."""


class DescriptionError(MobmanError):
    """A robot description that is missing, malformed or lacks a joint/frame."""


class ScenarioError(MobmanError, ValueError):
    """A scenario (start, goal, gains, obstacles) that is invalid; names the field."""


class UnreachableError(ScenarioError):
    """No way to the goal exists: the guided planner's evidence (:class:`mobman_pin.planner.route.Unreachable`) is ``evidence``."""

    def __init__(self, message: str, evidence: Any = None) -> None:
        super().__init__(message)
        self.evidence = evidence


class DependencyError(MobmanError, ImportError):
    """An optional dependency is missing; the message gives the install hint."""


class SweepError(MobmanError):
    """A sweep that cannot start or go on: its output folder, its backend or its scheduler."""


class SweepWarning(UserWarning):
    """A sweep went on past something a user should know: a part file moved aside, a stale lock taken over, a coarse dt."""


class DescriptionWarning(UserWarning):
    """A robot description that can be run but lacks something a user should give (a wheel effort limit)."""


class InertiaWarning(UserWarning):
    """A link of the URDF has an inertia that is not physical (see ``strict=``)."""


class SimulationError(MobmanError):
    """A simulation that ended early. ``result`` keeps what was computed."""

    def __init__(self, message: str, result: Any = None) -> None:
        super().__init__(message)
        self.result = result


class DivergenceError(SimulationError):
    """A non-finite value or a blow-up of the state or the torque."""


class CollisionError(SimulationError):
    """The clearance to an obstacle reached zero."""


class LocalMinimumError(SimulationError):
    """The robot came to rest far from the goal (a potential-field local minimum)."""


class RunInterrupted(SimulationError):
    """The run was stopped from outside (``should_stop``: a signal, a user) at a step boundary; ``result`` keeps it."""


class OutputError(MobmanError):
    """An output file that cannot be written, or that would replace an input or another output.

    ``path``: the file; ``reason``: why, in words; ``what``: the option that named it (``"--html"``), if any.
    """

    def __init__(self, path: Any, reason: str, what: str = "") -> None:
        super().__init__(f"{what} {path}: {reason}" if what else f"{path}: {reason}")
        self.path = path
        self.reason = reason
        self.what = what


__all__ = [
    "MobmanError",
    "ParameterError",
    "InputError",
    "DescriptionError",
    "ScenarioError",
    "UnreachableError",
    "DependencyError",
    "SimulationError",
    "DivergenceError",
    "CollisionError",
    "LocalMinimumError",
    "RunInterrupted",
    "OutputError",
    "SweepError",
    "SweepWarning",
    "InertiaWarning",
    "DescriptionWarning",
]
