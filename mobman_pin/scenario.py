"""Scenarios: start, goal, gains, obstacles, duration and step; the paper's (section 5) and files.

A scenario file (TOML or JSON) has these fields; every one but ``start`` and
``goal`` has a default (the paper's scenario)::

    name = "my run"
    duration = 20.0          # [s]
    dt = 0.001               # [s]
    [start]                  # the paper's q: (x, y) [m], phi and theta in degrees
    x = 0.0
    y = 0.0
    phi_deg = 0.0
    theta_deg = [0.0, 60.0, 120.0]
    [goal]
    x = 5.0
    y = 4.0
    phi_deg = 30.0
    theta_deg = [60.0, 10.0, 20.0]
    [gains]
    kp = 2.0                 # [1/s^2]
    kv = 2.0                 # [1/s] (the paper: kv = kp)
    k0 = 1.0
    rho0 = 1.0               # [m], the influence distance (not printed in the paper)
    [params]                 # optional PaperParams overrides, e.g. l2 = 0.6
    [[obstacles]]
    kind = "cylinder"        # sphere | box | cylinder | scan
    name = "pillar"
    center = [2.6, 2.2, 0.4]
    radius = 0.3
    height = 1.0
    [[obstacles]]
    kind = "scan"            # a partly scanned obstacle (eq. 15)
    name = "ball"
    sensor = [0.2, 0.0, 0.8]
    box = [[-10, 10], [-10, 10], [0.45, 10]]
    resolution = 0.04
    source = { kind = "sphere", center = [3.5, 3.6, 0.75], radius = 0.25 }

A bad file raises :class:`~mobman_pin.ScenarioError` naming the field.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .exceptions import MobmanError, ScenarioError
from .params import PaperParams
from .planning.obstacles import Box, Cylinder, Obstacle, ScannedObstacle, Sphere
from .planning.potentials import DEFAULT_RHO0

#: defaults of a scenario (the paper's section 5), defined once
DEFAULTS: dict[str, float] = {"kp": 2.0, "k0": 1.0, "rho0": DEFAULT_RHO0, "duration": 20.0, "dt": 1e-3}

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

OBSTACLE_KINDS = ("sphere", "box", "cylinder", "scan")


def paper_configuration(x: float, y: float, phi_deg: float, theta_deg: tuple[float, float, float]) -> np.ndarray:
    """q = [x, y, phi, th1, th2, th3] from metres and degrees."""
    return np.array([x, y, *np.radians([phi_deg, *theta_deg])], dtype=float)


@dataclass(frozen=True)
class Scenario:
    """Everything a run needs besides the robot model.

    Attributes:
        q_start, q_goal: configurations (6,) [m, rad]; X_s and X_d follow from
            forward kinematics.
        kp, kv, k0, rho0: gains (eq. 11-14); rho0 [m].
        obstacles: the obstacles.
        duration, dt: [s].
        params: the robot's physical parameters.
    """

    name: str
    q_start: np.ndarray
    q_goal: np.ndarray
    kp: float = DEFAULTS["kp"]
    kv: float = DEFAULTS["kp"]  # the paper: kv = kp
    k0: float = DEFAULTS["k0"]
    rho0: float = DEFAULTS["rho0"]
    obstacles: tuple[Obstacle, ...] = ()
    duration: float = DEFAULTS["duration"]
    dt: float = DEFAULTS["dt"]
    params: PaperParams = field(default_factory=PaperParams)

    def replace(self, **changes: Any) -> Scenario:
        """A copy with the given fields changed."""
        import dataclasses

        return dataclasses.replace(self, **changes)


def paper_scenario(params: PaperParams | None = None) -> Scenario:
    """Section 5: (0, 0, 0 deg; 0, 60, 120 deg) to (5, 4, 30 deg; 60, 10, 20 deg), kp = 2, k0 = 1.

    The paper's obstacles are not given; these are placed so that without
    repulsion the robot collides (tests/test_scenario.py): a pillar on the
    base's straight path and a ball in the arm's path, of which the robot's
    sensor at the start has scanned only the upper, facing part.
    """
    params = PaperParams() if params is None else params
    pillar = Cylinder(center=np.array([2.55, 2.15, 0.4]), radius=0.3, height=1.0, name="pillar")
    ball = Sphere(center=np.array([3.75, 3.65, 0.7]), radius=0.22, name="ball")
    scan = ScannedObstacle(
        ball, sensor=[0.2, 0.0, 0.8], box=((-10.0, 10.0), (-10.0, 10.0), (0.55, 10.0)), resolution=0.08, name="ball (scanned)"
    )
    return Scenario(
        name="Guo & Hu 2005, section 5",
        q_start=paper_configuration(0.0, 0.0, 0.0, (0.0, 60.0, 120.0)),
        q_goal=paper_configuration(5.0, 4.0, 30.0, (60.0, 10.0, 20.0)),
        obstacles=(pillar, scan),
        params=params,
    )


# ---------------------------------------------------------------- files
def load_scenario(path: str | Path) -> Scenario:
    """Read a TOML (``.toml``) or JSON (``.json``) scenario file (see the module doc)."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"scenario file not found: {path}")
    try:
        if path.suffix == ".toml":
            data = tomllib.loads(path.read_text())
        elif path.suffix == ".json":
            data = json.loads(path.read_text())
        else:
            raise ScenarioError(f"scenario file {path}: unknown format {path.suffix!r}; expected .toml or .json")
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise ScenarioError(f"scenario file {path} is malformed: {exc}") from exc
    return scenario_from_dict(data, source=str(path))


