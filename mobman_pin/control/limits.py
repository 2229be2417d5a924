"""Actuator and joint limits: a box-constrained QP on the torque, and joint-range barriers.

**Torques.** The unconstrained law asks for tau* = Mbar v'* + Vbar + Gbar +
Gamma_rep (Bbar = I). Clipping tau* breaks the task behaviour, so the torque
sent is the solution of

    min_tau  1/2 |J Mbar^-1 (tau - tau*)|^2 + mu/2 (tau - tau*)^T Mbar^-1 (tau - tau*)
    s.t.     -tau_max <= tau <= tau_max

The first term is the task acceleration lost to the limits (X'' = J v' + J' v
and v' = Mbar^-1 (tau - Vbar - Gbar)), the second, small, the rest of the
motion (the null space) in the kinetic metric. When tau* is within the
limits the solution is tau* exactly: the law is unchanged.

:func:`box_qp` solves it with a primal active-set method (exact in a finite
number of steps; plain numpy, numba-compatible).

**Task speed.** The attraction of eq. 12 grows with the distance to the goal
(kp |X - X_d|: 10 m/s^2 at the paper's start), and so do the torques it asks
for. With limits on, it becomes a speed servo toward the goal whose speed is
capped (Khatib 1986): F_d = -kv (X' - X'_d), X'_d = -(kp/kv) (X - X_d) scaled
to at most ``task_speed`` per task. Near the goal it is eq. 12 unchanged.

**Joint ranges and speeds.** A joint that moves toward a range limit faster
than it could stop there (sqrt(2 b d) with the braking b and the distance d
left), or faster than its speed limit allows, is *held*: its acceleration is
set to bring it back to the allowed speed, and the tasks are solved with the
other joints (the saturation-in-the-null-space idea of Flacco, De Luca &
Khatib 2012, at acceleration level). The torque QP weights the held joints'
accelerations above the tasks, so that the limits keep priority. Once v' is
known, a joint that v' with the repulsion folded in would drive out of its
speed band is held too (:func:`speed_caps_into`): the band's margin alone
let a light joint cross the limit between two steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..exceptions import ScenarioError
from ..jit import jit, leaf
from ..numerics.linalg import spd_solve


def _box_qp(H: np.ndarray, x_star: np.ndarray, lo: np.ndarray, hi: np.ndarray, max_iter: int = 100) -> tuple[np.ndarray, int]:
    """argmin 1/2 (x - x*)^T H (x - x*) subject to lo <= x <= hi, for H symmetric positive definite.

    Returns (x, the number of iterations); x = x* when x* is feasible. A primal
    active-set method: each iteration either adds the first bound met on the way
    to the minimiser with the active set held, or frees the bound whose
    multiplier has the wrong sign. Plain loops and a Cholesky solve: numba
    compiles it for the compiled run and the Python law calls the same code.
    """
    n = x_star.shape[0]
    x = np.minimum(np.maximum(x_star, lo), hi)
    # active[i]: 0 free, -1 at lo, +1 at hi
    active = np.zeros(n, dtype=np.int64)
    for i in range(n):
        if x[i] <= lo[i] and x_star[i] < lo[i]:
            active[i] = -1
        elif x[i] >= hi[i] and x_star[i] > hi[i]:
            active[i] = 1
    free = np.empty(n, dtype=np.int64)
    target = np.empty(n)
    step = np.empty(n)
    for it in range(max_iter):
        nf = 0
        for i in range(n):
            if active[i] == 0:
                free[nf] = i
                nf += 1
        target[:] = x
        if nf > 0:
            # minimiser over the free variables with the fixed ones held
            Hff = np.empty((nf, nf))
            rhs = np.zeros(nf)
            for a in range(nf):
                for b in range(nf):
                    Hff[a, b] = H[free[a], free[b]]
                for c in range(n):
                    if active[c] != 0:
                        rhs[a] += H[free[a], c] * (x[c] - x_star[c])
            sol = spd_solve(Hff, rhs)
            for a in range(nf):
                target[free[a]] = x_star[free[a]] - sol[a]
        alpha, blocking = 1.0, -1
        for i in range(n):
            step[i] = target[i] - x[i]
        for i in range(n):
            if active[i] != 0:
                continue
            if step[i] < 0.0 and target[i] < lo[i]:
                a = (lo[i] - x[i]) / step[i]
                if a < alpha:
                    alpha, blocking = a, i
            elif step[i] > 0.0 and target[i] > hi[i]:
                a = (hi[i] - x[i]) / step[i]
                if a < alpha:
                    alpha, blocking = a, i
        for i in range(n):
            x[i] += alpha * step[i]
        if blocking >= 0:
            x[blocking] = lo[blocking] if step[blocking] < 0.0 else hi[blocking]
            active[blocking] = -1 if step[blocking] < 0.0 else 1
            continue
        # at the minimiser of the working set: check the multipliers of the fixed bounds
        worst, release = 0.0, -1
        for i in range(n):
            if active[i] == 0:
                continue
            grad = 0.0
            for c in range(n):
                grad += H[i, c] * (x[c] - x_star[c])
            # at lo the multiplier is grad_i (must be >= 0); at hi it is -grad_i
            m = grad if active[i] < 0 else -grad
            if m < worst:
                worst, release = m, i
        if release < 0:
            return x, it + 1
        active[release] = 0
    return x, max_iter


box_qp = jit(_box_qp)


def _joint_holds(
    q: np.ndarray, qdot: np.ndarray, lower: np.ndarray, upper: np.ndarray, speed: np.ndarray,
    speed_fraction: float, brake: float, buffer: float, damping: float,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """:meth:`Limits.barrier` with the limits' numbers as arguments: :func:`joint_holds_into`, allocating."""
    held = np.zeros(q.shape[0], dtype=np.bool_)
    out = np.zeros(q.shape[0])
    joint_holds_into(q, qdot, lower, upper, speed, speed_fraction, brake, buffer, damping, held, out)
    return held, out


