"""The law's modes as small enums, resolved once where a scenario or a controller is built.

Each is a :class:`~enum.StrEnum`: a member equals its string (``Repulsion.PAPER == "paper"``),
prints as it, and writes to JSON as it, so scenario files, the command line and the summaries
keep their strings while the code compares members.
"""

from __future__ import annotations

from enum import IntEnum, StrEnum
from typing import TypeVar

from ..exceptions import ScenarioError


class TorqueLaw(StrEnum):
    """Which dynamics the torque law inverts (errata E1-E5)."""

    CORRECTED = "corrected"  #: the corrected eqs. 7-8, with gravity
    PRINTED = "printed"  #: the paper's printed law, for comparison


class Repulsion(StrEnum):
    """Where FIRAS pushes."""

    WHOLE_BODY = "whole-body"  #: every link-obstacle pair within rho0, through (J_p S)^T
    INERTIAL = "inertial"  #: the same, weighted by each pair's operational-space inertia
    PAPER = "paper"  #: the paper's: on the end effector A and on the base point only


class RepulsionKind(IntEnum):
    """:class:`Repulsion` as the compiled law compares it (:attr:`mobman_pin.control.law.Modes.repulsion`)."""

    WHOLE_BODY = 0
    INERTIAL = 1
    PAPER = 2

    @classmethod
    def of(cls, mode: Repulsion) -> RepulsionKind:
        """The kind of a :class:`Repulsion` member."""
        return cls[mode.name]


class Escape(StrEnum):
    """How the law leaves a local minimum (:mod:`.escape`)."""

    CIRCULATION = "circulation"
    DETOUR = "detour"
    NONE = "none"


M = TypeVar("M", bound=StrEnum)


def resolve(mode: type[M], value: object, field: str, what: str) -> M:
    """``value`` as a member of ``mode``.

    Raises:
        ScenarioError: ``"{field}={value!r} is not {what}; choose one of [...]"``.
    """
    try:
        return mode(value)  # type: ignore[arg-type]  # a wrong type is refused as a wrong value
    except ValueError:
        raise ScenarioError(f"{field}={value!r} is not {what}; choose one of {[m.value for m in mode]}") from None


#: the modes' strings, in their order (command-line choices, sweep variants)
LAWS = tuple(m.value for m in TorqueLaw)
REPULSIONS = tuple(m.value for m in Repulsion)
ESCAPES = tuple(m.value for m in Escape)

__all__ = ["ESCAPES", "LAWS", "REPULSIONS", "Escape", "Repulsion", "RepulsionKind", "TorqueLaw", "resolve"]
