"""Fixed-step RK4 simulation of the reduced dynamics, with checks and recording.

The state is (q, v): q' = S(q) v and v' from eq. 7, so the nonholonomic
constraint holds to rounding by construction. The torque is held constant over
each step (a controller sampled at 1/dt). A run ends when it converges, or
with a :class:`~mobman_pin.SimulationError` carrying the partial
:class:`SimulationResult` when it diverges, collides or stalls in a local
minimum.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from ._validation import as_positive, as_vector
from .exceptions import (
    CollisionError,
    DivergenceError,
    LocalMinimumError,
    MobmanError,
    SimulationError,
)
from .kernels import jit, leaf
from .model import MobileManipulator
from .planning.control import ControlOutput

Controller = Callable[[np.ndarray, np.ndarray], ControlOutput]


@dataclass(frozen=True)
class StopCriteria:
    """When a run ends.

    Attributes:
        goal_tolerance: |X - X_d| below which the goal is reached [m].
        speed_tolerance: |Xdot| below which the robot is at rest [m/s].
        settle_time: how long both must hold to stop as converged [s].
        stall_time: how long at rest far from the goal means a local minimum [s].
        progress_window: how long without progress means a local minimum [s]:
            the best |X - X_d| so far has not dropped by ``min_progress``, or
            by a tenth of itself near the goal (a robot that chatters against
            an obstacle is never at rest).
        min_progress: the progress that counts far from the goal [m].
        max_speed: |v| above which the run diverged [rad/s].
        max_torque: |tau| above which the run diverged [N m].
    """

    goal_tolerance: float = 0.01
    speed_tolerance: float = 2e-3
    settle_time: float = 0.5
    stall_time: float = 1.0
    progress_window: float = 8.0
    min_progress: float = 5e-3
    max_speed: float = 1e4
    max_torque: float = 1e7


#: what :func:`stop_check` returns
RUNNING, CONVERGED, NONFINITE_STATE, COLLISION, NONFINITE_TORQUE, BLOWUP, AT_REST, NO_PROGRESS = range(8)
#: the slots of the checks' counters (:func:`stop_check`)
AT_GOAL, AT_REST_STEPS, BEST_ERR, BEST_K = range(4)


def criteria_vector(stop: StopCriteria, dt: float) -> np.ndarray:
    """The criteria as :func:`stop_check` reads them, steps counted at ``dt`` [s]."""
    return np.array([
        stop.goal_tolerance, stop.speed_tolerance, max(1, int(round(stop.settle_time / dt))), max(1, int(round(stop.stall_time / dt))),
        max(1, int(round(stop.progress_window / dt))), stop.min_progress, stop.max_speed, stop.max_torque,
    ], dtype=float)  # fmt: skip


def _new_counters() -> np.ndarray:
    """The checks' counters at the start of a run."""
    c = np.zeros(4)
    c[BEST_ERR] = np.inf
    return c


new_counters = jit(_new_counters)


def _stop_check(
    k: int, state_finite: bool, v_max: float, tau_max: float, min_clear: float, err: float, speed: float, has_goal: bool,
    counters: np.ndarray, crit: np.ndarray,
) -> int:  # fmt: skip
    """Whether the run ends at step k, and why (RUNNING ... NO_PROGRESS); updates ``counters``.

    The one definition of the stop rules of :class:`StopCriteria`, in this order: a non-finite
    state, a collision (``min_clear`` <= 0), a non-finite or blown-up torque or speed, then,
    with a goal, convergence, rest far from the goal, and no progress. ``err`` = |X - X_d| and
    ``speed`` = |X'| are read only with a goal.
    """
    if not state_finite:
        return NONFINITE_STATE
    if min_clear <= 0.0:
        return COLLISION
    if not math.isfinite(tau_max):
        return NONFINITE_TORQUE
    if v_max > crit[6] or tau_max > crit[7]:
        return BLOWUP
    if not has_goal:
        return RUNNING
    tol, speed_tol = crit[0], crit[1]
    counters[AT_GOAL] = counters[AT_GOAL] + 1.0 if (err < tol and speed < speed_tol) else 0.0
    counters[AT_REST_STEPS] = counters[AT_REST_STEPS] + 1.0 if (err >= tol and speed < speed_tol and k > 0) else 0.0
    best = counters[BEST_ERR]
    if err < best - min(crit[5], 0.1 * best):
        counters[BEST_ERR], counters[BEST_K] = err, float(k)
    if counters[AT_GOAL] >= crit[2]:
        return CONVERGED
    if counters[AT_REST_STEPS] >= crit[3]:
        return AT_REST
    if err >= tol and k - counters[BEST_K] >= crit[4]:
        return NO_PROGRESS
    return RUNNING


