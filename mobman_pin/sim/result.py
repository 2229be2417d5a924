"""A recorded run: :class:`SimulationResult`, the same for both engines."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._validation import as_positive
from ..exceptions import InputError

#: the most memory a run's records may take [bytes]: a longer run is refused before anything is allocated
MAX_RECORD_BYTES = 4 * 2**30


def row_floats(nq: int, nv: int, m: int, n_obstacles: int) -> int:
    """The floats of one recorded row: t, q, v, tau, tau*, X, the clearances and five scalars."""
    return 1 + nq + 3 * nv + m + n_obstacles + 5


def record_steps(duration: float, dt: float, floats_per_row: int) -> int:
    """The steps of a run of ``duration`` [s] at ``dt`` [s], checked against its records' memory.

    Raises:
        InputError: dt larger than the duration (no step), or records larger than :data:`MAX_RECORD_BYTES`.
    """
    duration, dt = as_positive("duration", duration), as_positive("dt", dt)
    if dt > duration:
        raise InputError(f"dt = {dt:g} s is larger than duration = {duration:g} s: the run would take no step")
    if not math.isfinite(duration / dt):  # a denormal dt: more steps than a float counts
        raise InputError(f"dt = {dt:g} s is too small: duration = {duration:g} s would be more than 1e308 steps; coarsen dt")
    n = int(round(duration / dt))
    need = (n + 1) * floats_per_row * 8
    if need > MAX_RECORD_BYTES:
        raise InputError(
            f"duration = {duration:g} s at dt = {dt:g} s is {n + 1} recorded steps, {need / 2**30:.3g} GiB of records "
            f"(at most {MAX_RECORD_BYTES / 2**30:g} GiB): shorten the run or coarsen dt"
        )
    return n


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

    def goal_reached(self, *, task_tolerance: float = 0.01, position_tolerance: float = 0.02, heading_tolerance_deg: float = 2.0,
                     joint_tolerance: float = 0.05) -> dict:  # fmt: skip
        """Whether the run ends at its goal: ``tasks`` and ``configuration``.

        ``tasks``: |X - X_d| within ``task_tolerance`` [m]; ``configuration``: that, and P within ``position_tolerance`` [m], the heading within ``heading_tolerance_deg``, every joint
        within ``joint_tolerance`` [rad or m] of q_goal; None without q_goal). The defaults are the guided planner's.
        """
        if not len(self.t):
            return {"tasks": False, "configuration": None if self.q_goal is None else False}
        tasks = bool(self.task_error[-1] <= task_tolerance)
        cfg = self.configuration_error()
        configuration = None if cfg is None else bool(
            tasks and cfg["position_m"] <= position_tolerance and abs(cfg["heading_deg"]) <= heading_tolerance_deg
            and cfg["max_abs_joint"] <= joint_tolerance
        )  # fmt: skip
        return {"tasks": tasks, "configuration": configuration}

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
            "converged_means": "the stop rule held: under planner 'field' the task outputs reached X_d (|X - X_d| below the "
            "goal tolerance, at rest); under planner 'guided' the goal configuration too (tasks_converged, configuration_reached)",
            "tasks_converged": self.goal_reached()["tasks"],
            "configuration_reached": self.goal_reached()["configuration"],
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


__all__ = ["MAX_RECORD_BYTES", "SimulationResult", "record_steps", "row_floats"]
