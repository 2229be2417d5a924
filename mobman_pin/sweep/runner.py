"""One run of one scene under one variant, to one row; batches of them, for a worker.

A row holds plain numbers and strings only (see :data:`ROW_COLUMNS`), so
that every backend returns, and every format stores, the same values. A run
that raises is a row with status ``"error"`` and the message, never a lost
sweep. Everything but ``wall_time`` is a function of the task alone: the same
task gives the same row on any worker.
"""

from __future__ import annotations

import json
import math
import time
import traceback
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from ..exceptions import MobmanError, UnreachableError
from ..pipeline import run_scenario
from ..scenario import build_robot
from .scenes import SceneSpec, random_scene, template
from .variants import Variant

#: the columns of a row, in order, with their meaning and units
ROW_COLUMNS: dict[str, str] = {
    "scene": "the scene's index in the sweep",
    "seed": "the scene's seed (random_scene(seed, spec) draws it again)",
    "density": "obstacles per m^2 of the corridor",
    "n_obstacles": "obstacles placed",
    "dropped": "obstacles left out for want of a free place",
    "distance": "start-to-goal distance of the base [m]",
    "variant": "the variant's key (Variant.key)",
    "repulsion": "repulsion mode used",
    "kp": "attractive stiffness used [1/s^2]",
    "kv": "damping used [1/s]",
    "k0": "repulsive gain used",
    "rho0": "influence distance used [m]",
    "limits": "effort and joint limits enforced",
    "escape": "local-minimum escape used",
    "goal_scaling": "repulsion faded near the goal (GoalScaling) or plain FIRAS",
    "planner": "guided (route, carrot, parking) or field (the paper's field with the escape)",
    "route_length": "the guided planner's route for the base point [m] (NaN: none)",
    "route_tier": "the route's tier (planner.route.TIERS: 1 most cautious; 0: none)",
    "replans": "new routes taken when the base point left the route's tube",
    "law": "torque law",
    "engine": "the engine that stepped it (pinocchio or compiled)",
    "status": "converged, finished, local minimum, collision, diverged, unreachable (no way: the evidence in error) or error",
    "tasks_converged": "|X - X_d| within 1 cm at the end",
    "configuration_reached": "the goal configuration at the end: tasks within 1 cm, P 2 cm, heading 2 deg, joints 0.05",
    "t_end": "simulated time at the end [s]",
    "t_converged": "time of convergence [s] (NaN unless converged)",
    "final_task_error": "|X - X_d| at the end [m]",
    "final_position_error": "base position error against q_goal at the end [m]",
    "final_heading_error": "|heading error| against q_goal at the end [deg]",
    "final_joint_error": "largest |joint error| against q_goal at the end [rad or m]",
    "progress": "1 - final / initial task error",
    "min_clearance": "smallest clearance to any obstacle over the run [m] (NaN without obstacles)",
    "nearest_obstacle": "the obstacle nearest the robot at the end ('' without obstacles)",
    "end_clearance": "clearance to it at the end [m]",
    "peak_tau_ratio": "largest |tau| / tau_max over joints and time (joints with a finite limit)",
    "peak_tau_joint": "the joint where it happened",
    "range_violation": "largest excursion beyond a joint range [rad or m] (0: none)",
    "speed_violation": "largest excursion beyond a joint speed limit [rad/s or m/s] (0: none)",
    "steps": "recorded steps",
    "wall_time": "wall-clock time of the run on its worker [s]",
    "error": "the error message of a run that raised ('' otherwise)",
}

#: the columns that may differ between two runs of the same task
NONDETERMINISTIC = ("wall_time",)


class Task(NamedTuple):
    """One run to do: a scene of the sweep under one variant."""

    scene: int
    seed: int
    density: float
    spec: Mapping[str, Any]  #: SceneSpec fields except density
    variant: Mapping[str, Any]  #: Variant fields


_ROBOTS: dict[tuple[str, str], Any] = {}  # per process: building a robot costs 0.1-2 s


def _robot(spec: SceneSpec):
    key = (spec.robot, json.dumps(spec.robot_table, sort_keys=True))  # a worker builds each robot once
    if key not in _ROBOTS:
        _ROBOTS[key] = build_robot(template(spec.robot, spec.robot_table))
    return _ROBOTS[key]


def _row(task: Task, variant: Variant, **values: Any) -> dict[str, Any]:
    row: dict[str, Any] = dict.fromkeys(ROW_COLUMNS, math.nan)
    row.update(scene=task.scene, seed=task.seed, density=float(task.density), variant=variant.key, law=variant.law)
    row.update(
        n_obstacles=0, dropped=0, repulsion="", limits=False, escape="", goal_scaling=False, engine="", status="error", nearest_obstacle="", steps=0,
        peak_tau_joint="", error="", range_violation=0.0, speed_violation=0.0, planner="", route_tier=0, replans=0, tasks_converged=False,
        configuration_reached=False,
    )  # fmt: skip
    row.update(values)
    return row