stop_check = leaf(_stop_check)


def stop_message(code: int, t: float, stop: StopCriteria, err: float, counters: np.ndarray, clear: np.ndarray,
                 obstacle_names: Sequence[str], v_max: float, tau_max: float) -> tuple[str, type[MobmanError] | None, str]:  # fmt: skip
    """(status, the exception to raise or None, message) of a run that ended with ``code`` at time t [s]."""
    if code == NONFINITE_STATE:
        return "diverged", DivergenceError, f"non-finite state at t = {t:.3f} s"
    if code == COLLISION:
        i = int(np.argmin(clear))
        return "collision", CollisionError, f"collision with obstacle {obstacle_names[i]!r} at t = {t:.3f} s (clearance {clear[i]:.3g} m)"
    if code == NONFINITE_TORQUE:
        return "diverged", DivergenceError, f"non-finite torque at t = {t:.3f} s"
    if code == BLOWUP:
        return "diverged", DivergenceError, (
            f"blow-up at t = {t:.3f} s: max |v| = {v_max:.3g} rad/s (limit {stop.max_speed:g}), "
            f"max |tau| = {tau_max:.3g} N m (limit {stop.max_torque:g})"
        )
    if code == CONVERGED:
        return "converged", None, f"converged at t = {t:.3f} s, |X - X_d| = {err:.2e} m"
    if code == AT_REST:
        return "local minimum", LocalMinimumError, (
            f"local minimum: at rest (|Xdot| < {stop.speed_tolerance:g} m/s for {stop.stall_time:g} s) "
            f"at t = {t:.3f} s, {err:.3f} m from the goal"
        )
    if code == NO_PROGRESS:
        best = counters[BEST_ERR]
        return "local minimum", LocalMinimumError, (
            f"local minimum: no progress (|X - X_d| not below {best - min(stop.min_progress, 0.1 * best):.3f} m "
            f"for {stop.progress_window:g} s) at t = {t:.3f} s, {err:.3f} m from the goal"
        )
    return "finished", None, ""


