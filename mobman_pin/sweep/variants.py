"""Planner variants: the law's choices a sweep compares, and their grid.

A :class:`Variant` changes a scene's scenario (gains, repulsion, limits,
escape) and names the torque law; fields left None keep the scene's own
value. :func:`variant_grid` is the Cartesian product of swept fields, parsed
from ``FIELD=V1,V2`` strings (the CLI's ``--vary``).
"""

from __future__ import annotations

import dataclasses
import itertools
import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..control.modes import ESCAPES, LAWS, REPULSIONS
from ..control.potentials import Attractive, GoalScaling
from ..exceptions import ScenarioError
from ..planner import planner_names
from ..scenario import MAX_MAGNITUDE, Scenario


@dataclass(frozen=True)
class Variant:
    """One planner: None keeps the scene's value.

    Attributes:
        repulsion: ``"whole-body"``, ``"inertial"`` or ``"paper"``.
        kp: attractive stiffness [1/s^2].
        kv: damping [1/s], or ``"critical"`` for 2 sqrt(kp).
        k0: repulsive gain (eq. 14).
        rho0: influence distance [m].
        limits: obey the URDF's effort and joint limits.
        escape: ``"detour"``, ``"circulation"`` or ``"none"``.
        goal_scaling: the repulsion faded near the goal (GoalScaling()) or not; None keeps the scene's.
        law: ``"corrected"`` (gravity compensated) or ``"printed"`` (the paper's eq. 11).
        planner: ``"guided"`` (route, carrot, parking) or ``"field"`` (the paper's field with ``escape``).
    """

    repulsion: str | None = None
    kp: float | None = None
    kv: float | str | None = None
    k0: float | None = None
    rho0: float | None = None
    limits: bool | None = None
    escape: str | None = None
    law: str = "corrected"
    goal_scaling: bool | None = None
    planner: str | None = None

    def __post_init__(self) -> None:
        choices = {"repulsion": REPULSIONS, "escape": ESCAPES, "law": LAWS, "planner": tuple(planner_names())}
        for name, allowed in choices.items():
            value = getattr(self, name)
            if value is not None and value not in allowed:
                raise ScenarioError(f"variant {name}={value!r}: expected one of {list(allowed)}")
        for name in ("kp", "k0", "rho0"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, int | float) and not isinstance(value, bool) and 0 < value <= MAX_MAGNITUDE):
                raise ScenarioError(f"variant {name}={value!r}: expected a number > 0 and at most {MAX_MAGNITUDE:g}")
        if self.kv is not None and self.kv != "critical":
            if isinstance(self.kv, bool) or not isinstance(self.kv, int | float) or not 0 <= self.kv <= MAX_MAGNITUDE:
                raise ScenarioError(f"variant kv={self.kv!r}: expected a number >= 0 and at most {MAX_MAGNITUDE:g}, or 'critical'")
        for name in ("limits", "goal_scaling"):
            value = getattr(self, name)
            if value is not None and not isinstance(value, bool):
                raise ScenarioError(f"variant {name}={value!r}: expected true or false")

    def apply(self, scenario: Scenario) -> Scenario:
        """``scenario`` with this variant's choices."""
        changes: dict[str, Any] = {}
        for name in ("repulsion", "kp", "k0", "rho0", "limits", "escape", "planner"):
            value = getattr(self, name)
            if value is not None:
                changes[name] = value
        kp = changes.get("kp", scenario.kp)
        if self.kv == "critical":
            changes["kv"] = Attractive.critical_damping(kp)
        elif self.kv is not None:
            changes["kv"] = float(self.kv)
        if self.goal_scaling is not None:
            changes["goal_scaling"] = GoalScaling() if self.goal_scaling else None
        return scenario.replace(**changes)

    def fields(self) -> dict[str, Any]:
        """The variant as a JSON-ready dict."""
        return dataclasses.asdict(self)

    @property
    def key(self) -> str:
        """A canonical identifier: the fields that are set, sorted, as ``name=value`` joined by ``;``."""
        return ";".join(f"{k}={json.dumps(v)}" for k, v in sorted(self.fields().items()) if v is not None)

    def label(self, names: Iterable[str] | None = None) -> str:
        """A short label of the given fields (default: every field that is set)."""
        items = self.fields()
        names = [k for k, v in items.items() if v is not None] if names is None else list(names)
        return ", ".join(f"{k}={items[k]}" for k in names)


VARIANT_FIELDS = tuple(f.name for f in dataclasses.fields(Variant))


def from_key(key: str) -> Variant:
    """The variant of a :attr:`Variant.key` (a row's ``variant`` column)."""
    fields = {}
    for item in key.split(";"):
        name, _, value = item.partition("=")
        fields[name] = json.loads(value)
    return Variant(**fields)


def _parse_value(name: str, text: str) -> Any:
    text = text.strip()
    if name in ("repulsion", "escape", "law", "planner"):
        return text
    if name in ("limits", "goal_scaling"):
        if text.lower() in ("true", "on", "yes", "1"):
            return True
        if text.lower() in ("false", "off", "no", "0"):
            return False
        raise ScenarioError(f"variant {name}={text!r}: expected true or false")
    if name == "kv" and text == "critical":
        return text
    try:
        return float(text)
    except ValueError:
        raise ScenarioError(f"variant {name}={text!r}: expected a number") from None


def parse_vary(items: Sequence[str]) -> dict[str, list[Any]]:
    """``["kv=2,critical", "repulsion=paper,whole-body"]`` to ``{"kv": [2.0, "critical"], ...}``.

    Raises:
        ScenarioError: an unknown field, a missing ``=``, an empty or repeated field.
    """
    out: dict[str, list[Any]] = {}
    for item in items:
        name, sep, values = item.partition("=")
        name = name.strip()
        if not sep:
            raise ScenarioError(f"--vary {item!r}: expected FIELD=V1,V2,... with FIELD one of {list(VARIANT_FIELDS)}")
        if name not in VARIANT_FIELDS:
            raise ScenarioError(f"unknown variant field {name!r}: expected one of {list(VARIANT_FIELDS)}")
        if name in out:
            raise ScenarioError(f"variant field {name!r} is given twice")
        parsed = [_parse_value(name, v) for v in values.split(",") if v.strip()]
        if not parsed:
            raise ScenarioError(f"--vary {item!r}: no values for {name!r}")
        out[name] = parsed
    return out


def variant_grid(swept: Mapping[str, Sequence[Any]], fixed: Mapping[str, Any] | None = None) -> list[Variant]:
    """Every combination of the swept fields (in their given order), each with the ``fixed`` fields too.

    Raises:
        ScenarioError: an unknown field or a bad value (the variant's own check).
    """
    fixed = dict(fixed or {})
    for name in (*swept, *fixed):
        if name not in VARIANT_FIELDS:
            raise ScenarioError(f"unknown variant field {name!r}: expected one of {list(VARIANT_FIELDS)}")
    names = list(swept)
    grid = [Variant(**fixed, **dict(zip(names, combo, strict=True))) for combo in itertools.product(*swept.values())]
    keys = [v.key for v in grid]
    if len(set(keys)) != len(keys):
        raise ScenarioError("the variant grid repeats a variant (a value is given twice)")
    return grid