def scenario_from_dict(data: Mapping[str, Any], source: str = "scenario") -> Scenario:
    """Build a :class:`Scenario` from parsed TOML/JSON data; errors name the field."""
    r = _Reader(source)
    r.mapping("", data)
    r.only("", data, ("name", "duration", "dt", "start", "goal", "gains", "params", "obstacles"))
    base = DEFAULTS
    params_data = data.get("params", {})
    r.mapping("params", params_data)
    try:
        params = PaperParams.from_dict(params_data)
    except MobmanError as exc:
        raise ScenarioError(f"{source}: field 'params': {exc}") from exc
    gains = data.get("gains", {})
    r.mapping("gains", gains)
    r.only("gains", gains, ("kp", "kv", "k0", "rho0"))
    kp = r.number("gains.kp", gains.get("kp", base["kp"]), positive=True)
    obstacles_data = data.get("obstacles", [])
    if not isinstance(obstacles_data, list):
        r.fail("obstacles", "expected a list of tables", obstacles_data)
    return Scenario(
        name=str(data.get("name", Path(source).stem)),
        q_start=r.configuration("start", data.get("start")),
        q_goal=r.configuration("goal", data.get("goal")),
        kp=kp,
        kv=r.number("gains.kv", gains.get("kv", kp), nonnegative=True),
        k0=r.number("gains.k0", gains.get("k0", base["k0"]), nonnegative=True),
        rho0=r.number("gains.rho0", gains.get("rho0", base["rho0"]), positive=True),
        obstacles=tuple(r.obstacle(f"obstacles[{i}]", o) for i, o in enumerate(obstacles_data)),
        duration=r.number("duration", data.get("duration", base["duration"]), positive=True),
        dt=r.number("dt", data.get("dt", base["dt"]), positive=True),
        params=params,
    )