@dataclass(frozen=True)
class SimulationResult:
    """A recorded run; arrays have one row per recorded step (time t[k])."""

    t: np.ndarray  #: (n,) [s]
    q: np.ndarray  #: (n, nq)
    v: np.ndarray  #: (n, nv)
    tau: np.ndarray  #: (n, nv) [N m], applied over [t_k, t_k+1)
    X: np.ndarray  #: (n, m) the task outputs [m, rad]
    task_error: np.ndarray  #: (n,) |X - X_d| (orientation rows as log(R R_d^T)) [m, rad]; NaN without a goal
    clearance: np.ndarray  #: (n, n_obstacles) [m]
    #: (n,) sideways slip of the integrated path over the step that ended at row k,
    #: |A(q_mid) (q_k - q_{k-1})| / dt with q_mid the step's midpoint [m/s] (0 at row 0)
    lateral_slip: np.ndarray
    sigma_min: np.ndarray  #: (n,) smallest singular value of J (wheel columns as rim speed)
    energy: np.ndarray  #: (n,) T + U [J]
    #: (n,) E(t_k) - E(0) - (work of tau up to t_k) [J]; the work of step j is tau_j . (RK4 integral of v)
    energy_balance: np.ndarray
    status: str  #: "converged", "finished", "diverged", "collision", "local minimum"
    message: str
    obstacle_names: tuple[str, ...] = ()
    wall_time: float = 0.0  #: [s]
    X_d: np.ndarray | None = None
    tau_request: np.ndarray | None = None  #: (n, nv) the law's torque before the limits [N m]
    tau_names: tuple[str, ...] = ()  #: the names of tau's entries: the wheel joints, then robot.joint_names
    effort_limit: np.ndarray | None = None  #: (nv,) the limits used [N m or N]; None: unlimited
    joint_lower: np.ndarray | None = None  #: (nq - 3,) the joints' ranges [rad or m]
    joint_upper: np.ndarray | None = None
    velocity_limit: np.ndarray | None = None  #: (nv - 2,) the joints' speed limits [rad/s or m/s]
    q_goal: np.ndarray | None = None  #: (nq,) the goal configuration, if the goal has one

    @property
    def converged(self) -> bool:
        """Whether the run stopped because it reached the goal."""
        return self.status == "converged"

    def configuration_error(self) -> dict | None:
        """The final configuration against ``q_goal``: heading [deg] and each joint [deg, or m if prismatic-like].

        None without a goal configuration.
        """
        if self.q_goal is None or not len(self.t):
            return None
        q = self.q[-1]
        dphi = math.degrees(math.atan2(math.sin(q[2] - self.q_goal[2]), math.cos(q[2] - self.q_goal[2])))
        names = self.tau_names[2:] if len(self.tau_names) == len(q) - 1 else tuple(f"q{i}" for i in range(3, len(q)))
        joints = {n: float(q[3 + i] - self.q_goal[3 + i]) for i, n in enumerate(names)}
        return {"heading_deg": dphi, "position_m": float(np.hypot(*(q[:2] - self.q_goal[:2]))), "joints": joints,
                "max_abs_joint": float(max((abs(x) for x in joints.values()), default=0.0))}  # fmt: skip

    def limits_report(self) -> dict:
        """The largest |tau| / tau_max per joint, the fraction of steps saturated, and range or speed violations."""
        out: dict = {"max_torque_ratio": {}, "saturated_fraction": {}, "position_violations": {}, "velocity_violations": {}}
        if not len(self.t):
            return out
        names = self.tau_names or tuple(f"tau{i}" for i in range(self.tau.shape[1]))
        if self.effort_limit is not None:
            lim = self.effort_limit
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(np.isfinite(lim), np.abs(self.tau) / lim, 0.0)
            for i, n in enumerate(names):
                if np.isfinite(lim[i]):
                    out["max_torque_ratio"][n] = float(ratio[:, i].max())
                    out["saturated_fraction"][n] = float(np.mean(ratio[:, i] >= 1.0 - 1e-9))
        if self.joint_lower is not None and self.joint_upper is not None:
            joints = self.q[:, 3:]
            over = np.maximum(self.joint_lower - joints, joints - self.joint_upper).max(axis=0)
            for i, n in enumerate(names[2:]):
                if over[i] > 1e-9:
                    out["position_violations"][n] = float(over[i])
        if self.velocity_limit is not None:
            over_v = (np.abs(self.v[:, 2:]) - self.velocity_limit).max(axis=0)
            for i, n in enumerate(names[2:]):
                if over_v[i] > 1e-9:
                    out["velocity_violations"][n] = float(over_v[i])
        return out

    def summary(self) -> dict:
        """The numbers of the run, JSON-ready."""
        sim_time = float(self.t[-1]) if len(self.t) else 0.0
        min_clear = {n: float(np.min(self.clearance[:, i])) for i, n in enumerate(self.obstacle_names)} if len(self.t) else {}
        return {
            "status": self.status,
            "message": self.message,
            "converged": self.converged,
            "converged_means": "the task outputs reached X_d (|X - X_d| below the goal tolerance, at rest); "
            "final_configuration_error says how far the configuration is from q_goal",
            "final_task_error": float(self.task_error[-1]) if len(self.t) else None,
            "min_clearance": min_clear,
            "max_lateral_slip": float(np.max(self.lateral_slip)) if len(self.t) else None,
            "lateral_drift": float(np.sum(self.lateral_slip) * (self.t[1] - self.t[0])) if len(self.t) > 1 else 0.0,
            "max_abs_torque": dict(zip(self.tau_names or tuple(f"tau{i}" for i in range(self.tau.shape[1])), np.max(np.abs(self.tau), axis=0).tolist(), strict=True))
            if len(self.t)
            else {},
            "tau_names": list(self.tau_names),
            "effort_limit": None if self.effort_limit is None else [None if not np.isfinite(x) else float(x) for x in self.effort_limit],
            "limits": self.limits_report(),
            "final_configuration_error": self.configuration_error(),
            "min_singular_value": float(np.min(self.sigma_min)) if len(self.t) else None,
            "energy_balance": float(self.energy_balance[-1]) if len(self.t) else None,
            "max_abs_energy_balance": float(np.max(np.abs(self.energy_balance))) if len(self.t) else None,
            "work": float(self.energy[-1] - self.energy[0] - self.energy_balance[-1]) if len(self.t) else None,
            "all_finite": bool(all(np.all(np.isfinite(a)) for a in (self.q, self.v, self.tau, self.X))),
            "sim_time_s": sim_time,
            "wall_time_s": self.wall_time,
            "real_time_factor": sim_time / self.wall_time if self.wall_time > 0 else None,
            "steps": int(len(self.t)),
            "units": {
                "final_task_error": "m", "min_clearance": "m", "max_lateral_slip": "m/s", "lateral_drift": "m",
                "max_abs_torque": "N m (N for prismatic joints)", "energy_balance": "J", "max_abs_energy_balance": "J",
                "work": "J", "sim_time_s": "s", "wall_time_s": "s",
            },
        }  # fmt: skip

    def save_npz(self, path: str | Path) -> None:
        """Write t, q, v, tau, X (and the other records) to an ``.npz`` file."""
        np.savez_compressed(
            path, t=self.t, q=self.q, v=self.v, tau=self.tau, X=self.X, clearance=self.clearance,
            lateral_slip=self.lateral_slip, sigma_min=self.sigma_min, energy=self.energy, energy_balance=self.energy_balance,
            obstacle_names=np.array(self.obstacle_names, dtype=str),
        )  # fmt: skip