def _joint_holds_into(
    q: np.ndarray, qdot: np.ndarray, lower: np.ndarray, upper: np.ndarray, speed: np.ndarray,
    speed_fraction: float, brake: float, buffer: float, damping: float, held: np.ndarray, out: np.ndarray,
) -> int:  # fmt: skip
    """:meth:`Limits.barrier` into held (n,) bool and out (n,) (the one definition); returns how many are held."""
    n = q.shape[0]
    count = 0
    for i in range(n):
        held[i], out[i] = False, 0.0
        cap = speed_fraction * speed[i]
        hi, lo = cap, -cap  # the allowed range of q'_i
        ff_hi = ff_lo = 0.0  # the allowed speed's own rate of change, fed forward (else the hold lags by 1/damping)
        if math.isfinite(upper[i]):
            d = upper[i] - q[i] - buffer
            v_stop = math.sqrt(2.0 * brake * d) if d > 0.0 else -math.sqrt(2.0 * brake * -d)
            if v_stop < hi:
                hi, ff_hi = v_stop, -brake
        if math.isfinite(lower[i]):
            d = q[i] - lower[i] - buffer
            v_stop = -math.sqrt(2.0 * brake * d) if d > 0.0 else math.sqrt(2.0 * brake * -d)
            if v_stop > lo:
                lo, ff_lo = v_stop, brake
        if qdot[i] > hi:
            held[i], out[i] = True, -damping * (qdot[i] - hi) + ff_hi
            count += 1
        elif qdot[i] < lo:
            held[i], out[i] = True, -damping * (qdot[i] - lo) + ff_lo
            count += 1
    return count


joint_holds_into = leaf(_joint_holds_into)


def _speed_caps_into(
    qdot: np.ndarray, speed: np.ndarray, speed_fraction: float, damping: float, vdot: np.ndarray, fold: np.ndarray,
    held: np.ndarray, out: np.ndarray,
) -> int:  # fmt: skip
    """Hold the joints that v' + fold would drive out of their speed band; returns how many it holds.

    :func:`joint_holds_into` holds a joint once it is past ``speed_fraction`` of its speed limit, so a light joint
    that the repulsion accelerates (fold = Mbar^-1 Gamma_rep) could cross the band's margin between two steps and
    the limit itself before the hold caught it (Stretch's wrist yaw, 1.7 % past its limit). This bounds the joint's
    acceleration instead, at the rate that reaches the band's edge exponentially:
    -damping (q'_i + cap) <= v'_i <= -damping (q'_i - cap), cap = speed_fraction * speed_i. A joint whose v'_i + fold_i
    is beyond a bound is held at it. ``qdot``, ``vdot``, ``fold``: (nv,) reduced (the first two the wheels, never
    capped); ``speed``, ``held``, ``out``: (nv - 2,) the joints; the joints held already are left as they are.
    """
    count = 0
    for i in range(held.shape[0]):
        cap = speed_fraction * speed[i]
        if held[i] or not math.isfinite(cap):
            continue
        a = vdot[i + 2] + fold[i + 2]
        a_hi, a_lo = -damping * (qdot[i + 2] - cap), -damping * (qdot[i + 2] + cap)
        if a > a_hi:
            held[i], out[i] = True, a_hi
            count += 1
        elif a < a_lo:
            held[i], out[i] = True, a_lo
            count += 1
    return count


speed_caps_into = leaf(_speed_caps_into)
joint_holds = jit(_joint_holds)


