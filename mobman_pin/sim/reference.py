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
from typing import Protocol

import numpy as np

from .._validation import as_positive, as_vector
from ..control.controller import ControlOutput
from ..dynamics.model import MobileManipulator
from ..exceptions import InputError, MobmanError
from ..planner.guide import goal_error
from .result import SimulationResult, record_steps, row_floats
from .stop import (
    BLOWUP,
    COLLISION,
    INTERRUPTED,
    NONFINITE_STATE,
    NONFINITE_TORQUE,
    RUNNING,
    StopCriteria,
    new_counters,
    saturation_note,
    stop_check,
    stop_inputs,
    stop_message,
)

Controller = Callable[[np.ndarray, np.ndarray], ControlOutput]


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


def check_output(out: object, nv: int) -> None:
    """Refuse what a controller returned if it is not a ControlOutput with tau of shape (nv,)."""
    if not isinstance(out, ControlOutput):
        raise InputError(
            f"the controller returned a {type(out).__name__}: expected a ControlOutput (tau, X, Xdot, clearance, sigma_min, "
            "damping)"
        )
    if np.shape(out.tau) != (nv,):
        raise InputError(f"the controller returned tau of shape {np.shape(out.tau)}: expected ({nv},) (wheels first, then the joints)")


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
    should_stop: Callable[[], bool] | None = None,
) -> SimulationResult:
    """Integrate from (q0, v0) for ``duration`` [s] at step ``dt`` [s].

    ``controller(q, v)`` returns a :class:`ControlOutput`; None applies zero
    torque (a passive robot; then clearances are not computed, and X is the
    paper's output). ``X_d`` (the task outputs' goal; its error uses the
    controller's ``tasks.error`` when it has one) enables the convergence and
    local-minimum checks; ``q_goal`` adds the final configuration error to the
    summary. ``progress(k)`` is called every
    100 steps; so is ``should_stop()``, and when it is true the run ends there as ``interrupted``. ``engine`` (step and energy) defaults to :class:`PinocchioEngine`;
    :class:`CompiledEngine (benchmarks/compiled_paper.py)` steps the closed forms (the whole compiled run,
    law and obstacles included, is :func:`mobman_pin.engine.loop.simulate_compiled`).

    Raises:
        DivergenceError, CollisionError, LocalMinimumError, RunInterrupted: with ``.result``
            holding every step computed up to the event.
    """
    if controller is not None and not callable(controller):
        raise InputError(f"controller must be None or callable as controller(q, v) -> ControlOutput, got {type(controller).__name__}")
    q = as_vector("q0", q0, robot.nq)
    v = np.zeros(robot.nv) if v0 is None else as_vector("v0", v0, robot.nv)
    duration, dt = as_positive("duration", duration), as_positive("dt", dt)
    if float(np.abs(v).max()) > stop.max_speed:
        raise InputError(
            f"v0 has |v| = {float(np.abs(v).max()):.3g} [rad/s or m/s], above the blow-up limit stop.max_speed="
            f"{stop.max_speed:g}: the run would stop as diverged at t = 0"
        )
    tasks = getattr(controller, "tasks", None)
    m = tasks.dim if tasks is not None else 5
    goal = None if X_d is None else as_vector("X_d", X_d, m)
    q_goal_arr = None if q_goal is None else as_vector("q_goal", q_goal, robot.nq)
    task_error = tasks.error if tasks is not None else (lambda X_, g_: X_ - g_)
    guide = getattr(controller, "guide", None)  # the guided planner: converged means the goal configuration
    n_obs = len(obstacle_names)
    n_steps = record_steps(duration, dt, row_floats(robot.nq, robot.nv, m, n_obs))
    rec = {
        "t": np.empty(n_steps + 1), "q": np.empty((n_steps + 1, robot.nq)), "v": np.empty((n_steps + 1, robot.nv)),
        "tau": np.empty((n_steps + 1, robot.nv)), "X": np.empty((n_steps + 1, m)), "task_error": np.full(n_steps + 1, np.nan),
        "clearance": np.empty((n_steps + 1, n_obs)), "lateral_slip": np.zeros(n_steps + 1),
        "sigma_min": np.empty(n_steps + 1), "energy": np.empty(n_steps + 1), "energy_balance": np.empty(n_steps + 1),
        "tau_request": np.empty((n_steps + 1, robot.nv)),
    }  # fmt: skip
    has_request = False
    crit, counters = stop.settings(dt), new_counters()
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
            if k == 0:
                check_output(out, robot.nv)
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
        finite, v_max, tau_max, speed, min_clear = stop_inputs(q, v, tau, Xdot, clear)
        err = 0.0
        if goal is not None:
            e = task_error(X, goal)
            err = math.sqrt(float(e @ e))
        err_stop = err if guide is None or goal is None else goal_error(err, stop.goal_tolerance, q, guide.q_goal, guide.g)
        code = stop_check(k, finite, v_max, tau_max, min_clear, err_stop, speed, goal is not None, counters, crit)
        if code == RUNNING and k < n_steps and should_stop is not None and k % 100 == 0 and should_stop():
            code = INTERRUPTED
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


__all__ = ["Controller", "Engine", "PinocchioEngine", "rk4_step", "simulate"]