class _Reader:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, name: str, expected: str, got: Any) -> None:
        raise ScenarioError(f"{self.source}: field {name!r}: {expected}, got {got!r}")

    def mapping(self, name: str, value: Any) -> None:
        if not isinstance(value, Mapping):
            self.fail(name or "<top level>", "expected a table", value)

    def only(self, name: str, value: Mapping[str, Any], allowed: tuple[str, ...]) -> None:
        unknown = sorted(set(value) - set(allowed))
        if unknown:
            where = f"{name}." if name else ""
            self.fail(f"{where}{unknown[0]}", f"unknown field; valid fields are {list(allowed)}", value[unknown[0]])

    def number(self, name: str, value: Any, positive: bool = False, nonnegative: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(name, "expected a finite number", value)
        if positive and value <= 0:
            self.fail(name, "expected a number > 0", value)
        if nonnegative and value < 0:
            self.fail(name, "expected a number >= 0", value)
        return float(value)

    def vector(self, name: str, value: Any, n: int) -> np.ndarray:
        if not isinstance(value, (list, tuple)) or len(value) != n:
            self.fail(name, f"expected a list of {n} numbers", value)
        return np.array([self.number(f"{name}[{i}]", x) for i, x in enumerate(value)])

    def configuration(self, name: str, value: Any) -> np.ndarray:
        if value is None:
            self.fail(name, "missing; expected a table with x, y, phi_deg, theta_deg", value)
        self.mapping(name, value)
        self.only(name, value, ("x", "y", "phi_deg", "theta_deg"))
        for key in ("x", "y", "phi_deg", "theta_deg"):
            if key not in value:
                self.fail(f"{name}.{key}", "missing", None)
        theta = self.vector(f"{name}.theta_deg", value["theta_deg"], 3)
        return paper_configuration(
            self.number(f"{name}.x", value["x"]), self.number(f"{name}.y", value["y"]),
            self.number(f"{name}.phi_deg", value["phi_deg"]), tuple(theta),
        )  # fmt: skip

    def obstacle(self, name: str, value: Any) -> Obstacle:
        self.mapping(name, value)
        kind = value.get("kind")
        if kind not in OBSTACLE_KINDS:
            self.fail(f"{name}.kind", f"expected one of {list(OBSTACLE_KINDS)}", kind)
        label = str(value.get("name", f"{kind} {name}"))
        try:
            if kind == "scan":
                self.only(name, value, ("kind", "name", "source", "sensor", "box", "resolution"))
                if value.get("source", {}).get("kind") == "scan":
                    self.fail(f"{name}.source.kind", "expected a primitive (sphere, box, cylinder)", "scan")
                source = self.obstacle(f"{name}.source", value.get("source"))
                box = value.get("box")
                if box is not None:
                    if not isinstance(box, list) or len(box) != 3:
                        self.fail(f"{name}.box", "expected [[a1, b1], [a2, b2], [a3, b3]]", box)
                    box = tuple(tuple(self.vector(f"{name}.box[{i}]", b, 2)) for i, b in enumerate(box))
                return ScannedObstacle(
                    source, self.vector(f"{name}.sensor", value.get("sensor"), 3), box,
                    self.number(f"{name}.resolution", value.get("resolution", 0.05), positive=True), name=label,
                )  # fmt: skip
            center = self.vector(f"{name}.center", value.get("center"), 3)
            if kind == "sphere":
                self.only(name, value, ("kind", "name", "center", "radius"))
                return Sphere(center=center, radius=self.number(f"{name}.radius", value.get("radius"), positive=True), name=label)
            if kind == "cylinder":
                self.only(name, value, ("kind", "name", "center", "radius", "height"))
                return Cylinder(
                    center=center, radius=self.number(f"{name}.radius", value.get("radius"), positive=True),
                    height=self.number(f"{name}.height", value.get("height"), positive=True), name=label,
                )  # fmt: skip
            self.only(name, value, ("kind", "name", "center", "size", "yaw_deg"))
            size = self.vector(f"{name}.size", value.get("size"), 3)
            if np.any(size <= 0):
                self.fail(f"{name}.size", "expected positive sizes", value.get("size"))
            return Box(center=center, size=tuple(size), yaw=math.radians(self.number(f"{name}.yaw_deg", value.get("yaw_deg", 0.0))), name=label)
        except ScenarioError as exc:
            if str(exc).startswith(self.source):
                raise
            raise ScenarioError(f"{self.source}: field {name!r}: {exc}") from exc