def rk4_step(
    robot: MobileManipulator, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One RK4 step of (q' = S v, v' = forward dynamics) with tau held constant.

    Returns (q_next, v_next, v_int): v_int = integral of v over the step by the
    same RK4 quadrature, dt/6 (v1 + 2 v2 + 2 v3 + v4), so that the work of the
    step is tau . v_int [J].
    """
    drive = robot.drive

    def f(q_: np.ndarray, v_: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return drive.S(q_) @ v_, robot.forward_dynamics_unchecked(q_, v_, tau)

    v1, v2 = v, v
    k1q, k1v = f(q, v1)
    v2 = v + 0.5 * dt * k1v
    k2q, k2v = f(q + 0.5 * dt * k1q, v2)
    v3 = v + 0.5 * dt * k2v
    k3q, k3v = f(q + 0.5 * dt * k2q, v3)
    v4 = v + dt * k3v
    k4q, k4v = f(q + dt * k3q, v4)
    return (
        q + dt / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q),
        v + dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v),
        dt / 6.0 * (v1 + 2 * v2 + 2 * v3 + v4),
    )


class Engine(Protocol):
    """What :func:`simulate` needs of an engine: one step and the energy."""

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_next, v_next, integral of v over the step) with tau held."""
        ...

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic plus potential energy T + U [J]."""
        ...


class PinocchioEngine:
    """RK4 step and energy from Pinocchio (the reference)."""

    def __init__(self, robot: MobileManipulator) -> None:
        self.robot = robot

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One RK4 step of dt [s] with tau held: (q, v, the integral of v over the step)."""
        return rk4_step(self.robot, q, v, tau, dt)

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic plus potential energy [J]."""
        return self.robot.energy_unchecked(q, v)


def simulate(
    robot: MobileManipulator,
    controller: Controller | None,
    q0: object,
    v0: object | None = None,
    duration: float = 20.0,
    dt: float = 1e-3,
    X_d: object | None = None,
    stop: StopCriteria = StopCriteria(),
    obstacle_names: Sequence[str] = (),
    progress: Callable[[int], None] | None = None,
    engine: PinocchioEngine | None = None,
    q_goal: object | None = None,
) -> SimulationResult:
    """Integrate from (q0, v0) for ``duration`` [s] at step ``dt`` [s].

    ``controller(q, v)`` returns a :class:`ControlOutput`; None applies zero
    torque (a passive robot; then clearances are not computed, and X is the
    paper's output). ``X_d`` (the task outputs' goal; its error uses the
    controller's ``tasks.error`` when it has one) enables the convergence and
    local-minimum checks; ``q_goal`` adds the final configuration error to the
    summary. ``progress(k)`` is called every
    100 steps. ``engine`` (step and energy) defaults to :class:`PinocchioEngine`;
    :class:`mobman_pin.fast.CompiledEngine` steps the closed forms (the whole compiled run,
    law and obstacles included, is :func:`mobman_pin.loop.simulate_compiled`).

    Raises:
        DivergenceError, CollisionError, LocalMinimumError: with ``.result``
            holding every step computed up to the event.
    """
    q = as_vector("q0", q0, robot.nq)
    v = np.zeros(robot.nv) if v0 is None else as_vector("v0", v0, robot.nv)
    duration, dt = as_positive("duration", duration), as_positive("dt", dt)
    tasks = getattr(controller, "tasks", None)
    m = tasks.dim if tasks is not None else 5
    goal = None if X_d is None else as_vector("X_d", X_d, m)
    q_goal_arr = None if q_goal is None else as_vector("q_goal", q_goal, robot.nq)
    task_error = tasks.error if tasks is not None else (lambda X_, g_: X_ - g_)
    n_steps = int(round(duration / dt))
    n_obs = len(obstacle_names)
    rec = {
        "t": np.empty(n_steps + 1), "q": np.empty((n_steps + 1, robot.nq)), "v": np.empty((n_steps + 1, robot.nv)),
        "tau": np.empty((n_steps + 1, robot.nv)), "X": np.empty((n_steps + 1, m)), "task_error": np.full(n_steps + 1, np.nan),
        "clearance": np.empty((n_steps + 1, n_obs)), "lateral_slip": np.zeros(n_steps + 1),
        "sigma_min": np.empty(n_steps + 1), "energy": np.empty(n_steps + 1), "energy_balance": np.empty(n_steps + 1),
        "tau_request": np.empty((n_steps + 1, robot.nv)),
    }  # fmt: skip
    has_request = False
    crit, counters = criteria_vector(stop, dt), new_counters()
    error: type[MobmanError] | None = None
    status, message = "finished", f"ran the full {duration:g} s"
    zero = np.zeros(robot.nv)
    work = 0.0
    engine = PinocchioEngine(robot) if engine is None else engine
    start = time.perf_counter()
    k = 0
    for k in range(n_steps + 1):
        if controller is not None:
            out = controller(q, v)
            tau, X, Xdot, clear, smin = out.tau, out.X, out.Xdot, out.clearance, out.sigma_min
            if out.tau_request is not None:
                rec["tau_request"][k], has_request = out.tau_request, True
        else:
            X, J, _ = robot.output_kinematics_unchecked(q, v)
            tau, Xdot, clear = zero, J @ v, np.full(n_obs, np.inf)
            smin = float(np.linalg.svd(J, compute_uv=False)[-1])
        rec["t"][k], rec["q"][k], rec["v"][k], rec["tau"][k], rec["X"][k] = k * dt, q, v, tau, X
        rec["clearance"][k], rec["sigma_min"][k] = clear, smin
        rec["energy"][k] = engine.energy(q, v)
        rec["energy_balance"][k] = rec["energy"][k] - rec["energy"][0] - work
        if progress is not None and k % 100 == 0:
            progress(k)
        # --- checks on the recorded state (stop_check: the rules written once, for the compiled run too)
        v_max, tau_max = float(np.abs(v).max()), float(np.abs(tau).max())
        err = speed = 0.0
        if goal is not None:
            e = task_error(X, goal)
            err, speed = math.sqrt(float(e @ e)), math.sqrt(float(Xdot @ Xdot))
        finite = math.isfinite(float(q.sum())) and math.isfinite(v_max)
        code = stop_check(k, finite, v_max, tau_max, float(np.min(clear)) if n_obs else np.inf, err, speed, goal is not None, counters, crit)
        if goal is not None and code not in (NONFINITE_STATE, COLLISION, NONFINITE_TORQUE, BLOWUP):
            rec["task_error"][k] = err
        if code != RUNNING:
            status, error, message = stop_message(code, k * dt, stop, err, counters, clear, obstacle_names, v_max, tau_max)
        if status != "finished" or k == n_steps:
            break
        q_next, v, v_int = engine.step(q, v, tau, dt)
        work += float(tau @ v_int)
        phi_mid = 0.5 * (q[2] + q_next[2])
        rec["lateral_slip"][k + 1] = abs(math.sin(phi_mid) * (q_next[0] - q[0]) - math.cos(phi_mid) * (q_next[1] - q[1])) / dt
        q = q_next
    wall = time.perf_counter() - start
    if not has_request:
        rec["tau_request"] = None  # type: ignore[assignment]
    if status == "local minimum":
        message += saturation_note(robot, rec["tau"][max(0, k - 100) : k + 1])
    result = SimulationResult(
        **{name: (a[: k + 1] if a is not None else None) for name, a in rec.items()},
        status=status, message=message, obstacle_names=tuple(obstacle_names), wall_time=wall, X_d=goal,
        tau_names=(*robot.wheel_joints, *robot.joint_names), effort_limit=robot.effort_limit.copy(),
        joint_lower=robot.joint_lower.copy(), joint_upper=robot.joint_upper.copy(),
        velocity_limit=robot.velocity_limit.copy(), q_goal=q_goal_arr,
    )  # fmt: skip
    if error is not None:
        raise error(message, result)
    return result


def saturation_note(robot: MobileManipulator, tau: np.ndarray) -> str:
    """'; saturated: NAME (LIMIT N m), ...' for the joints at their effort limit over the last steps, or ''."""
    names = (*robot.wheel_joints, *robot.joint_names)
    lim = robot.effort_limit
    hit = [f"{names[i]} ({lim[i]:g} N m)" for i in range(len(lim)) if np.isfinite(lim[i]) and np.mean(np.abs(tau[:, i]) >= lim[i] * (1 - 1e-6)) > 0.5]
    return f"; saturated: {', '.join(hit)}" if hit else ""


__all__ = ["PinocchioEngine", "SimulationResult", "StopCriteria", "rk4_step", "simulate", "SimulationError"]
