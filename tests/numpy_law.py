"""The torque law in plain numpy: the independent reference that the package's law is held equal to.

:class:`mobman_pin.control.controller.PotentialFieldController` orchestrates the law's compiled leaves
(:mod:`mobman_pin.control.law`), which the compiled loop calls too. This module is the law written again
from its documented form with numpy's SVD, LAPACK's solves and explicit index sets, as the controller was
before it called the leaves (``tests/test_law_reference.py`` holds the two equal per query). It shares
with the package only what is not the law's composition: the task kinematics and the repulsion (Pinocchio
and coal, held to the tree kernels and GJK elsewhere), the joint holds, the speed caps, the guided
planner's acceleration and the torque QP (each tested against its own reference).
"""

from __future__ import annotations

import math

import numpy as np

from mobman_pin.control.controller import PotentialFieldController
from mobman_pin.control.guided import guided_accel_into
from mobman_pin.control.limits import limit_torque, speed_caps_into
from mobman_pin.control.modes import TorqueLaw


def dls_with_null_space(J: np.ndarray, b: np.ndarray, col_scale: np.ndarray, epsilon: float, lambda_max: float):
    """x = J# b by numpy's SVD of J with columns scaled by ``col_scale``, Nakamura's damping: (x, sigma_min, lambda, N).

    N = I - J# J (n, n), orthogonal in the scaled velocities.
    """
    Js = J * col_scale
    U, s, Vt = np.linalg.svd(Js, full_matrices=False)
    smin = float(s[-1])
    lam2 = 0.0 if smin >= epsilon else lambda_max**2 * (1.0 - (smin / epsilon) ** 2)
    y = Vt.T @ ((s / (s * s + lam2)) * (U.T @ b))
    Ns = np.eye(J.shape[1]) - (Vt.T * (s * s / (s * s + lam2))) @ Vt
    N = (col_scale[:, None] * Ns) / col_scale[None, :]
    return col_scale * y, smin, float(np.sqrt(lam2)), N


def posture_acceleration(c: PotentialFieldController, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """v'_posture (nv,): the joints toward q_ref, the wheels and the joints damped."""
    p = c.posture
    a = np.empty(c.robot.nv)
    a[:2] = -p.wheel_damping * v[:2]
    a[2:] = -p.kp * (q[3:] - c.q_ref) - p.kv * v[2:]
    return a


def _fold_and_hold(c, v, vdot, gamma, Mbar, held_j, a_held):
    fold = np.linalg.solve(Mbar, gamma) if np.any(gamma) else np.zeros(len(vdot))
    speed_caps_into(v, c.robot.velocity_limit.astype(float), c.limits.speed_fraction, c.limits.damping, vdot, fold, held_j, a_held)
    held = np.concatenate([[False, False], held_j])
    if np.any(held):
        vdot = vdot + fold
        vdot[held] = a_held[held_j]
        gamma = np.zeros_like(gamma)
    return vdot, gamma, held


def reference_law(c: PotentialFieldController, q: np.ndarray, v: np.ndarray):
    """(tau, tau*, sigma_min, lambda) of ``c``'s law at (q, v), for a fresh guide and detour (no shift under way).

    The guide, when there is one, is stepped from its reset state, as the controller's call after ``reset()``.
    """
    assert c.circulation is None, "the reference has no circulation"
    robot, limits = c.robot, c.limits
    scale = np.ones(robot.nv)
    scale[:2] = 1.0 / robot.drive.R
    eps, lmax = c.inverse.epsilon, c.inverse.lambda_max
    X, J, Jdv, _ = c.tasks.kinematics(q, v)
    Xdot = J @ v
    rd = robot.reduced_dynamics_unchecked(q, v)
    gamma, F_extra, _ = c.repulsion(q, X, rd.Mbar)
    e = c.tasks.error(X, c.attractive.X_d)
    if c.goal_scaling is not None:
        s = c.goal_scaling.scale(math.sqrt(float(e @ e)))
        gamma, F_extra = s * gamma, s * F_extra
    sl = c.tasks.base_rows
    park = None
    if c.guide is not None:
        c.guide.reset()
        shift, park = c.guide.step(q, X[sl], c.attractive.X_d[sl], robot.look_ahead)
        if c.guide.new_route(q) is not None:  # L off the route's tube: the controller's new route from q
            shift, park = c.guide.step(q, X[sl], c.attractive.X_d[sl], robot.look_ahead)
        for t, rows in zip(c.tasks.tasks, c.tasks.slices, strict=True):
            if t.kind in ("position", "base"):
                e[rows.start : rows.start + 2] -= shift[:2]
    speed = np.inf if limits is None else limits.task_speed
    if limits is None:
        F = -c.tasks.kp * e - c.tasks.kv * Xdot + F_extra
    else:
        F = c.tasks.speed_limited_attraction(e, Xdot, speed) + F_extra
    held = None
    if park is not None:
        b = F - Jdv
        _, smin, lam, _ = dls_with_null_space(J, b, scale, eps, lmax)
        r = sl.start
        bx, by = float(b[r]), float(b[r + 1])
        if park[0] != 0.0:
            bx = c.guide.guide.servo * (park[1] - Xdot[r]) - Jdv[r]
            by = c.guide.guide.servo * (park[2] - Xdot[r + 1]) - Jdv[r + 1]
        vdot = np.empty(robot.nv)
        fraction = math.inf if limits is None else limits.speed_fraction
        guided_accel_into(J, r, bx, by, v, q, c.guide.q_goal, (float(c.tasks.kp[0]), fraction), robot.velocity_limit.astype(float), vdot)
        if limits is not None:
            held_j, a_held = limits.barrier(q[3:], v[2:], robot.joint_lower, robot.joint_upper, robot.velocity_limit)
            vdot, gamma, held = _fold_and_hold(c, v, vdot, gamma, rd.Mbar, held_j, a_held)
    elif limits is None:
        vdot, smin, lam, N = dls_with_null_space(J, F - Jdv, scale, eps, lmax)
        if c.redundant:
            vdot += N @ posture_acceleration(c, q, v)
    else:
        held_j, a_held = limits.barrier(q[3:], v[2:], robot.joint_lower, robot.joint_upper, robot.velocity_limit)
        held = np.concatenate([[False, False], held_j])
        vdot = np.zeros(robot.nv)
        vdot[held] = a_held[held_j]
        free = ~held
        Jf = J[:, free]
        vf, smin, lam, Nf = dls_with_null_space(Jf, F - Jdv - J[:, held] @ vdot[held], scale[free], eps, lmax)
        if Jf.shape[0] < Jf.shape[1]:
            vf += Nf @ posture_acceleration(c, q, v)[free]
        vdot[free] = vf
        vdot, gamma, held = _fold_and_hold(c, v, vdot, gamma, rd.Mbar, held_j, a_held)
    rhs = rd.Mbar @ vdot + rd.Vbar + gamma
    if c.law is TorqueLaw.CORRECTED:
        rhs = rhs + rd.Gbar
    tau_star = np.linalg.solve(rd.Bbar, rhs)
    tau = tau_star
    if limits is not None:
        tau, _ = limit_torque(tau_star, rd.Mbar, J, robot.effort_limit, limits.mu, held)
    return tau, tau_star, smin, lam