def _limit_torque(
    tau_star: np.ndarray, Mbar: np.ndarray, J: np.ndarray, tau_max: np.ndarray, mu: float, held: np.ndarray,
    held_weight: float = 100.0,
) -> tuple[np.ndarray, int]:  # fmt: skip
    """The torque QP of the module doc: (tau, iterations). tau = tau* when |tau*| <= tau_max.

    ``held``: the reduced velocities (nv,) whose acceleration the limits fix (bool); their rows
    of Mbar^-1 join the task rows with weight ``held_weight``, so that the limits keep priority.
    """
    n = tau_star.shape[0]
    within = True
    for i in range(n):
        if not abs(tau_star[i]) <= tau_max[i]:
            within = False
    if within:
        return tau_star.copy(), 0
    Minv = np.empty((n, n))
    e = np.zeros(n)
    for c in range(n):
        e[:] = 0.0
        e[c] = 1.0
        Minv[:, c] = spd_solve(Mbar, e)
    A = J @ Minv
    H = A.T @ A
    for r in range(n):
        if held[r]:
            for a in range(n):
                for b in range(n):
                    H[a, b] += held_weight * Minv[r, a] * Minv[r, b]
    tr_h = tr_m = 0.0
    for i in range(n):
        tr_h += H[i, i]
        tr_m += Minv[i, i]
    w = mu * tr_h / tr_m
    for a in range(n):
        for b in range(n):
            H[a, b] += w * Minv[a, b]
    H = 0.5 * (H + H.T)
    return box_qp(H, tau_star, -tau_max, tau_max)


limit_torque_kernel = jit(_limit_torque)


def limit_torque(
    tau_star: np.ndarray, Mbar: np.ndarray, J: np.ndarray, tau_max: np.ndarray, mu: float, held: np.ndarray | None = None,
    held_weight: float = 100.0,
) -> tuple[np.ndarray, int]:
    """The torque QP of the module doc: (tau, iterations). tau = tau* when |tau*| <= tau_max.

    ``held``: the reduced velocities (nv,) whose acceleration the limits fix; their rows of
    Mbar^-1 join the task rows with weight ``held_weight``, so that the limits keep priority.
    """
    held_b = np.zeros(tau_star.shape[0], dtype=bool) if held is None else np.asarray(held, dtype=bool)
    return limit_torque_kernel(
        np.ascontiguousarray(tau_star, dtype=float), np.ascontiguousarray(Mbar, dtype=float), np.ascontiguousarray(J, dtype=float),
        np.ascontiguousarray(tau_max, dtype=float), float(mu), held_b, float(held_weight),
    )  # fmt: skip


class LimitSettings(NamedTuple):
    """:class:`Limits`' numbers as the compiled law reads them (:meth:`Limits.settings`)."""

    task_speed: float  #: [m/s, rad/s per task]
    brake: float  #: [rad/s^2 or m/s^2]
    speed_fraction: float  #: [-]
    buffer: float  #: [rad or m]
    damping: float  #: [1/s]
    mu: float  #: [-]


#: the settings of the unlimited law (never read: :attr:`mobman_pin.control.law.Modes.limited` is off)
NO_LIMITS = LimitSettings(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Limits:
    """What a robot that obeys its limits adds to the law: a task speed limit, joint range and speed holds, the torque QP.

    Attributes:
        task_speed: the attraction's speed limit [m/s, rad/s per task]: F_d = -kv (X' - X'_d) with
            X'_d = -(kp/kv) (X - X_d), scaled down to this norm per task (Khatib 1986); kv = 0 keeps eq. 12.
        brake: the deceleration a joint may use to stop at its range limit [rad/s^2 or m/s^2]: a joint
            at distance d from its limit may move toward it at sqrt(2 brake d) at most.
        speed_fraction: the share of the URDF's speed limit a joint may use [-].
        buffer: how far inside its range a joint stops [rad or m].
        damping: how fast a held joint is brought back to its allowed speed [1/s].
        mu: weight of the null-space term of the torque QP, relative to the task term [-].
    """

    task_speed: float = 0.5
    brake: float = 2.0
    speed_fraction: float = 0.95
    buffer: float = 2e-3
    damping: float = 20.0
    mu: float = 0.1

    def __post_init__(self) -> None:
        for name in ("task_speed", "brake", "speed_fraction", "buffer", "damping", "mu"):
            value = getattr(self, name)
            if name == "buffer" and np.isfinite(value) and value >= 0.0:
                continue
            if not (np.isfinite(value) and value > 0.0):
                raise ScenarioError(f"Limits.{name} must be a finite number > 0, got {value!r}")

    def settings(self) -> LimitSettings:
        """The numbers as the compiled law reads them (:attr:`mobman_pin.control.law.Law.limits`)."""
        return LimitSettings(float(self.task_speed), float(self.brake), float(self.speed_fraction), float(self.buffer),
                             float(self.damping), float(self.mu))  # fmt: skip

    def barrier(self, q: np.ndarray, qdot: np.ndarray, lower: np.ndarray, upper: np.ndarray, speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The joints held by their limits and the acceleration they get: (held (n,) bool, v' (n,)).

        A joint is held when it moves toward a range limit faster than it could stop with
        ``brake`` (sqrt(2 brake d), d the distance left; past the limit, it is sent back at
        sqrt(2 brake |d|)), or faster than ``speed_fraction`` of its speed limit. A held joint
        gets v' = -damping (q' - its allowed speed).
        """
        return joint_holds(q, qdot, lower, upper, speed, self.speed_fraction, self.brake, self.buffer, self.damping)