def error_row(task: Task, why: str) -> dict[str, Any]:
    """The row of a task that could not run: status ``"error"`` and the reason."""
    return _row(task, Variant(**task.variant), error=why)


def run_task(task: Task) -> dict[str, Any]:
    """Draw the task's scene, simulate it under its variant, and return the row (never raises)."""
    start = time.perf_counter()
    variant = Variant(**task.variant)
    try:
        spec = SceneSpec(**{**task.spec, "density": task.density})
        robot = _robot(spec)
        scene = random_scene(task.seed, spec, robot=robot)
        sc = variant.apply(scene.scenario)
        meta = dict(
            n_obstacles=len(sc.obstacles), dropped=scene.dropped, distance=float(np.hypot(*sc.q_goal[:2])),
            repulsion=str(sc.repulsion), kp=float(sc.kp), kv=float(sc.kv), k0=float(sc.k0), rho0=float(sc.rho0),
            limits=bool(sc.limits), escape=str(sc.escape), goal_scaling=sc.goal_scaling is not None, planner=str(sc.planner),
        )  # fmt: skip
    except Exception as exc:  # noqa: BLE001 - a bad scene is a row, not a lost sweep
        return _row(task, variant, error=_message(exc), wall_time=time.perf_counter() - start)
    try:
        run = run_scenario(sc, law=variant.law, robot=robot)
    except UnreachableError as exc:  # no way exists: counted apart from the planner's failures, with the evidence
        return _row(task, variant, **meta, status="unreachable", error=_message(exc), wall_time=time.perf_counter() - start)
    except Exception as exc:  # noqa: BLE001
        return _row(task, variant, **meta, error=_message(exc), wall_time=time.perf_counter() - start)
    return _row(task, variant, **{**meta, **outcome(run)}, wall_time=time.perf_counter() - start)  # the figures as run win


def outcome(run) -> dict[str, Any]:
    """The row's figures of a finished (or failed) :class:`~mobman_pin.pipeline.Run`."""
    res = run.result
    n = len(res.t)
    out: dict[str, Any] = {"engine": str(run.engine_name), "status": res.status, "steps": n}
    route = None if run.plan is None else run.plan.route
    out["rho0"], out["goal_scaling"] = float(run.controller.firas.rho0), run.controller.goal_scaling is not None  # as run
    if route is not None:
        out["route_length"], out["route_tier"], out["replans"] = float(route.length), int(route.tier), run.controller.guide.replans
    reached = res.goal_reached()
    out["tasks_converged"], out["configuration_reached"] = reached["tasks"], bool(reached["configuration"])
    if run.error is not None:  # a diverged, collided or stalled run: its message, as the command line prints it
        out["error"] = _message(run.error)
    if n == 0:
        return out
    err = res.task_error
    out["t_end"] = float(res.t[-1])
    out["t_converged"] = float(res.t[-1]) if res.converged else math.nan
    out["final_task_error"] = float(err[-1])
    out["progress"] = float(1.0 - err[-1] / err[0]) if err[0] > 0 else math.nan
    cfg = res.configuration_error()
    if cfg is not None:
        out["final_position_error"] = cfg["position_m"]
        out["final_heading_error"] = abs(cfg["heading_deg"])
        out["final_joint_error"] = cfg["max_abs_joint"]
    if res.clearance.shape[1]:
        out["min_clearance"] = float(np.min(res.clearance))
        j = int(np.argmin(res.clearance[-1]))
        out["nearest_obstacle"] = res.obstacle_names[j]
        out["end_clearance"] = float(res.clearance[-1, j])
    limits = res.limits_report()
    ratios = limits["max_torque_ratio"]
    if ratios:
        joint = max(ratios, key=ratios.get)
        out["peak_tau_ratio"], out["peak_tau_joint"] = float(ratios[joint]), joint
    out["range_violation"] = float(max(limits["position_violations"].values(), default=0.0))
    out["speed_violation"] = float(max(limits["velocity_violations"].values(), default=0.0))
    return out


def _message(exc: BaseException) -> str:
    if isinstance(exc, MobmanError):
        return f"{type(exc).__name__}: {exc}"
    # not the package's own error: a bug; keep where it happened
    tb = traceback.extract_tb(exc.__traceback__)[-1:]
    where = f" ({tb[0].filename.rsplit('/', 1)[-1]}:{tb[0].lineno})" if tb else ""
    return f"{type(exc).__name__}: {exc}{where}"


def run_batch(tasks: Sequence[Task]) -> list[dict[str, Any]]:
    """The rows of ``tasks``, in order: what a worker runs for one scheduled task."""
    return [run_task(t) for t in tasks]
